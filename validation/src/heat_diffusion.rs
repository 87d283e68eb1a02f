//! `heat_diffusion` case (issue 14): conduction (`heat_diffusion_cleary1999`)
//! in the built-in `heat_slab`, a static slab whose first layer is held at
//! T1 = 400 K while the rest starts at T0 = 300 K. Reference: the semi-infinite
//! body with a face held at T1, T(x, t) = T0 + (T1 − T0) erfc((x − x_face)/(2√(αt))),
//! α = k/(ρ c) (Carslaw & Jaeger 1959, §2.4), at 0.5, 1 and 2 s. The profile is
//! taken over the particles at least two spacings inside the slab's sides (its
//! sides are insulating surfaces, where SPH sees fewer neighbours); the error
//! is ‖T − T_ref‖₂ / ‖T_ref − T0‖₂, bounded at 2 % (a solid that does not
//! conduct scores 1, one conducting at twice the rate about 0.3).
//!
//! Then the same slab with no source, its first half starting at 400 K
//! (insulated everywhere): the total heat Σ m c T must stay constant to 1e-12
//! over the run (which holds by construction: pair exchanges cancel), and the
//! halves must even out as conduction says: the spread between the coldest
//! and the hottest particle (at the ends, dx/2 from the faces) against the
//! Fourier series of the insulated slab,
//! T(x, t) = T̄ + Σ_n a_n cos(nπx/L) e^{−α (nπ/L)² t}, within [`MAX_SPREAD_ERROR_K`]
//! (96.39 K at 2 s; a slab that does not conduct keeps 100 K).

use super::{CaseReport, Check};
use soak_core::behaviours::heat_diffusion_cleary1999::{heat_j, HeatParams, ThermalFields};
use soak_core::scene::builtin_text;
use soak_core::simulation::Simulation;
use soak_core::{real_to_f64, Real};
use std::time::Instant;

pub const MAX_PROFILE_ERROR: Real = 0.02;
pub const MAX_ENERGY_DRIFT: Real = 1e-12;
pub const MAX_SPREAD_ERROR_K: Real = 1.0;
const TIMES_S: [Real; 3] = [0.5, 1.0, 2.0];
const T0: Real = 300.0;
const T1: Real = 400.0;
/// The insulated slab's length along x (the two halves of `heat_slab`'s box).
const SLAB_LENGTH_M: Real = 0.3;

/// T(L − dx/2) − T(dx/2) of an insulated slab of length L whose half x < L/2
/// starts at T0 and the other half at T1, at time t: the cosine series with
/// a_n = −2 (T1 − T0) sin(nπ/2)/(nπ).
fn insulated_spread_k(length: Real, alpha: Real, t: Real, dx: Real) -> Real {
    let at = |x: Real| -> Real {
        (1..4000)
            .map(|n| {
                let k = n as Real * std::f64::consts::PI as Real;
                let a = -2.0 * (T1 - T0) * (0.5 * k).sin() / k;
                a * (k * x / length).cos() * (-alpha * (k / length).powi(2) * t).exp()
            })
            .sum()
    };
    at(length - 0.5 * dx) - at(0.5 * dx)
}

fn slab(overrides: &[String]) -> Result<Simulation, String> {
    let text = builtin_text("heat_slab").ok_or("missing built-in scene heat_slab")?;
    let scene = super::parse_scene_with(text, "heat_slab", overrides).map_err(|e| e.to_string())?;
    scene.instantiate().map_err(|e| e.to_string())
}

/// Σ m c T over the particles (J), with the scene's heat capacities, so that
/// it reads a slab whose conduction does not run (the `conduction_skipped` control).
fn total_heat_j(sim: &Simulation) -> Real {
    heat_j(&sim.particles, |m| sim.materials[m].params::<HeatParams>().map(|h| h.heat_capacity_j_kg_k.get()))
}

/// α = k/(ρ c) of the slab's material.
fn diffusivity(sim: &Simulation) -> Real {
    let m = &sim.materials[0];
    let p = m.params::<HeatParams>().expect("the slab conducts");
    p.conductivity_w_m_k.get() / (m.rest_density_kg_m3 * p.heat_capacity_j_kg_k.get())
}

/// The relative L2 error of the interior profile against erfc at the current time.
fn profile_error(sim: &Simulation, face_x: Real, interior: &[usize]) -> Real {
    let thermal = sim.particles.block::<ThermalFields>().expect("temperatures");
    let spread = 2.0 * (diffusivity(sim) * sim.time_s()).sqrt();
    let (mut error, mut norm) = (0.0, 0.0);
    for &i in interior {
        let x = sim.particles.x[i].x;
        let reference = T0 + (T1 - T0) * libm::erfc(real_to_f64((x - face_x) / spread)) as Real;
        error += (thermal.temperature_k[i] - reference).powi(2);
        norm += (reference - T0).powi(2);
    }
    (error / norm).sqrt()
}

/// `heat_slab`'s spacing.
pub const DEFAULT_SPACING_M: Real = 0.01;

pub fn run() -> Result<CaseReport, String> {
    run_at(DEFAULT_SPACING_M)
}

/// The case at spacing `dx`: the held face stays one layer thick (its source box 1.2 dx deep).
pub fn run_at(dx: Real) -> Result<CaseReport, String> {
    let start = Instant::now();
    let spacing = super::spacing_override(dx);
    let face = format!(
        "materials.slab.heat_diffusion_cleary1999.sources=[{{ shape = {{ box = {{ min = [0.0, -1.0, -1.0], max = [{}, 1.0, 1.0] }} }}, temperature_k = {T1:?} }}]",
        1.2 * dx
    );
    let mut sim = slab(&[spacing.clone(), face])?;
    let p = &sim.particles;
    let (lo, hi) = p.x.iter().fold((p.x[0], p.x[0]), |(lo, hi), x| (lo.inf(x), hi.sup(x)));
    let inside = |v: Real, a: Real, b: Real| v > a + 1.5 * dx && v < b - 1.5 * dx;
    let interior: Vec<usize> = (0..p.len())
        .filter(|&i| p.x[i].x > lo.x + 0.5 * dx && inside(p.x[i].y, lo.y, hi.y) && inside(p.x[i].z, lo.z, hi.z))
        .collect();
    let mut errors = Vec::new();
    for t in TIMES_S {
        while sim.time_s() < t - 1e-9 {
            sim.step().map_err(|e| e.to_string())?;
        }
        errors.push(profile_error(&sim, lo.x, &interior));
    }
    let mut steps = sim.step_count();

    // Insulated: the hot first half evens out with the rest, the total heat stays.
    let mut sim = slab(&[
        spacing,
        "materials.slab.heat_diffusion_cleary1999.sources=[]".into(),
        "bodies=[{ material = \"slab\", motion = \"static\", shape = { box = { min = [0.0, 0.0, 0.0], max = [0.15, 0.09, 0.09] } } }, { material = \"hot\", motion = \"static\", shape = { box = { min = [0.15, 0.0, 0.0], max = [0.3, 0.09, 0.09] } } }]".into(),
        "materials.hot={ kind = \"rigid\", rest_density_kg_m3 = 1000.0, heat_diffusion_cleary1999 = { conductivity_w_m_k = 1000.0, heat_capacity_j_kg_k = 1000.0, initial_temperature_k = 400.0 } }".into(),
    ])?;
    let heat = total_heat_j;
    let spread = |sim: &Simulation| {
        let t = &sim.particles.block::<ThermalFields>().expect("temperatures").temperature_k;
        t.iter().copied().fold(Real::NEG_INFINITY, Real::max) - t.iter().copied().fold(Real::INFINITY, Real::min)
    };
    let (q0, spread0) = (heat(&sim), spread(&sim));
    let mut drift: Real = 0.0;
    while sim.time_s() < TIMES_S[2] {
        sim.step().map_err(|e| e.to_string())?;
        drift = drift.max((heat(&sim) - q0).abs() / q0);
    }
    steps += sim.step_count();
    let worst = errors.iter().copied().fold(0.0, Real::max);
    let mut checks = vec![Check::bounded("profile_rel_l2", worst, MAX_PROFILE_ERROR)];
    checks.extend(TIMES_S.iter().zip(&errors).map(|(t, e)| Check::reported(format!("profile_rel_l2_at_{t}s"), *e)));
    checks.push(Check::bounded("energy_drift_rel", drift, MAX_ENERGY_DRIFT));
    let reference = insulated_spread_k(SLAB_LENGTH_M, diffusivity(&sim), sim.time_s(), dx);
    checks.push(Check::reported("insulated_spread_start_k", spread0));
    checks.push(Check::reported("insulated_spread_end_k", spread(&sim)));
    checks.push(Check::reported("insulated_spread_reference_k", reference));
    checks.push(Check::bounded("insulated_spread_error_abs_k", (spread(&sim) - reference).abs(), MAX_SPREAD_ERROR_K));
    Ok(CaseReport::from_checks(
        "heat_diffusion",
        sim.particles.len(),
        steps,
        start.elapsed().as_secs_f64(),
        format!(
            "slab with its face held at {T1} K from {T0} K against T0 + (T1 − T0) erfc(x/2√(αt)) at {TIMES_S:?} s: L2 ≤ {MAX_PROFILE_ERROR}; insulated, total heat to {MAX_ENERGY_DRIFT:e} and its spread within {MAX_SPREAD_ERROR_K} K of the Fourier series"
        ),
        checks,
    )
    .simulated(TIMES_S[2]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_insulated_spread_starts_at_the_step_and_shrinks_as_the_series_says() {
        // A hundred nanoseconds in, the ends are still at T0 and T1.
        assert!((insulated_spread_k(SLAB_LENGTH_M, 1e-3, 1e-7, 0.01) - (T1 - T0)).abs() < 0.05);
        // α t = 2e-3 m²: the diffusion length is 0.3 half-lengths, the ends have moved 1.8 K each.
        let spread = insulated_spread_k(SLAB_LENGTH_M, 1e-3, 2.0, 0.01);
        assert!((spread - 96.39).abs() < 0.01, "{spread}");
        // Long after, the slab is even.
        assert!(insulated_spread_k(SLAB_LENGTH_M, 1e-3, 1e4, 0.01).abs() < 1e-6);
    }
}
