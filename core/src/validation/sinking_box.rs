//! `sinking_box` case: in the built-in `boxes_in_tank`, the 1500 kg/m³ brick
//! must reach the floor and rest on it within the scene's 4 s. Resting means
//! its lowest particle centres sit half a spacing above the floor (a particle
//! is a sphere of radius dx/2), within half a spacing. With WCSPH the resting
//! fluid under it jams like a lattice and holds it about 0.1 m up; a brick
//! that floats, hangs or sinks through the floor fails.

use super::{CaseReport, Check};
use crate::scene::{builtin_text, Scene};
use crate::Real;
use std::time::Instant;

const MATERIAL: &str = "brick";

/// Runs `boxes_in_tank` (with `overrides`) to its end time.
pub fn run_with(overrides: &[String]) -> Result<CaseReport, String> {
    let text = builtin_text("boxes_in_tank").ok_or("missing built-in scene boxes_in_tank")?;
    let scene = Scene::parse_with_overrides(text, "boxes_in_tank", overrides).map_err(|e| e.to_string())?;
    let end = scene.solver.end_time_s.get();
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    let dx = sim.settings.particle_spacing_m;
    let brick = sim.materials.iter().position(|m| m.name == MATERIAL).ok_or("no brick material")? as u16;
    let start = Instant::now();
    while sim.time_s() < end {
        sim.step().map_err(|e| e.to_string())?;
    }
    let p = &sim.particles;
    let members: Vec<usize> = (0..p.len()).filter(|&i| p.material[i] == brick).collect();
    let lowest = members.iter().map(|&i| p.x[i].y).fold(Real::INFINITY, Real::min);
    let speed = members.iter().map(|&i| p.v[i].norm()).fold(0.0, Real::max);
    let gap = lowest - 0.5 * dx;
    Ok(CaseReport::from_checks(
        "sinking_box",
        p.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!(
            "boxes_in_tank ({}): the 1500 kg/m³ brick rests on the floor at {end} s, its lowest particle centres dx/2 above it within dx/2",
            sim.pipeline()[0]
        ),
        vec![
            Check::bounded("rest_gap_abs_m", gap.abs(), 0.5 * dx),
            Check::reported("lowest_centre_above_floor_m", lowest),
            Check::reported("brick_max_speed_m_s", speed),
        ],
    ))
}

pub fn run() -> Result<CaseReport, String> {
    run_with(&[])
}
