//! `dam_break` case: the canonical dam break (VALIDATION.md), surge front
//! against Martin & Moyce (1952, n² = 2) and Koshizuka & Oka (1996).
//!
//! Front z: the largest x of fluid within two particle layers of the floor,
//! plus half a spacing (the particle's extent). Z = z/a, T = t √(2g/a), a = 0.5 m.
//! Error: RMS of (Z_sim − Z_exp)/Z_exp over the reference points with Z ≤ 3.6
//! (the far wall is at Z = 4), Z_sim interpolated linearly in T.

use super::{CaseReport, Check};
use crate::particles::Phase;
use crate::scene::{builtin, Scene, SceneError};
use crate::{Real, Simulation};
use std::time::Instant;

/// Column width a (m).
pub const COLUMN_WIDTH_M: Real = 0.5;
/// Largest accepted RMS error against Martin & Moyce: what a good solver
/// reaches. A column that never moves scores 0.453, a front that covers 18 %
/// or 182 % of the experiment's run-out scores more than 0.2.
pub const FRONT_RMS_BOUND: Real = 0.20;

/// Martin & Moyce 1952, a = 2.25 in and a = 1.125 in: (T, Z).
pub const MARTIN_MOYCE: &[(Real, Real)] = &[
    (0.832, 1.217),
    (1.219, 1.474),
    (1.997, 2.292),
    (2.547, 2.995),
    (3.345, 4.134),
    (0.849, 1.245),
    (1.212, 1.443),
    (1.602, 1.884),
    (2.283, 2.689),
    (2.950, 3.728),
];

/// Koshizuka & Oka 1996: (T, Z).
pub const KOSHIZUKA_OKA: &[(Real, Real)] = &[
    (0.0, 1.000),
    (0.381, 1.111),
    (0.769, 1.252),
    (1.153, 1.505),
    (1.537, 1.892),
    (1.935, 2.241),
    (2.323, 2.615),
    (2.719, 3.003),
    (3.096, 3.624),
];

/// Simulated time that covers every reference point used (T ≤ 3.1).
pub const END_TIME_S: Real = 0.5;

/// What one dam-break run measured.
#[derive(Clone, Debug)]
pub struct DamBreakRun {
    /// The pressure solver's method name.
    pub solver: &'static str,
    pub spacing_m: Real,
    pub particles: usize,
    pub steps: u64,
    pub wall_s: f64,
    pub simulated_s: Real,
    /// (T, Z) after every step.
    pub front: Vec<(Real, Real)>,
    pub rms_martin_moyce: Real,
    pub rms_koshizuka_oka: Real,
    /// Fluid particles outside the tank at the end.
    pub escaped: usize,
    /// Iterations of an implicit solver's density and divergence solves, summed over the run.
    pub density_iterations: u64,
    pub divergence_iterations: u64,
    /// Wall time per stage over the run (s), in [`crate::pipeline::Stage::ALL`] order.
    pub stage_seconds: [f64; crate::pipeline::Stage::COUNT],
    /// The worst compression seen after any step.
    pub compression: super::compression::Worst,
}

impl DamBreakRun {
    pub fn mean_dt_s(&self) -> Real {
        self.simulated_s / self.steps.max(1) as Real
    }

    pub fn particle_steps_per_s(&self) -> f64 {
        self.particles as f64 * self.steps as f64 / self.wall_s
    }

    pub fn wall_s_per_simulated_s(&self) -> f64 {
        self.wall_s / crate::real_to_f64(self.simulated_s)
    }

    /// Whether the run kept its water and its front within [`FRONT_RMS_BOUND`].
    pub fn passed(&self) -> bool {
        self.escaped == 0 && self.rms_martin_moyce.is_finite() && self.rms_martin_moyce <= FRONT_RMS_BOUND
    }
}

/// The built-in dam break at spacing `spacing_m` (its default is 0.025 m).
pub fn scene(spacing_m: Real, extra: &[String]) -> Result<Scene, SceneError> {
    let text = crate::scene::builtin_text("dam_break").unwrap_or_default();
    let mut overrides = vec![format!("solver.particle_spacing_m={spacing_m}")];
    overrides.extend_from_slice(extra);
    Scene::parse_with_overrides(text, "builtin:dam_break", &overrides)
}

/// Runs a dam break until `until_s` and measures its front.
pub fn run(mut sim: Simulation, until_s: Real) -> Result<DamBreakRun, String> {
    let dx = sim.settings.particle_spacing_m;
    let g = sim.settings.gravity_m_s2.norm();
    let time_scale = (2.0 * g / COLUMN_WIDTH_M).sqrt();
    let mut front = vec![(0.0, front_z(&sim) / COLUMN_WIDTH_M)];
    let start = Instant::now();
    let (mut density_iterations, mut divergence_iterations) = (0u64, 0u64);
    let mut stage_seconds = [0.0; crate::pipeline::Stage::COUNT];
    let mut compression = super::compression::Worst::default();
    while sim.time_s() < until_s {
        sim.step().map_err(|e| e.to_string())?;
        compression.sample(&sim);
        for (t, s) in stage_seconds.iter_mut().zip(sim.diagnostics().stage_seconds) {
            *t += s;
        }
        if let Some(r) = sim.diagnostics().solver {
            density_iterations += r.density.iterations as u64;
            divergence_iterations += r.divergence.iterations as u64;
        }
        front.push((sim.time_s() * time_scale, front_z(&sim) / COLUMN_WIDTH_M));
    }
    let wall_s = start.elapsed().as_secs_f64();
    let escaped = sim
        .particles
        .x
        .iter()
        .filter(|x| x.x < -dx || x.x > 2.0 + dx || x.y < -dx || x.z < -dx || x.z > 0.5 + dx)
        .count();
    Ok(DamBreakRun {
        solver: sim.pipeline()[0],
        spacing_m: dx,
        particles: sim.particles.len(),
        steps: sim.step_count(),
        wall_s,
        simulated_s: sim.time_s(),
        rms_martin_moyce: rms_relative_error(&front, MARTIN_MOYCE),
        rms_koshizuka_oka: rms_relative_error(&front, KOSHIZUKA_OKA),
        front,
        escaped,
        density_iterations,
        divergence_iterations,
        stage_seconds,
        compression,
    })
}

/// The default case of `soak validate`.
pub fn run_case() -> Result<CaseReport, String> {
    let scene = builtin("dam_break").ok_or("built-in scene dam_break is missing")?.map_err(|e| e.to_string())?;
    let r = run(scene.instantiate().map_err(|e| e.to_string())?, END_TIME_S)?;
    Ok(CaseReport::from_checks(
        "dam_break",
        r.particles,
        r.steps,
        r.wall_s,
        format!(
            "Martin & Moyce 1952 / Koshizuka & Oka 1996 surge front ({}); pass: MM RMS ≤ {FRONT_RMS_BOUND}",
            r.solver
        ),
        [
            Check::bounded("front_rms_rel_error_mm", r.rms_martin_moyce, FRONT_RMS_BOUND),
            Check::reported("front_rms_rel_error_ko", r.rms_koshizuka_oka),
            Check::bounded("escaped_particles", r.escaped as Real, 0.0),
        ]
        .into_iter()
        .chain(r.compression.checks())
        .collect(),
    ))
}

/// Surge front z (m) from the left wall.
pub fn front_z(sim: &Simulation) -> Real {
    let dx = sim.settings.particle_spacing_m;
    let p = &sim.particles;
    p.x.iter()
        .zip(&p.phase)
        .filter(|(x, phase)| **phase == Phase::Fluid && x.y < 2.0 * dx)
        .map(|(x, _)| x.x)
        .fold(Real::MIN, Real::max)
        + 0.5 * dx
}

/// RMS of (Z_sim − Z_ref)/Z_ref over the reference points with Z ≤ 3.6 that the run covers.
pub fn rms_relative_error(front: &[(Real, Real)], reference: &[(Real, Real)]) -> Real {
    let mut sum = 0.0;
    let mut n = 0usize;
    for &(t, z) in reference.iter().filter(|(_, z)| *z <= 3.6) {
        if let Some(sim_z) = interpolate(front, t) {
            sum += ((sim_z - z) / z).powi(2);
            n += 1;
        }
    }
    if n == 0 {
        return Real::NAN;
    }
    (sum / n as Real).sqrt()
}

fn interpolate(curve: &[(Real, Real)], t: Real) -> Option<Real> {
    let k = curve.windows(2).position(|w| w[0].0 <= t && t <= w[1].0)?;
    let ((t0, z0), (t1, z1)) = (curve[k], curve[k + 1]);
    let s = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
    Some(z0 + s * (z1 - z0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_front_on_the_reference_has_no_error() {
        let curve: Vec<(Real, Real)> = MARTIN_MOYCE.iter().copied().filter(|p| p.1 <= 3.6).collect();
        let mut sorted = curve.clone();
        sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
        // Interpolating through the points themselves reproduces them where they are monotone.
        let e = rms_relative_error(&[(0.0, 1.0), (0.832, 1.217), (5.0, 1.217)], &[(0.832, 1.217)]);
        assert!(e < 1e-12);
        assert!(rms_relative_error(&[(0.0, 1.1), (10.0, 1.1)], &[(1.0, 1.0)]) - 0.1 < 1e-12);
    }
}
