#!/usr/bin/env python3
"""An independent DDS peer (Cyclone DDS) that subscribes to a PointCloud2 topic
as a ROS 2 user's node would and counts what arrives.

Usage: cyclone_cloud_counter.py DOMAIN_ID TOPIC SECONDS best_effort|reliable
Prints `received N clouds of P points (B bytes each) in S s`.
"""
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ros_types import Header, PointField  # noqa: E402  (sets up Cyclone DDS first)

from dataclasses import dataclass  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl.types import sequence, uint32  # noqa: E402


@dataclass
class CloudSize(IdlStruct, typename="sensor_msgs::msg::dds_::PointCloud2_"):
    """PointCloud2 read up to the length of its data: a counter need not turn
    2 MB into a list of Python ints (22 ms a cloud) to count it."""
    header: Header
    height: uint32
    width: uint32
    fields: sequence[PointField]
    is_bigendian: bool
    point_step: uint32
    row_step: uint32
    data_length: uint32

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402


def main():
    domain, topic_name, seconds, reliability = int(sys.argv[1]), sys.argv[2], float(sys.argv[3]), sys.argv[4]
    policy = Policy.Reliability.BestEffort if reliability == "best_effort" else Policy.Reliability.Reliable(duration(milliseconds=100))
    participant = DomainParticipant(domain)
    topic = Topic(participant, "rt" + topic_name, CloudSize)
    reader = DataReader(participant, topic, qos=Qos(policy, Policy.History.KeepLast(1)))
    received, points, size, first = 0, 0, 0, None
    deadline = time.time() + seconds
    while time.time() < deadline:
        clouds = reader.take(N=4)
        for cloud in clouds:
            if not hasattr(cloud, "width"):
                continue  # an invalid sample: the writer went away
            first = first or time.time()
            received += 1
            points, size = cloud.width * cloud.height, cloud.data_length
        if not clouds:
            time.sleep(0.002)
    span = time.time() - first if first else 0.0
    print(f"received {received} clouds of {points} points ({size} bytes each) in {span:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
