//! `porous_squeeze` case (issue 5, "squeezing an elastic porous body lowers its
//! porosity and pushes water out"): the built-in `squeezed_blob`, a porous
//! elastic ball at S = 0.95 pressed by a kinematic plate for 1 s. Reported: the
//! share of its water pressed out (free water at the end over all water), the
//! new particles, the smallest fluid particle (share of a full one), and the
//! mass drift; bounded: some water must come out (≥ 5 %), the total must stay
//! exact (≤ 1e-12), and no value may turn non-finite (the step reports that as
//! an error, which fails the case).

use super::porous_mass::WaterWatch;
use super::{CaseReport, Check};
use soak_core::scene::builtin_text;
use soak_core::Real;
use std::time::Instant;

const DURATION_S: Real = 1.0;
pub const MIN_EMITTED_SHARE: Real = 0.05;
pub const MAX_DRIFT: Real = 1e-12;

pub fn run() -> Result<CaseReport, String> {
    let text = builtin_text("squeezed_blob").ok_or("missing built-in scene squeezed_blob")?;
    let mut sim = super::parse_scene(text, "squeezed_blob")
        .map_err(|e| e.to_string())?
        .instantiate()
        .map_err(|e| e.to_string())?;
    let (mut watch, start_count) = (WaterWatch::new(&sim), sim.particles.len());
    let start = Instant::now();
    while sim.time_s() < DURATION_S {
        watch.step(&mut sim)?;
    }
    let emitted = sim.particles.free_fluid_mass_kg() / watch.total;
    Ok(CaseReport::from_checks(
        "porous_squeeze",
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!("a wet porous elastic ball squeezed for {DURATION_S} s: ≥ {MIN_EMITTED_SHARE} of its water out, total exact to {MAX_DRIFT:e}"),
        vec![
            // at_least, not a shortfall max(0, ·): a NaN share (no water at all) must fail.
            Check::at_least("emission_fraction", emitted, MIN_EMITTED_SHARE),
            Check::bounded("mass_drift_rel", watch.drift, MAX_DRIFT),
            Check::reported("new_particles", (watch.most_particles - start_count) as Real),
            Check::reported("smallest_fluid_particle_share", watch.smallest),
        ],
    ))
}
