//! `porous_sinking` case (issue 5, "a porous box that floats, soaks and
//! sinks"): the built-in `porous_box_sinks`, a dry porous box of 400 kg/m³ and
//! φ = 0.7 on a tank of water; full of water its bulk density is 1100 kg/m³.
//! Reported: how long its top stays above the water (floating), its saturation
//! then, and how deep it has sunk at the end; bounded: it must go under within
//! the run.

use super::{CaseReport, Check};
use soak_core::behaviours::porous_lenaerts2009::saturation_and_wetness;
use soak_core::particles::Phase;
use soak_core::scene::builtin_text;
use soak_core::{Real, Simulation};
use std::time::Instant;

const DURATION_S: Real = 4.0;

/// Top of the box, the water's surface (99th percentile of fluid heights), and the box's mean saturation.
fn state(sim: &Simulation) -> (Real, Real, Real) {
    let p = &sim.particles;
    let solid: Vec<usize> = (0..p.len()).filter(|&i| p.phase[i] == Phase::Rigid).collect();
    let top = solid.iter().map(|&i| p.x[i].y).fold(Real::MIN, Real::max);
    let mut heights: Vec<Real> = (0..p.len()).filter(|&i| p.phase[i] == Phase::Fluid).map(|i| p.x[i].y).collect();
    heights.sort_by(|a, b| a.total_cmp(b));
    let surface = heights.get(heights.len() * 99 / 100).copied().unwrap_or(0.0);
    let saturation = solid.iter().map(|&i| saturation_and_wetness(p, &sim.materials, i).0).sum::<Real>()
        / solid.len().max(1) as Real;
    (top, surface, saturation)
}

pub fn run() -> Result<CaseReport, String> {
    let text = builtin_text("porous_box_sinks").ok_or("missing built-in scene porous_box_sinks")?;
    let mut sim = super::parse_scene(text, "porous_box_sinks")
        .map_err(|e| e.to_string())?
        .instantiate()
        .map_err(|e| e.to_string())?;
    let start = Instant::now();
    let mut under: Option<(Real, Real)> = None;
    while sim.time_s() < DURATION_S && under.is_none() {
        sim.step().map_err(|e| e.to_string())?;
        if sim.step_count() % 50 == 0 && sim.time_s() > 0.2 {
            let (top, surface, saturation) = state(&sim);
            if top < surface {
                under = Some((sim.time_s(), saturation));
            }
        }
    }
    let (top, surface, saturation) = state(&sim);
    let (floated_s, saturation_then) = under.unwrap_or((Real::INFINITY, saturation));
    Ok(CaseReport::from_checks(
        "porous_sinking",
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!("a dry porous box (400 kg/m³, φ 0.7) floats, soaks and goes under within {DURATION_S} s"),
        vec![
            Check::reported("floating_s", floated_s),
            Check::bounded("stayed_afloat", under.is_none() as u8 as Real, 0.0),
            Check::reported("saturation_when_under", saturation_then),
            Check::reported("top_below_surface_m", surface - top),
        ],
    ))
}
