#!/usr/bin/env python3
"""Another node changing soak's parameters on /soak/parameter_updates
(rcl_interfaces/ParameterEvent, reliable): one good change and one out of range,
repeated for DURATION seconds so that discovery has time to complete.

Usage: cyclone_parameter_publisher.py DOMAIN_ID DURATION_S NAME VALUE BAD_NAME BAD_VALUE
"""
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ros_types import ParameterEvent, Time, double_parameter  # noqa: E402

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402


def main():
    domain, run_s = int(sys.argv[1]), float(sys.argv[2])
    name, value, bad_name, bad_value = sys.argv[3], float(sys.argv[4]), sys.argv[5], float(sys.argv[6])
    participant = DomainParticipant(domain)
    topic = Topic(participant, "rt/soak/parameter_updates", ParameterEvent)
    writer = DataWriter(participant, topic, qos=Qos(Policy.Reliability.Reliable(max_blocking_time=duration(seconds=1)),
                                                     Policy.History.KeepLast(10)))
    start, sent = time.time(), 0
    while time.time() - start < run_s:
        event = ParameterEvent(stamp=Time(sec=0, nanosec=0), node="/tester", new_parameters=[],
                               changed_parameters=[double_parameter(name, value), double_parameter(bad_name, bad_value)],
                               deleted_parameters=[])
        writer.write(event)
        sent += 1
        time.sleep(0.25)
    print(f"sent {sent} parameter events")
    return 0


if __name__ == "__main__":
    sys.exit(main())
