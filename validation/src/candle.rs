//! `candle` case (issue 14, thesis Fig 7.8): the built-in `candle`, wax whose
//! elastic weight follows its temperature, under a flame (a heat source of
//! 600 W) that goes out at 1.5 s. Checked:
//! - the melted mass (wax at or above 330 K, where it is wholly fluid) grows
//!   while the flame burns (`melt_growth_missing` 0 when it grew by at least a
//!   tenth of the wax under the flame);
//! - it stops growing within 0.5 s after the flame is out: after 2.0 s it
//!   never exceeds its value at 2.0 s by more than one particle (`melt_stopped` 1);
//! - energy: the heat the wax gained by the end, Σ m c T then minus at the
//!   start, equals what the flame put in, to 1e-9 of it (`energy_balance_rel`);
//! - conduction: at flame-out, wax that was never inside the flame's box is
//!   warmer than T0 + 1 K over at least one layer of the block's cross-section
//!   (`conducted_layers` ≥ 1). Conduction carries heat √(α t) = 1.2 cm, more
//!   than a spacing, below the flame in 1.5 s; without it only wax the flame
//!   touched warms (the `no_conduction` control: the other checks pass then).
//!
//! The flame puts in less than P t_on (855 J of 900 J): its power goes to
//! the wax inside its box, and none while melted wax has run out of it.

use super::{CaseReport, Check};
use soak_core::behaviours::heat_diffusion_cleary1999::{HeatDiffusionCleary1999, HeatParams, ThermalFields};
use soak_core::scene::builtin_text;
use soak_core::simulation::Simulation;
use soak_core::Real;
use std::time::Instant;

pub const MAX_ENERGY_IMBALANCE: Real = 1e-9;
const MELT_K: Real = 330.0;
const FLAME_OUT_S: Real = 1.5;
const SETTLE_S: Real = 0.5;
const END_S: Real = 3.0;
/// Particles in one layer of the block's 6 × 6 cross-section.
const LAYER_PARTICLES: Real = 36.0;
/// What "warmed by conduction" means here (K above the start).
const WARMED_K: Real = 1.0;

/// Marks the wax inside a flame's box as touched; returns the mass of the
/// untouched wax warmer than its start by [`WARMED_K`].
fn mark_touched_and_weigh_the_rest(
    sim: &Simulation,
    flames: &[soak_core::behaviours::heat_diffusion_cleary1999::HeatSource],
    touched: &mut Vec<bool>,
) -> Real {
    let p = &sim.particles;
    let Some(thermal) = p.block::<ThermalFields>() else { return 0.0 };
    let start_k = sim.materials[0].params::<HeatParams>().map_or(Real::NAN, |h| h.initial_temperature_k.get());
    let mut warmed = 0.0;
    for i in 0..p.len() {
        let id = p.id[i] as usize;
        if id >= touched.len() {
            touched.resize(id + 1, false);
        }
        touched[id] |= flames.iter().any(|f| f.contains(&p.x[i]));
        if !touched[id] && thermal.temperature_k[i] >= start_k + WARMED_K {
            warmed += p.mass[i];
        }
    }
    warmed
}

fn melted_kg(sim: &Simulation) -> Real {
    let p = &sim.particles;
    let t = &p.block::<ThermalFields>().expect("temperatures").temperature_k;
    (0..p.len()).filter(|&i| t[i] >= MELT_K).map(|i| p.mass[i]).sum()
}

pub fn run() -> Result<CaseReport, String> {
    let start = Instant::now();
    let text = builtin_text("candle").ok_or("missing built-in scene candle")?;
    let mut sim =
        super::parse_scene(text, "candle").map_err(|e| e.to_string())?.instantiate().map_err(|e| e.to_string())?;
    let heat = |sim: &Simulation| -> Result<(Real, Real), String> {
        let h = sim.behaviour::<HeatDiffusionCleary1999>().ok_or("no heat conduction")?;
        Ok((h.total_heat_j(&sim.particles), h.energy_in_j()))
    };
    let (q0, _) = heat(&sim)?;
    let particle_kg = sim.materials[0].particle_mass_kg;
    let (mut at_out, mut at_settled, mut after_settled) = (0.0, 0.0, Real::NEG_INFINITY);
    let flames = sim.materials[0].params::<HeatParams>().map(|h| h.sources.clone()).unwrap_or_default();
    let mut touched = vec![false; sim.particles.id.iter().copied().max().map_or(0, |m| m as usize + 1)];
    let mut conducted_kg = 0.0;
    // The largest |ΔQ − E_in| over the run (J): Q sums 10⁴-J terms, so each reading carries ~1e-9 J of rounding.
    let mut largest_imbalance_j: Real = 0.0;
    while sim.time_s() < END_S {
        sim.step().map_err(|e| e.to_string())?;
        let (q, energy_in) = heat(&sim)?;
        largest_imbalance_j = largest_imbalance_j.max(((q - q0) - energy_in).abs());
        let t = sim.time_s();
        let melted = melted_kg(&sim);
        if t <= FLAME_OUT_S {
            at_out = melted;
            conducted_kg = mark_touched_and_weigh_the_rest(&sim, &flames, &mut touched);
        } else if t <= FLAME_OUT_S + SETTLE_S {
            at_settled = melted;
        } else {
            after_settled = after_settled.max(melted);
        }
    }
    let (q, energy_in) = heat(&sim)?;
    let imbalance = ((q - q0) - energy_in).abs() / energy_in.abs();
    // The wax under the flame: 6 × 2 layers of 6 × 6 at 0.01 m (the source box).
    let under_flame_kg = 72.0 * particle_kg;
    let grew = at_out >= 0.1 * under_flame_kg;
    let layer_kg = LAYER_PARTICLES * particle_kg;
    let stopped = after_settled <= at_settled + particle_kg;
    Ok(CaseReport::from_checks(
        "candle",
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!(
            "wax melting under a flame that goes out at {FLAME_OUT_S} s: the melted mass grows, stops growing within {SETTLE_S} s, heat gained = heat put in to {MAX_ENERGY_IMBALANCE:e}"
        ),
        vec![
            Check::bounded("melt_growth_missing", if grew { 0.0 } else { 1.0 }, 0.0),
            Check::bounded("melt_not_stopped", if stopped { 0.0 } else { 1.0 }, 0.0),
            Check::reported("melt_stopped", if stopped { 1.0 } else { 0.0 }),
            Check::bounded("energy_balance_rel", imbalance, MAX_ENERGY_IMBALANCE),
            Check::reported("largest_imbalance_j", largest_imbalance_j),
            Check::reported("energy_in_j", energy_in),
            Check::reported("melted_at_flame_out_kg", at_out),
            Check::reported("melted_settled_kg", at_settled),
            Check::reported("melted_later_max_kg", after_settled),
            Check::at_least("conducted_layers", conducted_kg / layer_kg, 1.0),
        ],
    ))
}
