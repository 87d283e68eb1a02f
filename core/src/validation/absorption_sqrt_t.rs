//! `absorption_sqrt_t` case (VALIDATION.md "Diffusion front"): a porous column
//! (static, no gravity) whose top layer is held saturated, as if it touched a
//! reservoir. In the diffusion regime the absorbed mass grows as √t for any
//! diffusivity that depends on the saturation only (Boltzmann's similarity
//! x/√t), so the fitted power of absorbed mass against time must be 0.5.
//!
//! The fit takes the samples while the front (the deepest particle with
//! S > 1 %) is between 5 and 35 spacings below the face: past the first
//! layers, before the bottom. The column is 3 × 50 × 3 particles at dx = 1 cm
//! with the thesis' k_c, α, β and φ; K = 1e-9 m² (a coarse sand) so the front
//! crosses the column in seconds instead of hours.

use super::{CaseReport, Check};
use crate::behaviours::porous_lenaerts2009::pore_capacity_kg;
use crate::{Real, Simulation};
use std::time::Instant;

const SCENE: &str = r#"
name = "absorption_sqrt_t"
[solver]
particle_spacing_m = 0.01
gravity_m_s2 = [0.0, 0.0, 0.0]
max_dt_s = 0.01
[materials.sponge]
kind = "rigid"
rest_density_kg_m3 = 300.0
[materials.sponge.porous_lenaerts2009]
porosity = 0.7
permeability_m2 = 1e-9
capillary_pressure_pa = 15000.0
capillary_exponent = 0.1
saturation_exponent = 7.0
[[bodies]]
material = "sponge"
motion = "static"
shape = { box = { min = [0.0, 0.0, 0.0], max = [0.03, 0.5, 0.03] } }
"#;

/// Accepted |exponent − 0.5|.
pub const MAX_EXPONENT_ERROR: Real = 0.05;
const FIT_FROM_SPACINGS: Real = 5.0;
const FIT_TO_SPACINGS: Real = 35.0;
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

pub fn run() -> Result<CaseReport, String> {
    let scene = super::parse_scene(SCENE, "validation:absorption_sqrt_t").map_err(|e| e.to_string())?;
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    let dx = sim.settings.particle_spacing_m;
    let top = sim.particles.x.iter().map(|x| x.y).fold(Real::MIN, Real::max) + 0.5 * dx;
    let start = Instant::now();
    let mut samples = Vec::new();
    let mut front_depth: Real = 0.0;
    while sim.time_s() < MAX_SIMULATED_S && front_depth < FIT_TO_SPACINGS * dx {
        // The face is the reservoir: it is refilled before every step.
        let (face, capacity) = face_and_capacity(&sim, top, dx);
        let p = &mut sim.particles;
        let porous = p.optional.porous.as_mut().expect("porous column");
        for i in (0..face.len()).filter(|&i| face[i]) {
            porous.absorbed_mass_kg[i] = capacity[i];
        }
        sim.step().map_err(|e| e.to_string())?;
        let p = &sim.particles;
        let porous = p.optional.porous.as_ref().expect("porous column");
        let (face, capacity) = face_and_capacity(&sim, top, dx);
        let absorbed: Real = (0..p.len()).filter(|&i| !face[i]).map(|i| porous.absorbed_mass_kg[i]).sum();
        front_depth = (0..p.len())
            .filter(|&i| !face[i] && porous.absorbed_mass_kg[i] > 0.01 * capacity[i])
            .map(|i| top - p.x[i].y)
            .fold(0.0, Real::max);
        if front_depth >= FIT_FROM_SPACINGS * dx && absorbed > 0.0 {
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
        ],
    ))
}
