//! Helpers shared by the end-to-end tests.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// The `soak` program, built by `cargo test` for these tests.
pub fn soak_bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_soak-under-test"))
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
pub fn ensure_python_package(module: &str, package: &str) {
    let present = Command::new("python3").args(["-c", &format!("import {module}")]).status().is_ok_and(|s| s.success());
    if !present {
        let status = Command::new("python3").args(["-m", "pip", "install", "--quiet", package]).status().unwrap();
        assert!(status.success(), "pip install {package} failed");
    }
}
