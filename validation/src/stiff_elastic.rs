//! `stiff_elastic` case (issue 4): a block with E = 1e7 Pa dropped on the floor,
//! at least 1e4 steps. Stiff solids are where explicit elasticity explodes
//! (thesis 4.3: "the smallest variation from the reference shape then
//! generates large stresses"); the time step bound of the elastic model
//! (0.4 h / c_p) must keep it finite and its energy bounded: the mechanical
//! energy may not grow past its start by more than 5 % of the drop energy
//! m g h0. The largest particle speed is reported against the impact speed
//! √(2 g h0) = 1.4 m/s: an undamped elastic block rings after the impact, and
//! surface particles briefly move at a few times the impact speed; an
//! explosion would be orders of magnitude beyond.

use super::{CaseReport, Check};
use soak_core::Real;
use std::time::Instant;

const SCENE: &str = r#"
name = "stiff_elastic"
[solver]
particle_spacing_m = 0.01
[materials.stiff]
kind = "elastic"
rest_density_kg_m3 = 1000.0
[materials.stiff.elastic_becker2009]
youngs_modulus_pa = 1e7
poisson_ratio = 0.3
[[bodies]]
material = "stiff"
shape = { box = { min = [0.1, 0.1, 0.05], max = [0.2, 0.2, 0.15] } }
[[walls]]
container = { min = [0.0, 0.0, 0.0], max = [0.3, 0.4, 0.2], open_top = true }
"#;

pub const STEPS: u64 = 10_000;
pub const DROP_M: Real = 0.1;
pub const MAX_ENERGY_GAIN: Real = 0.05;

pub fn run() -> Result<CaseReport, String> {
    run_with_step_factor(None, STEPS)
}

/// The case with the time step scaled past its bounds by `factor` (the
/// negative control below: no scene can ask for a step longer than the bounds).
fn run_with_step_factor(factor: Option<Real>, steps: u64) -> Result<CaseReport, String> {
    let scene = super::parse_scene(SCENE, "validation:stiff_elastic").map_err(|e| e.to_string())?;
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    if let Some(f) = factor {
        sim.settings.cfl_factor = f;
    }
    let start = Instant::now();
    let (mut nonfinite, mut max_speed, mut gain): (u64, Real, Real) = (0, 0.0, 0.0);
    let energy = |d: &soak_core::StepDiagnostics| d.kinetic_energy_j + d.potential_energy_j;
    let e0 = energy(sim.diagnostics());
    let mass: Real = sim.particles.mass.iter().sum();
    let drop_energy = mass * sim.settings.gravity_m_s2.norm() * DROP_M;
    for _ in 0..steps {
        match sim.step() {
            Ok(d) => {
                max_speed = max_speed.max(d.max_speed_m_s);
                gain = gain.max((energy(d) - e0) / drop_energy);
            }
            Err(_) => {
                nonfinite += 1;
                break;
            }
        }
    }
    Ok(CaseReport::from_checks(
        "stiff_elastic",
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!(
            "E = 1e7 Pa block dropped {DROP_M} m, {STEPS} steps: no non-finite value, energy gain ≤ {MAX_ENERGY_GAIN} of m g h0; max speed against the 1.4 m/s impact"
        ),
        vec![
            Check::bounded("nonfinite_values", nonfinite as Real, 0.0),
            Check::bounded("energy_gain_rel", gain, MAX_ENERGY_GAIN),
            Check::reported("max_speed_m_s", max_speed),
            Check::reported("simulated_s", sim.time_s()),
        ],
    ))
}

#[cfg(test)]
mod tests {
    /// The negative control: a step 10× the elastic bound (0.4 h/c_p) must fail the case.
    #[test]
    fn a_step_past_the_elastic_bound_fails() {
        // 1000 steps gave an energy gain of 1.6e5 m g h0 (2026-12-20).
        let report = super::run_with_step_factor(Some(10.0), 300).unwrap();
        assert!(!report.passed, "{:?}", report.metrics);
    }
}
