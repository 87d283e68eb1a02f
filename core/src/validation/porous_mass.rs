//! `porous_mass` case (VALIDATION.md "Mass conservation"): the fluid mass
//! absorbed in porous bodies must stay constant to round-off while it moves.
//! A saturated porous block sits on a dry one of another material (both static,
//! under gravity), and a wet elastic porous ball drops onto them: the water
//! diffuses down and between the bodies through Eq 6.7–6.9. The metric is the
//! largest relative change of the total mass per 10⁴ steps.
//!
//! Not covered yet: absorption from and emission into free fluid (thesis 6.5)
//! are not built, so the mass here is all absorbed mass.

use super::{CaseReport, Check};
use crate::scene::Scene;
use crate::{Real, Simulation};
use std::time::Instant;

const SCENE: &str = r#"
name = "porous_mass"
[solver]
particle_spacing_m = 0.02
[materials.wet]
kind = "rigid"
rest_density_kg_m3 = 300.0
[materials.wet.porous_lenaerts2009]
permeability_m2 = 1e-9
initial_saturation = 1.0
[materials.dry]
kind = "rigid"
rest_density_kg_m3 = 300.0
[materials.dry.porous_lenaerts2009]
permeability_m2 = 3e-10
porosity = 0.5
[materials.foam]
kind = "elastic"
rest_density_kg_m3 = 400.0
[materials.foam.elastic_becker2009]
youngs_modulus_pa = 1e5
[materials.foam.porous_lenaerts2009]
permeability_m2 = 1e-9
initial_saturation = 0.8
[[bodies]]
material = "dry"
motion = "static"
shape = { box = { min = [0.0, 0.0, 0.0], max = [0.2, 0.1, 0.2] } }
[[bodies]]
material = "wet"
motion = "static"
shape = { box = { min = [0.0, 0.1, 0.0], max = [0.2, 0.16, 0.2] } }
[[bodies]]
material = "foam"
shape = { sphere = { centre = [0.1, 0.26, 0.1], radius_m = 0.06 } }
[[colliders]]
plane = { point = [0.0, 0.0, 0.0], normal = [0.0, 1.0, 0.0] }
"#;

pub const STEPS: u64 = 10_000;
pub const MAX_DRIFT: Real = 1e-12;

fn absorbed_total(sim: &Simulation) -> Real {
    sim.particles.optional.porous.as_ref().map_or(0.0, |p| p.absorbed_mass_kg.iter().sum())
}

pub fn run() -> Result<CaseReport, String> {
    let scene = Scene::parse(SCENE, "validation:porous_mass").map_err(|e| e.to_string())?;
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    let m0 = absorbed_total(&sim);
    let dry_start = dry_mass(&sim);
    let start = Instant::now();
    let mut drift: Real = 0.0;
    for _ in 0..STEPS {
        sim.step().map_err(|e| e.to_string())?;
        drift = drift.max((absorbed_total(&sim) - m0).abs() / m0);
    }
    let moved = dry_mass(&sim) - dry_start;
    Ok(CaseReport::from_checks(
        "porous_mass",
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!("|M(t) − M(0)|/M(0) of the absorbed water ≤ {MAX_DRIFT:e} over {STEPS} steps while it moves"),
        vec![
            Check::bounded("mass_drift_rel", drift, MAX_DRIFT),
            Check::reported("moved_into_dry_block_kg", moved),
            Check::reported("absorbed_kg", m0),
            Check::reported("simulated_s", sim.time_s()),
        ],
    ))
}

/// Absorbed mass in the initially dry block (material "dry"): shows that water moved.
fn dry_mass(sim: &Simulation) -> Real {
    let p = &sim.particles;
    let dry = sim.materials.iter().position(|m| m.name == "dry").unwrap_or(usize::MAX) as u16;
    let porous = p.optional.porous.as_ref().expect("porous scene");
    (0..p.len()).filter(|&i| p.material[i] == dry).map(|i| porous.absorbed_mass_kg[i]).sum()
}
