#!/usr/bin/env python3
"""An independent DDS peer: Cyclone DDS (pip package `cyclonedds`) receives
/soak/particles from the soak node on loopback and prints what it decoded.

Usage: cyclone_listener.py DOMAIN_ID TIMEOUT_S
Prints `received W points x=.. y=.. z=.. frame=world stamp=S.N` and exits 0, or
exits 1 when nothing arrived in time.
"""
import os
import struct
import sys
import time
from dataclasses import dataclass

CONFIG = """<CycloneDDS><Domain id="any">
  <General><Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces>
    <AllowMulticast>false</AllowMulticast></General>
  <Discovery><Peers><Peer address="127.0.0.1"/></Peers>
    <ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>60</MaxAutoParticipantIndex></Discovery>
  <Internal><SocketReceiveBufferSize min="4MB"/></Internal>
</Domain></CycloneDDS>"""
os.environ["CYCLONEDDS_URI"] = CONFIG

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl.types import int32, sequence, uint8, uint32  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class PointField(IdlStruct, typename="sensor_msgs::msg::dds_::PointField_"):
    name: str
    offset: uint32
    datatype: uint8
    count: uint32


@dataclass
class PointCloud2(IdlStruct, typename="sensor_msgs::msg::dds_::PointCloud2_"):
    header: Header
    height: uint32
    width: uint32
    fields: sequence[PointField]
    is_bigendian: bool
    point_step: uint32
    row_step: uint32
    data: sequence[uint8]
    is_dense: bool


def main():
    domain, timeout = int(sys.argv[1]), float(sys.argv[2])
    participant = DomainParticipant(domain)
    topic = Topic(participant, "rt/soak/particles", PointCloud2)
    reader = DataReader(participant, topic, qos=Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(1)))
    deadline = time.time() + timeout
    while time.time() < deadline:
        for cloud in reader.take(N=1):
            offsets = {f.name: f.offset for f in cloud.fields}
            data = bytes(cloud.data)
            x, y, z = (struct.unpack_from("<f", data, offsets[a])[0] for a in "xyz")
            print(f"received {cloud.width} points x={x:.4f} y={y:.4f} z={z:.4f} "
                  f"frame={cloud.header.frame_id} stamp={cloud.header.stamp.sec}.{cloud.header.stamp.nanosec:09d}")
            return 0
        time.sleep(0.05)
    print("nothing received", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
