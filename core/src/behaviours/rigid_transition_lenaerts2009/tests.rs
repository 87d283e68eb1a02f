//! Tests of the fluid ↔ rigid transitions.

use super::*;
use crate::simulation::Simulation;
use crate::Vec3;

/// Fluid blocks of 0.1 m at 0.02 m spacing, 0.05 m above the floor, with the
/// table and the weight keyframes `weights` (empty: none).
fn blocks(weights: &str, corners: &[[Real; 3]]) -> Simulation {
    let bodies: String = corners
        .iter()
        .map(|c| {
            format!(
                "[[bodies]]\nmaterial = \"wax\"\nshape = {{ box = {{ min = [{}, {}, {}], max = [{}, {}, {}] }} }}\n",
                c[0],
                c[1],
                c[2],
                c[0] + 0.1,
                c[1] + 0.1,
                c[2] + 0.1
            )
        })
        .collect();
    let text = format!(
        r#"
name = "rigid_blocks"
[solver]
particle_spacing_m = 0.02
[materials.wax]
kind = "fluid"
viscosity_monaghan1992 = {{ alpha = 0.1 }}
rigid_transition_lenaerts2009 = {{}}
{weights}
[[walls]]
container = {{ min = [0.0, 0.0, 0.0], max = [0.8, 0.5, 0.3] }}
{bodies}"#
    );
    crate::Scene::parse(&text, "rigid_blocks").unwrap().instantiate().unwrap()
}

fn run_until(sim: &mut Simulation, t: Real) {
    while sim.time_s() < t {
        sim.step().unwrap();
    }
}

fn by_id(sim: &Simulation) -> Vec<Vec3> {
    let p = &sim.particles;
    let mut out = vec![Vec3::zeros(); p.len()];
    for (&id, x) in p.id.iter().zip(&p.x) {
        out[id as usize] = *x;
    }
    out
}

/// The largest change of any pair distance between `a` and `b` (by id).
fn largest_distance_change(a: &[Vec3], b: &[Vec3]) -> Real {
    let mut worst: Real = 0.0;
    for i in 0..a.len() {
        for j in i + 1..a.len() {
            worst = worst.max(((a[i] - a[j]).norm() - (b[i] - b[j]).norm()).abs());
        }
    }
    worst
}

fn mean_height(sim: &Simulation) -> Real {
    sim.particles.x.iter().map(|x| x.y).sum::<Real>() / sim.particles.len() as Real
}

#[test]
fn a_rigid_fluid_block_falls_lands_and_keeps_its_shape() {
    let mut sim = blocks("", &[[0.35, 0.05, 0.1]]);
    let start = by_id(&sim);
    run_until(&mut sim, 0.5);
    let change = largest_distance_change(&start, &by_id(&sim));
    assert!(change < 2e-4, "a pair distance changed by {change} m (spacing 0.02 m)");
    let lowest = sim.particles.x.iter().map(|x| x.y).fold(Real::MAX, Real::min);
    assert!(lowest < 0.03, "the block did not land: lowest particle at {lowest} m");
    assert_eq!(sim.behaviour::<RigidTransitionLenaerts2009>().unwrap().bodies(), 1);
}

#[test]
fn a_block_whose_weight_falls_to_zero_melts_and_flows() {
    let mut sim = blocks("weights.rigid_transition_lenaerts2009 = { keys = [[0.0, 1.0], [0.2, 1.0], [0.21, 0.0]] }", &[[0.35, 0.05, 0.1]]);
    run_until(&mut sim, 0.2);
    let before = mean_height(&sim);
    run_until(&mut sim, 0.8);
    let after = mean_height(&sim);
    assert!(after < 0.6 * before, "mean height {before} m at 0.2 s, {after} m at 0.8 s");
    assert_eq!(sim.behaviour::<RigidTransitionLenaerts2009>().unwrap().bodies(), 0);
}

#[test]
fn a_weight_rising_from_zero_sets_each_connected_blob_into_its_own_body() {
    let keys = "weights.rigid_transition_lenaerts2009 = { keys = [[0.0, 0.0], [0.05, 0.0], [0.06, 1.0]] }";
    let mut sim = blocks(keys, &[[0.1, 0.05, 0.1], [0.5, 0.05, 0.1]]);
    run_until(&mut sim, 0.04);
    assert_eq!(sim.behaviour::<RigidTransitionLenaerts2009>().unwrap().bodies(), 0);
    run_until(&mut sim, 0.1);
    assert_eq!(sim.behaviour::<RigidTransitionLenaerts2009>().unwrap().bodies(), 2);
    // From then on, each keeps the shape it set in.
    let set = by_id(&sim);
    run_until(&mut sim, 0.4);
    let change = largest_distance_change(&set, &by_id(&sim));
    assert!(change < 2e-4, "a pair distance changed by {change} m");
}
