//! `moist_column` case (issue 15, thesis 6.6.2, Fig 6.4 and 6.12): the sand
//! column of the `moist_column` scene (0.1 m wide, 0.2 m high, free-standing
//! on a rough floor), without the water column, at three saturations held by
//! its pores from the start:
//! - at the ideal saturation S′ it is cohesive (Eq 6.12) and stands: it loses
//!   at most 5 % of its height in 2 s (`moist_height_loss`);
//! - dry it has no cohesion and collapses: it loses at least 30 %
//!   (`dry_height_loss`);
//! - saturated (S = 1) it has neither cohesion nor friction and flows as a
//!   viscous mud, further than the dry sand (`mud_runout_ratio` > 1, the
//!   spread of the deposit's base against the dry one's).
//!
//! A wrong model fails one of them: sand that never moves also stands dry,
//! sand that flows like water also flows at S′, and sand whose water does
//! nothing gives a ratio of 1.

use super::{CaseReport, Check};
use crate::behaviours::sand_zhu2005::SandParams;
use crate::particles::Phase;
use crate::scene::builtin_text;
use crate::simulation::Simulation;
use crate::Real;
use std::time::Instant;

pub const MAX_MOIST_LOSS: Real = 0.05;
pub const MIN_DRY_LOSS: Real = 0.3;
pub const MIN_MUD_RATIO: Real = 1.0;
const DURATION_S: Real = 2.0;
/// The water column's body in the scene, left out here.
const WATER_BODY: &str =
    "[[bodies]]\nmaterial = \"water\"\nshape = { box = { min = [0.0, 0.0, 0.0], max = [0.15, 0.3, 0.05] } }\n";

struct Outcome {
    height_loss: Real,
    spread_m: Real,
    particles: usize,
    steps: u64,
}

fn column(saturation: Real) -> Result<Outcome, String> {
    let text = builtin_text("moist_column").ok_or("no built-in scene moist_column")?;
    if !text.contains(WATER_BODY) {
        return Err("moist_column no longer has its water body as the case expects".into());
    }
    let text = text.replace(WATER_BODY, "");
    let overrides = [format!("materials.sand.porous_lenaerts2009.initial_saturation={saturation}")];
    let scene = super::parse_scene_with(&text, "moist_column", &overrides).map_err(|e| e.to_string())?;
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    let (h0, _) = extent(&sim);
    while sim.time_s() < DURATION_S {
        sim.step().map_err(|e| e.to_string())?;
    }
    let (h, spread) = extent(&sim);
    Ok(Outcome { height_loss: 1.0 - h / h0, spread_m: spread, particles: sim.particles.len(), steps: sim.step_count() })
}

/// Height of the highest sand particle and the width of the sand's lowest layer (m);
/// the drops a saturated column gives off are not sand.
fn extent(sim: &Simulation) -> (Real, Real) {
    let p = &sim.particles;
    let sand: Vec<_> = (0..p.len()).filter(|&i| p.phase[i] == Phase::Granular).map(|i| p.x[i]).collect();
    let top = sand.iter().map(|x| x.y).fold(Real::NEG_INFINITY, Real::max);
    let low = sand.iter().map(|x| x.y).fold(Real::INFINITY, Real::min);
    let base = sand.iter().filter(|x| x.y < low + 0.01);
    let (lo, hi) = base.fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), x| (lo.min(x.x), hi.max(x.x)));
    (top, hi - lo)
}

pub fn run() -> Result<CaseReport, String> {
    let start = Instant::now();
    let scene =
        super::parse_scene(builtin_text("moist_column").ok_or("no built-in scene moist_column")?, "moist_column")
            .map_err(|e| e.to_string())?;
    let ideal = scene
        .materials
        .get("sand")
        .and_then(|m| m.params::<SandParams>())
        .ok_or("moist_column has no sand with a sand_zhu2005 table")?
        .ideal_saturation
        .get();
    let moist = column(ideal)?;
    let dry = column(0.0)?;
    let mud = column(1.0)?;
    Ok(CaseReport::from_checks(
        "moist_column",
        moist.particles,
        moist.steps + dry.steps + mud.steps,
        start.elapsed().as_secs_f64(),
        format!(
            "free-standing sand column, {DURATION_S} s: at S′ = {ideal} it stands (height loss ≤ {MAX_MOIST_LOSS}), dry it collapses (≥ {MIN_DRY_LOSS}), saturated it spreads further than dry"
        ),
        vec![
            Check::bounded("moist_height_loss", moist.height_loss, MAX_MOIST_LOSS),
            Check::at_least("dry_height_loss", dry.height_loss, MIN_DRY_LOSS),
            Check::at_least("mud_runout_ratio", mud.spread_m / dry.spread_m, MIN_MUD_RATIO + Real::EPSILON),
            Check::reported("mud_height_loss", mud.height_loss),
            Check::reported("dry_spread_m", dry.spread_m),
            Check::reported("mud_spread_m", mud.spread_m),
        ],
    ))
}
