//! `fluid_elastic_transition` and `fluid_rigid_transition` cases (issue 14,
//! thesis 7.2.3): a fluid sphere (R = 0.15 m) resting on a floor, its elastic
//! (or rigid) weight 1 from the start and falling to 0 just after 1 s. Set
//! solid, it takes its shape at the first step and must keep it under
//! gravity: the largest displacement of a particle from where it started
//! stays within 5 % of R at 1 s (a sphere that stayed fluid slumps by more
//! than R). Made fluid again, it drops its shape and spreads: its height (the
//! height below which 99 % of its particles lie) is at most 30 % of its
//! diameter 1 s later (one that stayed solid keeps its full height). The
//! highest particle is reported too: on WCSPH the released puddle sloshes
//! and throws a few drops up (`fluid_rigid_transition`: 0.21 m, against a
//! height of 0.08 m).

use super::{CaseReport, Check};
use soak_core::Real;
use std::time::Instant;

pub const MAX_DISPLACEMENT_REL: Real = 0.05;
pub const MAX_HEIGHT_REL: Real = 0.3;
const RADIUS_M: Real = 0.15;
const SOLID_UNTIL_S: Real = 1.0;
const END_S: Real = 2.0;

/// The scene, with `{solid}` for the solid method's table and weight lines
/// and `{solver}` for its pressure solver.
const SCENE: &str = r#"
name = "fluid_transition"
[solver]
particle_spacing_m = 0.02
pressure = "{solver}"

[materials.goo]
kind = "fluid"
viscosity_monaghan1992 = { alpha = 0.05 }
{solid}

[[walls]]
container = { min = [0.0, 0.0, 0.0], max = [1.2, 0.6, 1.2] }

[[bodies]]
material = "goo"
shape = { sphere = { centre = [0.6, 0.15, 0.6], radius_m = 0.15 } }
"#;

/// Made elastic (`elastic_becker2009`, E = 1 MPa), then fluid.
pub fn run() -> Result<CaseReport, String> {
    let elastic = "{ youngs_modulus_pa = 1e6, poisson_ratio = 0.3 }";
    run_with("fluid_elastic_transition", "elastic", ("elastic_becker2009", elastic), "dfsph_bender2017")
}

/// Made rigid (`rigid_transition_lenaerts2009`), then fluid.
pub fn run_rigid() -> Result<CaseReport, String> {
    run_with("fluid_rigid_transition", "rigid", ("rigid_transition_lenaerts2009", "{}"), "dfsph_bender2017")
}

/// The case `name` for the solid state `state` of the method (name and
/// inline table), on the pressure solver `solver`.
fn run_with(name: &str, state: &str, (method, table): (&str, &str), solver: &str) -> Result<CaseReport, String> {
    let start = Instant::now();
    let weights = format!(
        "weights.{method} = {{ keys = [[0.0, 1.0], [{SOLID_UNTIL_S}, 1.0], [{}, 0.0]] }}",
        SOLID_UNTIL_S + 1e-4
    );
    let text = SCENE.replace("{solid}", &format!("{method} = {table}\n{weights}")).replace("{solver}", solver);
    let scene = super::parse_scene(&text, name).map_err(|e| e.to_string())?;
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    let start_positions = sim.particles.positions_by_id();
    while sim.time_s() < SOLID_UNTIL_S {
        sim.step().map_err(|e| e.to_string())?;
    }
    let now = sim.particles.positions_by_id();
    let displacement = now.iter().zip(&start_positions).map(|(a, b)| (a - b).norm()).fold(0.0, Real::max);
    let height_solid = sim.particles.x.iter().map(|x| x.y).fold(Real::NEG_INFINITY, Real::max);
    while sim.time_s() < END_S {
        sim.step().map_err(|e| e.to_string())?;
    }
    let top = sim.particles.x.iter().map(|x| x.y).fold(Real::NEG_INFINITY, Real::max);
    // The height the fluid has: 99 % of its particles lie below it, so the
    // few drops a sloshing puddle throws up are not counted.
    let mut ys: Vec<Real> = sim.particles.x.iter().map(|x| x.y).collect();
    ys.sort_by(Real::total_cmp);
    let height = ys[(ys.len() - 1) * 99 / 100];
    let diameter = 2.0 * RADIUS_M;
    Ok(CaseReport::from_checks(
        name,
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!(
            "fluid sphere made {state} (weight 1) until {SOLID_UNTIL_S} s: largest displacement ≤ {MAX_DISPLACEMENT_REL} R; made fluid: height ≤ {MAX_HEIGHT_REL} × diameter {} s later",
            END_S - SOLID_UNTIL_S
        ),
        vec![
            Check::bounded(format!("{state}_displacement_rel"), displacement / RADIUS_M, MAX_DISPLACEMENT_REL),
            Check::bounded("fluid_height_rel", height / diameter, MAX_HEIGHT_REL),
            Check::reported(format!("{state}_top_m"), height_solid),
            Check::reported("fluid_height_m", height),
            Check::reported("fluid_top_m", top),
        ],
    ))
}
