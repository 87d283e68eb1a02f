//! `obstacle_dam_break` case: the built-in `obstacle_dam_break` (a 43k-particle
//! dam break over a box, Kleefsman et al. 2005's geometry) runs its 2.5 s
//! with no water particle piled up above 1.1 ρ0 beyond a share of 1e-3 after
//! any step, and no water leaving the tank. There is no reference curve here:
//! the case checks what the surge's impacts on the box and the far wall do to
//! the density. Measured before this case existed: DFSPH with Poly6 at
//! 1.55 dx piled 474 of 43 696 particles at 1.5–11 ρ0 by 2.5 s, WCSPH none.

use super::compression::Worst;
use super::{CaseReport, Check};
use crate::particles::Phase;
use crate::scene::builtin;
use crate::Real;
use std::time::Instant;

pub fn run() -> Result<CaseReport, String> {
    let scene = builtin("obstacle_dam_break").ok_or("built-in scene obstacle_dam_break is missing")?;
    let scene = scene.map_err(|e| e.to_string())?;
    let end = scene.solver.end_time_s.get();
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    let start = Instant::now();
    let mut worst = Worst::default();
    while sim.time_s() < end {
        sim.step().map_err(|e| e.to_string())?;
        worst.sample(&sim);
    }
    let dx = sim.settings.particle_spacing_m;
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
        Check::reported("mean_compression_end", sim.diagnostics().mean_density_error),
    ];
    Ok(CaseReport::from_checks(
        "obstacle_dam_break",
        p.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!(
            "obstacle_dam_break ({}): after every step at most {} of the water above {} ρ0, none out of the tank",
            sim.pipeline()[0],
            super::compression::MAX_PILED_SHARE,
            super::compression::PILED_DENSITY_RATIO
        ),
        checks.into_iter().chain(worst.checks()).collect(),
    ))
}
