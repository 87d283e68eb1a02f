//! `porous_cost` case (issue 5, "porous flow costs ≤ 15 % of step time
//! compared with the same particles as plain elastic"; the thesis reports
//! +9 %): the built-in `four_sponges` at half its spacing (7600 particles), once
//! as it is and once with every `porous_lenaerts2009` table taken out, so the
//! sponges are plain elastic bodies standing in the same pool.
//!
//! Both runs take [`WARM_UP_STEPS`] untimed steps, then [`ROUNDS`] alternating
//! rounds of [`ROUND_STEPS`] timed steps each (alternating, so a busy moment of
//! the machine hits both). The figure is the wall time per particle-step: the
//! porous run loses the fluid particles it absorbs, and per step it would look
//! cheaper for that alone. Per step is reported too, with both particle counts.
//! The time step is not compared: porous flow adds its own bound and makes
//! small particles (Eq 3.19), which is what it costs per simulated second, not
//! per step; `dt_ratio` reports it.

use super::{CaseReport, Check};
use crate::scene::{builtin_text, Scene};
use crate::{Real, Simulation};
use std::time::Instant;

pub const MAX_OVERHEAD: Real = 0.15;
const SPACING_M: &str = "solver.particle_spacing_m=0.005";
const WARM_UP_STEPS: u64 = 100;
const ROUNDS: usize = 6;
const ROUND_STEPS: u64 = 150;

/// Accumulated timing of one of the two runs.
#[derive(Default)]
struct Timing {
    wall_s: f64,
    steps: u64,
    particle_steps: f64,
    simulated_s: Real,
}

impl Timing {
    fn round(&mut self, sim: &mut Simulation) -> Result<(), String> {
        let t0 = sim.time_s();
        let start = Instant::now();
        for _ in 0..ROUND_STEPS {
            sim.step().map_err(|e| e.to_string())?;
            self.particle_steps += sim.particles.len() as f64;
        }
        self.wall_s += start.elapsed().as_secs_f64();
        self.steps += ROUND_STEPS;
        self.simulated_s += sim.time_s() - t0;
        Ok(())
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
    let porous =
        Scene::parse_with_overrides(text, "four_sponges", &[SPACING_M.to_string()]).map_err(|e| e.to_string())?;
    let mut plain = porous.clone();
    for material in plain.materials.values_mut() {
        material.porous_lenaerts2009 = None;
    }
    Ok((porous, plain))
}

pub fn run() -> Result<CaseReport, String> {
    let (porous_scene, plain_scene) = scenes()?;
    let mut porous = porous_scene.instantiate().map_err(|e| e.to_string())?;
    let mut plain = plain_scene.instantiate().map_err(|e| e.to_string())?;
    let start = Instant::now();
    for sim in [&mut porous, &mut plain] {
        for _ in 0..WARM_UP_STEPS {
            sim.step().map_err(|e| e.to_string())?;
        }
    }
    let (mut with, mut without) = (Timing::default(), Timing::default());
    for _ in 0..ROUNDS {
        with.round(&mut porous)?;
        without.round(&mut plain)?;
    }
    let overhead = with.per_particle_step_s() / without.per_particle_step_s() - 1.0;
    let mean_dt = |t: &Timing| t.simulated_s / t.steps as Real;
    Ok(CaseReport::from_checks(
        "porous_cost",
        porous.particles.len(),
        with.steps + without.steps,
        start.elapsed().as_secs_f64(),
        format!(
            "four_sponges at 5 mm with porous flow against the same particles as plain elastic: ≤ {:.0} % more wall time per particle-step (thesis: +9 %)",
            100.0 * MAX_OVERHEAD
        ),
        vec![
            Check::bounded("overhead_rel", overhead, MAX_OVERHEAD),
            Check::reported("porous_us_per_particle_step", 1e6 * with.per_particle_step_s()),
            Check::reported("plain_us_per_particle_step", 1e6 * without.per_particle_step_s()),
            Check::reported("porous_ms_per_step", 1e3 * with.per_step_s()),
            Check::reported("plain_ms_per_step", 1e3 * without.per_step_s()),
            Check::reported("porous_particles", porous.particles.len() as Real),
            Check::reported("plain_particles", plain.particles.len() as Real),
            Check::reported("dt_ratio", mean_dt(&with) / mean_dt(&without)),
            Check::reported("porous_neighbour_rebuilds", porous.neighbour_rebuilds() as Real),
            Check::reported("plain_neighbour_rebuilds", plain.neighbour_rebuilds() as Real),
        ],
    ))
}
