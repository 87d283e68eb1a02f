#!/usr/bin/env python3
"""An independent DDS peer: Cyclone DDS (pip package `cyclonedds`) receives
a cloud (/soak/particles unless TOPIC is given) from the soak node on
loopback and prints what it decoded.

Usage: cyclone_listener.py DOMAIN_ID TIMEOUT_S [TOPIC]
Prints `received W points x=.. y=.. z=.. frame=world stamp=S.N fields=a,b,..`
and exits 0, or exits 1 when nothing arrived in time.
"""
import os
import struct
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ros_types import PointCloud2  # noqa: E402  (sets up Cyclone DDS first)

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402


def main():
    domain, timeout = int(sys.argv[1]), float(sys.argv[2])
    name = sys.argv[3] if len(sys.argv) > 3 else "/soak/particles"
    participant = DomainParticipant(domain)
    topic = Topic(participant, "rt" + name, PointCloud2)
    reader = DataReader(participant, topic, qos=Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(1)))
    deadline = time.time() + timeout
    while time.time() < deadline:
        for cloud in reader.take(N=1):
            offsets = {f.name: f.offset for f in cloud.fields}
            data = bytes(cloud.data)
            x, y, z = (struct.unpack_from("<f", data, offsets[a])[0] for a in "xyz")
            print(f"received {cloud.width} points x={x:.4f} y={y:.4f} z={z:.4f} "
                  f"frame={cloud.header.frame_id} stamp={cloud.header.stamp.sec}.{cloud.header.stamp.nanosec:09d} "
                  f"fields={','.join(f.name for f in cloud.fields)}")
            return 0
        time.sleep(0.05)
    print("nothing received", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
