//! Scratch: a built-in scene's state after a time, as one hash of every
//! particle's position and velocity bits (to check that a speed change kept
//! the physics bit for bit): `state_hash SCENE END_S [KEY=VALUE ...]`.
use std::hash::{Hash, Hasher};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (name, end) = (&args[0], args[1].parse::<f64>().expect("END_S"));
    let text = soak_core::scene::builtin_text(name).expect("a built-in scene");
    let scene = soak_core::scene::Scene::parse_with_overrides(text, name, &args[2..]).expect("scene");
    let mut sim = scene.instantiate().expect("instantiate");
    while sim.time_s() < end as soak_core::Real {
        sim.step().expect("step");
    }
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    let p = &sim.particles;
    for i in 0..p.len() {
        p.id[i].hash(&mut hasher);
        for c in p.x[i].iter().chain(p.v[i].iter()) {
            c.to_bits().hash(&mut hasher);
        }
    }
    println!("{name}: {} steps, {} particles, state {:016x}", sim.step_count(), p.len(), hasher.finish());
}
