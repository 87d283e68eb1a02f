//! `granular_stability` case (issue 15): every built-in scene with granular
//! matter, run for [`DURATION_S`] (the water and sand meet and splash in that
//! time in the scenes that pour water): no value may become non-finite
//! (`nonfinite_values`, the runs that stopped on one) and no sand particle may
//! leave the scene's container, a spacing of slack allowed, through its floor,
//! its sides or above its walls' top, at any step (`escaped_particles`, the
//! sand particles that were ever outside: sand thrown out of an open-topped
//! box and falling back counts).

use super::{CaseReport, Check};
use soak_core::particles::Phase;
use soak_core::scene::{Scene, WallSpec, BUILTIN_SCENES};
use soak_core::simulation::Simulation;
use soak_core::{Real, Vec3};
use std::time::Instant;

const DURATION_S: Real = 1.5;

/// Marks, by particle id, the sand particles outside every container's box.
pub fn mark_escaped(sim: &Simulation, scene: &Scene, ever_out: &mut Vec<bool>) {
    let dx = scene.spacing_m();
    let boxes: Vec<(Vec3, Vec3)> = scene
        .walls
        .iter()
        .map(|w| match w.get_ref() {
            WallSpec::Container { min, max, .. } => (min.vec().add_scalar(-dx), max.vec().add_scalar(dx)),
        })
        .collect();
    let p = &sim.particles;
    let inside = |x: &Vec3, (lo, hi): &(Vec3, Vec3)| (0..3).all(|k| x[k] >= lo[k] && x[k] <= hi[k]);
    for i in (0..p.len()).filter(|&i| p.phase[i] == Phase::Granular && !boxes.iter().any(|b| inside(&p.x[i], b))) {
        let id = p.id[i] as usize;
        if id >= ever_out.len() {
            ever_out.resize(id + 1, false);
        }
        ever_out[id] = true;
    }
}

pub fn run() -> Result<CaseReport, String> {
    let start = Instant::now();
    let (mut nonfinite, mut escaped_total, mut particles, mut steps) = (0usize, 0usize, 0, 0);
    let mut checks = Vec::new();
    for (name, text) in BUILTIN_SCENES.iter().filter(|(_, t)| t.contains("kind = \"granular\"")) {
        let scene = super::parse_scene(text, name).map_err(|e| e.to_string())?;
        let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
        let (mut failed, mut ever_out) = (false, Vec::new());
        while sim.time_s() < DURATION_S {
            if let Err(e) = sim.step() {
                checks.push(Check::reported(format!("{name}_failed_at_s"), sim.time_s()));
                eprintln!("granular_stability: {name}: {e}");
                failed = true;
                break;
            }
            mark_escaped(&sim, &scene, &mut ever_out);
        }
        nonfinite += failed as usize;
        let out = ever_out.iter().filter(|&&o| o).count();
        escaped_total += out;
        particles = particles.max(sim.particles.len());
        steps += sim.step_count();
        checks.push(Check::reported(format!("{name}_escaped"), out as Real));
    }
    checks.insert(0, Check::bounded("nonfinite_values", nonfinite as Real, 0.0));
    checks.insert(1, Check::bounded("escaped_particles", escaped_total as Real, 0.0));
    Ok(CaseReport::from_checks(
        "granular_stability",
        particles,
        steps,
        start.elapsed().as_secs_f64(),
        format!("every built-in granular scene for {DURATION_S} s: no non-finite value, no sand outside its container"),
        checks,
    ))
}
