//! `angle_of_repose` case (issue 15): sand poured from a small nozzle onto a
//! rough floor in a channel 0.04 m wide (a planar pile) at two friction angles,
//! 25° and 35°. In a Mohr–Coulomb continuum the pile's flanks settle at the
//! friction angle; the slope of each flank is fitted (least squares) to the
//! top surface between 20 % and 80 % of the pile's half-width, the two flanks
//! averaged. Bound: within 3° of the friction angle for both
//! (`max_angle_error_deg`). Sand that flows like water spreads flat (0°);
//! sand that never moves stands as a column under the nozzle (near 90°).

use super::{CaseReport, Check};
use soak_core::simulation::Simulation;
use soak_core::Real;
use std::time::Instant;

pub const MAX_ANGLE_ERROR_DEG: Real = 3.0;
pub const ANGLES_DEG: [Real; 2] = [25.0, 35.0];
pub const DEFAULT_SPACING_M: Real = 0.0075;
const CENTRE_X: Real = 0.4;
const POUR_END_S: Real = 3.0;
const SETTLE_S: Real = 1.0;

fn scene(angle: Real, dx: Real) -> String {
    format!(
        r#"
name = "angle_of_repose"
[solver]
pressure = "wcsph_becker2007"
particle_spacing_m = {dx}
[materials.sand]
kind = "granular"
rest_density_kg_m3 = 1600.0
speed_of_sound_m_s = 20.0
sand_zhu2005 = {{ friction_angle_deg = {angle} }}
viscosity_monaghan1992 = {{ alpha = 0.1 }}
[[emitters]]
material = "sand"
jet = {{ origin = [{CENTRE_X}, 0.3, 0.02], direction = [0.0, -1.0, 0.0], radius_m = 0.015, speed_m_s = 0.5, stop_s = {POUR_END_S} }}
[[walls]]
container = {{ min = [0.0, 0.0, 0.0], max = [0.8, 0.4, 0.04], open_top = true, floor_friction = 1.0 }}
"#
    )
}

/// The mean slope of the two flanks (degrees), fitted to the top surface.
pub fn flank_angle_deg(sim: &Simulation, centre_x: Real, dx: Real) -> Real {
    let p = &sim.particles;
    // Top surface per column of width dx, by distance from the centre line, both sides.
    let half_width = p.x.iter().map(|x| (x.x - centre_x).abs()).fold(0.0, Real::max);
    let columns = (half_width / dx).ceil() as usize + 1;
    let mut top = vec![[Real::NEG_INFINITY; 2]; columns];
    for x in &p.x {
        let side = (x.x > centre_x) as usize;
        let k = (((x.x - centre_x).abs()) / dx) as usize;
        top[k.min(columns - 1)][side] = top[k.min(columns - 1)][side].max(x.y);
    }
    // The pile's extent on each side: the last column with a particle above the floor layer.
    let mut slopes = Vec::new();
    for side in [0, 1] {
        let flank: Vec<Real> = top.iter().map(|t| t[side]).collect();
        let edge = (0..columns).rev().find(|&k| flank[k] > 1.5 * dx).unwrap_or(0);
        let fit: Vec<(Real, Real)> = (0..=edge)
            .filter(|&k| {
                let r = k as Real / edge.max(1) as Real;
                (0.2..=0.8).contains(&r) && flank[k].is_finite()
            })
            .map(|k| ((k as Real + 0.5) * dx, flank[k]))
            .collect();
        if fit.len() >= 2 {
            slopes.push(-least_squares_slope(&fit));
        }
    }
    if slopes.is_empty() {
        return Real::NAN;
    }
    (slopes.iter().sum::<Real>() / slopes.len() as Real).atan().to_degrees()
}

fn least_squares_slope(points: &[(Real, Real)]) -> Real {
    let n = points.len() as Real;
    let (mx, my) = points.iter().fold((0.0, 0.0), |(a, b), (x, y)| (a + x / n, b + y / n));
    let (sxy, sxx) = points.iter().fold((0.0, 0.0), |(a, b), (x, y)| (a + (x - mx) * (y - my), b + (x - mx).powi(2)));
    sxy / sxx
}

pub fn run() -> Result<CaseReport, String> {
    run_at(DEFAULT_SPACING_M)
}

/// The case at spacing `dx`.
pub fn run_at(dx: Real) -> Result<CaseReport, String> {
    let start = Instant::now();
    let (mut worst, mut particles, mut steps) = (0.0 as Real, 0, 0);
    let mut checks = Vec::new();
    for angle in ANGLES_DEG {
        let scene = super::parse_scene(&scene(angle, dx), "angle_of_repose").map_err(|e| e.to_string())?;
        let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
        while sim.time_s() < POUR_END_S + SETTLE_S {
            sim.step().map_err(|e| e.to_string())?;
        }
        let slope = flank_angle_deg(&sim, CENTRE_X, dx);
        worst = worst.max((slope - angle).abs());
        particles = particles.max(sim.particles.len());
        steps += sim.step_count();
        checks.push(Check::reported(format!("slope_deg_phi{angle}"), slope));
    }
    checks.insert(0, Check::bounded("max_angle_error_deg", worst, MAX_ANGLE_ERROR_DEG));
    Ok(CaseReport::from_checks(
        "angle_of_repose",
        particles,
        steps,
        start.elapsed().as_secs_f64(),
        format!("planar pile poured on a rough floor at friction angles 25° and 35°: flank slope within {MAX_ANGLE_ERROR_DEG}° of the friction angle"),
        checks,
    )
    .simulated(POUR_END_S + SETTLE_S))
}
