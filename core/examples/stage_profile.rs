//! Scratch: per-stage wall time and iterations of a built-in scene.
use soak_core::pipeline::Stage;
fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = &args[0];
    let end: f64 = args[1].parse().unwrap();
    let overrides: Vec<String> = args.iter().skip(2).cloned().collect();
    let text = soak_core::scene::builtin_text(name).unwrap();
    let scene = soak_core::scene::Scene::parse_with_overrides(text, name, &overrides).unwrap();
    let mut sim = scene.instantiate().unwrap();
    let mut stages = [0.0f64; Stage::COUNT];
    let (mut dit, mut vit) = (0u64, 0u64);
    let t0 = std::time::Instant::now();
    while sim.time_s() < end {
        let d = sim.step().unwrap();
        for (s, t) in stages.iter_mut().zip(d.stage_seconds) {
            *s += t;
        }
        if let Some(r) = d.solver {
            dit += r.density.iterations as u64;
            vit += r.divergence.iterations as u64;
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    let n = sim.step_count() as f64;
    println!(
        "{name}: {} particles, {} steps, wall {:.2} s ({:.2} s per sim s), it/step {:.1}+{:.1}, pairs {}",
        sim.particles.len(),
        sim.step_count(),
        wall,
        wall / end,
        dit as f64 / n,
        vit as f64 / n,
        sim.diagnostics().neighbour_pairs
    );
    for (s, t) in Stage::ALL.iter().zip(stages) {
        if t > 0.005 {
            println!("  {:14} {:7.3} s  {:6.2} ms/step", s.name(), t, 1000.0 * t / n);
        }
    }
}
