//! An independent DDS implementation (Cyclone DDS, from pip) receives the node's
//! `/soak/particles` over loopback with unicast discovery and decodes x, y, z.

mod common;

use std::process::{Command, Stdio};

#[test]
fn cyclone_dds_receives_particles_on_loopback() {
    common::ensure_python_package("cyclonedds", "cyclonedds");
    // A domain of our own, so parallel runs do not see each other.
    let domain = (40 + std::process::id() % 150).to_string();
    let soak = Command::new(common::soak_bin())
        .args(["run", "dam_break", "--until", "60", "--set", "solver.particle_spacing_m=0.05", "--no-record"])
        .env("ROS_DOMAIN_ID", &domain)
        .env("ROS_LOCALHOST_ONLY", "1")
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/peers/cyclone_listener.py");
    let listener = Command::new("python3").args([script, &domain, "40"]).output().unwrap();
    let _ = Command::new("kill").args(["-TERM", &soak.id().to_string()]).status();
    let soak_out = soak.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&listener.stdout);
    assert!(
        listener.status.success(),
        "listener: {stdout}{}\nsoak: {}",
        String::from_utf8_lossy(&listener.stderr),
        String::from_utf8_lossy(&soak_out.stderr)
    );
    // "received 2000 points x=… y=… z=… frame=world stamp=…"
    assert!(stdout.starts_with("received 2000 points"), "{stdout}");
    assert!(stdout.contains("frame=world"), "{stdout}");
    let value = |key: &str| -> f64 {
        stdout.split_whitespace().find_map(|w| w.strip_prefix(key)).and_then(|v| v.parse().ok()).unwrap()
    };
    let (x, y, z) = (value("x="), value("y="), value("z="));
    assert!((0.0..=2.0).contains(&x) && (0.0..=1.5).contains(&y) && (0.0..=0.5).contains(&z), "{stdout}");
    assert!(soak_out.status.success(), "soak should end cleanly on SIGTERM");
}
