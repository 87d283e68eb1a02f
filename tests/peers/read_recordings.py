"""Reads every MCAP file named on the command line with mcap-ros2-support, as a
ROS 2 user would, and prints one line per file: `PATH ok N` (N messages decoded)
or `PATH FAIL N ERROR` (the reader raised after N messages)."""

import sys

from mcap_ros2.reader import read_ros2_messages

for path in sys.argv[1:]:
    n = 0
    try:
        for _ in read_ros2_messages(path):
            n += 1
        print(f"{path} ok {n}")
    except Exception as e:  # noqa: BLE001 - every failure is reported, not raised
        print(f"{path} FAIL {n} {type(e).__name__}: {e}")
