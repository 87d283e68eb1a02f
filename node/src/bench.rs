//! `soak bench`: speed against error. The dam break at several resolutions,
//! SPlisHSPlasH (WCSPH and DFSPH) on the same geometry and spacing in the same
//! run, the parallel speed-up, and what unused behaviours cost. Writes Markdown,
//! JSON (the `cases` format of `soak validate`) and a PNG of error against wall time.

use crate::outputs::{send_frame, FrameSinks, OutputOptions, Outputs};
use crate::plot::{self, Series};
use crate::record::Recorder;
use crate::report::{CaseJson, CasesJson};
use crate::ros::{CloudListener, RosEnvironment, RosOutputs};
use crate::stats::NodeCounters;
use anyhow::{anyhow, Context, Result};
use clap::Args;
use serde::Deserialize;
use soak_core::validation::dam_break::{self, DamBreakRun, KOSHIZUKA_OKA, MARTIN_MOYCE};
use soak_core::Simulation;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::{Command, ExitCode};
use std::time::Instant;

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Write the results as JSON (default: OUT/bench.json).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Directory for bench.md, bench.json and error_vs_time.png.
    #[arg(long, default_value = "bench-results")]
    pub out: PathBuf,
    /// Particle spacings of the dam break (m); 0.05, 0.025, 0.0125 give ≈2k, 16k, 128k particles.
    #[arg(long, value_delimiter = ',', default_values_t = [0.05, 0.025, 0.0125])]
    pub spacings: Vec<f64>,
    /// Simulated seconds per dam break (covers every reference point at 0.5).
    #[arg(long, default_value_t = dam_break::END_TIME_S)]
    pub until: f64,
    /// Skip the SPlisHSPlasH peer.
    #[arg(long)]
    pub no_peer: bool,
    /// The peer script (installs pysplishsplash with pip when missing).
    #[arg(long, default_value = "bench/peers/splishsplash.py")]
    pub peer_script: PathBuf,
    /// Spacing the peer runs at (the ≈16k-particle resolution).
    #[arg(long, default_value_t = 0.025)]
    pub peer_spacing: f64,
    /// Steps timed for the 1- and 2-thread speed-up at the finest spacing.
    #[arg(long, default_value_t = 60)]
    pub speedup_steps: u64,
    /// Steps timed per round of the unused-behaviour overhead measurement.
    #[arg(long, default_value_t = 300)]
    pub overhead_steps: u64,
    /// Steps timed for the node-overhead measurement at ≈100k particles.
    #[arg(long, default_value_t = 200)]
    pub node_steps: u64,
    /// Run only these parts (default: all).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub only: Vec<BenchPart>,
}

/// The parts of `soak bench`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum BenchPart {
    /// soak's dam break at every resolution.
    DamBreak,
    /// SPlisHSPlasH on the same dam break.
    Peer,
    /// 1- against 2-thread step rate.
    Speedup,
    /// Cost of behaviours no particle uses.
    UnusedBehaviours,
    /// Cost of recording and publishing at ≈100k particles.
    NodeOverhead,
    /// The solid validation cases (error and wall time).
    Solids,
    /// The porous-flow validation cases (error and wall time).
    Porous,
}

/// Validation cases of the solids (issue 4) that `soak bench` also times.
const SOLID_CASES: &[&str] = &["rigid_free_flight", "floating", "plate", "stiff_elastic", "cloth_stretch", "leaks"];

/// Validation cases of porous flow (issue 5) that `soak bench` also times.
const POROUS_CASES: &[&str] = &[
    "porous_mass",
    "absorption_sqrt_t",
    "heterogeneous_tank",
    "porous_squeeze",
    "porous_sinking",
    "sponge_ordering",
    "cloth_wringing",
    "funnel_sag",
    "porous_cost",
];

/// What the peer script prints.
#[derive(Deserialize, Debug, Clone)]
struct PeerRun {
    method: String,
    particles: usize,
    steps: Option<u64>,
    wall_s: f64,
    mean_dt_s: Option<f64>,
    simulated_s: f64,
    front: Vec<(f64, f64)>,
    escaped: usize,
    neighbour_search_ms: Option<f64>,
    step_ms: Option<f64>,
}

impl PeerRun {
    fn particle_steps_per_s(&self) -> Option<f64> {
        self.steps.map(|s| self.particles as f64 * s as f64 / self.wall_s)
    }
}

pub fn bench(args: BenchArgs) -> Result<ExitCode> {
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let mut cases: Vec<CaseJson> = Vec::new();
    let mut md = String::from("# soak bench\n\n");
    let wants = |part: BenchPart| args.only.is_empty() || args.only.contains(&part);

    // 1. soak's dam break at every resolution.
    let mut runs: Vec<DamBreakRun> = Vec::new();
    for &dx in args.spacings.iter().filter(|_| wants(BenchPart::DamBreak)) {
        eprintln!("soak bench: dam break at spacing {dx} m …");
        let sim = dam_break_sim(dx, &[])?;
        let run = dam_break::run(sim, args.until).map_err(|e| anyhow!("dam break at {dx} m: {e}"))?;
        eprintln!(
            "  {} particles, {} steps, {:.1} s wall, front RMS {:.3} (MM) {:.3} (KO)",
            run.particles, run.steps, run.wall_s, run.rms_martin_moyce, run.rms_koshizuka_oka
        );
        cases.push(dam_break_case(&run));
        runs.push(run);
    }

    // 2. The peer, same geometry and spacing, same run.
    let mut peers: Vec<PeerRun> = Vec::new();
    if !args.no_peer && wants(BenchPart::Peer) {
        for method in ["wcsph", "dfsph"] {
            eprintln!("soak bench: SPlisHSPlasH {method} at spacing {} m …", args.peer_spacing);
            match run_peer(&args, method) {
                Ok(p) => {
                    cases.push(peer_case(&p));
                    peers.push(p);
                }
                Err(e) => eprintln!("  peer {method} failed: {e:#}"),
            }
        }
    }

    // 3. Throughput against the peer's WCSPH at the same spacing.
    let same_spacing = runs.iter().find(|r| (r.spacing_m - args.peer_spacing).abs() < 1e-12);
    let peer_wcsph = peers.iter().find(|p| p.method == "wcsph");
    let peer_dfsph = peers.iter().find(|p| p.method == "dfsph");
    if let Some(run) = same_spacing {
        let mut metrics = BTreeMap::new();
        metrics.insert("soak_particle_steps_per_s".into(), run.particle_steps_per_s());
        let ratio = peer_wcsph.and_then(|p| p.particle_steps_per_s()).map(|peer| {
            metrics.insert("peer_wcsph_particle_steps_per_s".into(), peer);
            run.particle_steps_per_s() / peer
        });
        if let Some(r) = ratio {
            metrics.insert("throughput_ratio".into(), r);
        }
        let front_ok = peer_dfsph.map(|p| {
            let peer_rms = dam_break::rms_relative_error(&p.front, MARTIN_MOYCE);
            metrics.insert("peer_dfsph_front_rms_rel_error_mm".into(), peer_rms);
            metrics.insert("front_rms_rel_error_mm".into(), run.rms_martin_moyce);
            run.rms_martin_moyce <= peer_rms
        });
        cases.push(CaseJson {
            name: "wcsph_against_peer".into(),
            particles: run.particles,
            steps: run.steps,
            wall_s: run.wall_s,
            metrics,
            reference:
                "throughput ≥ 3× SPlisHSPlasH WCSPH; front error ≤ SPlisHSPlasH DFSPH's (same geometry, spacing, run)"
                    .into(),
            passed: ratio.is_some_and(|r| r >= 3.0) && front_ok.unwrap_or(false),
        });
    }

    // 4. Parallel speed-up at the finest resolution.
    if let Some(&finest) = args.spacings.iter().filter(|_| wants(BenchPart::Speedup)).min_by(|a, b| a.total_cmp(b)) {
        eprintln!("soak bench: parallel speed-up at spacing {finest} m …");
        let (one, two, particles) = speedup(finest, args.speedup_steps)?;
        let mut metrics = BTreeMap::new();
        metrics.insert("steps_per_s_1_thread".into(), one);
        metrics.insert("steps_per_s_2_threads".into(), two);
        metrics.insert("speedup".into(), two / one);
        eprintln!("  {particles} particles: {one:.2} steps/s on 1 thread, {two:.2} on 2: ×{:.2}", two / one);
        cases.push(CaseJson {
            name: "parallel_speedup".into(),
            particles,
            steps: args.speedup_steps,
            wall_s: args.speedup_steps as f64 / one + args.speedup_steps as f64 / two,
            metrics,
            reference: "2-thread over 1-thread step rate ≥ 1.7".into(),
            passed: two / one >= 1.7,
        });
    }

    // 5. What a fluid-only scene pays for behaviours it does not use.
    if wants(BenchPart::UnusedBehaviours) {
        eprintln!("soak bench: unused-behaviour overhead …");
        let (base, with_unused) = overhead(args.overhead_steps)?;
        let mut metrics = BTreeMap::new();
        metrics.insert("fluid_only_wall_s".into(), base);
        metrics.insert("with_unused_behaviours_wall_s".into(), with_unused);
        metrics.insert("overhead_rel".into(), with_unused / base - 1.0);
        eprintln!("  {base:.3} s against {with_unused:.3} s: {:+.2} %", 100.0 * (with_unused / base - 1.0));
        cases.push(CaseJson {
            name: "unused_behaviour_overhead".into(),
            particles: 16000,
            steps: args.overhead_steps,
            wall_s: base + with_unused,
            metrics,
            reference:
                "dam break with an extra material whose behaviours no particle uses, against the plain dam break: ≤ 3 %"
                    .into(),
            passed: with_unused / base - 1.0 <= 0.03,
        });
    }

    // 6. What recording and publishing 100k-particle clouds at 30 Hz cost the simulation.
    if wants(BenchPart::NodeOverhead) {
        eprintln!("soak bench: node overhead (≈100k particles, live clouds at 30 Hz of wall time, recording) …");
        let o = node_overhead(args.node_steps, &args.out)?;
        let overhead = o.as_run_s / o.plain_s - 1.0;
        let every_frame = o.recording_every_live_frame_s / o.plain_s - 1.0;
        eprintln!(
            "  {} particles, {} steps: {:.2} s plain, {:.2} s as soak run ({} recorded frames, {} live clouds): {:+.1} %; \
             recording every 30 Hz cloud too: {:.2} s, {:+.1} %",
            o.particles,
            args.node_steps,
            o.plain_s,
            o.as_run_s,
            o.frames,
            o.live_frames,
            100.0 * overhead,
            o.recording_every_live_frame_s,
            100.0 * every_frame
        );
        let mut metrics = BTreeMap::new();
        metrics.insert("plain_wall_s".into(), o.plain_s);
        metrics.insert("as_run_wall_s".into(), o.as_run_s);
        metrics.insert("recorded_frames".into(), o.frames as f64);
        metrics.insert("live_frames".into(), o.live_frames as f64);
        metrics.insert("live_hz".into(), o.live_frames as f64 / o.as_run_s);
        metrics.insert("clouds_received_by_subscriber".into(), o.received as f64);
        metrics.insert("overhead_rel".into(), overhead);
        metrics.insert("recording_every_live_frame_wall_s".into(), o.recording_every_live_frame_s);
        metrics.insert("recording_every_live_frame_overhead_rel".into(), every_frame);
        cases.push(CaseJson {
            name: "node_overhead".into(),
            particles: o.particles,
            steps: args.node_steps,
            wall_s: o.plain_s + o.as_run_s + o.recording_every_live_frame_s,
            metrics,
            reference: "publishing /soak/particles, /soak/stats, /clock at 30 Hz plus recording the output frames: ≤ 10 % of step time"
                .into(),
            passed: overhead <= 0.10,
        });
    }

    // 7–8. Solids and porous flow: their validation cases, with error and wall time.
    let timed_cases = SOLID_CASES
        .iter()
        .filter(|_| wants(BenchPart::Solids))
        .chain(POROUS_CASES.iter().filter(|_| wants(BenchPart::Porous)));
    for name in timed_cases {
        eprintln!("soak bench: {name} …");
        let report = soak_core::validation::run_case(name).map_err(|e| anyhow!("{name}: {e}"))?;
        eprintln!("  {:.1} s wall, {}", report.wall_s, if report.passed { "pass" } else { "FAIL" });
        cases.push(CaseJson::from(&report));
    }

    // Reports.
    write_markdown(&mut md, &runs, &peers, &cases);
    let md_path = args.out.join("bench.md");
    std::fs::write(&md_path, &md).with_context(|| format!("writing {}", md_path.display()))?;
    let json_path = args.json.clone().unwrap_or_else(|| args.out.join("bench.json"));
    let passed = cases.iter().all(|c| c.passed);
    std::fs::write(&json_path, serde_json::to_string_pretty(&CasesJson { cases })?)
        .with_context(|| format!("writing {}", json_path.display()))?;
    let png_path = args.out.join("error_vs_time.png");
    let mut series = vec![Series {
        label: "soak WCSPH (thesis), dx 0.05 / 0.025 / 0.0125 m".into(),
        points: runs.iter().map(|r| (r.wall_s_per_simulated_s(), r.rms_martin_moyce)).collect(),
        colour: 0,
    }];
    for (k, p) in peers.iter().enumerate() {
        series.push(Series {
            label: format!("SPlisHSPlasH {} dx {} m", p.method.to_uppercase(), args.peer_spacing),
            points: vec![(p.wall_s / p.simulated_s, dam_break::rms_relative_error(&p.front, MARTIN_MOYCE))],
            colour: k + 1,
        });
    }
    match plot::error_against_time(
        &png_path,
        "Dam break: front error against Martin & Moyce vs compute time",
        "wall seconds per simulated second",
        "front RMS relative error",
        &series,
    ) {
        Ok(()) => {
            eprintln!("soak bench: wrote {}, {} and {}", md_path.display(), json_path.display(), png_path.display())
        }
        Err(e) => eprintln!("soak bench: plot not written: {e:#}"),
    }
    print!("{md}");
    Ok(if passed { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

fn dam_break_sim(dx: f64, extra: &[String]) -> Result<Simulation> {
    let scene = dam_break::scene(dx as soak_core::Real, extra).map_err(|e| anyhow!("{e}"))?;
    scene.instantiate().map_err(|e| anyhow!("{e}"))
}

fn dam_break_case(run: &DamBreakRun) -> CaseJson {
    let mut metrics = BTreeMap::new();
    metrics.insert("spacing_m".into(), run.spacing_m);
    metrics.insert("mean_dt_s".into(), run.mean_dt_s());
    metrics.insert("wall_s_per_simulated_s".into(), run.wall_s_per_simulated_s());
    metrics.insert("particle_steps_per_s".into(), run.particle_steps_per_s());
    metrics.insert("front_rms_rel_error_mm".into(), run.rms_martin_moyce);
    metrics.insert("front_rms_rel_error_ko".into(), run.rms_koshizuka_oka);
    metrics.insert("escaped_particles".into(), run.escaped as f64);
    CaseJson {
        name: format!("dam_break_dx{}", run.spacing_m),
        particles: run.particles,
        steps: run.steps,
        wall_s: run.wall_s,
        metrics,
        reference: "Martin & Moyce 1952, Koshizuka & Oka 1996".into(),
        passed: run.escaped == 0 && run.rms_martin_moyce.is_finite(),
    }
}

fn peer_case(p: &PeerRun) -> CaseJson {
    let mut metrics = BTreeMap::new();
    if let Some(dt) = p.mean_dt_s {
        metrics.insert("mean_dt_s".into(), dt);
    }
    metrics.insert("wall_s_per_simulated_s".into(), p.wall_s / p.simulated_s);
    if let Some(t) = p.particle_steps_per_s() {
        metrics.insert("particle_steps_per_s".into(), t);
    }
    if let Some(ms) = p.step_ms {
        metrics.insert("step_ms".into(), ms);
    }
    if let Some(ms) = p.neighbour_search_ms {
        metrics.insert("neighbour_search_ms".into(), ms);
    }
    metrics.insert("front_rms_rel_error_mm".into(), dam_break::rms_relative_error(&p.front, MARTIN_MOYCE));
    metrics.insert("front_rms_rel_error_ko".into(), dam_break::rms_relative_error(&p.front, KOSHIZUKA_OKA));
    metrics.insert("escaped_particles".into(), p.escaped as f64);
    CaseJson {
        name: format!("peer_splishsplash_{}", p.method),
        particles: p.particles,
        steps: p.steps.unwrap_or(0),
        wall_s: p.wall_s,
        metrics,
        reference: "SPlisHSPlasH 2.19 (pysplishsplash) on soak's dam break".into(),
        passed: true,
    }
}

fn run_peer(args: &BenchArgs, method: &str) -> Result<PeerRun> {
    let output = Command::new("python3")
        .arg(&args.peer_script)
        .args(["--method", method, "--spacing", &args.peer_spacing.to_string(), "--until", &args.until.to_string()])
        .output()
        .with_context(|| format!("starting python3 {}", args.peer_script.display()))?;
    let stdout = String::from_utf8_lossy(&output.stdout);
    let line = stdout.lines().last().unwrap_or_default();
    if !output.status.success() {
        return Err(anyhow!("peer exited {}: {}", output.status, line.chars().take(600).collect::<String>()));
    }
    serde_json::from_str(line).with_context(|| format!("reading the peer's output: {line:.300}"))
}

/// Step rates (steps/s) on 1 and 2 threads at spacing `dx`, and the particle count.
fn speedup(dx: f64, steps: u64) -> Result<(f64, f64, usize)> {
    let rate = |threads: usize| -> Result<(f64, usize)> {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
        pool.install(|| {
            let mut sim = dam_break_sim(dx, &[])?;
            for _ in 0..5 {
                sim.step().map_err(|e| anyhow!("{e}"))?;
            }
            let start = Instant::now();
            for _ in 0..steps {
                sim.step().map_err(|e| anyhow!("{e}"))?;
            }
            Ok((steps as f64 / start.elapsed().as_secs_f64(), sim.particles.len()))
        })
    };
    let (one, particles) = rate(1)?;
    let (two, _) = rate(2)?;
    Ok((one, two, particles))
}

/// Wall time of `steps` dam-break steps, plain and with an extra material whose
/// behaviours no particle uses (best of three alternating rounds each).
fn overhead(steps: u64) -> Result<(f64, f64)> {
    let unused = [
        "materials.unused.kind=\"fluid\"".to_string(),
        "materials.unused.surface_tension_becker2007.kappa=0.1".to_string(),
        "materials.unused.viscosity_monaghan1992.alpha=0.1".to_string(),
        "materials.unused_solid.kind=\"rigid\"".to_string(),
    ];
    let time = |extra: &[String]| -> Result<f64> {
        let mut sim = dam_break_sim(0.025, extra)?;
        let start = Instant::now();
        for _ in 0..steps {
            sim.step().map_err(|e| anyhow!("{e}"))?;
        }
        Ok(start.elapsed().as_secs_f64())
    };
    let (mut base, mut with_unused) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..3 {
        base = base.min(time(&[])?);
        with_unused = with_unused.min(time(&unused)?);
    }
    Ok((base, with_unused))
}

fn write_markdown(md: &mut String, runs: &[DamBreakRun], peers: &[PeerRun], cases: &[CaseJson]) {
    let _ = writeln!(
        md,
        "Dam break (VALIDATION.md), {} s simulated; front error = RMS relative error of the surge front.\n",
        runs.first().map(|r| r.simulated_s).unwrap_or(0.0)
    );
    let _ = writeln!(md, "| solver | spacing m | particles | steps | mean dt s | wall s / sim s | M particle-steps/s | front RMS (M&M) | front RMS (K&O) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
    for r in runs {
        let _ = writeln!(
            md,
            "| soak WCSPH | {} | {} | {} | {:.2e} | {:.1} | {:.2} | {:.3} | {:.3} |",
            r.spacing_m,
            r.particles,
            r.steps,
            r.mean_dt_s(),
            r.wall_s_per_simulated_s(),
            r.particle_steps_per_s() / 1e6,
            r.rms_martin_moyce,
            r.rms_koshizuka_oka
        );
    }
    for p in peers {
        let _ = writeln!(
            md,
            "| SPlisHSPlasH {} | same | {} | {} | {} | {:.1} | {} | {:.3} | {:.3} |",
            p.method.to_uppercase(),
            p.particles,
            p.steps.map(|s| s.to_string()).unwrap_or("?".into()),
            p.mean_dt_s.map(|d| format!("{d:.2e}")).unwrap_or("?".into()),
            p.wall_s / p.simulated_s,
            p.particle_steps_per_s().map(|t| format!("{:.2}", t / 1e6)).unwrap_or("?".into()),
            dam_break::rms_relative_error(&p.front, MARTIN_MOYCE),
            dam_break::rms_relative_error(&p.front, KOSHIZUKA_OKA)
        );
    }
    let _ = writeln!(md, "\n| check | result | metrics |\n|---|---|---|");
    for c in cases.iter().filter(|c| !c.name.starts_with("dam_break_dx") && !c.name.starts_with("peer_")) {
        let metrics: Vec<String> =
            c.metrics.iter().map(|(k, v)| format!("{k} = {}", crate::report::format_value(*v))).collect();
        let _ = writeln!(md, "| {} | {} | {} |", c.name, if c.passed { "pass" } else { "FAIL" }, metrics.join(", "));
    }
}

struct NodeOverhead {
    particles: usize,
    plain_s: f64,
    /// As `soak run` does it: frames (recorded, published) at the scene's output
    /// interval of simulated time, live clouds published at 30 Hz of wall time between them.
    as_run_s: f64,
    frames: usize,
    live_frames: u64,
    /// Clouds a subscriber of its own (another ROS 2 node) received.
    received: u64,
    /// The harder case: every 30 Hz frame also recorded.
    recording_every_live_frame_s: f64,
}

/// `steps` steps of a ≈100k-particle dam break: plain; as `soak run` does it
/// (recording to OUT/node_overhead.mcap, a ROS 2 node on a private loopback
/// domain, live clouds at 30 Hz); and with every 30 Hz frame also recorded.
fn node_overhead(steps: u64, out: &std::path::Path) -> Result<NodeOverhead> {
    let spacing = 0.0135; // 37 × 74 × 37 ≈ 101k particles
    let path = out.join("node_overhead.mcap");
    let scene = dam_break::scene(spacing, &[]).map_err(|e| anyhow!("{e}"))?;
    let ros = RosEnvironment { domain_id: 231, localhost_only: true };
    let fresh = || -> Result<Simulation> {
        let mut sim = scene.instantiate().map_err(|e| anyhow!("{e}"))?;
        sim.step().map_err(|e| anyhow!("{e}"))?;
        Ok(sim)
    };
    let plain = || -> Result<(f64, usize)> {
        let mut sim = fresh()?;
        let start = Instant::now();
        for _ in 0..steps {
            sim.step().map_err(|e| anyhow!("{e}"))?;
        }
        Ok((start.elapsed().as_secs_f64(), sim.particles.len()))
    };
    let as_run = || -> Result<(f64, usize, u64, u64)> {
        let mut sim = fresh()?;
        // Someone watching: live clouds are only built for a subscriber.
        let listener = CloudListener::start(&ros)?;
        let options = OutputOptions {
            export_dir: None,
            record: Some(path.clone()),
            ros: Some(ros.clone()),
            rerun: Default::default(),
            frame_interval_s: scene.output.interval_s.get(),
            live_hz: 30.0,
        };
        let mut outputs = Outputs::open(options, &scene, &sim)?;
        // Discovery: the node must see the listener before the timing starts.
        let deadline = Instant::now() + std::time::Duration::from_secs(10);
        while !outputs.has_listeners() && Instant::now() < deadline {
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        let start = Instant::now();
        for _ in 0..steps {
            outputs.tick(&sim)?;
            sim.step().map_err(|e| anyhow!("{e}"))?;
        }
        let live = outputs.live_frames();
        let frames = outputs.frames_sent();
        let wall = start.elapsed().as_secs_f64();
        outputs.close()?;
        std::thread::sleep(std::time::Duration::from_millis(300));
        Ok((wall, frames, live, listener.received()))
    };
    let every_frame_recorded = || -> Result<f64> {
        let mut sim = fresh()?;
        let mut recorder = Recorder::create(&path, "dam_break", "bench", "", "soak bench")?;
        let mut node = RosOutputs::start(&ros, &sim.parameters()).ok();
        let mut counters = NodeCounters::default();
        let period = std::time::Duration::from_secs_f64(1.0 / 30.0);
        let start = Instant::now();
        let mut next = start;
        for _ in 0..steps {
            if Instant::now() >= next {
                let sinks = FrameSinks {
                    recorder: Some(&mut recorder),
                    ros: node.as_mut(),
                    rerun: None,
                    counters: &mut counters,
                };
                send_frame(&sim, sinks)?;
                next += period;
            }
            sim.step().map_err(|e| anyhow!("{e}"))?;
        }
        recorder.finish()?;
        Ok(start.elapsed().as_secs_f64())
    };
    let (plain_s, particles) = plain()?;
    let (as_run_s, frames, live_frames, received) = as_run()?;
    let recording_every_live_frame_s = every_frame_recorded()?;
    let _ = std::fs::remove_file(&path);
    Ok(NodeOverhead { particles, plain_s, as_run_s, frames, live_frames, received, recording_every_live_frame_s })
}
