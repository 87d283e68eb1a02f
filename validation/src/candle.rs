//! `candle` case (issue 14, thesis Fig 7.8): the built-in `candle`, wax whose
//! elastic weight follows its temperature, under a flame (a heat source of
//! 600 W) that goes out at 1.5 s. Checked:
//! - the melted mass (wax at or above 330 K, where it is wholly fluid) grows
//!   while the flame burns (`melt_growth_missing` 0 when it grew by at least a
//!   tenth of the wax under the flame);
//! - after the flame is out, the heat above the melting point,
//!   H(t) = Σ m c max(T − T_m, 0), never rises from one step to the next
//!   (`excess_heat_rise` ≤ 1e-9 of its value at flame-out), and the melted
//!   mass never exceeds what the heat the wax holds at flame-out can melt
//!   (`melt_over_heat_bound` ≤ 1); both below;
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
//!
//! Why melting goes on after flame-out, and the bound on it. The model has
//! no latent heat: wax at 330 K or above is melted, and wax above 330 K when
//! the flame goes out passes its sensible heat to neighbours just below
//! 330 K, which cross it. So the melted mass may grow for a while after
//! flame-out (measured: 0.0704 kg at flame-out, up to 0.0770–0.0799 kg later,
//! depending on the last bits of the run). The earlier bound (at most one
//! particle of growth after 0.5 s) decided on those bits. The bound now is
//! what conduction can do at most. Once no heat enters, the explicit update
//! T_i ← T_i + Δt Σ_j a_ij (T_j − T_i), with m_i c a_ij = m_j c a_ji ≥ 0 and
//! Δt Σ_j a_ij ≤ 1 (its step bound), makes every new temperature a weighted
//! mean of old ones, so Σ_i m_i max(T_i − a, 0) never grows, for every a
//! (Jensen). Every melted particle has T ≥ T_m, so with a = T_m − δ the
//! melted mass M(t) obeys M(t) δ ≤ Σ_i m_i max(T_i(t_out) − T_m + δ, 0), and
//! M(t) ≤ min_δ of the right side over δ: a bound from the temperatures at
//! flame-out alone. The same argument with a = T_m is the first bound: H
//! never rises. Both are smooth in the temperatures, so they do not flip on
//! the last bits of a run. The ceiling is loose (0.14 kg against 0.08 kg
//! melted at most); H is the sharp one: a flame that never goes out (the
//! `flame_stays_lit` control) keeps raising it, and so would a conduction
//! step that is not a weighted mean (too long a Δt, a flux of the wrong sign).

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
/// Rounding slack of the bounds after flame-out (a share of their values at flame-out).
const ROUNDING_SLACK: Real = 1e-9;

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

/// H = Σ m c max(T − T_m, 0): the heat that could still melt wax (J).
fn heat_above_melting_j(sim: &Simulation, heat_capacity: Real) -> Real {
    let p = &sim.particles;
    let t = &p.block::<ThermalFields>().expect("temperatures").temperature_k;
    (0..p.len()).map(|i| p.mass[i] * heat_capacity * (t[i] - MELT_K).max(0.0)).sum()
}

fn melted_kg(sim: &Simulation) -> Real {
    let p = &sim.particles;
    let t = &p.block::<ThermalFields>().expect("temperatures").temperature_k;
    (0..p.len()).filter(|&i| t[i] >= MELT_K).map(|i| p.mass[i]).sum()
}

/// The most wax conduction alone can ever melt from these temperatures:
/// min over δ > 0 of Σ_i m_i max(T_i − T_m + δ, 0) / δ (module docs), over δ
/// from 0.01 K to 100 K in steps of 1 % (the minimum over a finite set of δ
/// is still a bound).
fn melt_ceiling_kg(temperature_k: &[Real], mass: &[Real]) -> Real {
    (0..=1000)
        .map(|k| 0.01 * (1.01 as Real).powi(k))
        .map(|delta| {
            let held: Real = temperature_k.iter().zip(mass).map(|(t, m)| m * (t - MELT_K + delta).max(0.0)).sum();
            held / delta
        })
        .fold(Real::INFINITY, Real::min)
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
    // From the first state at or after flame-out (every later step starts with
    // the flame out): the melt ceiling and H then, the most melted since, and
    // H's largest rise over one step.
    let (mut ceiling_kg, mut melted_since_out_kg): (Option<Real>, Real) = (None, 0.0);
    let heat_capacity = sim.materials[0].params::<HeatParams>().map_or(Real::NAN, |h| h.heat_capacity_j_kg_k.get());
    let (mut excess_at_out_j, mut excess_last_j, mut excess_largest_rise_j): (Real, Real, Real) =
        (Real::NAN, Real::NAN, 0.0);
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
        if ceiling_kg.is_none() && t >= FLAME_OUT_S {
            let temperatures = &sim.particles.block::<ThermalFields>().ok_or("no temperatures")?.temperature_k;
            ceiling_kg = Some(melt_ceiling_kg(temperatures, &sim.particles.mass));
            excess_at_out_j = heat_above_melting_j(&sim, heat_capacity);
            excess_last_j = excess_at_out_j;
        }
        if ceiling_kg.is_some() {
            melted_since_out_kg = melted_since_out_kg.max(melted);
            let excess = heat_above_melting_j(&sim, heat_capacity);
            excess_largest_rise_j = excess_largest_rise_j.max(excess - excess_last_j);
            excess_last_j = excess;
        }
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
    let over_ceiling = ceiling_kg.map_or(Real::INFINITY, |c| melted_since_out_kg / (c * (1.0 + ROUNDING_SLACK)));
    Ok(CaseReport::from_checks(
        "candle",
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!(
            "wax melting under a flame that goes out at {FLAME_OUT_S} s: the melted mass grows, never exceeds after flame-out what the heat held then can melt, heat gained = heat put in to {MAX_ENERGY_IMBALANCE:e}"
        ),
        vec![
            Check::bounded("melt_growth_missing", if grew { 0.0 } else { 1.0 }, 0.0),
            Check::bounded("excess_heat_rise", excess_largest_rise_j / excess_at_out_j, ROUNDING_SLACK),
            Check::reported("excess_heat_at_flame_out_j", excess_at_out_j),
            Check::reported("excess_heat_at_end_j", excess_last_j),
            Check::bounded("melt_over_heat_bound", over_ceiling, 1.0),
            Check::reported("melt_ceiling_kg", ceiling_kg.unwrap_or(Real::NAN)),
            Check::reported("melt_stopped_within_settle", if stopped { 1.0 } else { 0.0 }),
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
