//! `soak bench`: speed against error. The dam break with both of soak's
//! pressure solvers at several resolutions and about a million particles,
//! SPlisHSPlasH (WCSPH and DFSPH) on the same geometry and particles in the
//! same run, the parallel speed-up, what unused behaviours and the node cost,
//! the solid and porous validation cases, and every model's error against
//! its cost at three spacings (`accuracy`). Writes Markdown (with a per-stage
//! profile), JSON (the `cases` format of `soak validate`) and PNGs of error
//! against wall time.

mod accuracy;
mod bandwidth;
mod cpu;
mod granular;
mod node_overhead;
mod race;
mod ranks;
mod surfaces;

use crate::plot::{self, Series};
use crate::report::{CaseJson, CasesJson};
use anyhow::{anyhow, Context, Result};
use clap::Args;
use race::PeerRun;
use soak_core::Simulation;
use soak_validation::dam_break::{self, DamBreakRun};
use soak_validation::{Case, Group, CASES};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;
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
    /// soak's pressure solvers to run the dam break with. Default: every registered solver.
    #[arg(long, value_delimiter = ',')]
    pub solvers: Vec<String>,
    /// Simulated seconds per dam break (covers every reference point at 0.5).
    #[arg(long, default_value_t = soak_core::real_to_f64(dam_break::END_TIME_S))]
    pub until: f64,
    /// Skip the SPlisHSPlasH peer.
    #[arg(long)]
    pub no_peer: bool,
    /// The peer script (installs pysplishsplash with pip when missing).
    #[arg(long, default_value = "bench/peers/splishsplash.py")]
    pub peer_script: PathBuf,
    /// Spacings the peer's DFSPH runs at; its WCSPH (fixed Δt 1e-4 s) runs at the first only.
    #[arg(long, value_delimiter = ',', default_values_t = [0.025, 0.0125])]
    pub peer_spacings: Vec<f64>,
    /// Spacing of the million-particle dam break (0.00625 m: 1 024 000 particles).
    #[arg(long, default_value_t = 0.00625)]
    pub million_spacing: f64,
    /// Simulated seconds of the million-particle dam break.
    #[arg(long, default_value_t = 0.05)]
    pub million_until: f64,
    /// Spacings of the granular column collapse (m).
    #[arg(long, value_delimiter = ',', default_values_t = [0.0075, 0.005])]
    pub granular_spacings: Vec<f64>,
    /// Steps timed for the 1- and 2-thread speed-up at the finest spacing (60 gave 1.53–1.92 for one build on 2 cores).
    #[arg(long, default_value_t = 120)]
    pub speedup_steps: u64,
    /// Steps timed per round of the unused-behaviour overhead measurement.
    #[arg(long, default_value_t = 300)]
    pub overhead_steps: u64,
    /// Steps timed for the node-overhead measurement at ≈100k particles.
    #[arg(long, default_value_t = 200)]
    pub node_steps: u64,
    /// The accuracy studies to run (default: all; `soak bench --only accuracy --studies x` lists them on a wrong name).
    #[arg(long, value_delimiter = ',')]
    pub studies: Vec<String>,
    /// Draw the accuracy tables and plots again from this earlier bench JSON instead of running the studies.
    #[arg(long)]
    pub accuracy_from: Option<PathBuf>,
    /// Run only these parts (default: all).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub only: Vec<BenchPart>,
}

/// The parts of `soak bench`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum BenchPart {
    /// soak's dam break at every resolution, with each solver.
    DamBreak,
    /// SPlisHSPlasH on the same dam break.
    Peer,
    /// The dam break at about a million particles: time per particle-step and memory.
    Million,
    /// 1- against 2-thread step rate.
    Speedup,
    /// A STREAM-like copy's bandwidth against the pressure solve's bytes per
    /// second (by a model of its loops) in the dam breaks of this run.
    Bandwidth,
    /// Cost of behaviours no particle uses.
    UnusedBehaviours,
    /// Cost of recording and publishing at ≈100k particles.
    NodeOverhead,
    /// The solid validation cases (error and wall time).
    Solids,
    /// The porous-flow validation cases (error and wall time).
    Porous,
    /// The behaviour-architecture validation cases (ch. 7: heat, weights, transitions).
    Behaviours,
    /// Granular matter (ch. 5): the column collapse at two spacings, the
    /// cost of a resting pile against a flowing one, and its validation cases.
    Granular,
    /// Every model's error against its reference at three spacings, with its
    /// cost, observed order and the spacing 10 % and 3 % ask for.
    Accuracy,
    /// Surface meshes: time per frame at 16k and 100k particles, and the
    /// simulation's cost with surfaces on against off.
    Surfaces,
    /// The dam break split over 2 MPI ranks against 1 rank × 2 threads, with
    /// its communication, at 16k and 1M particles (a soak built with `--features mpi`).
    Mpi,
}

pub fn bench(args: BenchArgs) -> Result<ExitCode> {
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let mut cases: Vec<CaseJson> = Vec::new();
    let mut md = String::from("# soak bench\n\n");
    let wants = |part: BenchPart| args.only.is_empty() || args.only.contains(&part);

    // 1. soak's dam break at every resolution, with each pressure solver.
    let mut runs: Vec<DamBreakRun> = Vec::new();
    let every_solver: Vec<String> =
        soak_core::registry::PRESSURE_SOLVERS.iter().map(|s| s.name().to_string()).collect();
    let solvers = if args.solvers.is_empty() { &every_solver } else { &args.solvers };
    for solver in solvers.iter().filter(|_| wants(BenchPart::DamBreak)) {
        for &dx in &args.spacings {
            let run = race::soak_run(dx, solver, args.until)?;
            cases.push(race::dam_break_case(&run));
            runs.push(run);
        }
    }

    // 2. The peer, same geometry and particles, same run.
    let mut peers: Vec<PeerRun> = Vec::new();
    if !args.no_peer && wants(BenchPart::Peer) {
        peers = race::peer_runs(&args);
        cases.extend(peers.iter().map(race::peer_case));
    }

    // 3. Against the peer: throughput of the thesis' WCSPH, and the race per simulated second.
    cases.extend(race::against_peer(&runs, &peers));

    // 4. About a million particles.
    if wants(BenchPart::Million) {
        let reference = runs.iter().find(|r| r.solver == "dfsph_bender2017" && (r.spacing_m - 0.025).abs() < 1e-12);
        cases.push(race::million(&args, reference)?);
    }

    // After the million particles, whose peak memory the copy's arrays would raise.
    if wants(BenchPart::Bandwidth) {
        cases.push(bandwidth::case(&runs));
    }

    // 5. Parallel speed-up at the finest resolution.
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
            reference: "2-thread over 1-thread step rate of the dam break as built in (its default solver) ≥ 1.8"
                .into(),
            passed: two / one >= 1.8,
            controls: Vec::new(),
        });
    }

    // 6. What a fluid-only scene pays for behaviours it does not use, and for
    // keyframed weights that are all 1 and constant.
    if wants(BenchPart::UnusedBehaviours) {
        eprintln!("soak bench: unused-behaviour and keyframe overhead …");
        let [base, with_unused, with_weights] = overhead(args.overhead_steps)?;
        for (name, label, wall, reference) in [
            (
                "unused_behaviour_overhead",
                "with_unused_behaviours_wall_s",
                with_unused,
                "dam break with an extra material whose behaviours no particle uses, against the plain dam break: ≤ 3 %",
            ),
            (
                "keyframe_overhead",
                "with_constant_weights_wall_s",
                with_weights,
                "dam break with its viscosity weighted by a keyframe track held at 1, against the plain dam break: ≤ 3 %",
            ),
        ] {
            let mut metrics = BTreeMap::new();
            metrics.insert("fluid_only_wall_s".into(), base);
            metrics.insert(label.into(), wall);
            metrics.insert("overhead_rel".into(), wall / base - 1.0);
            eprintln!("  {name}: {base:.3} s against {wall:.3} s: {:+.2} %", 100.0 * (wall / base - 1.0));
            cases.push(CaseJson {
                name: name.into(),
                particles: 16000,
                steps: args.overhead_steps,
                wall_s: base + wall,
                metrics,
                reference: reference.into(),
                passed: wall / base - 1.0 <= 0.03,
                controls: Vec::new(),
            });
        }
    }

    // 7. What recording and publishing 100k-particle clouds at 30 Hz cost the simulation.
    if wants(BenchPart::NodeOverhead) {
        cases.push(node_overhead::case(args.node_steps, &args.out)?);
    }

    // 7b. What the surfaces cost.
    if wants(BenchPart::Surfaces) {
        cases.extend(surfaces::cases(&args.out)?);
    }

    // 7c. The split run over MPI ranks (asked for by name: it needs MPI).
    if args.only.contains(&BenchPart::Mpi) {
        cases.extend(ranks::cases()?);
    }

    // 8–10. Solids, porous flow and behaviours: their validation cases, with error and wall time.
    let timed = |c: &&Case| match c.group {
        Group::Solids => wants(BenchPart::Solids),
        Group::Porous => wants(BenchPart::Porous),
        Group::Behaviours => wants(BenchPart::Behaviours),
        // The collapse runs below at two spacings.
        Group::Granular => wants(BenchPart::Granular) && c.name != "granular_collapse",
        Group::Fluid | Group::Hard | Group::Surfaces => false,
    };
    if wants(BenchPart::Granular) {
        cases.extend(granular::cases(&args.granular_spacings)?);
    }
    for name in CASES.iter().filter(timed).map(|c| c.name) {
        eprintln!("soak bench: {name} …");
        let report = soak_validation::run_case(name).map_err(|e| anyhow!("{name}: {e}"))?;
        eprintln!("  {:.1} s wall, {}", report.wall_s, if report.passed { "pass" } else { "FAIL" });
        cases.push(CaseJson::from(&report));
    }

    // 11. Speed against error for every model.
    let studies = match (&args.accuracy_from, wants(BenchPart::Accuracy)) {
        (Some(path), _) => accuracy::from_json(path)?,
        (None, true) => accuracy::run(&args.studies)?,
        (None, false) => Vec::new(),
    };
    cases.extend(accuracy::cases(&studies));

    // Reports.
    race::write_markdown(&mut md, &runs, &peers);
    accuracy::write_markdown(&mut md, &studies);
    accuracy::plot(&args.out, &studies);
    write_checks(&mut md, &cases);
    let md_path = args.out.join("bench.md");
    std::fs::write(&md_path, &md).with_context(|| format!("writing {}", md_path.display()))?;
    let json_path = args.json.clone().unwrap_or_else(|| args.out.join("bench.json"));
    let passed = cases.iter().all(|c| c.passed);
    std::fs::write(&json_path, serde_json::to_string_pretty(&CasesJson { cases })?)
        .with_context(|| format!("writing {}", json_path.display()))?;
    let png_path = args.out.join("error_vs_time.png");
    if runs.is_empty() && peers.is_empty() {
        eprintln!("soak bench: wrote {} and {}", md_path.display(), json_path.display());
    } else {
        match plot::error_against_time(
            &png_path,
            "Dam break: front error against Martin & Moyce vs compute time",
            "wall seconds per simulated second",
            "front RMS relative error",
            &plot_series(&runs, &peers),
        ) {
            Ok(()) => {
                eprintln!("soak bench: wrote {}, {} and {}", md_path.display(), json_path.display(), png_path.display())
            }
            Err(e) => eprintln!("soak bench: plot not written: {e:#}"),
        }
    }
    print!("{md}");
    Ok(if passed { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

/// One series per soak solver (its spacings) and per peer method.
fn plot_series(runs: &[DamBreakRun], peers: &[PeerRun]) -> Vec<Series> {
    let mut solvers: Vec<&str> = runs.iter().map(|r| r.solver).collect();
    solvers.dedup();
    let mut series: Vec<Series> = solvers
        .iter()
        .enumerate()
        .map(|(k, solver)| {
            let mine: Vec<&DamBreakRun> = runs.iter().filter(|r| r.solver == *solver).collect();
            let spacings: Vec<String> = mine.iter().map(|r| r.spacing_m.to_string()).collect();
            Series {
                label: format!("soak {}, dx {} m", race::solver_label(solver), spacings.join(" / ")),
                points: mine
                    .iter()
                    .map(|r| (r.wall_s_per_simulated_s(), soak_core::real_to_f64(r.rms_martin_moyce)))
                    .collect(),
                colour: k,
            }
        })
        .collect();
    let mut methods: Vec<&str> = peers.iter().map(|p| p.method.as_str()).collect();
    methods.dedup();
    for (k, method) in methods.iter().enumerate() {
        let mine: Vec<&PeerRun> = peers.iter().filter(|p| p.method == *method).collect();
        let spacings: Vec<String> = mine.iter().map(|p| p.spacing_m.to_string()).collect();
        series.push(Series {
            label: format!("SPlisHSPlasH {}, dx {} m", method.to_uppercase(), spacings.join(" / ")),
            points: mine.iter().map(|p| (p.wall_s / p.simulated_s, p.rms())).collect(),
            colour: solvers.len() + k,
        });
    }
    series
}

fn dam_break_sim(dx: f64, extra: &[String]) -> Result<Simulation> {
    let scene = dam_break::scene(dx as soak_core::Real, extra).map_err(|e| anyhow!("{e}"))?;
    scene.instantiate().map_err(|e| anyhow!("{e}"))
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
/// Wall time of `steps` dam-break steps: plain, with an unused material, with
/// a constant weight track on the water's viscosity (the best of three
/// alternating rounds each).
fn overhead(steps: u64) -> Result<[f64; 3]> {
    let variants: [Vec<String>; 3] = [
        Vec::new(),
        vec![
            "materials.unused.kind=\"fluid\"".to_string(),
            "materials.unused.surface_tension_becker2007.kappa=0.1".to_string(),
            "materials.unused.viscosity_monaghan1992.alpha=0.1".to_string(),
            "materials.unused_solid.kind=\"rigid\"".to_string(),
        ],
        vec!["materials.water.weights.viscosity_monaghan1992={ keys = [[0.0, 1.0]] }".to_string()],
    ];
    let time = |extra: &[String]| -> Result<f64> {
        let mut sim = dam_break_sim(0.025, extra)?;
        let start = Instant::now();
        for _ in 0..steps {
            sim.step().map_err(|e| anyhow!("{e}"))?;
        }
        Ok(start.elapsed().as_secs_f64())
    };
    let mut best = [f64::INFINITY; 3];
    for _ in 0..3 {
        for (b, extra) in best.iter_mut().zip(&variants) {
            *b = b.min(time(extra)?);
        }
    }
    Ok(best)
}

fn write_checks(md: &mut String, cases: &[CaseJson]) {
    let tabled = ["dam_break_", "peer_", "accuracy_"];
    let checks: Vec<&CaseJson> = cases.iter().filter(|c| !tabled.iter().any(|t| c.name.starts_with(t))).collect();
    if checks.is_empty() {
        return;
    }
    let _ = writeln!(md, "\n| check | result | metrics |\n|---|---|---|");
    for c in checks {
        let metrics: Vec<String> =
            c.metrics.iter().map(|(k, v)| format!("{k} = {}", crate::report::format_value(*v))).collect();
        let _ = writeln!(md, "| {} | {} | {} |", c.name, if c.passed { "pass" } else { "FAIL" }, metrics.join(", "));
    }
}
