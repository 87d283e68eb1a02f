//! `moist_column` case (issue 15, thesis 6.6.2, Fig 6.4 and 6.12): the sand
//! column of the `moist_column` scene (0.1 m wide, 0.2 m high, free-standing
//! on a rough floor), without the water column, at three saturations held by
//! its pores from the start:
//! - at the ideal saturation S′ it is cohesive (Eq 6.12) and stands: it loses
//!   at most 5 % of its height in 2 s (`moist_height_loss`);
//! - dry it has no cohesion and collapses: it loses at least 30 %
//!   (`dry_height_loss`), and within 10 % of what Lube et al. 2005 give for
//!   it (`dry_height_loss_rel_error`): a free-standing column of width W
//!   collapses as two half-columns of L0 = W/2 against a symmetry plane, so
//!   H∞ = L0 a^(2/5) with a = H0/L0 (0.2 m over 0.05 m: a = 4, a loss of 0.565);
//! - saturated (S = 1) it has neither cohesion nor friction and flows as a
//!   viscous mud, further than the dry sand (`mud_runout_ratio` > 1, the
//!   spread of the deposit's base against the dry one's).
//!
//! The columns stand in a channel 3 m long (the scene's is 1 m, which the
//! mud crossed from wall to wall: the ratio then measured the channel); a
//! base that comes within two spacings of a wall scores NaN, a fail.
//!
//! A wrong model fails one of them: sand that never moves also stands dry,
//! sand that flows like water also flows at S′, and sand whose water does
//! nothing gives a ratio of 1.

use super::{CaseReport, Check};
use soak_core::behaviours::sand_zhu2005::SandParams;
use soak_core::particles::Phase;
use soak_core::scene::builtin_text;
use soak_core::simulation::Simulation;
use soak_core::Real;
use std::time::Instant;

pub const MAX_MOIST_LOSS: Real = 0.05;
pub const MIN_DRY_LOSS: Real = 0.3;
pub const MIN_MUD_RATIO: Real = 1.0;
/// Largest accepted |dry height loss − Lube's| / Lube's.
pub const MAX_DRY_LOSS_REL_ERROR: Real = 0.1;
/// The scene's channel, and the case's: 1 m on either side of the column.
const CHANNEL: &str = "container = { min = [0.0, 0.0, 0.0], max = [1.0, 0.5, 0.05]";
const LONG_CHANNEL: &str = "container = { min = [-1.0, 0.0, 0.0], max = [2.0, 0.5, 0.05]";
const LONG_CHANNEL_X_M: [Real; 2] = [-1.0, 2.0];
const DURATION_S: Real = 2.0;
/// The water column's body in the scene, left out here.
const WATER_BODY: &str =
    "[[bodies]]\nmaterial = \"water\"\nshape = { box = { min = [0.0, 0.0, 0.0], max = [0.15, 0.3, 0.05] } }\n";

struct Outcome {
    height_loss: Real,
    /// Lube et al.'s height loss for the column as it stood at the start.
    lube_height_loss: Real,
    spread_m: Real,
    particles: usize,
    steps: u64,
}

fn column(saturation: Real) -> Result<Outcome, String> {
    let text = builtin_text("moist_column").ok_or("no built-in scene moist_column")?;
    if !text.contains(WATER_BODY) || !text.contains(CHANNEL) {
        return Err("moist_column no longer has its water body or its channel as the case expects".into());
    }
    let text = text.replace(WATER_BODY, "").replace(CHANNEL, LONG_CHANNEL);
    let overrides = [format!("materials.sand.porous_lenaerts2009.initial_saturation={saturation}")];
    let scene = super::parse_scene_with(&text, "moist_column", &overrides).map_err(|e| e.to_string())?;
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    let dx = sim.settings.particle_spacing_m;
    let (h0, w0, _) = extent(&sim);
    let half_width = 0.5 * w0;
    let lube = 1.0 - super::granular_collapse::lube_height(h0 / half_width) * half_width / h0;
    while sim.time_s() < DURATION_S {
        sim.step().map_err(|e| e.to_string())?;
    }
    let (h, spread, (lo, hi)) = extent(&sim);
    let walled = lo < LONG_CHANNEL_X_M[0] + 2.0 * dx || hi > LONG_CHANNEL_X_M[1] - 2.0 * dx;
    Ok(Outcome {
        height_loss: 1.0 - h / h0,
        lube_height_loss: lube,
        spread_m: if walled { Real::NAN } else { spread },
        particles: sim.particles.len(),
        steps: sim.step_count(),
    })
}

/// Height of the sand's top, the width of its lowest layer, both to the
/// particles' outer edges, and that layer's ends (m); the drops a saturated
/// column gives off are not sand.
fn extent(sim: &Simulation) -> (Real, Real, (Real, Real)) {
    let dx = sim.settings.particle_spacing_m;
    let p = &sim.particles;
    let sand: Vec<_> = (0..p.len()).filter(|&i| p.phase[i] == Phase::Granular).map(|i| p.x[i]).collect();
    let top = sand.iter().map(|x| x.y).fold(Real::NEG_INFINITY, Real::max);
    let low = sand.iter().map(|x| x.y).fold(Real::INFINITY, Real::min);
    let base = sand.iter().filter(|x| x.y < low + 0.01);
    let (lo, hi) = base.fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), x| (lo.min(x.x), hi.max(x.x)));
    (top + 0.5 * dx, hi - lo + dx, (lo - 0.5 * dx, hi + 0.5 * dx))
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
            "free-standing sand column, {DURATION_S} s: at S′ = {ideal} it stands (height loss ≤ {MAX_MOIST_LOSS}), dry it collapses (≥ {MIN_DRY_LOSS}, and within {MAX_DRY_LOSS_REL_ERROR} of Lube et al. 2005's H∞ = L0 a^(2/5) for two half-columns), saturated it spreads further than dry, in a channel it does not cross"
        ),
        vec![
            Check::bounded("moist_height_loss", moist.height_loss, MAX_MOIST_LOSS),
            Check::at_least("dry_height_loss", dry.height_loss, MIN_DRY_LOSS),
            Check::bounded(
                "dry_height_loss_rel_error",
                (dry.height_loss - dry.lube_height_loss).abs() / dry.lube_height_loss,
                MAX_DRY_LOSS_REL_ERROR,
            ),
            Check::reported("dry_height_loss_lube", dry.lube_height_loss),
            Check::at_least("mud_runout_ratio", mud.spread_m / dry.spread_m, MIN_MUD_RATIO + Real::EPSILON),
            Check::reported("mud_height_loss", mud.height_loss),
            Check::reported("dry_spread_m", dry.spread_m),
            Check::reported("mud_spread_m", mud.spread_m),
        ],
    ))
}
