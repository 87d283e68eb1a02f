//! `hydrostatic` case: the built-in `hydrostatic` scene (a 1 m column) settles
//! for `SETTLE_S`, then rests for `REST_S`. Against p(y) = ρ0 g (H − y)
//! (VALIDATION.md) it reports the compression, the pressure profile's relative
//! L2 error and the drift of the free surface over the rest period.

use super::{CaseReport, Check};
use crate::particles::Phase;
use crate::{Real, Simulation};
use std::collections::BTreeMap;
use std::time::Instant;

pub const SETTLE_S: Real = 1.0;
pub const REST_S: Real = 2.0;

/// The thesis' WCSPH (the scene's solver).
pub fn run() -> Result<CaseReport, String> {
    run_with("hydrostatic", &[], 0.005, 0.01, Some(0.005))
}

/// `hydrostatic_dfsph`: the same column with DFSPH, to its tighter bounds
/// (mean compression ≤ 0.1 %, surface drift ≤ 0.1 % of H). Its raw summation
/// density is short at the free surface, so |ρ − ρ0| is only reported.
pub fn run_dfsph() -> Result<CaseReport, String> {
    run_with("hydrostatic_dfsph", &["solver.pressure=\"dfsph_bender2017\"".to_string()], 0.001, 0.001, None)
}

fn run_with(
    name: &str,
    overrides: &[String],
    max_compression: Real,
    max_drift: Real,
    max_density_error: Option<Real>,
) -> Result<CaseReport, String> {
    let text = crate::scene::builtin_text("hydrostatic").ok_or("built-in scene hydrostatic is missing")?;
    let scene = crate::Scene::parse_with_overrides(text, "hydrostatic", overrides).map_err(|e| e.to_string())?;
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    let start = Instant::now();
    advance(&mut sim, SETTLE_S)?;
    let h_settled = surface_height(&sim);
    advance(&mut sim, SETTLE_S + REST_S)?;
    let h_end = surface_height(&sim);
    let errors = profile_errors(&sim, h_end);
    let depth = 1.0;
    Ok(CaseReport::from_checks(
        name,
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!(
            "p = ρ0 g (H − y) ({}); mean compression max(0, ρ/ρ0 − 1) ≤ {max_compression}; surface drift over 2 s of rest / H ≤ {max_drift}",
            sim.pipeline()[0]
        ),
        vec![
            Check::bounded("mean_compression", sim.diagnostics().mean_density_error, max_compression),
            match max_density_error {
                Some(bound) => Check::bounded("mean_density_error", errors.mean_density, bound),
                None => Check::reported("mean_density_error", errors.mean_density),
            },
            Check::reported("max_density_error", errors.max_density),
            Check::bounded("pressure_rel_l2", errors.pressure_rel_l2, 0.03),
            Check::reported("pressure_profile_rel_l2", errors.layer_profile_rel_l2),
            Check::bounded("surface_drift_rel", (h_end - h_settled).abs() / depth, max_drift),
            Check::reported("surface_height_m", h_end),
            Check::reported("max_speed_m_s", sim.diagnostics().max_speed_m_s),
        ],
    ))
}

fn advance(sim: &mut Simulation, until_s: Real) -> Result<(), String> {
    while sim.time_s() < until_s {
        sim.step().map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Free-surface height: the top particle of each lattice column, averaged,
/// plus half a spacing (the particle's own extent).
pub fn surface_height(sim: &Simulation) -> Real {
    surface_height_where(sim, |_| true)
}

/// [`surface_height`] over the columns whose fluid particles pass `keep`.
pub fn surface_height_where(sim: &Simulation, keep: impl Fn(&crate::Vec3) -> bool) -> Real {
    let dx = sim.settings.particle_spacing_m;
    let mut top: BTreeMap<(i64, i64), Real> = BTreeMap::new();
    for (x, phase) in sim.particles.x.iter().zip(&sim.particles.phase) {
        if *phase != Phase::Fluid || !keep(x) {
            continue;
        }
        let key = ((x.x / dx).floor() as i64, (x.z / dx).floor() as i64);
        let y = top.entry(key).or_insert(Real::MIN);
        *y = y.max(x.y);
    }
    top.values().sum::<Real>() / top.len().max(1) as Real + 0.5 * dx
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
