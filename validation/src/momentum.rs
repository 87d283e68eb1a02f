//! `momentum` case: gravity and walls off, a fluid blob with random velocities.
//! Every pair force (Eq 3.10, 3.11, 3.14) is antisymmetric, so the total linear
//! momentum must stay constant up to round-off.

use super::{CaseReport, Check};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use soak_core::{Real, Vec3};
use std::time::Instant;

const SCENE: &str = r#"
name = "momentum"
[solver]
particle_spacing_m = 0.025
gravity_m_s2 = [0.0, 0.0, 0.0]
[materials.water]
kind = "fluid"
speed_of_sound_m_s = 20.0
[materials.water.viscosity_monaghan1992]
alpha = 0.1
[materials.water.surface_tension_becker2007]
kappa = 0.05
[[bodies]]
material = "water"
shape = { sphere = { centre = [0.0, 0.0, 0.0], radius_m = 0.15 } }
"#;

pub const STEPS: u64 = 1000;
pub const MAX_DRIFT: Real = 1e-10;

pub fn run() -> Result<CaseReport, String> {
    let scene = super::parse_scene(SCENE, "validation:momentum").map_err(|e| e.to_string())?;
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    for v in &mut sim.particles.v {
        *v = Vec3::new(rng.gen::<Real>() - 0.5, rng.gen::<Real>() - 0.5, rng.gen::<Real>() - 0.5);
    }
    let momentum = |sim: &soak_core::Simulation| -> Vec3 {
        sim.particles.v.iter().zip(&sim.particles.mass).map(|(v, m)| v * *m).sum()
    };
    let scale: Real = sim.particles.v.iter().zip(&sim.particles.mass).map(|(v, m)| v.norm() * m).sum();
    let p0 = momentum(&sim);
    let start = Instant::now();
    let mut drift: Real = 0.0;
    for _ in 0..STEPS {
        sim.step().map_err(|e| e.to_string())?;
        drift = drift.max((momentum(&sim) - p0).norm() / scale);
    }
    Ok(CaseReport::from_checks(
        "momentum",
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!("|P(t) − P(0)| / Σ m|v(0)| ≤ {MAX_DRIFT:e} over {STEPS} steps"),
        vec![Check::bounded("momentum_drift_rel", drift, MAX_DRIFT)],
    ))
}
