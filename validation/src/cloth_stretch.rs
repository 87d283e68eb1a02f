//! `cloth_stretch` case (issue 4): a cloth dropped on a sphere (the cloth of
//! thesis Fig 4.4) drapes over it; its bonds may not stretch by more than
//! 10 % at any time. Distance-only reference neighbourhoods (4.4.2) resist
//! stretching and leave bending free.

use super::{CaseReport, Check};
use soak_core::Real;
use std::time::Instant;

const SCENE: &str = r#"
name = "cloth_stretch"
[solver]
particle_spacing_m = 0.02
[materials.linen]
kind = "cloth"
rest_density_kg_m3 = 300.0
[materials.linen.cloth_lenaerts2009]
stretch_stiffness_n_m = 2000.0
damping_ratio = 0.5
[[bodies]]
material = "linen"
shape = { sheet = { corner = [0.0, 0.45, 0.0], edge_u = [0.5, 0.0, 0.0], edge_v = [0.0, 0.0, 0.5] } }
[[colliders]]
sphere = { centre = [0.25, 0.25, 0.25], radius_m = 0.12 }
[[colliders]]
plane = { point = [0.0, 0.0, 0.0], normal = [0.0, 1.0, 0.0] }
"#;

pub const DURATION_S: Real = 0.8;
pub const MAX_STRETCH: Real = 0.10;

pub fn run() -> Result<CaseReport, String> {
    let scene = super::parse_scene(SCENE, "validation:cloth_stretch").map_err(|e| e.to_string())?;
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    let start = Instant::now();
    let mut worst: Real = 0.0;
    let mut lowest_centre = Real::MAX;
    let centre_id = {
        let p = &sim.particles;
        (0..p.len())
            .min_by(|&a, &b| {
                let d = |i: usize| (p.x[i].x - 0.25).powi(2) + (p.x[i].z - 0.25).powi(2);
                d(a).total_cmp(&d(b))
            })
            .map(|i| p.id[i])
            .unwrap_or(0)
    };
    while sim.time_s() < DURATION_S {
        sim.step().map_err(|e| e.to_string())?;
        if let Some(cloth) = sim.behaviour::<soak_core::behaviours::cloth_lenaerts2009::ClothLenaerts2009>() {
            worst = worst.max(cloth.max_stretch(&sim.particles));
        }
        if let Some(i) = sim.particles.index_of(centre_id) {
            lowest_centre = lowest_centre.min(sim.particles.x[i].y);
        }
    }
    Ok(CaseReport::from_checks(
        "cloth_stretch",
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!("largest relative bond stretch of a cloth draped on a sphere over {DURATION_S} s: ≤ {MAX_STRETCH}"),
        vec![
            Check::bounded("max_stretch", worst, MAX_STRETCH),
            // The cloth's centre rests on the sphere's top (0.37 m) plus half a spacing.
            Check::reported("lowest_centre_m", lowest_centre),
        ],
    ))
}
