//! `soak bench --only surfaces`: what the surfaces cost. The mesh time per
//! frame (wall and CPU, on the mesher's own one-thread pool and on every
//! core) of the dam break after impact at about 16k and 100k particles, and
//! the simulation's wall time per simulated second at 16k streaming to a
//! Rerun file with and without surfaces (the mesher on its own thread at the
//! lowest priority, skipping frames while busy), in the same run.

use super::cpu;
use crate::outputs::{OutputOptions, Outputs};
use crate::report::CaseJson;
use crate::rerun_view::RerunTargets;
use crate::surface::{self, SurfaceArgs};
use anyhow::{anyhow, Result};
use soak_surface::SurfaceParticles;
use soak_validation::dam_break;
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

/// Spacings of the meshed frames: 16 000 and about 100 000 water particles.
const SPACINGS_M: [f64; 2] = [0.025, 0.01357];
/// The frame meshed: the dam break after the front hit the far wall.
const FRAME_S: f64 = 0.45;
/// Meshes timed per spacing and pool (after one to warm the workspace).
const REPEATS: usize = 3;
/// Simulated seconds of the with/without-surfaces runs.
const RUN_S: f64 = 0.5;
/// Rounds of the with/without pair, interleaved: this machine's run-to-run
/// spread (18.9–22.7 s per simulated s for the same run) is larger than the
/// effect, so each side reports its median.
const ROUNDS: usize = 3;

pub fn cases(out: &Path) -> Result<Vec<CaseJson>> {
    let mut cases = Vec::new();
    for dx in SPACINGS_M {
        cases.push(mesh_time(dx)?);
    }
    cases.push(run_cost(out)?);
    Ok(cases)
}

/// Mesh time per frame of the dam break at spacing `dx`.
fn mesh_time(dx: f64) -> Result<CaseJson> {
    eprintln!("soak bench: surfaces of the dam break at {dx} m …");
    let scene = dam_break::scene(dx as soak_core::Real, &[]).map_err(|e| anyhow!("{e}"))?;
    let mut sim = scene.instantiate().map_err(|e| anyhow!("{e}"))?;
    let simulated = Instant::now();
    while soak_core::real_to_f64(sim.time_s()) < FRAME_S {
        sim.step().map_err(|e| anyhow!("{e}"))?;
    }
    let simulated_s = simulated.elapsed().as_secs_f64();
    let particles = SurfaceParticles::of_simulation(&sim);
    let mut mesher =
        surface::mesher(&scene.output.surface, &sim).ok_or_else(|| anyhow!("the dam break has no surface"))?;
    let mut metrics = BTreeMap::new();
    let mut triangles = 0;
    for threads in [1, rayon::current_num_threads()] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
        pool.install(|| mesher.mesh(&particles))?;
        let (cpu_before, wall) = (cpu::of_process(std::process::id()), Instant::now());
        for _ in 0..REPEATS {
            triangles = pool.install(|| mesher.mesh(&particles))?.iter().map(|m| m.triangles.len()).sum();
        }
        let wall_ms = wall.elapsed().as_secs_f64() * 1e3 / REPEATS as f64;
        let cpu_ms = cpu_before.zip(cpu::of_process(std::process::id())).map(|(a, b)| (b - a) * 1e3 / REPEATS as f64);
        eprintln!("  {threads} thread(s): {wall_ms:.0} ms wall, {:.0} ms CPU a frame", cpu_ms.unwrap_or(f64::NAN));
        metrics.insert(format!("wall_ms_{threads}_threads"), wall_ms);
        metrics.insert(format!("cpu_ms_{threads}_threads"), cpu_ms.unwrap_or(f64::NAN));
    }
    metrics.insert("triangles".into(), triangles as f64);
    let cpu_ms = metrics["cpu_ms_1_threads"];
    Ok(CaseJson {
        name: format!("surface_mesh_time_{}", particles.len()),
        particles: particles.len(),
        steps: sim.step_count(),
        wall_s: simulated_s,
        metrics,
        reference: "CPU time to mesh one dam-break frame after impact (1-thread pool; default [output.surface]): ≤ 1000 ms at 100k".into(),
        passed: particles.len() < 50_000 || cpu_ms <= 1000.0,
        controls: Vec::new(),
    })
}

/// The 16k dam break streamed to a Rerun file for `RUN_S`, with and without
/// surfaces, [`ROUNDS`] times each, interleaved.
fn run_cost(out: &Path) -> Result<CaseJson> {
    let mut metrics = BTreeMap::new();
    let mut per_simulated: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    let (mut meshed, mut dropped) = (0, 0);
    for round in 0..ROUNDS {
        for (k, with) in [false, true].into_iter().enumerate() {
            let label = if with { "with" } else { "without" };
            eprintln!("soak bench: the dam break streamed to Rerun {label} surfaces (round {}) …", round + 1);
            let (wall_per_simulated, counters) = streamed_run(out, with)?;
            per_simulated[k].push(wall_per_simulated);
            if with {
                (meshed, dropped) = (meshed + counters.meshed_frames, dropped + counters.dropped_frames);
            }
        }
    }
    let [without, with] = per_simulated.map(|mut runs| {
        runs.sort_by(f64::total_cmp);
        runs
    });
    let median = |runs: &[f64]| runs[runs.len() / 2];
    let slowdown = median(&with) / median(&without) - 1.0;
    for (label, runs) in [("without", &without), ("with", &with)] {
        metrics.insert(format!("wall_s_per_simulated_s_{label}_surfaces"), median(runs));
        metrics.insert(format!("spread_{label}_surfaces"), runs[runs.len() - 1] / runs[0] - 1.0);
    }
    metrics.insert("meshed_frames".into(), meshed as f64 / ROUNDS as f64);
    metrics.insert("dropped_frames".into(), dropped as f64 / ROUNDS as f64);
    metrics.insert("slowdown_rel".into(), slowdown);
    eprintln!(
        "  medians {:.2} against {:.2} s per simulated s: {:+.1} %",
        median(&with),
        median(&without),
        100.0 * slowdown
    );
    Ok(CaseJson {
        name: "surface_run_cost".into(),
        particles: 16000,
        steps: 0,
        wall_s: (without.iter().sum::<f64>() + with.iter().sum::<f64>()) * RUN_S,
        metrics,
        reference: "the 16k dam break streamed to a Rerun file, surfaces on against off, interleaved in the same run \
                    (medians of 3): ≤ 10 % slower"
            .into(),
        passed: slowdown <= 0.10,
        controls: Vec::new(),
    })
}

/// One streamed run: its wall time per simulated second and the mesher's counters.
fn streamed_run(out: &Path, with: bool) -> Result<(f64, crate::surface::worker::SurfaceCounters)> {
    let scene = dam_break::scene(0.025, &[]).map_err(|e| anyhow!("{e}"))?;
    let mut sim = scene.instantiate().map_err(|e| anyhow!("{e}"))?;
    let rrd = out.join(format!("surface_cost_{}.rrd", if with { "with" } else { "without" }));
    let options = OutputOptions {
        export_dir: None,
        record: None,
        on_record_error: Default::default(),
        ros: None,
        rerun: RerunTargets { rrd: Some(rrd.clone()), ..Default::default() },
        grains: 0,
        surface: SurfaceArgs { no_surface: !with, ..Default::default() },
        frame_interval_s: soak_core::real_to_f64(scene.output.interval_s.get()),
        live_hz: 0.0,
    };
    let mut outputs = Outputs::open(options, &scene, &sim)?;
    let start = Instant::now();
    while soak_core::real_to_f64(sim.time_s()) < RUN_S {
        sim.step().map_err(|e| anyhow!("{e}"))?;
        outputs.tick(&sim)?;
    }
    let wall = start.elapsed().as_secs_f64();
    let counters = outputs.counters().surface;
    outputs.close()?;
    let _ = std::fs::remove_file(&rrd);
    Ok((wall / soak_core::real_to_f64(sim.time_s()), counters))
}
