#!/usr/bin/env python3
"""Another node driving soak: Cyclone DDS publishes one control particle on
/soak/control_particles (reliable) that moves from X0 to X1 along x at
y = Y, z = Z for DURATION seconds, 20 times a second. Every few messages it also
sends a malformed cloud (no z field), which soak must refuse and count.

Usage: cyclone_control_publisher.py DOMAIN_ID DURATION_S X0 X1 Y Z
"""
import os
import struct
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ros_types import Header, PointCloud2, PointField, Time  # noqa: E402

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402

FLOAT32 = 7


def cloud(names, values):
    fields = [PointField(name=n, offset=4 * k, datatype=FLOAT32, count=1) for k, n in enumerate(names)]
    data = struct.pack("<" + "f" * len(values), *values)
    return PointCloud2(header=Header(stamp=Time(sec=0, nanosec=0), frame_id="world"), height=1, width=1,
                       fields=fields, is_bigendian=False, point_step=4 * len(names), row_step=4 * len(names),
                       data=list(data), is_dense=True)


def main():
    domain, run_s = int(sys.argv[1]), float(sys.argv[2])
    x0, x1, y, z = (float(v) for v in sys.argv[3:7])
    participant = DomainParticipant(domain)
    topic = Topic(participant, "rt/soak/control_particles", PointCloud2)
    writer = DataWriter(participant, topic, qos=Qos(Policy.Reliability.Reliable(max_blocking_time=duration(seconds=1)),
                                                     Policy.History.KeepLast(10)))
    start = time.time()
    sent = 0
    speed = (x1 - x0) / run_s
    while time.time() - start < run_s:
        s = time.time() - start
        writer.write(cloud(["x", "y", "z", "vx", "vy", "vz", "radius", "strength"],
                           [x0 + speed * s, y, z, speed, 0.0, 0.0, 0.15, 30.0]))
        sent += 1
        if sent % 10 == 5:
            writer.write(cloud(["x", "y"], [0.0, 0.0]))
        time.sleep(0.05)
    print(f"sent {sent} control clouds")
    return 0


if __name__ == "__main__":
    sys.exit(main())
