#!/usr/bin/env python3
"""An independent ROS 2-over-Zenoh peer (eclipse-zenoh, with a router in
process, as rmw_zenoh's rmw_zenohd): it names everything as rmw_zenoh does,
with the type hashes rosbags computes for ROS 2 Jazzy, not soak's.

It listens on ENDPOINT as a router, subscribes /soak/particles/live and
/soak/stats, and once a live cloud has come, publishes one control particle on
/soak/control_particles (moving from X0 to X1 along x at y = Y, z = Z, 20 times
a second; of every ten, one malformed, with no z field, and one that is not CDR
at all) until SECONDS have passed.
It also asks the router for soak's liveliness tokens.

Usage: zenoh_peer.py ENDPOINT DOMAIN SECONDS X0 X1 Y Z
Prints one line of `key=value` counts.
"""
import json
import struct
import sys
import threading
import time

import numpy as np
import zenoh
from rosbags.typesys import Stores, get_typestore

STORE = get_typestore(Stores.ROS2_JAZZY)
FLOAT32 = 7


def key(domain, topic, typename):
    package, _, message = typename.split("/")
    return f"{domain}/{topic.strip('/')}/{package}::msg::dds_::{message}_/{STORE.hash_rihs01(typename)}"


class Counter:
    """Samples of one topic, decoded by rosbags, with rmw_zenoh's attachment checked."""

    def __init__(self, typename):
        self.typename = typename
        self.lock = threading.Lock()
        self.received = 0
        self.bad_attachments = 0
        self.sequence = None
        self.gids = set()
        self.last = None
        self.peaks = {}

    def __call__(self, sample):
        message = STORE.deserialize_cdr(bytes(sample.payload.to_bytes()), self.typename)
        attachment = bytes(sample.attachment.to_bytes()) if sample.attachment is not None else b""
        with self.lock:
            self.received += 1
            self.last = message
            for status in getattr(message, "status", []):
                for kv in status.values:
                    try:
                        self.peaks[kv.key] = max(self.peaks.get(kv.key, 0.0), float(kv.value))
                    except ValueError:
                        pass
            # int64 sequence number, int64 source timestamp (ns), then 16 as a varint and the 16-byte GID.
            if len(attachment) != 33 or attachment[16] != 16:
                self.bad_attachments += 1
                return
            sequence, stamp = struct.unpack_from("<qq", attachment)
            if (self.sequence is not None and sequence <= self.sequence) or abs(stamp / 1e9 - time.time()) > 60:
                self.bad_attachments += 1
            self.sequence = sequence
            self.gids.add(attachment[17:])


def cloud(names, values):
    types = STORE.types
    fields = [types["sensor_msgs/msg/PointField"](name=n, offset=4 * k, datatype=FLOAT32, count=1) for k, n in enumerate(names)]
    header = types["std_msgs/msg/Header"](stamp=types["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id="world")
    data = np.frombuffer(struct.pack("<" + "f" * len(values), *values), dtype=np.uint8)
    message = types["sensor_msgs/msg/PointCloud2"](header=header, height=1, width=1, fields=fields, is_bigendian=False,
                                                    point_step=4 * len(names), row_step=4 * len(names), data=data, is_dense=True)
    return bytes(STORE.serialize_cdr(message, "sensor_msgs/msg/PointCloud2"))


def main():
    endpoint, domain, seconds = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
    x0, x1, y, z = (float(v) for v in sys.argv[4:8])
    config = zenoh.Config()
    config.insert_json5("mode", '"router"')
    config.insert_json5("listen/endpoints", json.dumps([endpoint]))
    config.insert_json5("scouting/multicast/enabled", "false")
    session = zenoh.open(config)
    live, stats = Counter("sensor_msgs/msg/PointCloud2"), Counter("diagnostic_msgs/msg/DiagnosticArray")
    subscribers = [
        session.declare_subscriber(key(domain, "/soak/particles/live", live.typename), live),
        session.declare_subscriber(key(domain, "/soak/stats", stats.typename), stats),
    ]
    control = session.declare_publisher(key(domain, "/soak/control_particles", "sensor_msgs/msg/PointCloud2"))
    gid = bytes(range(16))
    start = time.time()
    sent, sequence, tokens = 0, 0, []
    speed = (x1 - x0) / seconds
    while time.time() - start < seconds:
        if not tokens:
            tokens = [str(reply.ok.key_expr) for reply in session.liveliness().get(f"@ros2_lv/{domain}/**", timeout=2.0) if reply.ok]
        if live.received:
            s = time.time() - start
            good = sent % 10 != 5
            names = ["x", "y", "z", "vx", "vy", "vz", "radius", "strength"] if good else ["x", "y"]
            values = [x0 + speed * s, y, z, speed, 0.0, 0.0, 0.15, 30.0] if good else [0.0, 0.0]
            payload = cloud(names, values) if sent % 10 != 7 else b"\x00\x01\x00\x00not a cloud"
            sequence += 1
            control.put(payload, attachment=struct.pack("<qqB", sequence, time.time_ns(), 16) + gid)
            sent += 1
        time.sleep(0.05)
    time.sleep(1.0)  # the last statistics
    peaks = stats.peaks
    node = f"@ros2_lv/{domain}/"
    has = lambda kind, topic: any(t.startswith(node) and f"/{kind}/%/%/soak" in t and (topic is None or f"/{topic}/" in t) for t in tokens)
    live_hash = STORE.hash_rihs01("sensor_msgs/msg/PointCloud2")
    counts = {
        "live": live.received,
        "live_points": live.last.width if live.last else 0,
        "stats": stats.received,
        "bad_attachments": live.bad_attachments + stats.bad_attachments,
        "publisher_gids": len(live.gids | stats.gids),
        "control_sent": sent,
        "controls": int(peaks.get("control_particles", -1)),
        "rejected": int(peaks.get("rejected_inputs.control_particles", -1)),
        "undecodable": int(peaks.get("rejected_inputs.control_particles.undecodable", -1)),
        "node_token": int(has("NN", None)),
        "live_token": int(any("/MP/" in t and "%soak%particles%live/" in t and live_hash in t for t in tokens)),
        "control_token": int(has("MS", "%soak%control_particles")),
        "tokens": len(tokens),
    }
    print(" ".join(f"{k}={v}" for k, v in counts.items()))
    del subscribers
    session.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
