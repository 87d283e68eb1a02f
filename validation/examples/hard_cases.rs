//! The hard cases of `soak validate hard_cases`, with a step count of your
//! choice, one line each: `cargo run --release -p soak-validation --example hard_cases -- 2000 [CASE…]`.

fn main() {
    let steps: u64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let only: Vec<String> = std::env::args().skip(2).collect();
    for name in
        soak_validation::hard_cases::CASE_NAMES.into_iter().filter(|n| only.is_empty() || only.iter().any(|o| o == n))
    {
        match soak_validation::hard_cases::run_one(name, steps) {
            Ok(r) => println!(
                "{name}: {} particles, {} steps ({:.3} s simulated) in {:.1} s, smallest dt {:.2e} s, outside the tank {}, energy ratio {:.3}, failure {:?}",
                r.particles, r.steps, r.simulated_s, r.wall_s, r.smallest_dt_s, r.outside_tank, r.energy_ratio, r.failure
            ),
            Err(e) => println!("{name}: {e}"),
        }
    }
}
