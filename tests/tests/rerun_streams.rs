//! Rerun output against Rerun's own tools (PyPI `rerun-sdk`): `soak run --rerun
//! URL --rrd FILE` streams live to a listening Rerun (which saves what it gets)
//! and to a file at once, and `soak play --rrd` turns a recording into the same
//! entities. Both files are read back with `rerun rrd print`.

mod common;

use std::net::TcpStream;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The columns DESIGN.md's entity layout promises for the default scene.
const ENTITY_COLUMNS: &[&str] = &[
    "/world/particles/water@Points3D:positions",
    "/world/particles/water@Points3D:colors",
    "/world/particles/water@Points3D:radii",
    "/world/colliders/0@Boxes3D:half_sizes",
    "/world/colliders/boundary_particles@Points3D:positions",
    "/world/control_particles@Points3D:positions",
    "/world/surface/water@Mesh3D:vertex_positions",
    "/world/surface/water@Mesh3D:vertex_normals",
    "/world/surface/water@Mesh3D:vertex_colors",
    "/world/surface/water@Mesh3D:triangle_indices",
    "/stats/kinetic_energy_j@Scalars:scalars",
    "/stats/stage_s/density@Scalars:scalars",
];

fn assert_entities(rrd: &Path, columns: &[&str]) {
    let printed = common::rerun_cli(&["rrd", "print", "-v", rrd.to_str().unwrap()]);
    for column in columns {
        assert!(printed.contains(column), "{column} missing from {}", rrd.display());
    }
    // The default blueprint: two 3D views (the surface tab and the particles
    // tab) and four time-series panels (counts, energies and mass, step and
    // accuracy, stage times).
    let blueprint_views = printed.lines().filter(|l| l.contains("ViewBlueprint:class_identifier")).count();
    assert!(
        printed.contains("Blueprint") && blueprint_views == 6,
        "{blueprint_views} blueprint views in {}",
        rrd.display()
    );
    let tables = common::rerun_cli(&["rrd", "print", "-vv", rrd.to_str().unwrap()]);
    for timeline in ["index_name: sim_time", "index_name: step"] {
        assert!(tables.contains(timeline), "timeline {timeline} missing from {}", rrd.display());
    }
}

#[test]
fn run_streams_live_to_a_viewer_and_saves_a_file_at_the_same_time() {
    let dir = common::temp_dir("rerun-live");
    let (live, file) = (dir.join("live.rrd"), dir.join("file.rrd"));
    common::ensure_python_package("rerun", "rerun-sdk>=0.33");
    let port = 19000 + std::process::id() % 5000;
    // A headless Rerun that saves whatever streams in.
    let mut listener = Command::new("python3")
        .args(["-m", "rerun", "--port", &port.to_string(), "--save", live.to_str().unwrap()])
        .env("RERUN_ANALYTICS", "false")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    while TcpStream::connect(("127.0.0.1", port as u16)).is_err() {
        assert!(Instant::now() < deadline, "rerun did not start listening on {port}");
        std::thread::sleep(Duration::from_millis(200));
    }
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let out = common::soak(&[
        "run",
        "dam_break",
        "--until",
        "0.05",
        "--set",
        "solver.particle_spacing_m=0.05",
        "--no-record",
        "--no-ros",
        "--rerun",
        &url,
        "--rrd",
        file.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // Rerun finishes its file on Ctrl-C. On a loaded machine it once left
    // Ctrl-C unanswered for minutes (2026-12-20, to the Python wrapper and to
    // the viewer alike) and SIGTERM ended it with its file whole.
    std::thread::sleep(Duration::from_secs(1));
    stop_viewer(&mut listener);
    assert_entities(&file, ENTITY_COLUMNS);
    assert_entities(&live, ENTITY_COLUMNS);
}

#[test]
fn play_turns_a_recording_into_the_same_entities() {
    let dir = common::temp_dir("rerun-play");
    let rrd = dir.join("play.rrd");
    let recording = common::in_package("../recordings/control_from_cyclone.mcap");
    let out = common::soak(&[
        "play",
        recording.to_str().unwrap(),
        "--speed",
        "1000",
        "--no-ros",
        "--rrd",
        rrd.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_entities(
        &rrd,
        &[
            "/world/particles/water@Points3D:positions",
            "/world/particles/water@Points3D:colors",
            "/world/particles/water@Points3D:radii",
            "/world/control_particles@Points3D:positions",
            "/world/surface/water@Mesh3D:vertex_positions",
            "/world/surface/water@Mesh3D:vertex_normals",
            "/world/surface/water@Mesh3D:vertex_colors",
            "/world/surface/water@Mesh3D:triangle_indices",
            "/stats/kinetic_energy_j@Scalars:scalars",
        ],
    );
}

#[test]
fn a_bad_rerun_url_is_refused_with_the_expected_form() {
    let out = common::soak(&["run", "dam_break", "--until", "0.01", "--no-record", "--no-ros", "--rerun", "ftp://x"]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("rerun+http://127.0.0.1:9876/proxy"), "{stderr}");
}

/// Ends the headless viewer: Ctrl-C (it saves its file) up to three times a
/// few seconds apart, then SIGTERM, then SIGKILL; the file is checked after.
fn stop_viewer(viewer: &mut std::process::Child) {
    let pid = viewer.id().to_string();
    for signal in ["-INT", "-INT", "-INT", "-TERM", "-KILL"] {
        let _ = Command::new("kill").args([signal, &pid]).status();
        let deadline = Instant::now() + Duration::from_secs(5);
        while Instant::now() < deadline {
            if viewer.try_wait().ok().flatten().is_some() {
                return;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        eprintln!("the viewer did not stop on kill {signal}");
    }
    let _ = viewer.wait();
}
