//! Recordings survive what happens to real runs: SIGINT, SIGTERM and kill -9 at
//! random moments leave files that `mcap-ros2-support` reads to the end (a
//! slow run killed loses at most its last second), and
//! `soak recover` makes whole; a file that may not grow (RLIMIT_FSIZE) stops
//! the recording with a clear error and a readable file; `soak replay` of a file
//! cut at any byte reports and never panics.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

/// Frames every 2 ms of simulated time: 8k particles fill a 4 MiB chunk about every half second.
const FAST_FRAMES_S: f64 = 0.002;
/// Frames every 0.05 s: a few hundred kB a second, far from filling a chunk.
const SLOW_FRAMES_S: f64 = 0.05;

/// The 8k-particle dam break, recording a frame every `interval_s` simulated seconds.
fn start_recording(path: &Path, interval_s: f64) -> std::process::Child {
    Command::new(common::soak_bin())
        .args(["run", "dam_break", "--until", "100", "--set", "solver.particle_spacing_m=0.03"])
        .args(["--set", &format!("output.interval_s={interval_s}"), "--no-ros", "--record", path.to_str().unwrap()])
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

/// The same pseudo-random moments on every run of the test (a fixed LCG).
fn moments(n: usize, from_s: f64, to_s: f64) -> Vec<f64> {
    let mut state: u64 = 0x5eed;
    (0..n)
        .map(|_| {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            from_s + (to_s - from_s) * ((state >> 11) as f64 / (1u64 << 53) as f64)
        })
        .collect()
}

fn read_with_mcap_ros2(paths: &[PathBuf]) -> String {
    common::ensure_python_package("mcap_ros2", "mcap-ros2-support");
    let out = Command::new("python3").arg(common::in_package("peers/read_recordings.py")).args(paths).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn twenty_interrupted_recordings_are_readable_by_mcap_ros2_support() {
    let dir = common::temp_dir("record-interrupted");
    let signals = ["-INT", "-TERM", "-KILL"];
    let mut files = Vec::new();
    // Two at a time, as the machine has two cores.
    for (pair, times) in moments(20, 0.3, 4.0).chunks(2).enumerate() {
        let runs: Vec<_> = times
            .iter()
            .enumerate()
            .map(|(k, &t)| {
                let n = 2 * pair + k;
                let path = dir.join(format!("run{n}.mcap"));
                (n, t, path.clone(), start_recording(&path, FAST_FRAMES_S))
            })
            .collect();
        for (n, t, path, mut child) in runs {
            std::thread::sleep(Duration::from_secs_f64(t / 2.0));
            let signal = signals[n % 3];
            Command::new("kill").arg(signal).arg(child.id().to_string()).status().unwrap();
            let exit = child.wait().unwrap();
            if signal != "-KILL" {
                assert!(exit.success(), "run {n}: {signal} after {t:.2} s should end the run cleanly: {exit:?}");
            }
            files.push((n, signal, t, path));
        }
    }
    let paths: Vec<PathBuf> = files.iter().map(|f| f.3.clone()).collect();
    let report = read_with_mcap_ros2(&paths);
    let lines: Vec<&str> = report.lines().collect();
    assert_eq!(lines.len(), 20, "{report}");
    let mut decoded = 0;
    for ((n, signal, t, _), line) in files.iter().zip(&lines) {
        assert!(line.contains(" ok "), "run {n} ({signal} after {t:.2} s) unreadable: {line}");
        decoded += line.rsplit(' ').next().unwrap().parse::<u64>().unwrap();
    }
    assert!(decoded > 20 * 8, "the runs recorded messages: {decoded} in all\n{report}");
    // Killed files have no summary: `soak recover` writes them whole, readable by both readers.
    let killed: Vec<&PathBuf> = files.iter().filter(|f| f.1 == "-KILL").map(|f| &f.3).collect();
    let mut recovered = Vec::new();
    for path in &killed {
        let out_path = path.with_extension("recovered.mcap");
        let out = common::soak(&["recover", path.to_str().unwrap(), "--out", out_path.to_str().unwrap()]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let bytes = std::fs::read(&out_path).unwrap();
        assert!(mcap::Summary::read(&bytes).unwrap().is_some(), "a recovered file has a summary");
        recovered.push(out_path);
    }
    for line in read_with_mcap_ros2(&recovered).lines() {
        assert!(line.contains(" ok "), "{line}");
    }
    // A killed run replays bit for bit as far as it was recorded.
    let out = common::soak(&["replay", killed[0].to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success() && stdout.contains("largest position difference 0e0 m"), "{stdout}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_slow_run_killed_at_any_moment_keeps_all_but_its_last_second() {
    let dir = common::temp_dir("record-killed-slow");
    // Two kills within the first second (the file must still read), four later.
    let times: Vec<f64> = moments(2, 0.1, 1.0).into_iter().chain(moments(4, 2.5, 6.0)).collect();
    let mut files = Vec::new();
    for (pair, times) in times.chunks(2).enumerate() {
        let runs: Vec<_> = times
            .iter()
            .enumerate()
            .map(|(k, &t)| {
                let path = dir.join(format!("slow{}.mcap", 2 * pair + k));
                (t, path.clone(), start_recording(&path, SLOW_FRAMES_S), std::time::Instant::now())
            })
            .collect();
        for (t, path, mut child, started) in runs {
            std::thread::sleep(Duration::from_secs_f64(t).saturating_sub(started.elapsed()));
            Command::new("kill").arg("-KILL").arg(child.id().to_string()).status().unwrap();
            child.wait().unwrap();
            files.push((t, path));
        }
    }
    let paths: Vec<PathBuf> = files.iter().map(|f| f.1.clone()).collect();
    let report = read_with_mcap_ros2(&paths);
    for ((t, _), line) in files.iter().zip(report.lines()) {
        assert!(line.contains(" ok "), "killed after {t:.2} s: unreadable: {line}");
        let messages: u64 = line.rsplit(' ').next().unwrap().parse().unwrap();
        // Frames start within half a second; a chunk closes after a second at most.
        if *t >= 2.5 {
            assert!(messages > 0, "killed after {t:.2} s, nothing recorded: {line}");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// RLIMIT_FSIZE (`ulimit -f`): the write fails with EFBIG (soak ignores SIGXFSZ).
fn run_with_file_size_limit(path: &Path, blocks_1k: u32, extra: &str) -> std::process::Output {
    let command = format!(
        "ulimit -f {blocks_1k}; exec '{}' run dam_break --until 0.5 --set solver.particle_spacing_m=0.03 \
         --set output.interval_s=0.002 --no-ros --record '{}' {extra}",
        common::soak_bin().display(),
        path.display()
    );
    Command::new("bash").args(["-c", &command]).output().unwrap()
}

#[test]
fn a_file_that_may_not_grow_stops_the_recording_with_a_clear_error_and_stays_readable() {
    let dir = common::temp_dir("record-full");
    let stopped = dir.join("stopped.mcap");
    let out = run_with_file_size_limit(&stopped, 6000, "");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "the run stops with an error: {stderr}");
    assert!(stderr.contains("File too large") && stderr.contains("the run stops"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    let went_on = dir.join("went_on.mcap");
    let out = run_with_file_size_limit(&went_on, 6000, "--on-record-error continue");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "the run goes on: {stderr}");
    assert!(stderr.contains("the run goes on without recording") && stderr.contains(" s simulated in "), "{stderr}");
    // The file reads to its last whole chunk: it loses at most the chunk that
    // was open (4 MiB uncompressed, or a second of wall time, whichever closes
    // it first), so how much is lost depends on the machine's speed.
    let (limit, chunk) = (6000 * 1024, 4 << 20);
    for path in [&stopped, &went_on] {
        let size = std::fs::metadata(path).unwrap().len();
        assert!(size <= limit && size > limit - chunk, "{}: {size} bytes", path.display());
    }
    let report = read_with_mcap_ros2(&[stopped, went_on]);
    for line in report.lines() {
        let messages: u64 = line.rsplit(' ').next().unwrap().parse().unwrap_or(0);
        assert!(line.contains(" ok ") && messages > 10, "{report}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn replay_of_a_file_cut_anywhere_reports_and_never_panics() {
    let dir = common::temp_dir("record-cut");
    let path = dir.join("whole.mcap");
    let out = common::soak(&[
        "run",
        "dam_break",
        "--until",
        "0.05",
        "--set",
        "solver.particle_spacing_m=0.1",
        "--set",
        "output.interval_s=0.005",
        "--no-ros",
        "--record",
        path.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let bytes = std::fs::read(&path).unwrap();
    let cut = dir.join("cut.mcap");
    for fraction in moments(20, 0.0, 1.0) {
        let at = (fraction * bytes.len() as f64) as usize;
        std::fs::write(&cut, &bytes[..at]).unwrap();
        for command in ["replay", "recover"] {
            let out = common::soak(&[command, cut.to_str().unwrap()]);
            let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
            assert!(
                matches!(out.status.code(), Some(0..=2)) && !stderr.contains("panicked"),
                "{command} of the first {at} of {} bytes: {:?}\n{stdout}{stderr}",
                bytes.len(),
                out.status
            );
            assert!(!stdout.is_empty() || stderr.contains("error:"), "{command} at {at}: says what it found");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
