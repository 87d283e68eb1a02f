//! Helpers shared by the end-to-end tests.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// The `soak` program, built by `cargo test` for these tests.
pub fn soak_bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_soak-under-test"))
}

/// A file of this test package, by its path relative to `tests/`. The path is
/// read when the test runs (cargo sets `CARGO_MANIFEST_DIR` for it), not baked
/// in at build time, so a build reused from another clone's directory still
/// finds this clone's files.
pub fn in_package(relative: &str) -> PathBuf {
    let root =
        std::env::var_os("CARGO_MANIFEST_DIR").map_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")), PathBuf::from);
    root.join(relative)
}

pub fn soak(args: &[&str]) -> Output {
    Command::new(soak_bin()).args(args).output().expect("running soak")
}

/// A fresh temporary directory for one test.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("soak-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// Installs a Python peer with pip when `module` does not import (the tests set up their own peers).
/// One install at a time: the tests of a binary run in parallel, and two pip runs
/// writing the same site-packages can break each other.
pub fn ensure_python_package(module: &str, package: &str) {
    static PIP: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _one_at_a_time = PIP.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    let present = Command::new("python3").args(["-c", &format!("import {module}")]).status().is_ok_and(|s| s.success());
    if !present {
        let status = Command::new("python3").args(["-m", "pip", "install", "--quiet", package]).status().unwrap();
        assert!(status.success(), "pip install {package} failed");
    }
}

/// A ROS domain of this test's own (from the process id and a per-test salt),
/// so that tests running at the same time do not see each other.
pub fn private_domain(salt: u32) -> String {
    (40 + (std::process::id() + salt) % 150).to_string()
}

/// Starts `soak ARGS` as a loopback-only ROS 2 node on `domain`.
pub fn spawn_node(args: &[&str], domain: &str) -> std::process::Child {
    Command::new(soak_bin())
        .args(args)
        .env("ROS_DOMAIN_ID", domain)
        .env("ROS_LOCALHOST_ONLY", "1")
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("starting soak")
}

/// Ends a node with SIGTERM (as Ctrl-C would) and collects its output.
pub fn stop(child: std::process::Child) -> Output {
    let _ = Command::new("kill").args(["-TERM", &child.id().to_string()]).status();
    child.wait_with_output().expect("waiting for soak")
}

/// Runs the Cyclone DDS peer `peers/SCRIPT DOMAIN PEER_ARGS…` (installing
/// `cyclonedds` when missing) beside the node `soak NODE_ARGS` on a private
/// domain (from `salt`), and stops the node when the peer is done. Returns what
/// the peer printed and the node's output; a failing peer fails the test with both.
pub fn cyclone_peer_beside_node(node_args: &[&str], salt: u32, script: &str, peer_args: &[&str]) -> (String, Output) {
    ensure_python_package("cyclonedds", "cyclonedds");
    let domain = private_domain(salt);
    let node = spawn_node(node_args, &domain);
    let peer = Command::new("python3")
        .arg(in_package(&format!("peers/{script}")))
        .arg(&domain)
        .args(peer_args)
        .output()
        .unwrap();
    let node = stop(node);
    let stdout = String::from_utf8_lossy(&peer.stdout).into_owned();
    assert!(
        peer.status.success(),
        "{script}: {stdout}{}\nsoak: {}",
        String::from_utf8_lossy(&peer.stderr),
        String::from_utf8_lossy(&node.stderr)
    );
    (stdout, node)
}

/// Runs Rerun's own command line (PyPI `rerun-sdk`, installed when missing) and
/// returns what it printed; a failure fails the test with its stderr.
pub fn rerun_cli(args: &[&str]) -> String {
    ensure_python_package("rerun", "rerun-sdk>=0.33");
    let out =
        Command::new("python3").args(["-m", "rerun"]).args(args).env("RERUN_ANALYTICS", "false").output().unwrap();
    assert!(out.status.success(), "rerun {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}
