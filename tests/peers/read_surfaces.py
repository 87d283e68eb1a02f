"""Reads soak's surface outputs with independent tools and prints what they
found, one line each:
  `mesh PATH vertices faces watertight volume red green blue` for each PLY
  file (trimesh), and
  `markers TIME NS TYPE ACTION POINTS COLORS FRAME` for each /soak/surface
  marker of an MCAP recording, read by mcap-ros2-support (`mcap`) or by
  rosbags' AnyReader with the recording's own schema (`rosbags`).
Usage: read_surfaces.py ply FILE... | read_surfaces.py mcap FILE | read_surfaces.py rosbags FILE"""

import sys

if sys.argv[1] == "ply":
    import trimesh

    for path in sys.argv[2:]:
        mesh = trimesh.load(path, process=False)
        colour = mesh.visual.vertex_colors[:, :3].mean(axis=0)
        print(
            f"mesh {path} {len(mesh.vertices)} {len(mesh.faces)} {mesh.is_watertight} {mesh.volume:.6e}"
            f" {colour[0]:.1f} {colour[1]:.1f} {colour[2]:.1f}"
        )
else:

    def marker_arrays():
        if sys.argv[1] == "rosbags":
            from pathlib import Path

            from rosbags.highlevel import AnyReader

            with AnyReader([Path(sys.argv[2])]) as reader:
                connections = [c for c in reader.connections if c.topic == "/soak/surface"]
                for connection, _, raw in reader.messages(connections=connections):
                    yield reader.deserialize(raw, connection.msgtype)
        else:
            from mcap_ros2.reader import read_ros2_messages

            for m in read_ros2_messages(sys.argv[2], topics=["/soak/surface"]):
                yield m.ros_msg

    for array in marker_arrays():
        for marker in array.markers:
            stamp = marker.header.stamp.sec + 1e-9 * marker.header.stamp.nanosec
            print(
                f"markers {stamp:.4f} {marker.ns} {marker.type} {marker.action} {len(marker.points)} {len(marker.colors)}"
                f" {marker.header.frame_id}"
            )
