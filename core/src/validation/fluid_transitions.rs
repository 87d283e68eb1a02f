//! `fluid_elastic_transition` case (issue 14, thesis 7.2.3): a fluid sphere
//! (R = 0.15 m) resting on a floor, its elastic weight 1 from the start and
//! falling to 0 just after 1 s. Made elastic, it takes its reference shape at
//! the first step and must keep it under gravity: the largest displacement of
//! a particle from where it started stays within 5 % of R at 1 s (a sphere
//! that stayed fluid slumps by more than R). Made fluid again, it drops its
//! shape and spreads: its height is at most 30 % of its diameter 1 s later
//! (one that stayed elastic keeps its full height).

use super::{CaseReport, Check};
use crate::scene::Scene;
use crate::simulation::Simulation;
use crate::{Real, Vec3};
use std::time::Instant;

pub const MAX_DISPLACEMENT_REL: Real = 0.05;
pub const MAX_HEIGHT_REL: Real = 0.3;
const RADIUS_M: Real = 0.15;
const ELASTIC_UNTIL_S: Real = 1.0;
const END_S: Real = 2.0;

const SCENE: &str = r#"
name = "fluid_elastic_transition"
[solver]
particle_spacing_m = 0.02
pressure = "dfsph_bender2017"

[materials.goo]
kind = "fluid"
viscosity_monaghan1992 = { alpha = 0.05 }
elastic_becker2009 = { youngs_modulus_pa = 1e6, poisson_ratio = 0.3 }
weights.elastic_becker2009 = { keys = [[0.0, 1.0], [1.0, 1.0], [1.0001, 0.0]] }

[[walls]]
container = { min = [0.0, 0.0, 0.0], max = [1.2, 0.6, 1.2] }

[[bodies]]
material = "goo"
shape = { sphere = { centre = [0.6, 0.15, 0.6], radius_m = 0.15 } }
"#;

fn positions_by_id(sim: &Simulation) -> Vec<Vec3> {
    let p = &sim.particles;
    let mut out = vec![Vec3::repeat(Real::NAN); p.id.iter().map(|&id| id as usize + 1).max().unwrap_or(0)];
    for (&id, x) in p.id.iter().zip(&p.x) {
        out[id as usize] = *x;
    }
    out
}

pub fn run() -> Result<CaseReport, String> {
    let start = Instant::now();
    let scene = Scene::parse(SCENE, "fluid_elastic_transition").map_err(|e| e.to_string())?;
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    let start_positions = positions_by_id(&sim);
    while sim.time_s() < ELASTIC_UNTIL_S {
        sim.step().map_err(|e| e.to_string())?;
    }
    let now = positions_by_id(&sim);
    let displacement = now.iter().zip(&start_positions).map(|(a, b)| (a - b).norm()).fold(0.0, Real::max);
    let height_elastic = sim.particles.x.iter().map(|x| x.y).fold(Real::NEG_INFINITY, Real::max);
    while sim.time_s() < END_S {
        sim.step().map_err(|e| e.to_string())?;
    }
    let height = sim.particles.x.iter().map(|x| x.y).fold(Real::NEG_INFINITY, Real::max);
    let diameter = 2.0 * RADIUS_M;
    Ok(CaseReport::from_checks(
        "fluid_elastic_transition",
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!(
            "fluid sphere made elastic (weight 1) until {ELASTIC_UNTIL_S} s: largest displacement ≤ {MAX_DISPLACEMENT_REL} R; made fluid: height ≤ {MAX_HEIGHT_REL} × diameter {} s later",
            END_S - ELASTIC_UNTIL_S
        ),
        vec![
            Check::bounded("elastic_displacement_rel", displacement / RADIUS_M, MAX_DISPLACEMENT_REL),
            Check::bounded("fluid_height_rel", height / diameter, MAX_HEIGHT_REL),
            Check::reported("elastic_top_m", height_elastic),
            Check::reported("fluid_top_m", height),
        ],
    ))
}
