#!/usr/bin/env python3
"""An independent node (Cyclone DDS) that sends soak every kind of malformed
input once, reliably: control clouds on /soak/control_particles and parameter
changes on /soak/parameter_updates. Prints, as `input.kind=count` words, how
many of each kind it sent, for the test to compare with soak's /soak/stats.

Usage: cyclone_hostile_inputs.py DOMAIN_ID
"""
import math
import os
import struct
import sys
import time
from collections import Counter
from dataclasses import dataclass

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ros_types import (Header, ParameterEvent, ParameterValue, Parameter, PointCloud2,  # noqa: E402
                       PointField, Time, double_parameter)

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402

FLOAT32, FLOAT64 = 7, 8
QOS = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(seconds=2)), Policy.History.KeepLast(64))


@dataclass
class NotACloud(IdlStruct, typename="sensor_msgs::msg::dds_::PointCloud2_"):
    """Same type name, different layout: decodes as no PointCloud2."""
    text: str


@dataclass
class NotAnEvent(IdlStruct, typename="rcl_interfaces::msg::dds_::ParameterEvent_"):
    text: str


def cloud(names, rows, width=None, point_step=None, datatype=FLOAT32, big_endian=False, data=None):
    fields = [PointField(name=n, offset=4 * k, datatype=datatype, count=1) for k, n in enumerate(names)]
    step = 4 * len(names) if point_step is None else point_step
    if data is None:
        data = b"".join(struct.pack("<" + "f" * len(r), *r) for r in rows)
    width = len(rows) if width is None else width
    return PointCloud2(header=Header(stamp=Time(sec=0, nanosec=0), frame_id="world"), height=1, width=width,
                       fields=fields, is_bigendian=big_endian, point_step=step, row_step=step * width,
                       data=list(data), is_dense=True)


XYZ = ["x", "y", "z"]
CONTROL = [
    ("layout", cloud(["x", "y"], [(0.1, 0.1)])),                      # no z
    ("non_finite", cloud(XYZ, [(math.nan, 0.1, 0.1)])),
    ("outside_domain", cloud(XYZ, [(1e30, 0.1, 0.1)])),
    ("out_of_range", cloud(XYZ + ["radius"], [(0.1, 0.1, 0.1, -1.0)])),
    ("non_finite", cloud(XYZ + ["strength"], [(0.1, 0.1, 0.1, math.inf)])),
    ("layout", cloud(XYZ, [(0.1, 0.1, 0.1)], point_step=8)),          # z past the point
    ("layout", cloud(XYZ, [(0.1, 0.1, 0.1)], width=2)),               # data for one point of two
    ("too_many_points", cloud(XYZ, [(0.1, 0.1, 0.1)] * 20000)),        # over the 10 000 the node takes
    ("too_many_points", cloud(XYZ, [(0.1, 0.1, 0.1)], width=10_000_000)),  # a header claiming 10 M points
    ("layout", cloud(XYZ, [(0.1, 0.1, 0.1)], big_endian=True)),
    ("layout", cloud(XYZ, [(0.1, 0.1, 0.1)], datatype=9)),             # no such datatype
    ("layout", cloud(XYZ, [(0.1, 0.1, 0.1)], datatype=FLOAT64)),       # x y z as float64, over 4 bytes each
]


def value(kind, double=0.0, string=""):
    return ParameterValue(type=kind, bool_value=False, integer_value=0, double_value=double, string_value=string,
                          byte_array_value=[], bool_array_value=[], integer_array_value=[], double_array_value=[],
                          string_array_value=[])


PARAMETERS = [
    ("unknown_name", double_parameter("solver.no_such_parameter", 0.5)),
    ("non_finite", double_parameter("solver.cfl_factor", math.nan)),
    ("non_finite", double_parameter("solver.cfl_factor", math.inf)),
    ("wrong_type", Parameter(name="solver.cfl_factor", value=value(4, string="0.5"))),  # a string for a double
    ("wrong_type", Parameter(name="solver.cfl_factor", value=value(0))),                # PARAMETER_NOT_SET
    ("unknown_name", double_parameter("", 0.5)),
    ("out_of_range", double_parameter("solver.cfl_factor", 3.0)),
]


def event(parameter):
    return ParameterEvent(stamp=Time(sec=0, nanosec=0), node="/hostile", new_parameters=[],
                          changed_parameters=[parameter], deleted_parameters=[])


def main():
    domain = int(sys.argv[1])
    participant = DomainParticipant(domain)
    clouds = DataWriter(participant, Topic(participant, "rt/soak/control_particles", PointCloud2), qos=QOS)
    events = DataWriter(participant, Topic(participant, "rt/soak/parameter_updates", ParameterEvent), qos=QOS)
    # Other layouts under the same type names, from a participant of their own.
    other = DomainParticipant(domain)
    bogus_clouds = DataWriter(other, Topic(other, "rt/soak/control_particles", NotACloud), qos=QOS)
    bogus_events = DataWriter(other, Topic(other, "rt/soak/parameter_updates", NotAnEvent), qos=QOS)
    time.sleep(4)  # discovery
    sent = Counter()
    for kind, message in CONTROL:
        clouds.write(message)
        sent["control_particles." + kind] += 1
        time.sleep(0.2)
    for kind, parameter in PARAMETERS:
        events.write(event(parameter))
        sent["parameters." + kind] += 1
        time.sleep(0.2)
    bogus_clouds.write(NotACloud(text="not a cloud"))
    sent["control_particles.undecodable"] += 1
    bogus_events.write(NotAnEvent(text="not an event"))
    sent["parameters.undecodable"] += 1
    time.sleep(2)  # let the reliable writers finish before the participants go
    print(" ".join(f"{k}={v}" for k, v in sorted(sent.items())))
    return 0


if __name__ == "__main__":
    sys.exit(main())
