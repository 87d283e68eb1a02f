//! Tests of the sand method: wall and body friction, rigid clusters, sleep.

use super::*;
use crate::simulation::Simulation;

/// A sand block 0.1 × 0.04 × 0.06 m sliding at `speed` on a floor of friction `floor`.
fn sliding_block(speed: Real, floor: Real) -> Simulation {
    block_scene(speed, floor, "", "")
}

/// The same block on a static stone slab 0.02 m thick on a smooth floor,
/// with the sand's `solid_friction` µ_s.
fn block_on_slab(speed: Real, solid_friction: Real) -> Simulation {
    let stone = r#"
[materials.stone]
kind = "rigid"
rest_density_kg_m3 = 2500.0
[[bodies]]
material = "stone"
shape = { box = { min = [0.0, 0.0, 0.0], max = [1.0, 0.02, 0.06] } }
motion = "static"
"#;
    block_scene(speed, 0.0, &format!(", solid_friction = {solid_friction}"), stone)
}

fn block_scene(speed: Real, floor: Real, sand_extra: &str, extra: &str) -> Simulation {
    let lift = if extra.is_empty() { 0.0 } else { 0.02 };
    let text = format!(
        r#"
name = "sliding_block"
[solver]
particle_spacing_m = 0.01
[materials.sand]
kind = "granular"
rest_density_kg_m3 = 1600.0
speed_of_sound_m_s = 15.0
sand_zhu2005 = {{ friction_angle_deg = 30.0{sand_extra} }}
[[bodies]]
material = "sand"
shape = {{ box = {{ min = [0.02, {lift}, 0.0], max = [0.12, {top}, 0.06] }} }}
velocity_m_s = [{speed}, 0.0, 0.0]
[[walls]]
container = {{ min = [0.0, 0.0, 0.0], max = [1.0, 0.3, 0.06], floor_friction = {floor} }}
{extra}"#,
        top = lift + 0.04
    );
    crate::Scene::parse(&text, "sliding_block").unwrap().instantiate().unwrap()
}

fn sand_centre_x(sim: &Simulation) -> Real {
    let p = &sim.particles;
    let sand: Vec<usize> = (0..p.len()).filter(|&i| p.phase[i] == crate::particles::Phase::Granular).collect();
    sand.iter().map(|&i| p.x[i].x).sum::<Real>() / sand.len() as Real
}

#[test]
fn a_block_on_a_rough_body_stops_where_coulomb_friction_stops_it() {
    // µ_s g = 4.9 m/s² from 1 m/s: it stops after 0.2 s, 0.10 m on.
    let mut sim = block_on_slab(1.0, 0.5);
    let start = sand_centre_x(&sim);
    run_until(&mut sim, 0.4);
    let travelled = sand_centre_x(&sim) - start;
    assert!((0.06..0.15).contains(&travelled), "travelled {travelled} m, Coulomb 0.10 m");
}

#[test]
fn a_block_on_a_smooth_body_slides_on() {
    let mut sim = block_on_slab(1.0, 0.0);
    let start = sand_centre_x(&sim);
    run_until(&mut sim, 0.3);
    let travelled = sand_centre_x(&sim) - start;
    assert!(travelled > 0.25, "travelled {travelled} m of 0.3 m");
}

fn centre_x(sim: &Simulation) -> Real {
    sim.particles.x.iter().map(|x| x.x).sum::<Real>() / sim.particles.len() as Real
}

fn run_until(sim: &mut Simulation, t: Real) {
    while sim.time_s() < t {
        sim.step().unwrap();
    }
}

#[test]
fn a_block_on_a_rough_floor_stops_where_coulomb_friction_stops_it() {
    // µ g = 4.9 m/s² from 1 m/s: it stops after 0.2 s, 0.10 m on.
    let mut sim = sliding_block(1.0, 0.5);
    let start = centre_x(&sim);
    run_until(&mut sim, 0.4);
    let travelled = centre_x(&sim) - start;
    assert!((0.06..0.15).contains(&travelled), "travelled {travelled} m, Coulomb 0.10 m");
    let mean_speed = sim.particles.v.iter().map(|v| v.norm()).sum::<Real>() / sim.particles.len() as Real;
    assert!(mean_speed < 0.02, "still moving at {mean_speed} m/s on average");
}

#[test]
fn a_block_on_a_smooth_floor_slides_on() {
    let mut sim = sliding_block(1.0, 0.0);
    let start = centre_x(&sim);
    run_until(&mut sim, 0.3);
    let travelled = centre_x(&sim) - start;
    assert!(travelled > 0.25, "travelled {travelled} m of 0.3 m");
}

#[test]
fn a_resting_column_stands_and_moves_rigidly() {
    let mut sim = sliding_block(0.0, 0.5);
    let top = |s: &Simulation| s.particles.x.iter().map(|x| x.y).fold(0.0, Real::max);
    let before = top(&sim);
    run_until(&mut sim, 0.3);
    let sand = sim.behaviour::<SandZhu2005>().unwrap();
    // The WCSPH pressure's noise makes the near-surface layer shear now and
    // then; the rigid particles move as clusters or sleep.
    let (rigid, n, asleep) = (sand.rigid_particles(), sim.particles.len(), sand.asleep_particles());
    assert!(rigid * 4 > n && (sand.clusters() >= 1 || asleep == n), "{rigid} rigid of {n} in {} clusters", sand.clusters());
    assert!(top(&sim) > before - 0.005, "the block sank from {before} to {}", top(&sim));
}

/// The resting block of [`sliding_block`] once it sleeps, with its sleepers.
fn sleeping_block() -> (Simulation, usize) {
    let mut sim = sliding_block(0.0, 0.5);
    run_until(&mut sim, 0.6);
    let asleep = sim.behaviour::<SandZhu2005>().unwrap().asleep_particles();
    assert!(asleep * 2 > sim.particles.len(), "{asleep} of {} asleep after 0.6 s at rest", sim.particles.len());
    (sim, asleep)
}

#[test]
fn resting_sand_falls_asleep_and_keeps_its_place() {
    let (mut sim, _) = sleeping_block();
    let place = |sim: &Simulation| -> std::collections::HashMap<u32, Vec3> {
        let p = &sim.particles;
        (0..p.len()).map(|i| (p.id[i], p.x[i])).collect()
    };
    // The particles asleep through all of 20 steps, and where they were.
    let start = place(&sim);
    let mut slept_through: std::collections::HashSet<u32> = start.keys().copied().collect();
    for _ in 0..20 {
        sim.step().unwrap();
        let (p, sand) = (&sim.particles, sim.behaviour::<SandZhu2005>().unwrap());
        slept_through.retain(|id| (0..p.len()).any(|i| p.id[i] == *id && sand.asleep[i]));
    }
    let end = place(&sim);
    let moved = slept_through.iter().filter(|id| end[id] != start[id]).count();
    assert_eq!(moved, 0, "{moved} of {} sleepers moved", slept_through.len());
    assert!(slept_through.len() * 2 > end.len(), "{} of {} slept through", slept_through.len(), end.len());
}

#[test]
fn a_moving_neighbour_wakes_sleeping_sand() {
    let (mut sim, asleep) = sleeping_block();
    // Kick one particle of the top layer: its neighbours wake at the next step.
    let p = &mut sim.particles;
    let top = (0..p.len()).max_by(|&a, &b| p.x[a].y.total_cmp(&p.x[b].y)).unwrap();
    let xi = p.x[top];
    let neighbours = (0..p.len()).filter(|&j| j != top && (p.x[j] - xi).norm() < p.h[top]).count();
    p.v[top] = Vec3::new(0.5, 0.0, 0.0);
    sim.step().unwrap();
    let now = sim.behaviour::<SandZhu2005>().unwrap().asleep_particles();
    assert!(now + neighbours / 2 <= asleep, "{asleep} asleep before, {now} after a kick beside {neighbours}");
}

#[test]
fn a_parameter_change_or_new_gravity_wakes_sleeping_sand() {
    use crate::params::ParameterValue;
    let (mut sim, _) = sleeping_block();
    sim.set_parameter("materials.sand.sand_zhu2005.friction_angle_deg", ParameterValue::Double(25.0)).unwrap();
    sim.step().unwrap();
    assert_eq!(sim.behaviour::<SandZhu2005>().unwrap().asleep_particles(), 0);
    let (mut sim, _) = sleeping_block();
    sim.set_parameter("gravity.y_m_s2", ParameterValue::Double(-5.0)).unwrap();
    sim.step().unwrap();
    assert_eq!(sim.behaviour::<SandZhu2005>().unwrap().asleep_particles(), 0);
}

#[test]
fn a_cluster_keeps_its_momenta_and_moves_rigidly() {
    let mut p = Particles::default();
    let mut rng = 1u64;
    let mut random = move || {
        rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (rng >> 11) as Real / (1u64 << 53) as Real - 0.5
    };
    for k in 0..12 {
        let x = Vec3::new(k as Real * 0.01, (k % 3) as Real * 0.01, (k % 4) as Real * 0.01);
        p.push(crate::particles::NewParticle {
            x,
            v: Vec3::new(random(), random(), random()),
            mass: 1e-3 * (1.0 + 0.1 * k as Real),
            h: 0.0155,
            rest_density: 1600.0,
            material: 0,
            phase: crate::particles::Phase::Granular,
        });
    }
    let momenta = |p: &Particles| {
        (0..p.len()).fold((Vec3::zeros(), Vec3::zeros()), |(m, l), i| {
            (m + p.v[i] * p.mass[i], l + p.x[i].cross(&p.v[i]) * p.mass[i])
        })
    };
    let (m0, l0) = momenta(&p);
    let sand = SandZhu2005 {
        members: (0..12).collect(),
        cluster_starts: vec![0, 12],
        rigid_particles: 12,
        ..SandZhu2005::new(Vec::new(), 1.0)
    };
    // dt = 0: the velocities become rigid without moving the particles, so the momenta compare exactly.
    sand.move_clusters(0.0, &mut p);
    let (m1, l1) = momenta(&p);
    assert!((m1 - m0).norm() < 1e-15 && (l1 - l0).norm() < 1e-15, "momentum {m0} → {m1}, angular {l0} → {l1}");
    for i in 0..12 {
        for j in 0..12 {
            let (xij, vij) = (p.x[i] - p.x[j], p.v[i] - p.v[j]);
            assert!(xij.dot(&vij).abs() < 1e-14, "particles {i} and {j} move apart at {}", xij.dot(&vij));
        }
    }
}
