//! `plate` case (VALIDATION.md "Oscillating plate", Gray, Monaghan & Swift 2001):
//! a cantilever plate of length L = 0.2 m and thickness H = 0.02 m, clamped at
//! one end (pinned particles over 0.04 m), starts with the first bending mode's
//! velocity v_y = V_f c_s f(x)/f(L) and swings freely without gravity. Its
//! period is compared with 2π/ω, ω² = E H² k⁴ / (12 ρ (1 − ν²)), kL = 1.875:
//! 0.254 s for E = 2 MPa, ν = 0.3975, ρ = 1000 kg/m³.
//!
//! Gray et al. ran in 2-D (plane strain): here the plate is a few particles
//! wide and its particles are kept from moving across (z and v_z held), which
//! is plane strain in 3-D. c_s is taken as √(E/ρ) (the reference leaves it open; it only
//! sets the amplitude, 0.09 m at the tip). The period is measured between
//! successive zero crossings (half periods) of the tip's displacement.

use super::{CaseReport, Check};
use soak_core::{Real, Simulation};
use std::time::Instant;

const LENGTH_M: Real = 0.2;
const THICKNESS_M: Real = 0.02;
const DENSITY: Real = 1000.0;
const YOUNG_PA: Real = 2e6;
const POISSON: Real = 0.3975;
const VF: Real = 0.05;
const KL: Real = 1.875;
pub const MAX_ERROR: Real = 0.05;

fn scene_text(spacing: Real) -> String {
    format!(
        r#"
name = "plate"
[solver]
particle_spacing_m = {spacing}
gravity_m_s2 = [0.0, 0.0, 0.0]
[materials.plate]
kind = "elastic"
rest_density_kg_m3 = {DENSITY}
[materials.plate.elastic_becker2009]
youngs_modulus_pa = {YOUNG_PA}
poisson_ratio = {POISSON}
[[bodies]]
material = "plate"
shape = {{ box = {{ min = [-0.04, 0.0, 0.0], max = [{LENGTH_M}, {THICKNESS_M}, {width}] }} }}
pinned = [{{ box = {{ min = [-1.0, -1.0, -1.0], max = [0.0, 1.0, 1.0] }} }}]
"#,
        width = 4.0 * spacing
    )
}

/// The reference period 2π/ω.
pub fn reference_period_s() -> Real {
    let k = KL / LENGTH_M;
    let omega2 = YOUNG_PA * THICKNESS_M.powi(2) * k.powi(4) / (12.0 * DENSITY * (1.0 - POISSON * POISSON));
    2.0 * std::f64::consts::PI as Real / omega2.sqrt()
}

/// First bending mode shape of a clamped–free beam.
fn mode(x: Real) -> Real {
    let k = KL / LENGTH_M;
    let kl = KL;
    let (m, n) = (kl.sin() + kl.sinh(), kl.cos() + kl.cosh());
    m * ((k * x).cos() - (k * x).cosh()) - n * ((k * x).sin() - (k * x).sinh())
}

/// Eight particles through the thickness: measured 6.7 % at five (dx 0.004),
/// 3.5 % at eight (dx 0.0025); the error falls about linearly with dx.
pub fn run() -> Result<CaseReport, String> {
    run_at(0.0025, 1.6)
}

/// Runs for `periods` reference periods at `spacing`.
pub fn run_at(spacing: Real, periods: Real) -> Result<CaseReport, String> {
    run_with(spacing, periods, VF)
}

/// [`run_at`] with another initial velocity scale V_f.
pub fn run_with(spacing: Real, periods: Real, vf: Real) -> Result<CaseReport, String> {
    let scene = super::parse_scene(&scene_text(spacing), "validation:plate").map_err(|e| e.to_string())?;
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    let cs = (YOUNG_PA / DENSITY).sqrt();
    let tip_x = sim.particles.x.iter().map(|x| x.x).fold(Real::MIN, Real::max);
    for (x, v) in sim.particles.x.iter().zip(sim.particles.v.iter_mut()) {
        if x.x > 0.0 {
            v.y = vf * cs * mode(x.x) / mode(LENGTH_M);
        }
    }
    // The tip: the particles of the free end at rest, followed by id.
    let tip_ids: Vec<u32> = (0..sim.particles.len())
        .filter(|&i| sim.particles.x[i].x > tip_x - 0.5 * spacing)
        .map(|i| sim.particles.id[i])
        .collect();
    let tip = |sim: &Simulation| {
        let p = &sim.particles;
        let ys: Vec<Real> = (0..p.len()).filter(|&i| tip_ids.contains(&p.id[i])).map(|i| p.x[i].y).collect();
        ys.iter().sum::<Real>() / ys.len().max(1) as Real
    };
    let y0 = tip(&sim);
    let mut rest_z = vec![0.0; sim.particles.id.iter().copied().max().unwrap_or(0) as usize + 1];
    for (x, id) in sim.particles.x.iter().zip(&sim.particles.id) {
        rest_z[*id as usize] = x.z;
    }
    let reference = reference_period_s();
    let start = Instant::now();
    let (mut crossings, mut previous, mut amplitude): (Vec<Real>, Real, Real) = (Vec::new(), 0.0, 0.0);
    while sim.time_s() < periods * reference {
        let t0 = sim.time_s();
        sim.step().map_err(|e| e.to_string())?;
        // Plane strain: nothing moves across the plate.
        let p = &mut sim.particles;
        for i in 0..p.len() {
            p.v[i].z = 0.0;
            p.x[i].z = rest_z[p.id[i] as usize];
        }
        let d = tip(&sim) - y0;
        amplitude = amplitude.max(d.abs());
        if (previous < 0.0) != (d < 0.0) && sim.step_count() > 1 {
            // Linear interpolation of the crossing time.
            crossings.push(t0 + (sim.time_s() - t0) * (-previous / (d - previous)));
        }
        previous = d;
    }
    // Crossings in both directions: half a period apart.
    let period = if crossings.len() >= 2 {
        2.0 * (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as Real
    } else {
        Real::NAN
    };
    Ok(CaseReport::from_checks(
        "plate",
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!("period of a clamped plate (Gray et al. 2001) against 2π/ω = {reference:.4} s: ≤ {MAX_ERROR}"),
        vec![
            Check::bounded("period_rel_error", (period - reference).abs() / reference, MAX_ERROR),
            Check::reported("period_s", period),
            Check::reported("reference_period_s", reference),
            Check::reported("tip_amplitude_m", amplitude),
        ],
    )
    .simulated(sim.time_s()))
}
