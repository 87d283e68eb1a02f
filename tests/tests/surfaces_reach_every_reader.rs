//! The surfaces as other tools read them (issue 29): `soak run --export-mesh`
//! writes one watertight binary PLY per material and frame, numbered as
//! `--export` numbers its frames, which trimesh reads with the water's volume
//! and colour; `--record-surface` records `/soak/surface` as a MarkerArray
//! that mcap-ros2-support and rosbags decode; and `soak mesh` makes the same
//! files from the recording.

mod common;

use std::path::Path;

/// The coarse dam break: 250 particles, 0.1 m apart, 0.15 s.
const RUN: &[&str] = &[
    "run",
    "dam_break",
    "--until",
    "0.15",
    "--set",
    "solver.particle_spacing_m=0.05",
    "--set",
    "output.interval_s=0.05",
    "--no-ros",
];

fn files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

fn read(kind: &str, paths: &[String]) -> Vec<String> {
    common::ensure_python_package("trimesh", "trimesh");
    common::ensure_python_package("mcap_ros2", "mcap-ros2-support");
    common::ensure_python_package("rosbags", "rosbags");
    let out = std::process::Command::new("python3")
        .arg(common::in_package("peers/read_surfaces.py"))
        .arg(kind)
        .args(paths)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).lines().map(String::from).collect()
}

#[test]
fn meshes_go_to_ply_files_and_the_recording_and_soak_mesh_makes_them_again() {
    let dir = common::temp_dir("surfaces");
    let (meshes, frames, again, recording) =
        (dir.join("meshes"), dir.join("frames"), dir.join("again"), dir.join("run.mcap"));
    let mut args = RUN.to_vec();
    args.extend([
        "--export-mesh",
        meshes.to_str().unwrap(),
        "--export",
        frames.to_str().unwrap(),
        "--record",
        recording.to_str().unwrap(),
        "--record-surface",
    ]);
    let out = common::soak(&args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));

    // One mesh per frame, with the frame's number.
    let (mesh_files, frame_files) = (files(&meshes), files(&frames));
    assert_eq!(mesh_files.len(), frame_files.len(), "{mesh_files:?} against {frame_files:?}");
    for (mesh, frame) in mesh_files.iter().zip(&frame_files) {
        assert_eq!(mesh.strip_prefix("water_"), frame.strip_prefix("frame_"), "{mesh} against {frame}");
    }

    // trimesh: closed, about the water's volume (0.5 × 1 × 0.5 m, coarsely), in the water's colour.
    let paths: Vec<String> = mesh_files.iter().map(|f| meshes.join(f).to_string_lossy().into_owned()).collect();
    let read_meshes = read("ply", &paths);
    assert_eq!(read_meshes.len(), paths.len());
    for line in &read_meshes {
        let f: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(f[4], "True", "not watertight: {line}");
        let volume: f64 = f[5].parse().unwrap();
        assert!((0.2..0.3).contains(&volume), "volume {volume} of 0.25 m³: {line}");
        let rgb: Vec<f64> = f[6..9].iter().map(|c| c.parse().unwrap()).collect();
        for (c, water) in rgb.iter().zip([40.0, 110.0, 230.0]) {
            assert!((c - water).abs() <= 1.0, "colour {rgb:?}: {line}");
        }
    }

    // The recording's /soak/surface, through mcap-ros2-support and through rosbags.
    let markers = read("mcap", &[recording.to_string_lossy().into_owned()]);
    assert_eq!(markers.len(), frame_files.len(), "{markers:?}");
    assert_eq!(read("rosbags", &[recording.to_string_lossy().into_owned()]), markers, "rosbags reads another surface");
    for line in &markers {
        let f: Vec<&str> = line.split_whitespace().collect();
        assert_eq!((f[2], f[3], f[4]), ("water", "11", "0"), "{line}");
        let (points, colours): (usize, usize) = (f[5].parse().unwrap(), f[6].parse().unwrap());
        assert!(points > 0 && points % 3 == 0 && colours == points, "{line}");
        assert_eq!(f[7], "world");
    }

    // soak mesh: the same files from the recording.
    let out = common::soak(&["mesh", recording.to_str().unwrap(), "--out", again.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(files(&again), mesh_files);
    let bad = common::soak(&[
        "mesh",
        recording.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
        "--set",
        "output.surface.iso_threshold=1.5",
    ]);
    assert!(!bad.status.success());
    let said = String::from_utf8_lossy(&bad.stderr);
    assert!(said.contains("out of range") && said.contains("(0, 1)"), "{said}");
}

/// A Cyclone DDS node subscribed to `/soak/surface` gets the water's
/// TRIANGLE_LIST marker, decoded with the Marker type of Humble and later.
#[test]
fn cyclone_dds_receives_the_surface_markers() {
    let (stdout, _) = common::cyclone_peer_beside_node(
        &["run", "dam_break", "--until", "60", "--set", "solver.particle_spacing_m=0.05", "--no-record"],
        61,
        "cyclone_surface_listener.py",
        &["40"],
    );
    let f: Vec<&str> = stdout.lines().next().unwrap_or_default().split_whitespace().collect();
    assert_eq!(&f[..4], &["marker", "water", "11", "0"], "{stdout}");
    let (points, colours): (usize, usize) = (f[4].parse().unwrap(), f[5].parse().unwrap());
    assert!(points > 0 && points % 3 == 0 && colours == points, "{stdout}");
    assert_eq!(f[6], "world", "{stdout}");
    let value = |key: &str| -> f64 { f.iter().find_map(|w| w.strip_prefix(key)).and_then(|v| v.parse().ok()).unwrap() };
    // A vertex of the water, in the tank; opaque.
    assert!((-0.1..=2.1).contains(&value("x=")) && (-0.1..=1.6).contains(&value("y=")), "{stdout}");
    assert!((value("a=") - 1.0).abs() < 1e-6, "{stdout}");
}
