//! `cloth_wringing` case (issue 5, Fig 6.8 bottom: "twisting a wet cloth causes
//! the fluid to flow out of the reduced pore space"): the built-in
//! `wrung_cloth` (S = 0.8, two grips turning the short edges once each way in
//! 2 s), and the same cloth hanging between grips that do not move. Reported:
//! the share of the cloth's water out as free water after 2.5 s in both runs
//! (the thesis measured ≈ 80 % out of its twisted cloth); bounded: wringing must
//! press out more than hanging still lets drip by at least [`MIN_MARGIN`], the
//! total must stay exact, and no value may turn non-finite (that stops a step
//! with an error, which fails the case).

use super::porous_mass::WaterWatch;
use super::{CaseReport, Check};
use soak_core::behaviours::holds::HoldKeys;
use soak_core::scene::builtin_text;
use soak_core::{Real, Simulation};
use std::time::Instant;

const DURATION_S: Real = 2.5;
pub const MIN_MARGIN: Real = 0.1;
pub const MAX_DRIFT: Real = 1e-12;

/// Share of the water out, largest relative drift of the total, smallest fluid particle.
fn wring(mut sim: Simulation) -> Result<(Real, Real, Real, u64), String> {
    let mut watch = WaterWatch::new(&sim);
    while sim.time_s() < DURATION_S {
        watch.step(&mut sim)?;
    }
    Ok((sim.particles.free_fluid_mass_kg() / watch.total, watch.drift, watch.smallest, sim.step_count()))
}

pub fn run() -> Result<CaseReport, String> {
    let text = builtin_text("wrung_cloth").ok_or("missing built-in scene wrung_cloth")?;
    let wrung = super::parse_scene(text, "wrung_cloth").map_err(|e| e.to_string())?;
    let mut still = wrung.clone();
    for body in &mut still.bodies {
        let grips = body.get_mut().params_mut::<HoldKeys>().map_or(&mut [][..], |h| &mut h.grips[..]);
        for grip in grips {
            grip.velocity_m_s = Default::default();
            grip.angular_velocity_rad_s = Default::default();
        }
    }
    let start = Instant::now();
    let particles = wrung.instantiate().map_err(|e| e.to_string())?.particles.len();
    let (out_wrung, drift_wrung, smallest, steps_wrung) = wring(wrung.instantiate().map_err(|e| e.to_string())?)?;
    let (out_still, drift_still, _, steps_still) = wring(still.instantiate().map_err(|e| e.to_string())?)?;
    Ok(CaseReport::from_checks(
        "cloth_wringing",
        particles,
        steps_wrung + steps_still,
        start.elapsed().as_secs_f64(),
        format!(
            "a cloth at S = 0.8 wrung by two grips for {DURATION_S} s against the same cloth hanging still: ≥ {MIN_MARGIN} more of its water out (thesis ≈ 0.8 out), total exact to {MAX_DRIFT:e}"
        ),
        vec![
            Check::reported("wrung_out_share", out_wrung),
            Check::reported("hanging_out_share", out_still),
            Check::bounded("margin_shortfall", (MIN_MARGIN - (out_wrung - out_still)).max(0.0), 0.0),
            Check::bounded("mass_drift_rel", drift_wrung.max(drift_still), MAX_DRIFT),
            Check::reported("smallest_fluid_particle_share", smallest),
        ],
    ))
}
