//! `leaks` case (issue 4, VALIDATION.md "No leaks"): a 0.3 m block of water
//! dropped from 0.2 m onto a cloth
//! pinned along its four edges (a trampoline) sags it and must stay on top:
//! a fluid particle seen above the cloth inside its frame and, 10 steps later,
//! more than a spacing below it (the cloth height under a particle is that of
//! the nearest cloth particle in the horizontal plane) has gone through it;
//! water spilling over the frame and running back under it on the floor does not
//! count. Without the explicit
//! collision handling of Eq 4.13–4.14 this case leaks (110 particles measured).

use super::{CaseReport, Check};
use crate::particles::Phase;
use crate::scene::Scene;
use crate::{Real, Simulation};
use std::collections::{BTreeSet, HashMap};
use std::time::Instant;

const SCENE: &str = r#"
name = "leaks"
[solver]
particle_spacing_m = 0.02
[materials.water]
kind = "fluid"
speed_of_sound_m_s = 30.0
[materials.water.viscosity_monaghan1992]
alpha = 0.1
[materials.linen]
kind = "cloth"
rest_density_kg_m3 = 300.0
[materials.linen.cloth_lenaerts2009]
stretch_stiffness_n_m = 3000.0
damping_ratio = 0.5
[[bodies]]
material = "linen"
shape = { sheet = { corner = [0.0, 0.3, 0.0], edge_u = [0.4, 0.0, 0.0], edge_v = [0.0, 0.0, 0.4] } }
pinned = [
    { box = { min = [-1.0, 0.0, -1.0], max = [0.01, 1.0, 1.0] } },
    { box = { min = [0.39, 0.0, -1.0], max = [1.0, 1.0, 1.0] } },
    { box = { min = [-1.0, 0.0, -1.0], max = [1.0, 1.0, 0.01] } },
    { box = { min = [-1.0, 0.0, 0.39], max = [1.0, 1.0, 1.0] } },
]
[[bodies]]
material = "water"
shape = { box = { min = [0.06, 0.5, 0.06], max = [0.34, 0.8, 0.34] } }
[[colliders]]
plane = { point = [0.0, 0.0, 0.0], normal = [0.0, 1.0, 0.0] }
"#;

pub const DURATION_S: Real = 1.0;

/// Which side of the cloth every fluid particle inside the frame is on now:
/// `Some(true)` above the nearest cloth particle in the horizontal plane,
/// `Some(false)` more than a spacing below it, `None` in between.
fn sides(sim: &Simulation, dx: Real) -> HashMap<u32, Option<bool>> {
    let p = &sim.particles;
    let key = |x: &crate::Vec3| ((x.x / dx).round() as i64, (x.z / dx).round() as i64);
    let mut cloth: HashMap<(i64, i64), Real> = HashMap::new();
    for i in (0..p.len()).filter(|&i| p.phase[i] == Phase::Shell) {
        let y = cloth.entry(key(&p.x[i])).or_insert(Real::MAX);
        *y = y.min(p.x[i].y);
    }
    (0..p.len())
        .filter(|&i| p.phase[i] == Phase::Fluid)
        .filter(|&i| (0.02..0.38).contains(&p.x[i].x) && (0.02..0.38).contains(&p.x[i].z))
        .filter_map(|i| {
            let y = *cloth.get(&key(&p.x[i]))?;
            let side = if p.x[i].y > y {
                Some(true)
            } else if p.x[i].y < y - dx {
                Some(false)
            } else {
                None
            };
            Some((p.id[i], side))
        })
        .collect()
}

pub fn run() -> Result<CaseReport, String> {
    let scene = Scene::parse(SCENE, "validation:leaks").map_err(|e| e.to_string())?;
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    let dx = sim.settings.particle_spacing_m;
    let start = Instant::now();
    let mut leaked = BTreeSet::new();
    let mut last_side: HashMap<u32, bool> = HashMap::new();
    let mut deepest_sag: Real = 0.0;
    while sim.time_s() < DURATION_S {
        sim.step().map_err(|e| e.to_string())?;
        if sim.step_count() % 10 == 0 {
            // The last side each particle was seen on while it stayed inside the
            // frame; above then and below now: it went through.
            let now = sides(&sim, dx);
            last_side.retain(|id, _| now.contains_key(id));
            for (id, side) in now {
                match (side, last_side.get(&id)) {
                    (Some(false), Some(true)) => {
                        leaked.insert(id);
                    }
                    (Some(s), _) => {
                        last_side.insert(id, s);
                    }
                    (None, _) => {}
                }
            }
            let p = &sim.particles;
            let lowest =
                (0..p.len()).filter(|&i| p.phase[i] == Phase::Shell).map(|i| p.x[i].y).fold(Real::MAX, Real::min);
            deepest_sag = deepest_sag.max(0.3 - lowest);
        }
    }
    Ok(CaseReport::from_checks(
        "leaks",
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!("fluid particles that cross a cloth pinned on its edges under dropped water, {DURATION_S} s: 0"),
        vec![
            Check::bounded("leaked_particles", leaked.len() as Real, 0.0),
            Check::reported("deepest_sag_m", deepest_sag),
        ],
    ))
}
