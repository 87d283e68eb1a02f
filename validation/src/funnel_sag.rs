//! `funnel_sag` case (issue 5, Fig 6.10: "the material is strong enough to
//! support and hold the Bunny above the funnel … as water is absorbed the
//! porous material weakens and the Bunny sags through"): the built-in
//! `funnel_blob`, a dry foam blob resting in a funnel under a pour, against the
//! same blob without the pour. Reported: how far above the outlet the dry blob's
//! centre rests at the end, when the wet blob's centre passes the outlet, and the
//! most water the blob held; bounded: the dry blob must stay above the outlet,
//! the wet one must pass it within the run, and it must have soaked
//! (≥ [`MIN_WATER_HELD_KG`]). The pour alone also pushes a blob through: with
//! porous flow left out, the unsoaked blob went through by 2.98 s against
//! 1.58 s soaked (2026-12-20). So the case runs that pour as its own
//! reference, and the soaked blob must pass the outlet in at most
//! [`MAX_THROUGH_SHARE`] of the unsoaked one's time (never: the run's end).

use super::porous_mass::smallest_fluid_share;
use super::{CaseReport, Check};
use soak_core::behaviours::porous_lenaerts2009::{PorousFields, PorousLenaerts2009};
use soak_core::behaviours::Method;
use soak_core::particles::Phase;
use soak_core::scene::{builtin_text, Shape};
use soak_core::{Real, Simulation};
use std::time::Instant;

const DURATION_S: Real = 3.0;
/// The water the wet blob must have held at some moment (kg): it holds 0.40.
const MIN_WATER_HELD_KG: Real = 0.1;
/// Largest accepted soaked / unsoaked time to pass the outlet.
const MAX_THROUGH_SHARE: Real = 0.75;
/// Steps between looks at the blob.
const LOOK_EVERY: u64 = 20;

/// Height of the elastic particles' centre and the water they hold (kg).
fn blob(sim: &Simulation) -> (Real, Real) {
    let p = &sim.particles;
    let blob: Vec<usize> = (0..p.len()).filter(|&i| p.phase[i] == Phase::Elastic).collect();
    let centre = blob.iter().map(|&i| p.x[i].y).sum::<Real>() / blob.len().max(1) as Real;
    let water = p.optional.block::<PorousFields>().map_or(0.0, |q| blob.iter().map(|&i| q.absorbed_mass_kg[i]).sum());
    (centre, water)
}

struct Run {
    /// When the blob's centre first went below the outlet.
    through_s: Option<Real>,
    /// Centre height at the end (or when it went through).
    centre: Real,
    most_water: Real,
    smallest: Real,
    steps: u64,
}

fn run_until_through(mut sim: Simulation, outlet_y: Real) -> Result<Run, String> {
    let (mut most_water, mut smallest) = (0.0, 1.0 as Real);
    let mut centre = blob(&sim).0;
    let mut through_s = None;
    while sim.time_s() < DURATION_S && through_s.is_none() {
        sim.step().map_err(|e| e.to_string())?;
        if sim.step_count().is_multiple_of(LOOK_EVERY) {
            let water;
            (centre, water) = blob(&sim);
            most_water = Real::max(most_water, water);
            smallest = smallest.min(smallest_fluid_share(&sim));
            if centre < outlet_y {
                through_s = Some(sim.time_s());
            }
        }
    }
    Ok(Run { through_s, centre, most_water, smallest, steps: sim.step_count() })
}

pub fn run() -> Result<CaseReport, String> {
    let text = builtin_text("funnel_blob").ok_or("missing built-in scene funnel_blob")?;
    let wet = super::parse_scene(text, "funnel_blob").map_err(|e| e.to_string())?;
    let outlet_y = wet
        .bodies
        .iter()
        .find_map(|b| match &b.get_ref().base.shape {
            Shape::Funnel { outlet, .. } => Some(outlet.0[1]),
            _ => None,
        })
        .ok_or("funnel_blob has no funnel body")?;
    let mut dry = wet.clone();
    dry.emitters.clear();
    let mut unsoaked = wet.clone();
    unsoaked.leave_out_method(PorousLenaerts2009::NAME);
    let start = Instant::now();
    let wet = wet.instantiate().map_err(|e| e.to_string())?;
    let particles = wet.particles.len();
    let dry = run_until_through(dry.instantiate().map_err(|e| e.to_string())?, outlet_y)?;
    let wet = run_until_through(wet, outlet_y)?;
    let unsoaked = run_until_through(unsoaked.instantiate().map_err(|e| e.to_string())?, outlet_y)?;
    let sagged_as_it_should = dry.through_s.is_none() && wet.through_s.is_some();
    let through_share =
        wet.through_s.unwrap_or(Real::INFINITY) / unsoaked.through_s.unwrap_or(DURATION_S).max(Real::MIN_POSITIVE);
    Ok(CaseReport::from_checks(
        "funnel_sag",
        particles,
        dry.steps + wet.steps + unsoaked.steps,
        start.elapsed().as_secs_f64(),
        format!(
            "a dry foam blob rests in a funnel for {DURATION_S} s; under a pour it soaks and its centre passes the outlet within that time (thesis Fig 6.10), in at most {MAX_THROUGH_SHARE} of the time the same pour takes an unsoaked blob through"
        ),
        vec![
            Check::reported("dry_centre_above_outlet_m", dry.centre - outlet_y),
            Check::reported("wet_through_s", wet.through_s.unwrap_or(Real::INFINITY)),
            Check::reported("unsoaked_through_s", unsoaked.through_s.unwrap_or(Real::INFINITY)),
            Check::bounded("through_share_of_unsoaked", through_share, MAX_THROUGH_SHARE),
            Check::bounded("ordering_failed", (!sagged_as_it_should) as u8 as Real, 0.0),
            // The pour alone pushes an unsoaked blob through by 2.98 s (the
            // no_absorption control); the blob must have soaked to count.
            Check::at_least("most_water_held_kg", wet.most_water, MIN_WATER_HELD_KG),
            Check::reported("smallest_fluid_particle_share", wet.smallest),
        ],
    ))
}
