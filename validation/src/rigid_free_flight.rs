//! `rigid_free_flight` case (VALIDATION.md "Rigid body in free flight"): a
//! spinning, translating box with three different moments of inertia, no
//! gravity, nothing to touch. Linear and angular momentum, summed over the
//! particles (not read from the body state), must stay constant to round-off
//! (Eq 4.7–4.10 with zero force and torque).

use super::{CaseReport, Check};
use soak_core::{Real, Simulation, Vec3};
use std::time::Instant;

const SCENE: &str = r#"
name = "rigid_free_flight"
[solver]
particle_spacing_m = 0.02
gravity_m_s2 = [0.0, 0.0, 0.0]
[materials.block]
kind = "rigid"
rest_density_kg_m3 = 700.0
[[bodies]]
material = "block"
shape = { box = { min = [0.0, 0.0, 0.0], max = [0.24, 0.1, 0.16] } }
velocity_m_s = [0.3, 0.1, -0.2]
angular_velocity_rad_s = [2.0, 5.0, 1.0]
"#;

pub const STEPS: u64 = 2000;
pub const MAX_DRIFT: Real = 1e-9;
/// The block's longest side (m).
const BLOCK_SIZE_M: Real = 0.24;

/// Each particle's distance from the centre of mass, indexed by id.
fn radii_by_id(sim: &Simulation) -> Vec<Real> {
    let p = &sim.particles;
    let mass: Real = p.mass.iter().sum();
    let centre = (0..p.len()).map(|i| p.x[i] * p.mass[i]).sum::<Vec3>() / mass;
    let mut radii = vec![0.0; p.id.iter().map(|&id| id as usize + 1).max().unwrap_or(0)];
    for i in 0..p.len() {
        radii[p.id[i] as usize] = (p.x[i] - centre).norm();
    }
    radii
}

/// Σ m v and Σ m x × v over the particles.
fn momenta(sim: &Simulation) -> (Vec3, Vec3) {
    let p = &sim.particles;
    (0..p.len()).fold((Vec3::zeros(), Vec3::zeros()), |(lin, ang), i| {
        let momentum = p.v[i] * p.mass[i];
        (lin + momentum, ang + p.x[i].cross(&momentum))
    })
}

pub fn run() -> Result<CaseReport, String> {
    let scene = super::parse_scene(SCENE, "validation:rigid_free_flight").map_err(|e| e.to_string())?;
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    let (p0, l0) = momenta(&sim);
    let energy = |sim: &Simulation| sim.diagnostics().kinetic_energy_j;
    let e0 = energy(&sim);
    let start = Instant::now();
    let (mut p_drift, mut l_drift, mut e_drift): (Real, Real, Real) = (0.0, 0.0, 0.0);
    let radii0 = radii_by_id(&sim);
    let mut shape_drift: Real = 0.0;
    for _ in 0..STEPS {
        sim.step().map_err(|e| e.to_string())?;
        let (p, l) = momenta(&sim);
        p_drift = p_drift.max((p - p0).norm() / p0.norm());
        l_drift = l_drift.max((l - l0).norm() / l0.norm());
        e_drift = e_drift.max((energy(&sim) - e0).abs() / e0);
        let radii = radii_by_id(&sim);
        let worst = radii.iter().zip(&radii0).map(|(r, r0)| (r - r0).abs()).fold(0.0, Real::max);
        shape_drift = shape_drift.max(worst / BLOCK_SIZE_M);
    }
    Ok(CaseReport::from_checks(
        "rigid_free_flight",
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!(
            "|P(t) − P(0)|/|P(0)|, |L(t) − L(0)|/|L(0)| and each particle's distance from the centre of mass \
             (over the block's size) ≤ {MAX_DRIFT:e} over {STEPS} steps; kinetic energy reported"
        ),
        vec![
            Check::bounded("momentum_drift_rel", p_drift, MAX_DRIFT),
            Check::bounded("angular_momentum_drift_rel", l_drift, MAX_DRIFT),
            Check::reported("kinetic_energy_drift_rel", e_drift),
            // Free particles conserve both momenta too: the block must also keep its shape.
            Check::bounded("shape_drift_rel", shape_drift, MAX_DRIFT),
            Check::reported("simulated_s", sim.time_s()),
        ],
    ))
}
