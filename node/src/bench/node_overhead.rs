//! What the node costs the simulation at ≈100k particles (the WCSPH dam break at
//! 0.0135 m, 101 306 particles): the same steps plain, and as `soak run` does
//! them — recording every output frame, the ROS 2 node up, live clouds at 30 Hz
//! of wall time — with no reader, with a ros2-client reader (a node of its own
//! on its own participant, in this process), with a Cyclone DDS reader in
//! another process beside it, and with a reader that stops reading. On this
//! 2-core machine the readers' own decoding competes with the simulation for
//! the cores, so the last figures include the readers' cost too. Each run
//! therefore also reports where its CPU time went ([`cpu`]): the simulation's
//! threads, the node's (publisher, recorder, its DDS participant), the
//! in-process reader's (its participant and thread) and the Cyclone process,
//! and the overhead the run would have had if the readers' CPU time had not
//! come out of these cores (wall time less their CPU time over the cores).

use super::cpu;
use super::*;
use crate::outputs::{OutputOptions, Outputs};
use crate::ros::{CloudListener, RosEnvironment};
use std::time::Duration;

/// One way of running the steps, timed.
#[derive(Default)]
struct Variant {
    name: &'static str,
    wall_s: f64,
    steps: u64,
    frames: usize,
    live_clouds: u64,
    /// Clouds each reader received.
    received: Vec<(&'static str, u64)>,
    /// Wall time against the plain run beside it, one per round (timing on this
    /// machine varies by ±20 % between runs a minute apart: rounds alternate).
    ratios: Vec<f64>,
    /// Where the CPU time of the timed steps went (the last round).
    cpu: CpuUse,
    /// The wall time of the plain run beside the last round.
    plain_beside_s: f64,
}

/// CPU seconds of the timed steps by who used them.
#[derive(Clone, Copy, Default)]
struct CpuUse {
    /// Threads that ran before any reader or node was started: the main
    /// thread and the simulation's workers.
    simulation: f64,
    /// Threads the node started: publisher, recorder, its DDS participant.
    node: f64,
    /// The ros2-client reader's threads (its participant and its loop).
    reader_in_process: f64,
    /// The Cyclone DDS reader, a process of its own.
    reader_process: f64,
}

impl CpuUse {
    fn readers(&self) -> f64 {
        self.reader_in_process + self.reader_process
    }
}

/// Rounds of (plain, variant) pairs per variant; the median ratio is reported.
const ROUNDS: usize = 3;
/// Share of the published live clouds each reader must receive (a benchmark
/// figure: `cargo test` asserts only what holds on a loaded machine).
const DELIVERY_BOUND: f64 = 0.9;

/// Who watches a run.
#[derive(Clone, Copy)]
enum Readers {
    None,
    Ros2Client,
    Ros2ClientAndCyclone,
    Stalled,
}

const LIVE: &crate::topics::Topic = &crate::topics::LIVE;

fn node_overhead(steps: u64, out: &std::path::Path) -> Result<Vec<Variant>> {
    let spacing = 0.0135;
    let path = out.join("node_overhead.mcap");
    let scene =
        dam_break::scene(spacing, &["solver.pressure=\"wcsph_becker2007\"".into()]).map_err(|e| anyhow!("{e}"))?;
    let ros = RosEnvironment { domain_id: 231, localhost_only: true, transport: crate::ros::Transport::Dds };
    let fresh = || -> Result<Simulation> {
        let mut sim = scene.instantiate().map_err(|e| anyhow!("{e}"))?;
        sim.step().map_err(|e| anyhow!("{e}"))?;
        Ok(sim)
    };
    let plain = || -> Result<Variant> {
        let mut sim = fresh()?;
        let start = Instant::now();
        for _ in 0..steps {
            sim.step().map_err(|e| anyhow!("{e}"))?;
        }
        let wall_s = start.elapsed().as_secs_f64();
        Ok(Variant { name: "plain", wall_s, steps, ..Variant::default() })
    };
    let as_run = |name: &'static str, readers: Readers, plain_s: f64| -> Result<Variant> {
        let mut sim = fresh()?;
        let before_readers = cpu::thread_ids();
        let listener = match readers {
            Readers::None => None,
            Readers::Stalled => Some(CloudListener::start(&ros, LIVE, Some(Duration::from_secs(1)))?),
            _ => Some(CloudListener::start(&ros, LIVE, None)?),
        };
        let options = OutputOptions {
            export_dir: None,
            record: Some(path.clone()),
            on_record_error: Default::default(),
            ros: Some(ros.clone()),
            rerun: Default::default(),
            grains: 0,
            surface: crate::surface::SurfaceArgs { no_surface: true, ..Default::default() },
            frame_interval_s: soak_core::real_to_f64(scene.output.interval_s.get()),
            live_hz: 30.0,
        };
        let reader_threads: std::collections::BTreeSet<u32> =
            cpu::thread_ids().difference(&before_readers).copied().collect();
        let mut outputs = Outputs::open(options, &scene, &sim)?;
        // The Cyclone reader (started after the node, so that it finds it) runs
        // for about as long as the timed steps will.
        let cyclone = match readers {
            Readers::Ros2ClientAndCyclone => cyclone_reader(ros.domain_id, 2.5 * plain_s + 5.0),
            _ => None,
        };
        // Discovery: the node must see its readers before the timing starts.
        let deadline = Instant::now() + Duration::from_secs(10);
        let expected = !matches!(readers, Readers::None);
        while expected && !outputs.has_live_listeners() && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(50));
        }
        if cyclone.is_some() {
            std::thread::sleep(Duration::from_secs(4));
        }
        let cyclone_cpu = || cyclone.as_ref().and_then(|c| cpu::of_process(c.id())).unwrap_or(0.0);
        let (threads_before, cyclone_before) = (cpu::per_thread(), cyclone_cpu());
        let start = Instant::now();
        for _ in 0..steps {
            outputs.tick(&sim)?;
            sim.step().map_err(|e| anyhow!("{e}"))?;
        }
        let wall_s = start.elapsed().as_secs_f64();
        let used = cpu::used_between(&threads_before, &cpu::per_thread());
        // (A fold from +0: an empty f64 sum is −0.)
        let sum = |keep: &dyn Fn(&u32) -> bool| used.iter().filter(|(t, _)| keep(t)).fold(0.0, |a, (_, s)| a + s);
        let cpu = CpuUse {
            simulation: sum(&|t| before_readers.contains(t)),
            node: sum(&|t| !before_readers.contains(t) && !reader_threads.contains(t)),
            reader_in_process: sum(&|t| reader_threads.contains(t)),
            reader_process: cyclone_cpu() - cyclone_before,
        };
        let (frames, live_clouds) = (outputs.frames_sent(), outputs.live_frames());
        outputs.close()?;
        std::thread::sleep(Duration::from_millis(300));
        let mut received = Vec::new();
        if let Some(l) = &listener {
            received.push(("ros2-client", l.received()));
        }
        if let Some(child) = cyclone {
            received.push(("cyclone", cyclone_received(child)));
        }
        Ok(Variant { name, wall_s, steps, frames, live_clouds, received, cpu, ..Variant::default() })
    };
    let plain_s = plain()?.wall_s;
    let mut variants = Vec::new();
    for (name, readers) in [
        ("recording + node, no reader", Readers::None),
        ("recording + node + ros2-client reader", Readers::Ros2Client),
        ("recording + node + ros2-client + Cyclone readers", Readers::Ros2ClientAndCyclone),
        ("recording + node + a reader that stops after 1 s", Readers::Stalled),
    ] {
        let mut ratios = Vec::new();
        let mut last = None;
        for _ in 0..ROUNDS {
            let p = plain()?;
            let v = as_run(name, readers, plain_s)?;
            ratios.push(v.wall_s / p.wall_s);
            last = Some(Variant { plain_beside_s: p.wall_s, ..v });
        }
        let mut v = last.ok_or_else(|| anyhow!("no rounds"))?;
        ratios.sort_by(f64::total_cmp);
        v.ratios = ratios;
        variants.push(v);
    }
    variants.push(Variant { name: "plain", wall_s: plain_s, steps, ..Variant::default() });
    let _ = std::fs::remove_file(&path);
    Ok(variants)
}

/// The Cyclone DDS counter of tests/peers, when python3 and cyclonedds are there.
fn cyclone_reader(domain: u16, seconds: f64) -> Option<std::process::Child> {
    let script = std::path::Path::new("tests/peers/cyclone_cloud_counter.py");
    let has_cyclone = std::process::Command::new("python3").args(["-c", "import cyclonedds"]).output();
    if !script.exists() || !has_cyclone.is_ok_and(|o| o.status.success()) {
        eprintln!("  (no Cyclone DDS reader: needs python3 with cyclonedds and tests/peers/ here)");
        return None;
    }
    std::process::Command::new("python3")
        .arg(script)
        .args([domain.to_string(), "/soak/particles/live".into(), format!("{seconds:.1}"), "best_effort".into()])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .ok()
}

/// "received N clouds …" of the Cyclone reader.
fn cyclone_received(child: std::process::Child) -> u64 {
    let out = child.wait_with_output().map(|o| String::from_utf8_lossy(&o.stdout).into_owned()).unwrap_or_default();
    out.split_whitespace().nth(1).and_then(|n| n.parse().ok()).unwrap_or(0)
}

/// The `node_overhead` case of `soak bench`.
pub(super) fn case(steps: u64, out: &std::path::Path) -> Result<CaseJson> {
    eprintln!("soak bench: node overhead (≈100k particles, WCSPH, live clouds at 30 Hz of wall time, recording) …");
    let variants = node_overhead(steps, out)?;
    let plain = variants.iter().find(|v| v.name == "plain").map_or(f64::NAN, |v| v.wall_s);
    let mut metrics = BTreeMap::new();
    let mut worst_delivery = f64::INFINITY;
    metrics.insert("plain_wall_s".into(), plain);
    metrics.insert("plain_steps_per_s".into(), steps as f64 / plain);
    let key = |name: &str| name.replace(['+', ',', ' '], "_").replace("__", "_").replace("__", "_");
    for v in variants.iter().filter(|v| v.name != "plain") {
        let overhead = v.ratios[v.ratios.len() / 2] - 1.0;
        let live_hz = v.live_clouds as f64 / v.wall_s;
        let received: Vec<String> = v
            .received
            .iter()
            .map(|(who, n)| format!("{who} {n} ({:.0} %)", 100.0 * *n as f64 / v.live_clouds.max(1) as f64))
            .collect();
        let spread: Vec<String> = v.ratios.iter().map(|r| format!("{:+.1} %", 100.0 * (r - 1.0))).collect();
        eprintln!(
            "  {}: median {:+.1} % over {} rounds ({}) of {} steps against the plain run beside each; last round: {} frames recorded, {} live clouds ({:.1} Hz); received: {}",
            v.name,
            100.0 * overhead,
            v.ratios.len(),
            spread.join(", "),
            v.steps,
            v.frames,
            v.live_clouds,
            live_hz,
            if received.is_empty() { "-".into() } else { received.join(", ") }
        );
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
        let without_readers = (v.wall_s - v.cpu.readers() / cores) / v.plain_beside_s - 1.0;
        eprintln!(
            "    CPU of the last round's steps ({:.1} s wall × {cores} cores = {:.1} CPU s): simulation {:.1}, node {:.1}, ros2-client reader {:.1}, Cyclone reader {:.1}; without the readers' CPU the overhead would be {:+.1} %",
            v.wall_s,
            v.wall_s * cores,
            v.cpu.simulation,
            v.cpu.node,
            v.cpu.reader_in_process,
            v.cpu.reader_process,
            100.0 * without_readers
        );
        let k = key(v.name);
        metrics.insert(format!("{k}.overhead_rel"), overhead);
        metrics.insert(format!("{k}.overhead_without_readers_cpu_rel"), without_readers);
        for (who, seconds) in [
            ("simulation", v.cpu.simulation),
            ("node", v.cpu.node),
            ("reader_in_process", v.cpu.reader_in_process),
            ("reader_process", v.cpu.reader_process),
        ] {
            metrics.insert(format!("{k}.cpu_s.{who}"), seconds);
        }
        metrics.insert(format!("{k}.live_hz"), live_hz);
        metrics.insert(format!("{k}.live_clouds"), v.live_clouds as f64);
        for (who, n) in &v.received {
            metrics.insert(format!("{k}.received.{who}"), *n as f64);
            let share = *n as f64 / v.live_clouds.max(1) as f64;
            metrics.insert(format!("{k}.received_share.{who}"), share);
            worst_delivery = worst_delivery.min(share);
        }
    }
    let with_reader = variants
        .iter()
        .find(|v| v.name.contains("ros2-client reader"))
        .map_or(f64::NAN, |v| v.ratios[v.ratios.len() / 2]);
    Ok(CaseJson {
        name: "node_overhead".into(),
        particles: 101_306,
        steps,
        wall_s: variants.iter().map(|v| v.wall_s * (1 + 2 * v.ratios.len()) as f64).sum(),
        metrics,
        reference: format!(
            "recording every frame and publishing live clouds at 30 Hz to a ros2-client reader: ≤ 10 % of step \
                 time; every reader receives ≥ {DELIVERY_BOUND} of the live clouds published"
        ),
        passed: with_reader - 1.0 <= 0.10 && worst_delivery >= DELIVERY_BOUND,
        controls: Vec::new(),
    })
}
