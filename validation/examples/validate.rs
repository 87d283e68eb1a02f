//! Validation cases without the node (a quick loop while working on a model):
//! `cargo run --release -p soak-validation --example validate -- CASE…`. `soak validate`
//! is the full tool (JSON, threads, every case by default).

fn main() {
    let names: Vec<String> = std::env::args().skip(1).collect();
    if names.is_empty() {
        eprintln!("usage: validate CASE…; cases: {}", soak_validation::case_names().collect::<Vec<_>>().join(", "));
        std::process::exit(2);
    }
    for name in &names {
        match soak_validation::run_case(name) {
            Ok(r) => {
                println!(
                    "{}: {} ({} particles, {} steps, {:.1} s)",
                    r.name,
                    if r.passed { "pass" } else { "FAIL" },
                    r.particles,
                    r.steps,
                    r.wall_s
                );
                for (metric, value) in &r.metrics {
                    println!("  {metric} = {value:.6e}");
                }
            }
            Err(e) => println!("{name}: error: {e}"),
        }
    }
}
