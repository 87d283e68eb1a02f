"""Reads soak's surface outputs with independent tools and prints what they
found, one line each:
  `mesh PATH vertices faces watertight volume red green blue` for each PLY
  file (trimesh), and
  `markers TIME NS TYPE ACTION POINTS COLORS` for each /soak/surface marker
  of an MCAP recording (mcap-ros2-support).
Usage: read_surfaces.py ply FILE... | read_surfaces.py mcap FILE"""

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
    from mcap_ros2.reader import read_ros2_messages

    for m in read_ros2_messages(sys.argv[2], topics=["/soak/surface"]):
        for marker in m.ros_msg.markers:
            stamp = marker.header.stamp.sec + 1e-9 * marker.header.stamp.nanosec
            print(
                f"markers {stamp:.4f} {marker.ns} {marker.type} {marker.action} {len(marker.points)} {len(marker.colors)}"
                f" {marker.header.frame_id}"
            )
