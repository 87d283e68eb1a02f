//! Scratch: the neighbour stage's parts, timed one by one on a built-in
//! scene's particles after END_S: `neighbour_profile SCENE END_S [REPEATS]`.
use soak_core::neighbours::{zorder_permutation, GridSearch, PairLists, PointSet};
use soak_core::particles::PermuteScratch;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (name, end) = (&args[0], args[1].parse::<f64>().expect("END_S"));
    let repeats: u32 = args.get(2).map_or(50, |r| r.parse().expect("REPEATS"));
    let text = soak_core::scene::builtin_text(name).expect("a built-in scene");
    let mut sim = soak_core::scene::Scene::parse(text, name).expect("scene").instantiate().expect("instantiate");
    while sim.time_s() < end as soak_core::Real {
        sim.step().expect("step");
    }
    let h = sim.particles.max_h();
    let mut scratch = PermuteScratch::default();
    let (mut grid, mut pairs) = (GridSearch::default(), PairLists::default());
    let mut seconds = [0.0f64; 4];
    for _ in 0..repeats {
        let t = Instant::now();
        let order = zorder_permutation(&sim.particles.x, &sim.particles.id, h);
        seconds[0] += t.elapsed().as_secs_f64();
        let t = Instant::now();
        sim.particles.permute(&order, &mut scratch);
        seconds[1] += t.elapsed().as_secs_f64();
        let set = PointSet { x: &sim.particles.x, h: &sim.particles.h };
        let t = Instant::now();
        grid.build(set, h);
        seconds[2] += t.elapsed().as_secs_f64();
        let t = Instant::now();
        grid.query_pairs(set, set, true, &mut pairs);
        seconds[3] += t.elapsed().as_secs_f64();
    }
    let n = sim.particles.len();
    println!("{name}: {n} particles, {} pairs", pairs.pair_count());
    for (part, s) in ["z-order sort", "permute", "grid build", "query"].iter().zip(seconds) {
        println!("  {part:14} {:7.3} ms", 1000.0 * s / repeats as f64);
    }
}
