//! Speed against error of the build's `Real` (f64 by default, f32 with
//! `--features f32`) on the dam break: run it in both builds and compare.
//!
//! cargo run --release -p soak-validation --example precision [-- SPACING_M]
//! cargo run --release -p soak-validation --example precision --features f32 [-- SPACING_M]

use soak_core::Real;
use soak_validation::dam_break;

fn main() -> Result<(), String> {
    let spacing: Real = match std::env::args().nth(1) {
        Some(arg) => arg.parse().map_err(|_| format!("spacing {arg:?} is not a number (m)"))?,
        None => 0.025,
    };
    let precision = if std::mem::size_of::<Real>() == 4 { "f32" } else { "f64" };
    for solver in ["wcsph_becker2007", "dfsph_bender2017"] {
        let scene = dam_break::scene(spacing, &[format!("solver.pressure=\"{solver}\"")]).map_err(|e| e.to_string())?;
        let sim = scene.instantiate().map_err(|e| e.to_string())?;
        let run = dam_break::run(sim, dam_break::END_TIME_S)?;
        println!(
            "{precision} {solver} dx {spacing}: {} particles, {} steps, {:.2} s wall per simulated s, \
             {:.3e} particle-steps/s, front RMS {:.3} (M&M) {:.3} (K&O), {} escaped",
            run.particles,
            run.steps,
            run.wall_s_per_simulated_s(),
            run.particle_steps_per_s(),
            run.rms_martin_moyce,
            run.rms_koshizuka_oka,
            run.escaped
        );
    }
    Ok(())
}
