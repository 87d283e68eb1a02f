//! `obstacle_dam_break` case: the built-in `obstacle_dam_break` (a 43k-particle
//! dam break over a box, Kleefsman et al. 2005's geometry) runs its 2.5 s
//! with no water particle piled up above 1.1 ρ0 beyond a share of 1e-3 after
//! any step, and no water leaving the tank. There is no reference curve here:
//! the case checks what the surge's impacts on the box and the far wall do to
//! the density. Measured before this case existed: DFSPH with Poly6 at
//! 1.55 dx piled 474 of 43 696 particles at 1.5–11 ρ0 by 2.5 s, WCSPH none.
//!
//! A fluid that never moves piles nothing up, so the surge must also reach
//! the box in time: the first water along the floor at the box's upstream
//! face arrives no earlier than Ritter's inviscid shallow-water front
//! (x_f = 2 √(g H) t from the dam at x = L, H the water's depth: 0.253 s)
//! and no later than twice that (a front at half Ritter's speed is pinned
//! or jammed). The rarefaction reaches the back wall at L/√(gH) = 0.53 s,
//! after the arrival, so Ritter's infinite reservoir holds until then.

use super::compression::Worst;
use super::{CaseReport, Check};
use soak_core::particles::Phase;
use soak_core::scene::builtin_text;
use soak_core::Real;
use std::time::Instant;

pub fn run() -> Result<CaseReport, String> {
    let text = builtin_text("obstacle_dam_break").ok_or("built-in scene obstacle_dam_break is missing")?;
    let scene = super::parse_scene(text, "obstacle_dam_break").map_err(|e| e.to_string())?;
    let end = scene.solver.base.end_time_s.get();
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    let start = Instant::now();
    let mut worst = Worst::default();
    let dx = sim.settings.particle_spacing_m;
    let mut arrival_s = Real::INFINITY;
    while sim.time_s() < end {
        sim.step().map_err(|e| e.to_string())?;
        worst.sample(&sim);
        if arrival_s.is_infinite() && reached_box(&sim, dx) {
            arrival_s = sim.time_s();
        }
    }
    let ritter_s = (BOX_UPSTREAM_X_M - DAM_X_M) / (2.0 * (sim.settings.gravity_m_s2.norm() * DEPTH_M).sqrt());
    let p = &sim.particles;
    let escaped = (0..p.len())
        .filter(|&i| p.phase[i] == Phase::Fluid)
        .filter(|&i| {
            let x = p.x[i];
            x.x < -dx || x.x > 3.225 + dx || x.y < -dx || x.z < -dx || x.z > 1.0 + dx
        })
        .count();
    let checks = [
        Check::bounded("escaped_particles", escaped as Real, 0.0),
        Check::within("box_arrival_over_ritter", arrival_s / ritter_s, 1.0, 2.0),
        Check::reported("box_arrival_s", arrival_s),
        Check::reported("mean_compression_end", sim.diagnostics().mean_density_error),
    ];
    Ok(CaseReport::from_checks(
        "obstacle_dam_break",
        p.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!(
            "obstacle_dam_break ({}): after every step at most {} of the water above {} ρ0, none out of the tank; \
             the surge reaches the box between 1 and 2 times Ritter's front time",
            sim.pipeline()[0],
            super::compression::MAX_PILED_SHARE,
            super::compression::PILED_DENSITY_RATIO
        ),
        checks.into_iter().chain(worst.checks()).collect(),
    ))
}

/// The scene's geometry (`obstacle_dam_break.toml`): the dam's face, the water's depth, the box's upstream face.
const DAM_X_M: Real = 1.225;
const DEPTH_M: Real = 0.55;
const BOX_UPSTREAM_X_M: Real = 2.4;

/// Whether water along the floor (lowest two layers) has reached the box's upstream face.
fn reached_box(sim: &soak_core::Simulation, dx: Real) -> bool {
    let p = &sim.particles;
    (0..p.len()).any(|i| p.phase[i] == Phase::Fluid && p.x[i].y < 2.0 * dx && p.x[i].x >= BOX_UPSTREAM_X_M - 0.5 * dx)
}
