//! `rayleigh_taylor` case (issue 14, thesis Fig 7.5's instability; VALIDATION.md):
//! heavy fluid (2000 kg/m³) over light (1000 kg/m³), Atwood number A = 1/3,
//! in a quasi-2D box L = 0.1 m wide between free-slip walls, so the single
//! mode v_y ∝ cos(kx), k = π/L (wavelength 2L), fits it with its nodes of
//! horizontal velocity on the walls. Each layer is 0.2 m deep (kH = 6.3: deep
//! water). WCSPH, the thesis' solver.
//!
//! The layers first settle for [`SETTLE_S`] with their velocities damped at
//! the rate 1/[`DAMPING_S`] (the lattice starts at rest density and would
//! ring: undamped, the acoustic waves projected 50 times the mode's
//! amplitude onto it; damped, the instability cannot grow either). Then the
//! interface is flat and the mode starts as a small velocity field, the linear eigenmode's potential flow
//! v = v0 (−sin kx, cos kx) e^(k(y − y0)) below and v0 (sin kx, cos kx)
//! e^(−k(y − y0)) above. The case projects every particle's vertical
//! displacement since then onto the mode every step, a(t) = Σ m Δy cos(kx0)
//! e^(−k|y0 − y_i|) / Σ m cos²(kx0) e^(−2k|y0 − y_i|) (x0 the particle's
//! start, found by its id: the simulation reorders its particles whenever it
//! rebuilds the neighbour lists, and positions matched by index had mixed
//! neighbours' displacements of a millimetre or so into every figure before
//! 2026-12-17).
//!
//! Two runs from the same settled state, seeded with +v0 and −v0, give the
//! response to the seed as (a₊ − a₋)/2: the layers' own settling after the
//! damping stops (a coherent drift of about 1 mm in 0.05 s with equal
//! densities) is the same in both and cancels, as do the even orders of the
//! response. That response is fitted to c sinh(σt) (the growing and decaying
//! modes from zero displacement, c = v0/σ) while |a| < 0.1/k.
//!
//! What it measures today (WCSPH, fails): the settled layers respond to a
//! seed as an elastic solid first. Seeded at 0.01 m/s, the response stops at
//! 2.2e-4 m, v0/ω with ω ≈ 45 s⁻¹: a shear wave of 1.4 m/s at this k, a shear
//! modulus of about 3 kPa, close to the pressure at the interface (4 kPa).
//! Sum-form pressure forces on a particle lattice under pressure have that
//! stiffness. Seeded at v0, the response at 0.1 s is 0.18 of the eigenmode's
//! (`early_response_rel`; about 1 for a fluid). The standard interface (each
//! fluid summing the other's masses) then mixes at the particle scale and the
//! fit is noise.
//!
//! Tried (bench/results/rayleigh-taylor-2026-12-17 has every run and a patch
//! to repeat them): the elastic answer weakens with a wider kernel (about
//! 6 s⁻¹ at h = 3 dx, 8 layers deep); Hu & Adams's (2006) interface (the other
//! fluid counted by rest volume) lets the layers settle truly at rest, but at
//! h = 1.55 dx it froze the mode and `layered_densities`. Together, at h = 3 dx
//! and 4 layers deep, a 0.01 m/s seed fits σ = 9.36 s⁻¹, while 0.005 and 0.002
//! m/s fit 0 and 3.8 s⁻¹ and deeper slabs 3–4 s⁻¹. Walls sampled at dx pin the
//! fluid sliding along them at half a spacing; sampled at dx/2 the late growth
//! is 8.0–8.4 s⁻¹, but the early response lags whatever the seed (σ fitted 8.0,
//! 6.4, 3.3 s⁻¹ for v0 = 0.002, 0.005, 0.01 m/s), and a longer settle stiffens
//! it. DFSPH and Fickian particle shifting (Lind et al. 2012) did not free it.
//! The limit: the linear window (0.64 dx) lies below the lattice's pinning.
//!
//! Reference: σ = √(A g k + ν² k⁴) − ν k² (Chandrasekhar 1961) with ν the
//! kinematic viscosity of Monaghan's artificial viscosity, α h c_s / 10 in 3D
//! (Monaghan 2005). Bounds: |σ − σ_ref|/σ_ref ≤ 0.2 (`growth_rate_rel_error`),
//! the fitted seed c σ within 30 % of the imposed v0 (`fitted_v0_rel_error`)
//! and the response at 0.1 s at least 0.7 of the eigenmode's
//! (`early_response_rel`): a noise fit near σ_ref cannot pass. A frozen or
//! equal-density flow (σ ≈ 0) or one that blows up fails.

use super::{CaseReport, Check};
use soak_core::scene::Scene;

/// Largest |c σ / V0 − 1| of the fit's seed against the imposed one.
const MAX_SEED_ERROR: Real = 0.3;
/// Least response at EARLY_S against the linear eigenmode's (about 1 for a fluid).
const MIN_EARLY_RESPONSE: Real = 0.7;
use soak_core::{Real, Simulation, Vec3};
use std::time::Instant;

pub const MAX_REL_ERROR: Real = 0.2;
const WIDTH_M: Real = 0.1;
const INTERFACE_M: Real = 0.2;
const HEAVY: Real = 2000.0;
const LIGHT: Real = 1000.0;
const ALPHA: Real = 0.02;
const SPEED_OF_SOUND: Real = 20.0;
/// Initial velocity amplitude of the mode (m/s): the displacement c = v0/σ
/// starts 16 times below 0.1/k, so the fit spans σt ≈ 3.
const V0: Real = 0.002;
const SETTLE_S: Real = 0.3;
const DAMPING_S: Real = 0.01;
/// The fit starts this long after the mode is imposed, once the pressure has adjusted to it.
const FIT_FROM_S: Real = 0.03;
const END_S: Real = 0.6;
/// When the response is compared with the eigenmode's (`early_response_rel`).
const EARLY_S: Real = 0.1;

fn scene_text(spacing: Real) -> String {
    format!(
        r#"
name = "rayleigh_taylor"
[solver]
particle_spacing_m = {spacing}
pressure = "wcsph_becker2007"

[materials.light]
kind = "fluid"
rest_density_kg_m3 = {LIGHT}
speed_of_sound_m_s = {SPEED_OF_SOUND}
viscosity_monaghan1992 = {{ alpha = {ALPHA} }}

[materials.heavy]
kind = "fluid"
rest_density_kg_m3 = {HEAVY}
speed_of_sound_m_s = {SPEED_OF_SOUND}
viscosity_monaghan1992 = {{ alpha = {ALPHA} }}

[[walls]]
container = {{ min = [0.0, 0.0, 0.0], max = [{WIDTH_M}, 0.5, {depth}], open_top = true }}

[[bodies]]
material = "light"
shape = {{ box = {{ min = [0.0, 0.0, 0.0], max = [{WIDTH_M}, {INTERFACE_M}, {depth}] }} }}

[[bodies]]
material = "heavy"
shape = {{ box = {{ min = [0.0, {INTERFACE_M}, 0.0], max = [{WIDTH_M}, 0.4, {depth}] }} }}
"#,
        depth = 4.0 * spacing
    )
}

/// The linear eigenmode's velocity field at amplitude `v0`.
fn impose_mode(sim: &mut Simulation, k: Real, v0: Real) {
    let p = &mut sim.particles;
    for (x, v) in p.x.iter().zip(p.v.iter_mut()) {
        let (s, c) = (k * x.x).sin_cos();
        let below = x.y < INTERFACE_M;
        let decay = (-k * (x.y - INTERFACE_M).abs()).exp();
        v.x = if below { -v0 * s * decay } else { v0 * s * decay };
        v.y = v0 * c * decay;
        v.z = 0.0;
    }
}

/// The projection on the mode of the vertical displacement since `start`
/// (the start positions indexed by particle id; none is added or removed).
fn mode_amplitude(sim: &Simulation, k: Real, start: &[Vec3]) -> Real {
    let p = &sim.particles;
    let (mut displacement, mut den) = (0.0, 0.0);
    for ((id, x), m) in p.id.iter().zip(&p.x).zip(&p.mass) {
        let x0 = start[*id as usize];
        let shape = (k * x0.x).cos() * (-k * (x0.y - INTERFACE_M).abs()).exp();
        displacement += m * (x.y - x0.y) * shape;
        den += m * shape * shape;
    }
    displacement / den
}

/// The layers settled at rest (velocities damped at the rate 1/[`DAMPING_S`]).
fn settled(scene: &Scene) -> Result<Simulation, String> {
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    while sim.time_s() < SETTLE_S {
        let before = sim.time_s();
        sim.step().map_err(|e| e.to_string())?;
        let keep = (-(sim.time_s() - before) / DAMPING_S).exp();
        sim.particles.v.iter_mut().for_each(|v| *v *= keep);
    }
    Ok(sim)
}

/// a(t) after seeding `sim` with the mode at `v0`, until [`END_S`] or until
/// |a| reaches twice 0.1/k; the simulation is returned for its counts.
fn response(mut sim: Simulation, k: Real, v0: Real) -> Result<(Vec<(Real, Real)>, Simulation), String> {
    let t0 = sim.time_s();
    impose_mode(&mut sim, k, v0);
    let start = sim.particles.positions_by_id();
    let (mut samples, mut a): (Vec<(Real, Real)>, Real) = (vec![(0.0, 0.0)], 0.0);
    while sim.time_s() - t0 < END_S && a.abs() < 0.2 / k {
        sim.step().map_err(|e| e.to_string())?;
        a = mode_amplitude(&sim, k, &start);
        samples.push((sim.time_s() - t0, a));
    }
    Ok((samples, sim))
}

/// Linear interpolation of `samples` (sorted by time) at `t`; None outside them.
fn interpolate(samples: &[(Real, Real)], t: Real) -> Option<Real> {
    let i = samples.partition_point(|s| s.0 < t);
    let (t1, a1) = *samples.get(i)?;
    if t1 == t {
        return Some(a1);
    }
    let (t0, a0) = samples[i.checked_sub(1)?];
    Some(a0 + (a1 - a0) * (t - t0) / (t1 - t0))
}

/// σ and c of c · shape(σt) fitted to (t, value) by least squares: c in
/// closed form for each σ on a grid over (0, 100] s⁻¹, then the grid refined
/// around the best σ.
fn fit_growth(samples: &[(Real, Real)], shape: fn(Real) -> Real) -> (Real, Real) {
    let residual = |sigma: Real| {
        let (vs, ss) = samples.iter().fold((0.0, 0.0), |(vs, ss), &(t, v)| {
            let f = shape(sigma * t);
            (vs + v * f, ss + f * f)
        });
        let c = vs / ss;
        (samples.iter().map(|&(t, v)| (v - c * shape(sigma * t)).powi(2)).sum::<Real>(), c)
    };
    let (mut best, mut step) = (0.0, 5.0);
    for _ in 0..6 {
        let centre = best;
        best = (-20..=20)
            .map(|k| (centre + k as Real * step).max(1e-3))
            .min_by(|&a, &b| residual(a).0.total_cmp(&residual(b).0))
            .unwrap_or(centre);
        step /= 10.0;
    }
    (best, residual(best).1)
}

pub fn run() -> Result<CaseReport, String> {
    run_at(0.005)
}

pub fn run_at(spacing: Real) -> Result<CaseReport, String> {
    let scene = super::parse_scene(&scene_text(spacing), "rayleigh_taylor").map_err(|e| e.to_string())?;
    let k = std::f64::consts::PI as Real / WIDTH_M;
    let g = -scene.solver.base.gravity_m_s2.0[1];
    let atwood = (HEAVY - LIGHT) / (HEAVY + LIGHT);
    let h = scene.smoothing_length_m();
    let nu = ALPHA * h * SPEED_OF_SOUND / 10.0;
    let reference = (atwood * g * k + nu * nu * k.powi(4)).sqrt() - nu * k * k;
    let start = Instant::now();
    // A Simulation is not Clone (its methods are trait objects); the settle is
    // deterministic, so each run settles its own copy of the same state.
    let (up, sim) = response(settled(&scene)?, k, V0)?;
    let (down, down_sim) = response(settled(&scene)?, k, -V0)?;
    let curve: Vec<(Real, Real)> =
        up.iter().filter_map(|&(t, a)| interpolate(&down, t).map(|b| (t, 0.5 * (a - b)))).collect();
    let window_end = curve.iter().find(|s| s.1.abs() >= 0.1 / k).or(curve.last()).map_or(0.0, |s| s.0);
    let samples: Vec<(Real, Real)> =
        curve.iter().copied().filter(|&(t, _)| (FIT_FROM_S..=window_end).contains(&t)).collect();
    let displacement = samples.last().map_or(0.0, |s| s.1);
    // The response at EARLY_S against the eigenmode's, V0/σ sinh(σt): about 1 for
    // a fluid, far below for layers that answer the seed elastically.
    let ideal = V0 / reference * (reference * EARLY_S).sinh();
    let early = interpolate(&curve, EARLY_S).map_or(Real::NAN, |a| a / ideal);
    let (sigma, amplitude) = fit_growth(&samples, Real::sinh);
    let error = (sigma - reference).abs() / reference;
    Ok(CaseReport::from_checks(
        "rayleigh_taylor",
        sim.particles.len(),
        sim.step_count() + down_sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!(
            "A = 1/3, k = π/{WIDTH_M} m⁻¹: σ = √(Agk + ν²k⁴) − νk² = {reference:.3} s⁻¹ (ν = αhc/10 = {nu:.2e} m²/s; inviscid {:.3}); settled {SETTLE_S} s, then the response to ±v0 seeds, (a₊ − a₋)/2, fitted to c sinh(σt) from {FIT_FROM_S} s until it reaches 0.1/k; |σ − σ_ref|/σ_ref ≤ {MAX_REL_ERROR}",
            (atwood * g * k).sqrt()
        ),
        vec![
            Check::bounded("growth_rate_rel_error", error, MAX_REL_ERROR),
            Check::reported("growth_rate_s", sigma),
            Check::reported("reference_growth_rate_s", reference),
            // The fit's seed c σ must be the imposed V0, and the response at EARLY_S
            // the eigenmode's: a noise fit that lands near σ_ref with the wrong
            // amplitude, or a mode that answered elastically first, fails.
            Check::reported("fitted_v0_m_s", amplitude * sigma),
            Check::bounded("fitted_v0_rel_error", (amplitude * sigma / V0 - 1.0).abs(), MAX_SEED_ERROR),
            Check::reported("fit_window_end_s", window_end),
            Check::reported("final_displacement_m", displacement),
            Check::at_least("early_response_rel", early, MIN_EARLY_RESPONSE),
        ],
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fit_recovers_a_known_growth_rate() {
        let samples: Vec<(Real, Real)> =
            (0..100).map(|k| (0.003 * k as Real, 0.002 * (7.3 * 0.003 * k as Real).sinh())).collect();
        let (sigma, v0) = fit_growth(&samples, Real::sinh);
        assert!((sigma - 7.3).abs() < 1e-4 && (v0 - 0.002).abs() < 1e-9, "σ {sigma}, V0 {v0}");
    }

    #[test]
    fn the_amplitude_follows_particles_by_id_through_a_reordering() {
        let scene = Scene::parse(&scene_text(0.02), "rayleigh_taylor").unwrap();
        let mut sim = scene.instantiate().unwrap();
        let k = std::f64::consts::PI as Real / WIDTH_M;
        let start = sim.particles.positions_by_id();
        let n = sim.particles.len() as u32;
        let reversed: Vec<u32> = (0..n).rev().collect();
        sim.particles.permute(&reversed, &mut Default::default());
        let amplitude = 1e-3;
        for x in sim.particles.x.iter_mut() {
            x.y += amplitude * (k * x.x).cos() * (-k * (x.y - INTERFACE_M).abs()).exp();
        }
        let a = mode_amplitude(&sim, k, &start);
        assert!((a - amplitude).abs() < 1e-12, "a {a}");
    }

    #[test]
    fn two_settles_of_the_scene_end_in_the_same_state() {
        let scene = Scene::parse(&scene_text(0.02), "rayleigh_taylor").unwrap();
        let (a, b) = (settled(&scene).unwrap(), settled(&scene).unwrap());
        assert_eq!(a.step_count(), b.step_count());
        assert!(a.particles.positions_by_id() == b.particles.positions_by_id(), "the settles differ");
    }

    #[test]
    fn interpolation_is_linear_inside_the_samples_and_none_outside() {
        let samples = [(0.0, 1.0), (1.0, 3.0), (3.0, -1.0)];
        assert_eq!(interpolate(&samples, 0.5), Some(2.0));
        assert_eq!(interpolate(&samples, 2.0), Some(1.0));
        assert_eq!(interpolate(&samples, 0.0), Some(1.0));
        assert_eq!(interpolate(&samples, 3.0), Some(-1.0));
        assert_eq!(interpolate(&samples, -0.1), None);
        assert_eq!(interpolate(&samples, 3.1), None);
    }
}
