//! `heterogeneous_tank` case (VALIDATION.md "Thesis behaviours", Fig 6.7): the
//! built-in `heterogeneous_tank`, a porous tank with an S-shaped channel 500×
//! more permeable than the rest and water on top. The channel must carry the
//! water to the bottom first: the metric `ordering_held` is 1 when the channel's
//! part of the bottom layer (y < 2 cm) reaches mean saturation 0.5 before the
//! rest's part does (the rest may not reach it in the run). Both arrival times,
//! the arrival of each region as a whole, and the saturations at the end are
//! in the report.

use super::{CaseReport, Check};
use soak_core::behaviours::porous_lenaerts2009::saturation_and_wetness;
use soak_core::behaviours::porous_lenaerts2009::PorousFields;
use soak_core::particles::Phase;
use soak_core::scene::builtin_text;
use soak_core::{Real, Simulation};
use std::time::Instant;

const DURATION_S: Real = 2.0;
const SATURATED: Real = 0.5;
/// Channel particles have the higher permeability (1e-9 against 2e-12 m²).
const CHANNEL_PERMEABILITY_ABOVE: Real = 1e-10;
/// The bottom layer: below this height (m).
const BOTTOM_M: Real = 0.02;

/// Mean saturations: [channel, rest, channel's bottom layer, rest's bottom layer].
fn saturations(sim: &Simulation) -> [Real; 4] {
    let p = &sim.particles;
    let porous = p.optional.block::<PorousFields>().expect("porous tank");
    let mut sums = [(0.0, 0usize); 4];
    for i in (0..p.len()).filter(|&i| p.phase[i] != Phase::Fluid && porous.porosity[i] > 0.0) {
        let (s, _) = saturation_and_wetness(p, &sim.materials, i);
        let region = if porous.permeability_m2[i] > CHANNEL_PERMEABILITY_ABOVE { 0 } else { 1 };
        sums[region].0 += s;
        sums[region].1 += 1;
        if p.x[i].y < BOTTOM_M {
            sums[region + 2].0 += s;
            sums[region + 2].1 += 1;
        }
    }
    sums.map(|(s, n)| if n > 0 { s / n as Real } else { 0.0 })
}

pub fn run() -> Result<CaseReport, String> {
    let text = builtin_text("heterogeneous_tank").ok_or("missing built-in scene heterogeneous_tank")?;
    let mut sim = super::parse_scene(text, "heterogeneous_tank")
        .map_err(|e| e.to_string())?
        .instantiate()
        .map_err(|e| e.to_string())?;
    let start = Instant::now();
    // First time each of the four means reaches SATURATED.
    let mut at: [Option<Real>; 4] = [None; 4];
    while sim.time_s() < DURATION_S && at[3].is_none() {
        sim.step().map_err(|e| e.to_string())?;
        if sim.step_count() % 20 != 0 {
            continue;
        }
        let t = sim.time_s();
        for (k, s) in saturations(&sim).into_iter().enumerate() {
            at[k] = at[k].or((s >= SATURATED).then_some(t));
        }
    }
    let end = saturations(&sim);
    let held = match (at[2], at[3]) {
        (Some(channel), Some(rest)) => channel < rest,
        (Some(_), None) => true,
        _ => false,
    };
    let never = |t: Option<Real>| t.unwrap_or(Real::INFINITY);
    Ok(CaseReport::from_checks(
        "heterogeneous_tank",
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!(
            "the 500× more permeable S channel brings water to the bottom layer (mean S {SATURATED}) before the rest (Fig 6.7); within {DURATION_S} s"
        ),
        vec![
            Check::reported("ordering_held", held as u8 as Real),
            Check::bounded("ordering_failed", (!held) as u8 as Real, 0.0),
            Check::reported("channel_bottom_saturated_at_s", never(at[2])),
            Check::reported("rest_bottom_saturated_at_s", never(at[3])),
            Check::reported("channel_saturated_at_s", never(at[0])),
            Check::reported("rest_saturated_at_s", never(at[1])),
            Check::reported("channel_saturation_end", end[0]),
            Check::reported("rest_saturation_end", end[1]),
            Check::reported("channel_bottom_saturation_end", end[2]),
            Check::reported("rest_bottom_saturation_end", end[3]),
            Check::reported("simulated_s", sim.time_s()),
        ],
    ))
}
