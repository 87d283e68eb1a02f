//! Rigid bodies (thesis 4.3) in small, fast cases: free flight conserves
//! momentum and angular momentum, boxes lighter than water float at their
//! Archimedes draft while a much heavier one sinks, runs with bodies stay
//! bitwise reproducible across thread counts, and bad body settings are
//! refused with their position in the scene.

use soak_core::scene::builtin_text;
use soak_core::{Scene, Vec3};
use soak_validation::rigid_free_flight;

#[test]
fn free_flight_conserves_momentum_and_angular_momentum() {
    let report = rigid_free_flight::run().unwrap();
    assert!(report.passed, "{:?}", report.metrics);
    assert!(report.metric("angular_momentum_drift_rel").unwrap() < 1e-12, "{:?}", report.metrics);
}

/// The built-in boxes scene at a coarse spacing, with the heavy box made heavy
/// enough to reach the floor at that spacing.
fn coarse_boxes() -> soak_core::Simulation {
    let overrides =
        ["solver.particle_spacing_m=0.04".to_string(), "materials.brick.rest_density_kg_m3=6000.0".to_string()];
    Scene::parse_with_overrides(builtin_text("boxes_in_tank").unwrap(), "boxes_in_tank", &overrides)
        .unwrap()
        .instantiate()
        .unwrap()
}

#[test]
fn light_boxes_float_and_a_heavy_one_sinks() {
    let mut sim = coarse_boxes();
    while sim.time_s() < 2.0 {
        sim.step().unwrap();
    }
    let rigid = sim.behaviour::<soak_core::behaviours::rigid_bodies_baraff1997::RigidBodiesBaraff1997>().unwrap();
    // Bodies in scene order: pine (300), oak (700), brick.
    let height = |k: usize| rigid.bodies[k].x_cm.y;
    let surface = sim.surface_height_where(|x| x.x > 0.36 && x.x < 0.46);
    assert!(height(0) > surface, "pine's centre {} should ride above the surface {surface}", height(0));
    assert!(height(1) < surface + 0.03 && height(1) > surface - 0.06, "oak at {} against surface {surface}", height(1));
    assert!(height(2) < 0.1, "the brick should rest near the floor, its centre is at {}", height(2));
    assert!(height(0) > height(1), "the lighter box floats higher");
    for b in &rigid.bodies {
        assert!(b.v_cm.norm() < 0.2, "bodies should have settled, one moves at {} m/s", b.v_cm.norm());
    }
}

#[test]
fn runs_with_bodies_do_not_depend_on_the_thread_count() {
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| {
            let mut sim = coarse_boxes();
            for _ in 0..300 {
                sim.step().unwrap();
            }
            let mut by_id: Vec<(u32, Vec3)> =
                sim.particles.id.iter().copied().zip(sim.particles.x.iter().copied()).collect();
            by_id.sort_by_key(|p| p.0);
            by_id
        })
    };
    assert_eq!(run(2), run(1));
}

#[test]
fn body_settings_on_a_fluid_are_refused_with_their_position() {
    let text = builtin_text("dam_break").unwrap().replace(
        "shape = { box = { min = [0.0, 0.0, 0.0], max = [0.5, 1.0, 0.5] } }",
        "shape = { box = { min = [0.0, 0.0, 0.0], max = [0.5, 1.0, 0.5] } }\nmotion = \"static\"",
    );
    let e = Scene::parse(&text, "bad.toml").expect_err("refused").to_string();
    assert!(
        e.contains("bad.toml:")
            && e.contains(
                "motion on a body apply to materials that use rigid_bodies_baraff1997 (every rigid material)"
            ),
        "{e}"
    );
}
