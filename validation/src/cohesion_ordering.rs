//! `cohesion_ordering` case (issue 15, thesis Fig 5.5): the `sand_pile_cohesion`
//! scene pours the same sand at two cohesions side by side; the cohesive pile
//! has more particles that pass the Mohr–Coulomb test as rigid and must stand
//! at least 20 % higher (`height_ratio`). Sand whose cohesion does nothing
//! scores 1. A pile's height is its highest particle at rest (slower than
//! [`REST_SPEED_M_S`]), so grains still falling from the nozzle do not count.

use super::{CaseReport, Check};
use soak_core::scene::builtin_text;
use soak_core::simulation::Simulation;
use soak_core::Real;
use std::time::Instant;

pub const MIN_HEIGHT_RATIO: Real = 1.2;
const REST_SPEED_M_S: Real = 0.05;
/// The emitters stop at 2.5 s; the piles have settled by then plus this.
const SETTLE_S: Real = 1.0;
const POUR_END_S: Real = 2.5;

/// The highest resting particle of material `m` (m).
fn pile_height(sim: &Simulation, m: usize) -> Real {
    let p = &sim.particles;
    (0..p.len())
        .filter(|&i| p.material[i] as usize == m && p.v[i].norm() < REST_SPEED_M_S)
        .map(|i| p.x[i].y)
        .fold(0.0, Real::max)
}

pub fn run() -> Result<CaseReport, String> {
    let start = Instant::now();
    let text = builtin_text("sand_pile_cohesion").ok_or("no built-in scene sand_pile_cohesion")?;
    let scene = super::parse_scene(text, "sand_pile_cohesion").map_err(|e| e.to_string())?;
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    let index = |name: &str| sim.materials.iter().position(|m| m.name == name).ok_or(format!("no material {name}"));
    let (loose, cohesive) = (index("loose_sand")?, index("cohesive_sand")?);
    while sim.time_s() < POUR_END_S + SETTLE_S {
        sim.step().map_err(|e| e.to_string())?;
    }
    let (low, high) = (pile_height(&sim, loose), pile_height(&sim, cohesive));
    Ok(CaseReport::from_checks(
        "cohesion_ordering",
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!("sand poured at cohesion 0 and 300 Pa (Fig 5.5): the cohesive pile ≥ {MIN_HEIGHT_RATIO}× as high"),
        vec![
            Check::at_least("height_ratio", high / low, MIN_HEIGHT_RATIO),
            Check::reported("loose_height_m", low),
            Check::reported("cohesive_height_m", high),
        ],
    ))
}
