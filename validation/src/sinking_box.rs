//! `sinking_box` case: in the built-in `boxes_in_tank`, the 1500 kg/m³ brick
//! must reach the floor and rest on it within the scene's 4 s. Resting means
//! its lowest particle centres sit half a spacing above the floor (a particle
//! is a sphere of radius dx/2), within half a spacing. With WCSPH the resting
//! fluid under it jams like a lattice and holds it about 0.1 m up; a brick
//! that floats, hangs or sinks through the floor fails. One particle must
//! not decide it: the brick's centre must also be half its height above the
//! floor, its thin axis vertical, and the brick at rest.

use super::{CaseReport, Check};
use soak_core::scene::builtin_text;
use soak_core::Real;
use std::time::Instant;

const MATERIAL: &str = "brick";
/// The brick's height in `boxes_in_tank` (its thinnest side, along y).
pub const BRICK_HEIGHT_M: Real = 0.1;
/// A brick at rest lies flat: its thin axis within this of the vertical.
const MAX_TILT_DEG: Real = 5.0;
/// A brick at rest is at rest (issue 26's figure).
const MAX_REST_SPEED_M_S: Real = 1e-3;

/// The centre of `points` and the angle (degrees) between the axis along
/// which they spread least (a box's thinnest side) and the vertical.
fn centre_and_tilt(points: &[soak_core::Vec3]) -> (soak_core::Vec3, Real) {
    let n = points.len().max(1) as Real;
    let centre = points.iter().sum::<soak_core::Vec3>() / n;
    let spread = points.iter().map(|x| (x - centre) * (x - centre).transpose()).sum::<nalgebra::Matrix3<Real>>() / n;
    let eigen = spread.symmetric_eigen();
    let thinnest = eigen.eigenvalues.imin();
    let axis = eigen.eigenvectors.column(thinnest);
    (centre, axis.y.abs().clamp(0.0, 1.0).acos().to_degrees())
}

/// Runs `boxes_in_tank` (with `overrides`) to its end time.
pub fn run_with(overrides: &[String]) -> Result<CaseReport, String> {
    let text = builtin_text("boxes_in_tank").ok_or("missing built-in scene boxes_in_tank")?;
    let scene = super::parse_scene_with(text, "boxes_in_tank", overrides).map_err(|e| e.to_string())?;
    let end = scene.solver.base.end_time_s.get();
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
    let (centre, tilt_deg) = centre_and_tilt(&members.iter().map(|&i| p.x[i]).collect::<Vec<_>>());
    Ok(CaseReport::from_checks(
        "sinking_box",
        p.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!(
            "boxes_in_tank ({}): the 1500 kg/m³ brick rests on the floor at {end} s: its lowest particle centres \
             dx/2 above it and its centre half its height above it, each within dx/2, lying flat within \
             {MAX_TILT_DEG}°, slower than {MAX_REST_SPEED_M_S} m/s",
            sim.pipeline()[0]
        ),
        vec![
            Check::bounded("rest_gap_abs_m", gap.abs(), 0.5 * dx),
            Check::reported("lowest_centre_above_floor_m", lowest),
            Check::bounded("centre_height_error_abs_m", (centre.y - 0.5 * BRICK_HEIGHT_M).abs(), 0.5 * dx),
            Check::bounded("tilt_deg", tilt_deg, MAX_TILT_DEG),
            Check::bounded("brick_max_speed_m_s", speed, MAX_REST_SPEED_M_S),
        ],
    )
    .simulated(sim.time_s()))
}

pub fn run() -> Result<CaseReport, String> {
    run_with(&[])
}
