//! How `[output.surface]`'s defaults were chosen: the resting column (0.5 s)
//! and the dam break after impact (0.45 s), meshed at a grid of iso
//! thresholds, smoothing passes and cube sizes, each with its volume error
//! against Σ m/ρ0 and its mesh time:
//! `cargo run --release -p soak-validation --example surface_sweep`.
use soak_core::scene::ranges::Ranged;
use soak_core::scene::SurfaceSpec;
use soak_core::{real_to_f64, Scene};
use soak_surface::{surface_materials, Mesher, SurfaceParticles};
use std::time::Instant;

fn frame(name: &str, t: f64) -> (SurfaceParticles, f64, f64, Vec<soak_core::materials::Material>) {
    let text = soak_core::scene::builtin_text(name).expect("built-in scene");
    let scene = Scene::parse(text, name).expect("scene");
    let mut sim = scene.instantiate().expect("simulation");
    while real_to_f64(sim.time_s()) < t {
        sim.step().expect("step");
    }
    let p = &sim.particles;
    let volume: f64 =
        (0..p.len()).map(|i| real_to_f64(p.mass[i] / sim.materials[p.material[i] as usize].rest_density_kg_m3)).sum();
    (SurfaceParticles::of_simulation(&sim), volume, real_to_f64(sim.settings.particle_spacing_m), sim.materials.clone())
}

fn main() {
    let frames = [frame("hydrostatic", 0.5), frame("dam_break", 0.45)];
    println!("iso  smooth cube | column vol %  dam vol %  | ms (column, dam)");
    for iso in [0.5, 0.55, 0.6] {
        for smoothing in [0.0, 5.0, 15.0] {
            for cube in [0.5, 0.75] {
                let spec = SurfaceSpec {
                    iso_threshold: Ranged::new(iso),
                    smoothing_iterations: Ranged::new(smoothing),
                    cube_size: Ranged::new(cube),
                    ..SurfaceSpec::default()
                };
                let mut row = format!("{iso:.2} {smoothing:>6} {cube:>4} |");
                let mut times = String::new();
                for (particles, volume, dx, materials) in &frames {
                    let mut mesher = Mesher::new(spec.clone(), *dx, surface_materials(materials, &spec));
                    let start = Instant::now();
                    let meshes = mesher.mesh(particles).expect("mesh");
                    times += &format!(" {:.0}", start.elapsed().as_secs_f64() * 1e3);
                    let enclosed: f64 = meshes.iter().map(|m| m.enclosed_volume()).sum();
                    row += &format!(" {:+9.2}", 100.0 * (enclosed / volume - 1.0));
                }
                println!("{row}  |{times}");
            }
        }
    }
}
