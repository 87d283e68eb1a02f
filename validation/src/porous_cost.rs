//! `porous_cost` case: what porous flow costs per simulated second (the thesis
//! reports +9 % total time). The built-in `four_sponges` at half its spacing
//! (7600 particles), once as it is and once with every `porous_lenaerts2009`
//! table taken out, so the sponges are plain elastic bodies standing in the
//! same pool.
//!
//! Both runs take [`WARM_UP_S`] of untimed simulation, then [`ROUNDS`]
//! alternating rounds of [`ROUND_S`] simulated seconds each (alternating, so a
//! busy moment of the machine hits both). The window is one in which the
//! sponges go on absorbing (the absorbed water must grow inside it by
//! [`MIN_ABSORBED_GROWTH`] of the water), past the first filling: until
//! 2026-12-20 it was the first 0.06 s (1.78–1.84 there). Measured over
//! 0.1–0.3 s: 5.06–5.88, 57–61 against 10–11 ms per step at the same Δt,
//! while every pair took the sub-steps the fastest-filling particle needs;
//! 2.99 (33 against 11 ms) since only the region of the particles whose own
//! bound is short takes them (2026-12-24, `local.rs` of the porous model:
//! about 11 sub-steps per exchange over 1200 of 6900 particles, and one full
//! evaluation of the rates each step). The figure, `cost_ratio_per_sim_s`,
//! is the wall time to simulate the same interval with porous flow over
//! without: it counts the exchange, the small particles absorption makes and
//! the step they need. Per particle-step and per step are reported beside it,
//! with both particle counts and the ratio of the mean steps.

use super::{CaseReport, Check};
use soak_core::behaviours::porous_lenaerts2009::absorbed_mass_kg;
use soak_core::scene::{builtin_text, Scene};
use soak_core::{Real, Simulation};
use std::time::Instant;

/// Largest accepted wall time with porous flow over without, per simulated second.
pub const MAX_COST_RATIO: Real = 1.25;
const SPACING_M: &str = "solver.particle_spacing_m=0.005";
const WARM_UP_S: Real = 0.1;
const ROUNDS: usize = 5;
const ROUND_S: Real = 0.04;
/// The least growth of the absorbed share of the water over the timed window
/// (0.23 → 0.41 measured, 2026-12-20).
const MIN_ABSORBED_GROWTH: Real = 0.05;

/// Accumulated timing of one of the two runs.
#[derive(Default)]
struct Timing {
    wall_s: f64,
    steps: u64,
    particle_steps: f64,
    simulated_s: Real,
}

impl Timing {
    fn round(&mut self, sim: &mut Simulation, until_s: Real) -> Result<(), String> {
        let t0 = sim.time_s();
        let start = Instant::now();
        while sim.time_s() < until_s {
            sim.step().map_err(|e| e.to_string())?;
            self.particle_steps += sim.particles.len() as f64;
            self.steps += 1;
        }
        self.wall_s += start.elapsed().as_secs_f64();
        self.simulated_s += sim.time_s() - t0;
        Ok(())
    }

    fn per_simulated_s(&self) -> f64 {
        self.wall_s / soak_core::real_to_f64(self.simulated_s)
    }

    fn per_particle_step_s(&self) -> f64 {
        self.wall_s / self.particle_steps
    }

    fn per_step_s(&self) -> f64 {
        self.wall_s / self.steps as f64
    }
}

/// The scene with and without porous flow.
fn scenes() -> Result<(Scene, Scene), String> {
    let text = builtin_text("four_sponges").ok_or("missing built-in scene four_sponges")?;
    let porous = super::parse_scene_with(text, "four_sponges", &[SPACING_M.to_string()]).map_err(|e| e.to_string())?;
    let mut plain = porous.clone();
    for material in plain.materials.values_mut() {
        material.methods.retain(|t| t.method != "porous_lenaerts2009");
    }
    Ok((porous, plain))
}

pub fn run() -> Result<CaseReport, String> {
    let (porous_scene, plain_scene) = scenes()?;
    let mut porous = porous_scene.instantiate().map_err(|e| e.to_string())?;
    let mut plain = plain_scene.instantiate().map_err(|e| e.to_string())?;
    let start = Instant::now();
    for sim in [&mut porous, &mut plain] {
        while sim.time_s() < WARM_UP_S {
            sim.step().map_err(|e| e.to_string())?;
        }
    }
    let water = super::porous_mass::water_total;
    let absorbed_at_start = absorbed_mass_kg(&porous.particles) / water(&porous);
    let (mut with, mut without) = (Timing::default(), Timing::default());
    for k in 1..=ROUNDS {
        let until = WARM_UP_S + k as Real * ROUND_S;
        with.round(&mut porous, until)?;
        without.round(&mut plain, until)?;
    }
    let absorbed_growth = absorbed_mass_kg(&porous.particles) / water(&porous) - absorbed_at_start;
    let cost_ratio = with.per_simulated_s() / without.per_simulated_s();
    let overhead = with.per_particle_step_s() / without.per_particle_step_s() - 1.0;
    let mean_dt = |t: &Timing| t.simulated_s / t.steps as Real;
    Ok(CaseReport::from_checks(
        "porous_cost",
        porous.particles.len(),
        with.steps + without.steps,
        start.elapsed().as_secs_f64(),
        format!(
            "four_sponges at 5 mm with porous flow against the same particles as plain elastic, from {WARM_UP_S} s for {} s while the sponges absorb: ≤ {MAX_COST_RATIO}× the wall time per simulated second (thesis: +9 % total time)",
            ROUNDS as Real * ROUND_S
        ),
        vec![
            Check::bounded("cost_ratio_per_sim_s", cost_ratio as Real, MAX_COST_RATIO),
            Check::at_least("absorbed_share_growth", absorbed_growth, MIN_ABSORBED_GROWTH),
            Check::reported("absorbed_share_at_start", absorbed_at_start),
            Check::reported("overhead_rel_per_particle_step", overhead as Real),
            Check::reported("porous_us_per_particle_step", 1e6 * with.per_particle_step_s() as Real),
            Check::reported("plain_us_per_particle_step", 1e6 * without.per_particle_step_s() as Real),
            Check::reported("porous_ms_per_step", 1e3 * with.per_step_s() as Real),
            Check::reported("plain_ms_per_step", 1e3 * without.per_step_s() as Real),
            Check::reported("porous_particles", porous.particles.len() as Real),
            Check::reported("plain_particles", plain.particles.len() as Real),
            Check::reported("dt_ratio", mean_dt(&with) / mean_dt(&without)),
            Check::reported("porous_neighbour_rebuilds", porous.neighbour_rebuilds() as Real),
            Check::reported("plain_neighbour_rebuilds", plain.neighbour_rebuilds() as Real),
        ],
    ))
}
