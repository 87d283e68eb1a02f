//! `solver_survey [T] [SCENE…]`: runs built-in scenes for T s (default 0.5)
//! with each pressure solver and prints, per run, the wall time per simulated
//! second, the steps, the largest speed, the worst compression (largest ρ/ρ0
//! of the water and the share above 1.1 ρ0) and whether it finished, to
//! choose each scene's solver by measurement (README, "Pressure solvers").
fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let end: f64 = args.first().and_then(|s| s.parse().ok()).unwrap_or(0.5);
    let chosen: Vec<&str> = args.iter().skip(1).map(String::as_str).collect();
    for name in soak_core::scene::builtin_names().filter(|n| chosen.is_empty() || chosen.contains(n)) {
        for solver in soak_core::registry::PRESSURE_SOLVERS.iter().map(|s| s.name()) {
            let text = soak_core::scene::builtin_text(name).expect("built-in");
            let set = [format!("solver.pressure=\"{solver}\"")];
            let scene = match soak_core::scene::Scene::parse_with_overrides(text, name, &set) {
                Ok(s) => s,
                Err(e) => {
                    println!("{name:28} {solver:18} refused: {e}");
                    continue;
                }
            };
            let mut sim = scene.instantiate().expect("instantiate");
            let mut worst = soak_validation::compression::Worst::default();
            let (start, mut vmax, mut failure) = (std::time::Instant::now(), 0.0f64, None);
            while sim.time_s() < end {
                if let Err(e) = sim.step() {
                    failure = Some(e.to_string());
                    break;
                }
                worst.sample(&sim);
                vmax = vmax.max(sim.diagnostics().max_speed_m_s);
            }
            let wall = start.elapsed().as_secs_f64();
            println!(
                "{name:28} {solver:18} {:>8.2} s/sim-s {:>6} steps  vmax {vmax:6.2} m/s  max rho {:.3}  piled {:.1e}{}",
                wall / sim.time_s().max(1e-9),
                sim.step_count(),
                worst.largest,
                worst.share,
                failure.map_or(String::new(), |e| format!("  FAILED: {e}"))
            );
        }
    }
}
