//! `absorption_sqrt_t` case (VALIDATION.md "Diffusion front"): a porous column
//! (static, no gravity) whose top layer is held saturated, as if it touched a
//! reservoir. In the diffusion regime the absorbed mass grows as √t for any
//! diffusivity that depends on the saturation only (Boltzmann's similarity
//! x/√t), so the fitted power of absorbed mass against time must be 0.5.
//!
//! The fit takes the samples while the front (the deepest particle with
//! S > 1 %) is between 0.05 and 0.35 m below the face (5 and 35 spacings at
//! the default 1 cm): past the first layers, before the bottom. The column is
//! 3 particles square and 0.5 m long (3 × 50 × 3 at dx = 1 cm) with the
//! thesis' k_c, α, β and φ; K = 1e-9 m² (a coarse sand) so the front crosses
//! the column in seconds instead of hours.
//!
//! The prefactor is reported against the sharp-front (Lucas–Washburn, Green–Ampt
//! without gravity) Darcy solution: a saturated zone of depth L behind the
//! front, Darcy flux K/µ · k_c/L through it, so L² = 2 K k_c t/(φ µ) and the
//! absorbed mass per face area is ρ_f φ L = ρ_f √(2 φ K k_c t/µ). The thesis'
//! model is no Darcy discretisation (its transfer, Eq 6.7–6.8, multiplies a
//! pore velocity by a kernel Laplacian), so the ratio is a measurement, not a check.

use super::{CaseReport, Check};
use soak_core::behaviours::porous_lenaerts2009::pore_capacity_kg;
use soak_core::behaviours::porous_lenaerts2009::PorousFields;
use soak_core::{Real, Simulation};
use std::time::Instant;

/// The column at spacing `dx`: 3 particles square, 0.5 m long.
fn scene(dx: Real) -> String {
    let side = 3.0 * dx;
    format!(
        r#"
name = "absorption_sqrt_t"
[solver]
particle_spacing_m = {dx}
gravity_m_s2 = [0.0, 0.0, 0.0]
max_dt_s = 0.01
[materials.sponge]
kind = "rigid"
rest_density_kg_m3 = 300.0
[materials.sponge.porous_lenaerts2009]
porosity = {POROSITY}
permeability_m2 = {PERMEABILITY_M2:e}
capillary_pressure_pa = {CAPILLARY_PA:?}
capillary_exponent = 0.1
saturation_exponent = 7.0
fluid_viscosity_pa_s = {WATER_VISCOSITY_PA_S:e}
fluid_density_kg_m3 = {WATER_DENSITY:?}
[[bodies]]
material = "sponge"
motion = "static"
shape = {{ box = {{ min = [0.0, 0.0, 0.0], max = [{side}, {COLUMN_M}, {side}] }} }}
"#
    )
}

/// Length of the column (m) and its default spacing.
const COLUMN_M: Real = 0.5;
pub const DEFAULT_SPACING_M: Real = 0.01;
/// The thesis' parameters of the scene, for the Washburn reference.
const POROSITY: Real = 0.7;
const PERMEABILITY_M2: Real = 1e-9;
const CAPILLARY_PA: Real = 15000.0;
const WATER_VISCOSITY_PA_S: Real = 1e-3;
const WATER_DENSITY: Real = 1000.0;

/// ρ_f √(2 φ K k_c/µ): absorbed mass per face area per √s of a sharp Darcy front (kg m⁻² s^-½).
pub fn washburn_prefactor() -> Real {
    WATER_DENSITY * (2.0 * POROSITY * PERMEABILITY_M2 * CAPILLARY_PA / WATER_VISCOSITY_PA_S).sqrt()
}

/// Accepted |exponent − 0.5|.
pub const MAX_EXPONENT_ERROR: Real = 0.05;
const FIT_FROM_M: Real = 0.05;
const FIT_TO_M: Real = 0.35;
const MAX_SIMULATED_S: Real = 600.0;
/// A column into which no water has moved by then has no front to fit.
const NO_FRONT_BY_S: Real = 30.0;

/// Indices of the face layer and the pore capacity ρ_f φ V of each particle.
fn face_and_capacity(sim: &Simulation, top: Real, dx: Real) -> (Vec<bool>, Vec<Real>) {
    let p = &sim.particles;
    let face = p.x.iter().map(|x| x.y > top - dx).collect();
    let capacity = (0..p.len()).map(|i| pore_capacity_kg(p, &sim.materials, i)).collect();
    (face, capacity)
}

/// Least-squares slope of ln y against ln t.
fn power_fit(samples: &[(Real, Real)]) -> Real {
    let points: Vec<(Real, Real)> = samples.iter().map(|&(t, m)| (t.ln(), m.ln())).collect();
    let n = points.len() as Real;
    let (mx, my) = points.iter().fold((0.0, 0.0), |(a, b), &(x, y)| (a + x / n, b + y / n));
    let (sxy, sxx) = points.iter().fold((0.0, 0.0), |(a, b), &(x, y)| (a + (x - mx) * (y - my), b + (x - mx).powi(2)));
    sxy / sxx
}

/// Least-squares c of y = c √t.
fn sqrt_prefactor(samples: &[(Real, Real)]) -> Real {
    let (my, tt) = samples.iter().fold((0.0, 0.0), |(a, b), &(t, m)| (a + m * t.sqrt(), b + t));
    my / tt
}

pub fn run() -> Result<CaseReport, String> {
    run_at(DEFAULT_SPACING_M)
}

/// The case at spacing `dx`.
pub fn run_at(dx: Real) -> Result<CaseReport, String> {
    let scene = super::parse_scene(&scene(dx), "validation:absorption_sqrt_t").map_err(|e| e.to_string())?;
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    let top = sim.particles.x.iter().map(|x| x.y).fold(Real::MIN, Real::max) + 0.5 * dx;
    let start = Instant::now();
    let mut samples = Vec::new();
    let mut front_depth: Real = 0.0;
    while sim.time_s() < MAX_SIMULATED_S && front_depth < FIT_TO_M {
        // The face is the reservoir: it is refilled before every step.
        let (face, capacity) = face_and_capacity(&sim, top, dx);
        let p = &mut sim.particles;
        let porous = p.optional.block_mut::<PorousFields>().expect("porous column");
        for i in (0..face.len()).filter(|&i| face[i]) {
            porous.absorbed_mass_kg[i] = capacity[i];
        }
        sim.step().map_err(|e| e.to_string())?;
        let p = &sim.particles;
        let porous = p.optional.block::<PorousFields>().expect("porous column");
        let (face, capacity) = face_and_capacity(&sim, top, dx);
        let absorbed: Real = (0..p.len()).filter(|&i| !face[i]).map(|i| porous.absorbed_mass_kg[i]).sum();
        front_depth = (0..p.len())
            .filter(|&i| !face[i] && porous.absorbed_mass_kg[i] > 0.01 * capacity[i])
            .map(|i| top - p.x[i].y)
            .fold(0.0, Real::max);
        if front_depth >= FIT_FROM_M && absorbed > 0.0 {
            samples.push((sim.time_s(), absorbed));
        }
        if front_depth == 0.0 && sim.time_s() > NO_FRONT_BY_S {
            return Err(format!("no water moved into the column in {NO_FRONT_BY_S} s"));
        }
    }
    if samples.len() < 10 {
        return Err(format!(
            "the front reached {:.3} m in {:.1} s: too few samples ({}) to fit",
            front_depth,
            sim.time_s(),
            samples.len()
        ));
    }
    let exponent = power_fit(&samples);
    let area = (3.0 * dx).powi(2);
    let per_area: Vec<(Real, Real)> = samples.iter().map(|&(t, m)| (t, m / area)).collect();
    let prefactor = sqrt_prefactor(&per_area);
    let (t0, t1) = (samples[0].0, samples[samples.len() - 1].0);
    Ok(CaseReport::from_checks(
        "absorption_sqrt_t",
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!(
            "absorbed mass ∝ t^0.5 from a saturated face (diffusion regime); |exponent − 0.5| ≤ {MAX_EXPONENT_ERROR}"
        ),
        vec![
            Check::reported("exponent", exponent),
            Check::bounded("exponent_error", (exponent - 0.5).abs(), MAX_EXPONENT_ERROR),
            Check::reported("fit_from_s", t0),
            Check::reported("fit_to_s", t1),
            Check::reported("front_depth_m", front_depth),
            Check::reported("prefactor_kg_m2_s05", prefactor),
            Check::reported("washburn_prefactor_kg_m2_s05", washburn_prefactor()),
            Check::reported("prefactor_ratio", prefactor / washburn_prefactor()),
        ],
    )
    .simulated(sim.time_s()))
}
