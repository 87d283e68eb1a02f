#!/usr/bin/env python3
"""An independent DDS peer, as RViz or Foxglove would subscribe: Cyclone DDS
takes one /soak/surface MarkerArray from the soak node and prints each
marker: `marker NS TYPE ACTION POINTS COLORS FRAME x=.. y=.. z=.. a=..`.

Usage: cyclone_surface_listener.py DOMAIN_ID TIMEOUT_S; exits 1 when nothing arrived.
"""
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ros_types import MarkerArray  # noqa: E402  (sets up Cyclone DDS first)

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402


def main():
    domain, timeout = int(sys.argv[1]), float(sys.argv[2])
    participant = DomainParticipant(domain)
    topic = Topic(participant, "rt/soak/surface", MarkerArray)
    reader = DataReader(participant, topic, qos=Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(1)))
    deadline = time.time() + timeout
    while time.time() < deadline:
        for array in reader.take(N=1):
            for m in array.markers:
                p, c = m.points[0], m.colors[0]
                print(f"marker {m.ns} {m.type} {m.action} {len(m.points)} {len(m.colors)} {m.header.frame_id} "
                      f"x={p.x:.4f} y={p.y:.4f} z={p.z:.4f} a={c.a:.3f}")
            return 0
        time.sleep(0.05)
    print("nothing received", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
