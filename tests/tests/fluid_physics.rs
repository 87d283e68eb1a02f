//! Small, fast physics checks of the fluid core against references (the full
//! resolutions run in `soak validate` and `soak bench`).

use soak_core::scene::builtin;
use soak_core::{Scene, StepError, Vec3};
use soak_validation::dam_break;
use soak_validation::hydrostatic::profile_errors;

fn dam_break_at(dx: f64) -> soak_core::Simulation {
    dam_break::scene(dx, &[]).unwrap().instantiate().unwrap()
}

#[test]
fn coarse_dam_break_front_follows_koshizuka_oka() {
    // To the last reference point (T = 3.1): a shorter run is not scored.
    let run = dam_break::run(dam_break_at(0.05), dam_break::END_TIME_S).unwrap();
    assert_eq!(run.escaped, 0);
    // Coarse (2000 particles) but within 15 % RMS of the MPS reference.
    assert!(run.rms_koshizuka_oka < 0.15, "RMS {}", run.rms_koshizuka_oka);
    // Ritter's inviscid dry-bed front, 2√(gH) with H = 2a, bounds the surge:
    // Z ≤ 1 + 2T, plus the half spacing the front's measure adds.
    let half_spacing = 0.5 * 0.05 / dam_break::COLUMN_WIDTH_M;
    for &(t, z) in &run.front {
        assert!(z <= 1.0 + 2.0 * t + half_spacing + 1e-9, "front Z {z} at T {t} outruns Ritter");
    }
}

#[test]
fn resting_column_stays_at_rest_density() {
    let scene = Scene::parse_with_overrides(
        builtin_text("hydrostatic"),
        "hydrostatic",
        &["solver.particle_spacing_m=0.05".into()],
    )
    .unwrap();
    let mut sim = scene.instantiate().unwrap();
    // From p = 0: a column that never moves keeps p = 0 and fails the profile.
    sim.particles.pressure.iter_mut().for_each(|p| *p = 0.0);
    while sim.time_s() < 1.0 {
        sim.step().unwrap();
    }
    let h1 = sim.surface_height();
    while sim.time_s() < 1.5 {
        sim.step().unwrap();
    }
    let h2 = sim.surface_height();
    let e = profile_errors(&sim, h2);
    // Measured at 0.05 m (20 layers, DFSPH): mean density error 0.0038, per-particle
    // pressure L2 0.073, surface moved 1.7 mm, largest speed 0.015 m/s.
    assert!(e.mean_density < 0.005, "mean density error {}", e.mean_density);
    assert!(e.pressure_rel_l2 < 0.15, "pressure L2 {} (a column that never moves scores 1)", e.pressure_rel_l2);
    assert!((h2 - h1).abs() < 0.005, "surface moved {} m", h2 - h1);
    assert!(sim.diagnostics().max_speed_m_s < 0.1, "max speed {}", sim.diagnostics().max_speed_m_s);
}

#[test]
fn same_thread_count_gives_identical_runs_and_threads_do_not_change_results() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut sim = dam_break_at(0.05);
            for _ in 0..150 {
                sim.step().unwrap();
            }
            let mut by_id: Vec<(u32, Vec3)> =
                sim.particles.id.iter().copied().zip(sim.particles.x.iter().copied()).collect();
            by_id.sort_by_key(|p| p.0);
            by_id
        })
    };
    let a = run(2);
    assert_eq!(a, run(2), "two runs on 2 threads differ");
    // Every pass gathers per particle and reductions are min/max, so even the
    // thread count leaves the result bit for bit the same.
    assert_eq!(a, run(1), "1 and 2 threads differ");
}

#[test]
fn non_finite_state_stops_with_particle_stage_and_step() {
    let mut sim = dam_break_at(0.05);
    sim.step().unwrap();
    let victim = sim.particles.id[7];
    sim.particles.v[7] = Vec3::new(f64::NAN, 0.0, 0.0);
    match sim.step() {
        Err(StepError::NonFinite { id, stage, step, .. }) => {
            assert_eq!(id, victim);
            assert!(!stage.is_empty());
            assert!(step >= 1);
        }
        other => panic!("expected a non-finite error, got {other:?}"),
    }
}

#[test]
fn jet_fills_the_tank_without_leaking() {
    let mut sim = builtin("jet_into_tank").unwrap().unwrap().instantiate().unwrap();
    assert_eq!(sim.particles.len(), 0);
    while sim.time_s() < 0.4 {
        sim.step().unwrap();
    }
    let n = sim.particles.len();
    // π r² v t / dx³ with r = 0.05, v = 2 m/s, dx = 0.02: about 785 particles per 0.4 s
    // (the square lattice of the nozzle holds 21 particles per layer: 0.4 s · 100 layers/s).
    assert!((800..=880).contains(&n), "{n} particles after 0.4 s");
    let ids: std::collections::BTreeSet<u32> = sim.particles.id.iter().copied().collect();
    assert_eq!(ids.len(), n, "ids are unique");
    for x in &sim.particles.x {
        assert!(x.x >= 0.0 && x.x <= 0.6 && x.z >= 0.0 && x.z <= 0.6 && x.y >= 0.0, "particle at {x:?} left the tank");
    }
}

fn builtin_text(name: &str) -> &'static str {
    soak_core::scene::builtin_text(name).unwrap()
}

#[test]
fn a_control_particle_drags_water_along() {
    let scene = Scene::parse_with_overrides(
        builtin_text("control_drag"),
        "control_drag",
        &["solver.particle_spacing_m=0.04".into()],
    )
    .unwrap();
    let mut sim = scene.instantiate().unwrap();
    while sim.time_s() < 1.2 {
        sim.step().unwrap();
    }
    // The control particle moves at +0.4 m/s in x; water within its radius follows it.
    let c = sim.control.x[0];
    let near: Vec<f64> = sim
        .particles
        .x
        .iter()
        .zip(&sim.particles.v)
        .filter(|(x, _)| (**x - c).norm() < 0.08)
        .map(|(_, v)| v.x)
        .collect();
    assert!(near.len() >= 5, "only {} particles near the control particle", near.len());
    let mean = near.iter().sum::<f64>() / near.len() as f64;
    assert!(mean > 0.15, "water near the control particle moves at {mean} m/s, the particle at 0.4");
    // Far from it the water stays nearly still.
    let far: f64 = sim
        .particles
        .x
        .iter()
        .zip(&sim.particles.v)
        .filter(|(x, _)| (**x - c).norm() > 0.4)
        .map(|(_, v)| v.norm())
        .fold(0.0, f64::max);
    assert!(far < 0.3, "water far away moves at {far} m/s");
}
