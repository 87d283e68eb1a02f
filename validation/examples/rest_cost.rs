//! The a = 2 column of `sand_collapse` while it flows and once at rest, per
//! stage: `cargo run --release -p soak-validation --example rest_cost -- [DX]`.
//! `REST_ONLY=1` runs to the resting window and then 2 s of it (for a profiler).
use soak_core::behaviours::sand_zhu2005::SandZhu2005;
use soak_core::pipeline::Stage;
use soak_core::Simulation;
use soak_validation::granular_collapse::collapse_scene;

/// Milliseconds per step of every stage over [from, until), and of the whole step.
fn window(sim: &mut Simulation, from: f64, until: f64) -> (Vec<f64>, f64, usize) {
    while sim.time_s() < from {
        sim.step().expect("step");
    }
    let (start, first) = (std::time::Instant::now(), sim.step_count());
    let mut stages = vec![0.0; Stage::COUNT];
    while sim.time_s() < until {
        sim.step().expect("step");
        for (k, s) in Stage::ALL.iter().enumerate() {
            stages[k] += sim.diagnostics().stage_time(*s);
        }
    }
    let steps = (sim.step_count() - first) as usize;
    let per = |t: f64| 1e3 * t / steps.max(1) as f64;
    (stages.into_iter().map(per).collect(), per(start.elapsed().as_secs_f64()), steps)
}

fn main() {
    let dx: f64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(0.0075);
    let mut sim = collapse_scene(2.0, dx, false).expect("scene").instantiate().expect("instantiate");
    let windows: &[(&str, f64, f64)] = if std::env::var("REST_ONLY").is_ok() {
        &[("resting", 1.2, 3.2)]
    } else {
        &[("flowing", 0.0, 0.3), ("resting", 1.2, 1.4)]
    };
    for &(name, from, until) in windows {
        let (stages, total, steps) = window(&mut sim, from, until);
        let sand = sim.behaviour::<SandZhu2005>();
        let (rigid, still) = sand.map_or((0, 0), |s| (s.rigid_particles(), s.asleep_particles()));
        println!(
            "{name}: {total:.3} ms/step over {steps} steps, {rigid}/{} rigid, {still} asleep, vmax {:.4}",
            sim.particles.len(),
            sim.diagnostics().max_speed_m_s
        );
        let mut speeds: Vec<f64> = sim.particles.v.iter().map(|v| v.norm()).collect();
        speeds.sort_by(f64::total_cmp);
        let q = |f: f64| speeds[((speeds.len() - 1) as f64 * f) as usize];
        println!("  speed quantiles 50/90/99 %: {:.2e} {:.2e} {:.2e} m/s", q(0.5), q(0.9), q(0.99));
        for (s, t) in Stage::ALL.iter().zip(&stages) {
            println!("  {s:?}: {t:.3}");
        }
    }
}
