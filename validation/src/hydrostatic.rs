//! `hydrostatic` cases: the built-in `hydrostatic` scene (a 1 m column, 40
//! layers) settles for `SETTLE_S`, then rests for `REST_S`. Against
//! p(y) = ρ0 g (H − y) (VALIDATION.md) they report the compression, the
//! pressure profile's relative L2 error, the drift of the free surface over
//! the rest period, the largest speed at the end and whether the kinetic
//! energy fell through the rest period.
//!
//! `hydrostatic` and `hydrostatic_41` run the scene's default solver (DFSPH)
//! 40 and 41 layers deep. They start from p = 0: a column that never moves
//! keeps p = 0 and scores a pressure L2 of 1, so the profile is the solver's
//! own. `hydrostatic_wcsph` runs the thesis' WCSPH from its compressed Tait
//! equilibrium, to its looser bounds.

use super::{CaseReport, Check};
use soak_core::particles::Phase;
use soak_core::{Real, Simulation};
use std::collections::BTreeMap;
use std::time::Instant;

pub const SETTLE_S: Real = 1.0;
pub const REST_S: Real = 2.0;

/// The bounds of one column case.
struct Bounds {
    mean_compression: Real,
    pressure_rel_l2: Real,
    surface_drift_rel: Real,
    /// Largest speed at the end (m/s); `None`: reported only.
    max_speed_m_s: Option<Real>,
    /// Whether the kinetic energy must fall through the rest period.
    energy_falls: bool,
    /// Largest mean |ρ − ρ0|/ρ0; `None`: reported only (raw summation is short at the free surface).
    mean_density_error: Option<Real>,
}

/// The issue-26 figures of an implicit solver at rest.
const AT_REST: Bounds = Bounds {
    mean_compression: 0.001,
    pressure_rel_l2: 0.03,
    surface_drift_rel: 0.001,
    max_speed_m_s: Some(1e-3),
    energy_falls: true,
    mean_density_error: None,
};

/// The default solver 40 layers deep.
pub fn run() -> Result<CaseReport, String> {
    run_with("hydrostatic", &[], 1.0, true, &AT_REST)
}

/// The default solver 41 layers deep (an odd layer count: alternating
/// pressure modes cannot pair up layer by layer).
pub fn run_41() -> Result<CaseReport, String> {
    run_with("hydrostatic_41", &[], 1.025, true, &AT_REST)
}

/// WCSPH's looser bounds: it is weakly compressible and never comes to rest.
const WCSPH: Bounds = Bounds {
    mean_compression: 0.005,
    pressure_rel_l2: 0.03,
    surface_drift_rel: 0.01,
    max_speed_m_s: None,
    energy_falls: false,
    mean_density_error: Some(0.005),
};

/// `hydrostatic_wcsph`: the thesis' WCSPH, started in its Tait equilibrium.
pub fn run_wcsph() -> Result<CaseReport, String> {
    run_wcsph_at(DEFAULT_SPACING_M)
}

/// The built-in scene's spacing: 40 layers in its 1 m column.
pub const DEFAULT_SPACING_M: Real = 0.025;

/// `hydrostatic` at spacing `dx` (for `soak bench --only accuracy`).
pub fn run_at(dx: Real) -> Result<CaseReport, String> {
    run_with("hydrostatic", &[super::spacing_override(dx)], 1.0, true, &AT_REST)
}

/// `hydrostatic_wcsph` at spacing `dx`.
pub fn run_wcsph_at(dx: Real) -> Result<CaseReport, String> {
    let overrides = ["solver.pressure=\"wcsph_becker2007\"".to_string(), super::spacing_override(dx)];
    run_with("hydrostatic_wcsph", &overrides, 1.0, false, &WCSPH)
}

fn run_with(
    name: &str,
    overrides: &[String],
    depth_m: Real,
    from_zero: bool,
    bounds: &Bounds,
) -> Result<CaseReport, String> {
    let text = soak_core::scene::builtin_text("hydrostatic").ok_or("built-in scene hydrostatic is missing")?;
    let text = text.replace("max = [0.25, 1.0, 0.25]", &format!("max = [0.25, {depth_m:?}, 0.25]"));
    let scene = super::parse_scene_with(&text, "hydrostatic", overrides).map_err(|e| e.to_string())?;
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    if from_zero {
        // The frozen-column control: the pressure the solver reports is its own.
        sim.particles.pressure.iter_mut().for_each(|p| *p = 0.0);
    }
    let start = Instant::now();
    advance(&mut sim, SETTLE_S)?;
    let (h_settled, energy_settled) = (sim.surface_height(), kinetic_energy(&sim));
    advance(&mut sim, SETTLE_S + REST_S)?;
    let (h_end, energy_end) = (sim.surface_height(), kinetic_energy(&sim));
    let errors = profile_errors(&sim, h_end);
    let speed = sim.diagnostics().max_speed_m_s;
    let optional = |name: &str, value: Real, bound: Option<Real>| match bound {
        Some(b) => Check::bounded(name, value, b),
        None => Check::reported(name, value),
    };
    let energy_ratio = energy_end / energy_settled.max(Real::MIN_POSITIVE);
    let mut checks = vec![
        Check::bounded("mean_compression", sim.diagnostics().mean_density_error, bounds.mean_compression),
        optional("mean_density_error", errors.mean_density, bounds.mean_density_error),
        Check::reported("max_density_error", errors.max_density),
        Check::bounded("pressure_rel_l2", errors.pressure_rel_l2, bounds.pressure_rel_l2),
        Check::reported("pressure_profile_rel_l2", errors.layer_profile_rel_l2),
        Check::bounded("surface_drift_rel", (h_end - h_settled).abs() / depth_m, bounds.surface_drift_rel),
        Check::reported("surface_height_m", h_end),
        optional("max_speed_m_s", speed, bounds.max_speed_m_s),
        optional("kinetic_energy_ratio", energy_ratio, bounds.energy_falls.then_some(1.0)),
    ];
    checks.extend(super::compression::checks(&sim));
    Ok(CaseReport::from_checks(
        name,
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!(
            "p = ρ0 g (H − y), H = {depth_m} m ({}{}); mean compression ≤ {}; pressure L2 ≤ {}; surface drift over {REST_S} s of rest after {SETTLE_S} s / H ≤ {}{}{}",
            sim.pipeline()[0],
            if from_zero { ", from p = 0" } else { "" },
            bounds.mean_compression,
            bounds.pressure_rel_l2,
            bounds.surface_drift_rel,
            bounds.max_speed_m_s.map_or(String::new(), |v| format!("; largest speed at the end ≤ {v} m/s")),
            if bounds.energy_falls { "; kinetic energy at the end ≤ after the settle" } else { "" },
        ),
        checks,
    )
    .simulated(sim.time_s()))
}

/// Σ ½ m |v|² of the fluid (J).
fn kinetic_energy(sim: &Simulation) -> Real {
    let p = &sim.particles;
    (0..p.len()).filter(|&i| p.phase[i] == Phase::Fluid).map(|i| 0.5 * p.mass[i] * p.v[i].norm_squared()).sum()
}

fn advance(sim: &mut Simulation, until_s: Real) -> Result<(), String> {
    while sim.time_s() < until_s {
        sim.step().map_err(|e| e.to_string())?;
    }
    Ok(())
}

pub struct ProfileErrors {
    pub mean_density: Real,
    pub max_density: Real,
    /// Per particle: √(Σ (p_i − p(y_i))² / Σ p(y_i)²).
    pub pressure_rel_l2: Real,
    /// The same for the profile averaged over horizontal layers one spacing thick
    /// (what a pressure probe would see: the particle scatter averages out).
    pub layer_profile_rel_l2: Real,
}

/// Density and pressure errors of the fluid against the hydrostatic profile below `surface_m`.
pub fn profile_errors(sim: &Simulation, surface_m: Real) -> ProfileErrors {
    let g = sim.settings.gravity_m_s2.norm();
    let p = &sim.particles;
    let (mut sum_d, mut max_d, mut err2, mut ref2, mut n) = (0.0, 0.0 as Real, 0.0, 0.0, 0usize);
    let dx = sim.settings.particle_spacing_m;
    // layer index → (Σ p, Σ expected, count)
    let mut layers: BTreeMap<i64, (Real, Real, usize)> = BTreeMap::new();
    for i in 0..p.len() {
        if p.phase[i] != Phase::Fluid {
            continue;
        }
        let rho0 = sim.materials[p.material[i] as usize].rest_density_kg_m3;
        let d = (p.density[i] - rho0).abs() / rho0;
        sum_d += d;
        max_d = max_d.max(d);
        let expected = rho0 * g * (surface_m - p.x[i].y).max(0.0);
        err2 += (p.pressure[i] - expected).powi(2);
        ref2 += expected * expected;
        n += 1;
        let layer = layers.entry((p.x[i].y / dx).floor() as i64).or_insert((0.0, 0.0, 0));
        layer.0 += p.pressure[i];
        layer.1 += expected;
        layer.2 += 1;
    }
    let (layer_err2, layer_ref2) = layers.values().fold((0.0, 0.0), |(e, r), &(sp, se, k)| {
        let (mp, me) = (sp / k as Real, se / k as Real);
        (e + (mp - me).powi(2) * k as Real, r + me * me * k as Real)
    });
    ProfileErrors {
        mean_density: sum_d / n.max(1) as Real,
        max_density: max_d,
        pressure_rel_l2: (err2 / ref2.max(Real::MIN_POSITIVE)).sqrt(),
        layer_profile_rel_l2: (layer_err2 / layer_ref2.max(Real::MIN_POSITIVE)).sqrt(),
    }
}
