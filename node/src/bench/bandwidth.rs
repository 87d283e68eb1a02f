//! How far the pressure solve runs from the machine's memory bandwidth
//! (issue 39, item 8): a STREAM-like copy measured in the same run, beside
//! the bytes the DFSPH pressure-solve stage moves by a model of its loops.
//!
//! The model counts, for each pass over the pairs, every pair slot's
//! neighbour index (4 B) and single-precision gradient (12 B) once, and the
//! fields a pass reads and writes of each particle once ([`PARTICLE_BYTES`],
//! from the code of `dfsph_bender2017::system`: the 128 B factor record,
//! β, the source, the error weight, the accelerations). The stage makes two
//! passes per density iteration (the accelerations of β, then the update)
//! and two more per step (the predicted density rate and the final
//! accelerations). The neighbours' gathered values are not counted: in
//! Z-order they come from cache, so the model is a lower bound on traffic.

use super::race::solver_label;
use crate::report::CaseJson;
use rayon::prelude::*;
use soak_core::pipeline::Stage;
use soak_validation::dam_break::DamBreakRun;
use std::collections::BTreeMap;
use std::time::Instant;

/// Bytes per pair slot and pass: the neighbour index and the f32 gradient.
const PAIR_BYTES: f64 = 16.0;
/// Bytes per particle and pass, the mean of the two sweep passes.
const PARTICLE_BYTES: f64 = 144.0;
/// Each copied array, far above the last-level cache (32 MiB here).
const STREAM_BYTES: usize = 256 << 20;
const STREAM_ROUNDS: usize = 5;
/// The pressure solve is "near the hardware" within this factor of the copy's bandwidth.
const WITHIN: f64 = 2.0;

/// The best of a few parallel copies of one large array into another, as
/// STREAM's "copy" counts it (bytes read plus bytes written per second), GB/s.
pub(super) fn stream_copy_gb_per_s() -> f64 {
    let n = STREAM_BYTES / std::mem::size_of::<f64>();
    let source: Vec<f64> = (0..n).into_par_iter().map(|k| k as f64).collect();
    let mut target = vec![0.0f64; n];
    let chunk = n.div_ceil(rayon::current_num_threads().max(1) * 8);
    let best = (0..STREAM_ROUNDS)
        .map(|_| {
            let start = Instant::now();
            target.par_chunks_mut(chunk).zip(source.par_chunks(chunk)).for_each(|(t, s)| t.copy_from_slice(s));
            start.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min);
    std::hint::black_box(&target);
    2.0 * STREAM_BYTES as f64 / best / 1e9
}

/// The modelled bytes per second of a run's pressure-solve stage, GB/s
/// (`None` for a solver without density iterations).
fn pressure_solve_gb_per_s(run: &DamBreakRun) -> Option<f64> {
    let seconds = run.stage_seconds[Stage::ALL.iter().position(|&s| s == Stage::PressureSolve)?];
    if run.density_iterations == 0 || seconds <= 0.0 {
        return None;
    }
    let steps = run.steps as f64;
    let passes = 2.0 * run.density_iterations as f64 + 2.0 * steps;
    let per_pass = PAIR_BYTES * run.pair_steps as f64 / steps + PARTICLE_BYTES * run.particles as f64;
    Some(passes * per_pass / seconds / 1e9)
}

/// Particle-steps per second and the pressure solve's modelled bandwidth of
/// every implicit run, against the copy's.
pub(super) fn case(runs: &[DamBreakRun]) -> CaseJson {
    eprintln!("soak bench: memory bandwidth (a STREAM-like copy of {} MiB) …", STREAM_BYTES >> 20);
    let stream = stream_copy_gb_per_s();
    eprintln!("  copy: {stream:.1} GB/s");
    let mut metrics = BTreeMap::from([("stream_copy_gb_per_s".to_string(), stream)]);
    let mut near = true;
    for run in runs {
        let label = format!("{}_dx{}", solver_label(run.solver), run.spacing_m);
        metrics.insert(format!("particle_steps_per_s.{label}"), run.particle_steps_per_s());
        if let Some(gb) = pressure_solve_gb_per_s(run) {
            eprintln!("  {label}: pressure solve {gb:.1} GB/s by the model ({:.2} of the copy)", gb / stream);
            metrics.insert(format!("pressure_solve_gb_per_s.{label}"), gb);
            metrics.insert(format!("pressure_solve_share_of_copy.{label}"), gb / stream);
            near &= gb * WITHIN >= stream;
        }
    }
    CaseJson {
        name: "memory_bandwidth".into(),
        particles: runs.iter().map(|r| r.particles).max().unwrap_or(0),
        steps: 0,
        wall_s: 0.0,
        metrics,
        reference: format!(
            "the pressure-solve stage's bytes per second by a model of its loops (16 B per pair slot, \
             {PARTICLE_BYTES} B per particle, per pass) within {WITHIN}× of a parallel copy's"
        ),
        passed: near,
        controls: Vec::new(),
    }
}
