//! `sand_mass` case (issue 15, thesis 6.4 and 6.6.2): the `rain_on_soil`
//! scene at a coarse spacing (0.02 m), its rain stopped at 0.3 s; from the
//! moment the last drop has been emitted, [`STEPS`] steps in which the soil
//! absorbs the rain, the water moves through its pores and the mud flows. The
//! water, free plus absorbed in the soil, must stay constant to 1e-12 after
//! every step (`mass_drift_rel`, the largest drift seen); and the soil must
//! go on soaking it up inside the window, since a soil that never soaks
//! anything up conserves mass trivially: the absorbed share must grow by at
//! least [`MIN_ABSORBED_GROWTH`] of the water over the window
//! (`absorbed_share_growth`).

use super::{CaseReport, Check};
use soak_core::scene::builtin_text;
use soak_core::Real;
use std::time::Instant;

pub const MAX_DRIFT: Real = 1e-12;
pub const STEPS: u64 = 10_000;
/// The least growth of the absorbed share of the water over the window.
pub const MIN_ABSORBED_GROWTH: Real = 1e-3;
const RAIN: &str = "stop_s = 3.0 }";
const RAIN_STOP_S: Real = 0.3;

pub fn run() -> Result<CaseReport, String> {
    let start = Instant::now();
    let text = builtin_text("rain_on_soil").ok_or("no built-in scene rain_on_soil")?;
    if !text.contains(RAIN) {
        return Err(format!("rain_on_soil no longer has its rain's {RAIN}"));
    }
    let text = text.replace(RAIN, &format!("stop_s = {RAIN_STOP_S} }}"));
    let scene = super::parse_scene_with(&text, "rain_on_soil", &["solver.particle_spacing_m=0.02".into()])
        .map_err(|e| e.to_string())?;
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    while sim.time_s() < RAIN_STOP_S + 0.01 {
        sim.step().map_err(|e| e.to_string())?;
    }
    let water = |sim: &soak_core::Simulation| sim.diagnostics().fluid_mass_kg + sim.diagnostics().absorbed_mass_kg;
    let before = water(&sim);
    let absorbed_before = sim.diagnostics().absorbed_mass_kg / before;
    let first = sim.step_count();
    let mut drift: Real = 0.0;
    while sim.step_count() < first + STEPS {
        sim.step().map_err(|e| e.to_string())?;
        drift = drift.max(((water(&sim) - before) / before).abs());
    }
    let after = water(&sim);
    let absorbed = sim.diagnostics().absorbed_mass_kg / after;
    Ok(CaseReport::from_checks(
        "sand_mass",
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!(
            "rain on soil, {STEPS} steps after the rain stopped: free + absorbed water constant to {MAX_DRIFT} after \
             every step, the absorbed share growing by ≥ {MIN_ABSORBED_GROWTH}"
        ),
        vec![
            Check::bounded("mass_drift_rel", drift, MAX_DRIFT),
            Check::reported("absorbed_share", absorbed),
            Check::at_least("absorbed_share_growth", absorbed - absorbed_before, MIN_ABSORBED_GROWTH),
            Check::reported("simulated_s", sim.time_s()),
        ],
    ))
}
