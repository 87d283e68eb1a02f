//! An independent DDS implementation (Cyclone DDS, from pip) receives the node's
//! `/soak/particles` over loopback with unicast discovery and decodes x, y, z.

mod common;

use std::process::Command;

#[test]
fn cyclone_dds_receives_particles_on_loopback() {
    // A domain of our own, so parallel runs do not see each other.
    let (stdout, soak_out) = common::cyclone_peer_beside_node(
        &["run", "dam_break", "--until", "60", "--set", "solver.particle_spacing_m=0.05", "--no-record"],
        0,
        "cyclone_listener.py",
        &["40"],
    );
    // "received 2000 points x=… y=… z=… frame=world stamp=…"
    assert!(stdout.starts_with("received 2000 points"), "{stdout}");
    assert!(stdout.contains("frame=world"), "{stdout}");
    let value = |key: &str| -> f64 {
        stdout.split_whitespace().find_map(|w| w.strip_prefix(key)).and_then(|v| v.parse().ok()).unwrap()
    };
    let (x, y, z) = (value("x="), value("y="), value("z="));
    // Every coordinate of a particle of the column, not a misread length (a tiny denormal).
    assert!((0.01..=2.0).contains(&x) && (0.01..=1.5).contains(&y) && (0.01..=0.5).contains(&z), "{stdout}");
    assert!(soak_out.status.success(), "soak should end cleanly on SIGTERM");
}

/// With `--grains N`, a subscriber of `/soak/grains` gets N grains per sand
/// particle (thesis 5.3.2) with what a viewer draws.
#[test]
fn cyclone_dds_receives_the_grains_of_sand() {
    let (stdout, _) = common::cyclone_peer_beside_node(
        &[
            "run",
            "sand_collapse",
            "--until",
            "60",
            "--set",
            "solver.particle_spacing_m=0.02",
            "--grains",
            "6",
            "--no-record",
        ],
        43,
        "cyclone_listener.py",
        &["40", "/soak/grains"],
    );
    // sand_collapse at 0.02 m: a 0.1 × 0.2 × 0.05 m column of 5 × 10 × 2 or 3 particles.
    let points: usize = stdout.split_whitespace().nth(1).and_then(|w| w.parse().ok()).unwrap();
    assert!(points.is_multiple_of(6) && (6 * 50..=6 * 200).contains(&points), "{stdout}");
    assert!(stdout.contains("fields=x,y,z,colors,radii,material"), "{stdout}");
    let y: f64 = stdout.split_whitespace().find_map(|w| w.strip_prefix("y=")).and_then(|v| v.parse().ok()).unwrap();
    assert!((0.0..=0.25).contains(&y), "a grain outside the column: {stdout}");
}

/// Another node (Cyclone DDS) drives a control particle: the water responds,
/// malformed clouds are refused and counted, and the inputs are recorded at the
/// steps they were applied so that the recording replays bit for bit.
#[test]
fn control_particles_from_another_node_move_the_water_and_replay() {
    common::ensure_python_package("cyclonedds", "cyclonedds");
    common::ensure_python_package("mcap_ros2", "mcap-ros2-support");
    let dir = common::temp_dir("ros-control");
    let recording = dir.join("control.mcap");
    let domain = common::private_domain(71);
    // The run goes on until the publisher is done, then SIGTERM closes it.
    let soak = common::spawn_node(
        &["run", "control_drag", "--until", "1000", "--set", "solver.particle_spacing_m=0.08"]
            .into_iter()
            .chain(["--set", "control_particles=[]", "--record", recording.to_str().unwrap()])
            .collect::<Vec<_>>(),
        &domain,
    );
    let published = Command::new("python3")
        .arg(common::in_package("peers/cyclone_control_publisher.py"))
        .args([&domain, "4", "0.2", "0.8", "0.15", "0.2"])
        .output()
        .unwrap();
    let soak = common::stop(soak);
    let stderr = String::from_utf8_lossy(&soak.stderr);
    assert!(soak.status.success(), "{stderr}");
    assert!(published.status.success(), "publisher: {}", String::from_utf8_lossy(&published.stdout));
    assert!(stderr.contains("refused a /soak/control_particles message: required field z is missing"), "{stderr}");

    let script = r#"
import sys
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
with open(sys.argv[1], "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    inputs, peak, rejected, controls = 0, 0.0, 0, 0
    for schema, channel, message, msg in reader.iter_decoded_messages(topics=["/soak/control_particles", "/soak/stats"]):
        if channel.topic == "/soak/control_particles":
            inputs += 1
        else:
            values = {kv.key: kv.value for kv in msg.status[0].values}
            peak = max(peak, float(values["max_speed_m_s"]))
            rejected = int(values["rejected_inputs.control_particles"])
            assert int(values["rejected_inputs"]) >= rejected
            controls = max(controls, int(values["control_particles"]))
    print(f"inputs={inputs} rejected={rejected} controls={controls} peak={peak:.3f}")
"#;
    let out = Command::new("python3").arg("-c").arg(script).arg(&recording).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    let value = |key: &str| -> f64 {
        stdout.split_whitespace().find_map(|w| w.strip_prefix(key)).and_then(|v| v.parse().ok()).unwrap()
    };
    assert!(value("inputs=") >= 3.0, "{stdout}");
    assert!(value("rejected=") >= 1.0, "{stdout}");
    assert_eq!(value("controls="), 1.0, "{stdout}");
    // Still water starts at rest; the dragged water moves at a good fraction of 0.15 m/s.
    assert!(value("peak=") > 0.05, "the water did not respond: {stdout}");

    let replay = common::soak(&["replay", recording.to_str().unwrap()]);
    let replayed = String::from_utf8_lossy(&replay.stdout);
    assert!(replay.status.success() && replayed.contains("difference 0e0 m"), "{replayed}");
}

/// Another node changes a parameter on `/soak/parameter_updates`: the good value
/// is applied and recorded (the recording replays bit for bit), the out-of-range
/// one is refused with its allowed range and counted.
#[test]
fn parameter_updates_from_another_node_are_checked_applied_and_replayed() {
    common::ensure_python_package("cyclonedds", "cyclonedds");
    let dir = common::temp_dir("ros-parameters");
    let recording = dir.join("parameters.mcap");
    let domain = common::private_domain(37);
    let soak = common::spawn_node(
        &[
            "run",
            "dam_break",
            "--until",
            "1000",
            "--set",
            "solver.particle_spacing_m=0.1",
            "--record",
            recording.to_str().unwrap(),
        ],
        &domain,
    );
    let published = Command::new("python3")
        .arg(common::in_package("peers/cyclone_parameter_publisher.py"))
        .args([&domain, "3"])
        .args(["solver.cfl_factor", "0.5", "materials.water.viscosity_monaghan1992.alpha", "-1"])
        .output()
        .unwrap();
    let soak = common::stop(soak);
    let stderr = String::from_utf8_lossy(&soak.stderr);
    assert!(published.status.success(), "publisher: {}", String::from_utf8_lossy(&published.stderr));
    assert!(soak.status.success(), "{stderr}");
    assert!(stderr.contains("solver.cfl_factor = 0.5 from the next step on"), "{stderr}");
    assert!(
        stderr.contains("refused a parameter change: materials.water.viscosity_monaghan1992.alpha: -1 is out of range, allowed [0, inf)"),
        "{stderr}"
    );
    let replay = common::soak(&["replay", recording.to_str().unwrap()]);
    let replayed = String::from_utf8_lossy(&replay.stdout);
    assert!(replay.status.success() && replayed.contains("difference 0e0 m"), "{replayed}");
}

/// `soak play` republishes a checked-in recording; Cyclone DDS receives its clouds.
#[test]
fn play_republishes_a_recording_to_ros() {
    let recording = common::in_package("../recordings/dam_break_coarse.mcap");
    let recording = recording.to_str().expect("a UTF-8 path");
    let (stdout, _) =
        common::cyclone_peer_beside_node(&["play", recording, "--loop"], 97, "cyclone_listener.py", &["40"]);
    assert!(stdout.starts_with("received 250 points") && stdout.contains("frame=world"), "{stdout}");
}
