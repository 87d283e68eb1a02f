//! `dam_break` case: the canonical dam break (VALIDATION.md), surge front
//! against Martin & Moyce (1952, n² = 2) and Koshizuka & Oka (1996).
//!
//! Front z: the edge of the crowd of fluid within two particle layers of the
//! floor (the farthest such particle with at least [`FRONT_CROWD`] others
//! within 2 dx behind it, as `granular_collapse` takes its deposit's: one
//! sprayed particle does not move it), plus half a spacing (the particle's
//! extent). Until issue 40 it was the farthest single particle. Z = z/a, T = t √(2g/a), a = 0.5 m.
//! Error: RMS of (Z_sim − Z_exp)/Z_exp over the reference points with Z ≤ 3.6
//! (the far wall is at Z = 4), Z_sim interpolated linearly in T.

use super::{CaseReport, Check};
use soak_core::particles::Phase;
use soak_core::scene::{builtin_text, Scene, SceneError};
use soak_core::{Real, Simulation};
use std::time::Instant;

/// Fluid particles within 2 dx behind the front particle, at least.
pub const FRONT_CROWD: usize = 5;

/// Column width a (m).
pub const COLUMN_WIDTH_M: Real = 0.5;
/// Largest accepted RMS error against Martin & Moyce: what a good solver
/// reaches. A column that never moves scores 0.453; a front whose run-out
/// Z − 1 is the experiment's scaled by s scores 0.372 at s = 0.18 or 1.82,
/// 0.227 at 0.5 or 1.5 (fail) and 0.136 at 0.7 or 1.3 (pass): the bound
/// accepts run-outs within about ±45 % of the experiment's (unit tests below).
pub const FRONT_RMS_BOUND: Real = 0.20;
/// Largest accepted RMS error against Koshizuka & Oka: a frozen column scores
/// 0.436, run-outs scaled by 0.5 or 1.5 score 0.218, by 0.7 or 1.3 0.131.
pub const FRONT_RMS_BOUND_KO: Real = 0.15;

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
    /// Fluid pairs summed over the steps (each step's `neighbour_pairs`).
    pub pair_steps: u64,
    /// Wall time per stage over the run (s), in [`soak_core::pipeline::Stage::ALL`] order.
    pub stage_seconds: [f64; soak_core::pipeline::Stage::COUNT],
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
        self.wall_s / soak_core::real_to_f64(self.simulated_s)
    }

    /// Whether the run kept its water and its front within [`FRONT_RMS_BOUND`].
    pub fn passed(&self) -> bool {
        let within = |rms: Real, bound: Real| rms.is_finite() && rms <= bound;
        self.escaped == 0
            && within(self.rms_martin_moyce, FRONT_RMS_BOUND)
            && within(self.rms_koshizuka_oka, FRONT_RMS_BOUND_KO)
    }
}

/// The built-in dam break at spacing `spacing_m` (its default is 0.025 m).
pub fn scene(spacing_m: Real, extra: &[String]) -> Result<Scene, SceneError> {
    let text = builtin_text("dam_break").unwrap_or_default();
    let mut overrides = vec![super::spacing_override(spacing_m)];
    overrides.extend_from_slice(extra);
    super::parse_scene_with(text, "builtin:dam_break", &overrides)
}

/// Runs a dam break until `until_s` and measures its front.
pub fn run(mut sim: Simulation, until_s: Real) -> Result<DamBreakRun, String> {
    let dx = sim.settings.particle_spacing_m;
    let g = sim.settings.gravity_m_s2.norm();
    let time_scale = (2.0 * g / COLUMN_WIDTH_M).sqrt();
    let mut front = vec![(0.0, front_z(&sim) / COLUMN_WIDTH_M)];
    let start = Instant::now();
    let (mut density_iterations, mut divergence_iterations, mut pair_steps) = (0u64, 0u64, 0u64);
    let mut stage_seconds = [0.0; soak_core::pipeline::Stage::COUNT];
    let mut compression = super::compression::Worst::default();
    while sim.time_s() < until_s {
        sim.step().map_err(|e| e.to_string())?;
        compression.sample(&sim);
        pair_steps += sim.diagnostics().neighbour_pairs as u64;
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
        pair_steps,
        stage_seconds,
        compression,
    })
}

/// The default case of `soak validate`.
pub fn run_case() -> Result<CaseReport, String> {
    let text = builtin_text("dam_break").ok_or("built-in scene dam_break is missing")?;
    let scene = super::parse_scene(text, "dam_break").map_err(|e| e.to_string())?;
    let r = run(scene.instantiate().map_err(|e| e.to_string())?, END_TIME_S)?;
    Ok(CaseReport::from_checks(
        "dam_break",
        r.particles,
        r.steps,
        r.wall_s,
        format!(
            "Martin & Moyce 1952 / Koshizuka & Oka 1996 surge front ({}); pass: MM RMS ≤ {FRONT_RMS_BOUND}, \
             KO RMS ≤ {FRONT_RMS_BOUND_KO}",
            r.solver
        ),
        [
            Check::bounded("front_rms_rel_error_mm", r.rms_martin_moyce, FRONT_RMS_BOUND),
            Check::bounded("front_rms_rel_error_ko", r.rms_koshizuka_oka, FRONT_RMS_BOUND_KO),
            Check::reported("front_mean_signed_error_mm", mean_signed_error(&r.front, MARTIN_MOYCE)),
            Check::reported("front_mean_signed_error_ko", mean_signed_error(&r.front, KOSHIZUKA_OKA)),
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
    let near_floor = p.x.iter().zip(&p.phase).filter(|(x, phase)| **phase == Phase::Fluid && x.y < 2.0 * dx);
    super::fronts::crowd_edge(near_floor.map(|(x, _)| x.x), FRONT_CROWD, 2.0 * dx) + 0.5 * dx
}

/// Mean of (Z_sim − Z_ref)/Z_ref over the points [`rms_relative_error`]
/// scores: positive where the front runs ahead of the reference.
pub fn mean_signed_error(front: &[(Real, Real)], reference: &[(Real, Real)]) -> Real {
    mean_over_reference(front, reference, |e| e)
}

/// RMS of (Z_sim − Z_ref)/Z_ref over the reference points with Z ≤ 3.6 that the run covers.
pub fn rms_relative_error(front: &[(Real, Real)], reference: &[(Real, Real)]) -> Real {
    mean_over_reference(front, reference, |e| e * e).sqrt()
}

/// The mean of `f` of each relative error (Z_sim − Z_ref)/Z_ref over the
/// reference points with Z ≤ 3.6. Every one must be covered: a run that
/// stops early (or a front that never leaves T = 0) is not scored on the
/// points it missed, it scores NaN.
fn mean_over_reference(front: &[(Real, Real)], reference: &[(Real, Real)], f: impl Fn(Real) -> Real) -> Real {
    let mut sum = 0.0;
    let mut n = 0usize;
    for &(t, z) in reference.iter().filter(|(_, z)| *z <= 3.6) {
        let Some(sim_z) = interpolate(front, t) else { return Real::NAN };
        sum += f((sim_z - z) / z);
        n += 1;
    }
    if n == 0 {
        return Real::NAN;
    }
    sum / n as Real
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
    fn a_front_on_the_reference_has_no_error_and_an_offset_one_has_its_offset() {
        let on = rms_relative_error(&[(0.0, 1.0), (0.832, 1.217), (5.0, 1.217)], &[(0.832, 1.217)]);
        assert!(on.abs() < 1e-12, "{on}");
        let offset = rms_relative_error(&[(0.0, 1.1), (10.0, 1.1)], &[(1.0, 1.0)]);
        assert!((offset - 0.1).abs() < 1e-12, "{offset}");
        // A point the run does not reach is not left out: the run is not scored.
        assert!(rms_relative_error(&[(0.0, 1.0), (0.5, 1.1)], &[(0.3, 1.05), (1.0, 1.3)]).is_nan());
    }

    /// The reference itself, its run-out Z − 1 scaled by `s`, as a front curve.
    fn scaled_run_out(reference: &[(Real, Real)], s: Real) -> Vec<(Real, Real)> {
        let mut curve: Vec<(Real, Real)> = reference.iter().map(|&(t, z)| (t, 1.0 + s * (z - 1.0))).collect();
        curve.sort_by(|a, b| a.0.total_cmp(&b.0));
        curve.insert(0, (0.0, 1.0));
        curve.push((10.0, curve.last().unwrap().1));
        curve
    }

    #[test]
    fn the_bounds_fail_a_frozen_column_and_run_outs_off_by_half() {
        for (reference, bound) in [(MARTIN_MOYCE, FRONT_RMS_BOUND), (KOSHIZUKA_OKA, FRONT_RMS_BOUND_KO)] {
            let frozen = rms_relative_error(&[(0.0, 1.0), (10.0, 1.0)], reference);
            assert!(frozen > 0.4, "{frozen}");
            for s in [0.5, 1.5] {
                let e = rms_relative_error(&scaled_run_out(reference, s), reference);
                assert!(e > bound, "run-out × {s}: {e}");
            }
            for s in [0.7, 1.3] {
                let e = rms_relative_error(&scaled_run_out(reference, s), reference);
                assert!(e < bound, "run-out × {s}: {e}");
            }
        }
    }
}
