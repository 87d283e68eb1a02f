//! `floating` case (VALIDATION.md "Floating body"): boxes lighter than water
//! are dropped into a tank and float; each one's submerged fraction, averaged
//! over the last second, is compared with Archimedes' ρ_b/ρ_f. Nothing in the
//! model knows about buoyancy: it is the fluid pressure on the box particles
//! (rigid bodies, thesis 4.3, as boundary particles to the fluid).

use super::{CaseReport, Check};
use soak_core::particles::NO_BODY;
use soak_core::{Real, Simulation};
use std::time::Instant;

/// Densities of the boxes (kg/m³), against water at 1000.
pub const DENSITIES: [Real; 2] = [400.0, 700.0];
/// Edge of the cubes and where their centres sit along x (m).
const EDGE_M: Real = 0.16;
const CENTRES_X: [Real; 2] = [0.2, 0.6];
pub const SETTLE_S: Real = 2.5;
pub const AVERAGE_S: Real = 1.0;
pub const MAX_ERROR: Real = 0.05;

fn scene_text(spacing: Real) -> String {
    let boxes: String = DENSITIES
        .iter()
        .zip(CENTRES_X)
        .enumerate()
        .map(|(k, (_, cx))| {
            let (x0, x1) = (cx - 0.5 * EDGE_M, cx + 0.5 * EDGE_M);
            format!(
                "[[bodies]]\nmaterial = \"box{k}\"\nshape = {{ box = {{ min = [{x0}, 0.34, 0.04], max = [{x1}, {}, 0.2] }} }}\n",
                0.34 + EDGE_M
            )
        })
        .collect();
    let materials: String = DENSITIES
        .iter()
        .enumerate()
        .map(|(k, rho)| format!("[materials.box{k}]\nkind = \"rigid\"\nrest_density_kg_m3 = {rho}\n"))
        .collect();
    format!(
        r#"
name = "floating"
[solver]
particle_spacing_m = {spacing}
[materials.water]
kind = "fluid"
speed_of_sound_m_s = 30.0
[materials.water.viscosity_monaghan1992]
alpha = 0.1
{materials}
[[bodies]]
material = "water"
shape = {{ box = {{ min = [0.0, 0.0, 0.0], max = [0.8, 0.32, 0.24] }} }}
initial_state = "hydrostatic"
{boxes}
[[walls]]
container = {{ min = [0.0, 0.0, 0.0], max = [0.8, 0.8, 0.24], open_top = true }}
"#
    )
}

/// Submerged volume fraction of every box: each particle stands for a slab
/// dx thick, counted for the part of it below the water surface (measured in
/// the columns away from the boxes). Cubes of these densities float tilted
/// (upright is stable only below 0.21 and above 0.79), so the draft is taken
/// as volume, which Archimedes fixes whatever the orientation.
fn submerged_fractions(sim: &Simulation) -> Vec<Real> {
    let dx = sim.settings.particle_spacing_m;
    let away = |x: &soak_core::Vec3| CENTRES_X.iter().all(|c| (x.x - c).abs() > 0.5 * EDGE_M + 2.0 * dx);
    let surface = sim.surface_height_where(away);
    let p = &sim.particles;
    let Some(solid) = p.optional.solid.as_ref() else { return vec![] };
    let (mut below, mut count) = (vec![0.0; DENSITIES.len()], vec![0usize; DENSITIES.len()]);
    for i in 0..p.len() {
        if solid.body[i] != NO_BODY {
            let b = solid.body[i] as usize;
            below[b] += ((surface - (p.x[i].y - 0.5 * dx)) / dx).clamp(0.0, 1.0);
            count[b] += 1;
        }
    }
    below.iter().zip(count).map(|(b, n)| b / n.max(1) as Real).collect()
}

pub fn run() -> Result<CaseReport, String> {
    run_at(0.02)
}

pub fn run_at(spacing: Real) -> Result<CaseReport, String> {
    let scene = super::parse_scene(&scene_text(spacing), "validation:floating").map_err(|e| e.to_string())?;
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    let start = Instant::now();
    while sim.time_s() < SETTLE_S {
        sim.step().map_err(|e| e.to_string())?;
    }
    let mut sums = vec![0.0; DENSITIES.len()];
    let mut samples = 0;
    while sim.time_s() < SETTLE_S + AVERAGE_S {
        sim.step().map_err(|e| e.to_string())?;
        if sim.step_count() % 20 == 0 {
            for (s, f) in sums.iter_mut().zip(submerged_fractions(&sim)) {
                *s += f;
            }
            samples += 1;
        }
    }
    let mut checks = Vec::new();
    let mut worst: Real = 0.0;
    for (k, (sum, rho)) in sums.iter().zip(DENSITIES).enumerate() {
        let fraction = sum / samples.max(1) as Real;
        let expected = rho / 1000.0;
        worst = worst.max((fraction - expected).abs() / expected);
        checks.push(Check::reported(format!("submerged_fraction_{k}"), fraction));
    }
    checks.insert(0, Check::bounded("draft_rel_error", worst, MAX_ERROR));
    Ok(CaseReport::from_checks(
        "floating",
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!(
            "submerged fraction of boxes of ρ = {DENSITIES:?} kg/m³ against ρ_b/ρ_f (Archimedes), mean over {AVERAGE_S} s after {SETTLE_S} s: ≤ {MAX_ERROR}"
        ),
        checks,
    )
    .simulated(sim.time_s()))
}
