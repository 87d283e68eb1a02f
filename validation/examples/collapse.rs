//! One planar column collapse of the `sand_collapse` scene at any aspect ratio:
//! `cargo run --release -p soak-validation --example collapse -- A [DX] [frictionless]`
//! prints its runout and final height against Lube et al. 2005.
use soak_validation::granular_collapse::{collapse_scene, lube_height, lube_runout, run_collapse};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let a: f64 = args.first().and_then(|s| s.parse().ok()).unwrap_or(2.0);
    let dx: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(0.005);
    let frictionless = args.get(2).is_some_and(|s| s == "frictionless");
    let start = std::time::Instant::now();
    let result = collapse_scene(a, dx, frictionless).and_then(|scene| run_collapse(&scene, a));
    match result {
        Ok(c) => println!(
            "a = {a}, dx = {dx}: runout {:.3} (Lube {:.3}), height {:.3} (Lube {:.3}), at rest at {:.2} s; {} particles, {} steps, {:.1} s",
            c.runout,
            lube_runout(a),
            c.height,
            lube_height(a),
            c.stopped_s,
            c.particles,
            c.steps,
            start.elapsed().as_secs_f64()
        ),
        Err(e) => {
            eprintln!("collapse: {e}");
            std::process::exit(1);
        }
    }
}
