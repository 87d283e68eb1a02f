use crate::particles::Phase;
use crate::scene::Scene;
use crate::{Real, Simulation, Vec3};

fn sim(text: &str) -> Simulation {
    Scene::parse(text, "dfsph-test.toml").unwrap().instantiate().unwrap()
}

fn run_until(sim: &mut Simulation, t: Real) {
    while sim.time_s() < t {
        sim.step().unwrap();
    }
}

fn momentum(sim: &Simulation) -> (Vec3, Real) {
    let p = &sim.particles;
    (0..p.len())
        .fold((Vec3::zeros(), 0.0), |(sum, scale), i| (sum + p.v[i] * p.mass[i], scale + p.v[i].norm() * p.mass[i]))
}

const COLUMN: &str = r#"
name = "column"
[solver]
pressure = "dfsph_bender2017"
particle_spacing_m = 0.04
[materials.water]
kind = "fluid"
[materials.water.viscosity_monaghan1992]
alpha = 0.1
[[bodies]]
material = "water"
shape = { box = { min = [0.0, 0.0, 0.0], max = [0.2, 0.48, 0.2] } }
[[walls]]
container = { min = [0.0, 0.0, 0.0], max = [0.2, 0.6, 0.2], open_top = true }
"#;

/// A resting column stays at rest density and standing, with the step of a
/// resting flow (the pressure profile's accuracy is `soak validate hydrostatic`'s).
#[test]
fn resting_column_keeps_rest_density_and_stands() {
    let mut s = sim(COLUMN);
    run_until(&mut s, 0.3);
    let settled = s.surface_height();
    let mut worst_compression: Real = 0.0;
    while s.time_s() < 1.0 {
        s.step().unwrap();
        worst_compression = worst_compression.max(s.diagnostics().mean_density_error);
    }
    let surface = s.surface_height();
    // The solve stops at a mean error of 0.05 %; what integration adds stays within twice that.
    assert!(worst_compression < 0.001, "mean compression {worst_compression}");
    // The top layer carries no pressure of its own (its raw density is short
    // of ρ0) and settles into the hollows of the layer under it: 7.5 mm here
    // (0.19 dx), measured; a column that sinks or rises further fails.
    assert!((surface - settled).abs() < 0.25 * 0.04, "surface moved {} m", surface - settled);
    assert!(s.diagnostics().max_speed_m_s < 0.5, "max speed {}", s.diagnostics().max_speed_m_s);
    let report = s.diagnostics().solver.expect("DFSPH reports its iterations");
    assert!(report.density.iterations >= 2 && report.density.error <= 0.0005, "{report:?}");
    // Steps follow the flow and the sag bound (2.0 ms at 0.04 m), not the speed of sound (WCSPH: 0.35 ms here).
    assert!(s.diagnostics().dt_s > 1.5e-3, "dt {}", s.diagnostics().dt_s);
    // Near rest density, the under-dense top layer included (the solve bounds only compression).
    let p = &s.particles;
    let off: Vec<Real> = (0..p.len())
        .filter(|&i| p.phase[i] == Phase::Fluid)
        .map(|i| (p.density[i] / s.materials[p.material[i] as usize].rest_density_kg_m3 - 1.0).abs())
        .collect();
    let mean_density_error = off.iter().sum::<Real>() / off.len() as Real;
    assert!(mean_density_error < 0.02, "density error {mean_density_error}");
}

const COLLISION: &str = r#"
name = "collision"
[solver]
pressure = "dfsph_bender2017"
particle_spacing_m = 0.05
gravity_m_s2 = [0.0, 0.0, 0.0]
[materials.water]
kind = "fluid"
[materials.oak]
kind = "rigid"
rest_density_kg_m3 = 600.0
[[bodies]]
material = "water"
shape = { box = { min = [0.0, 0.0, 0.0], max = [0.3, 0.3, 0.3] } }
velocity_m_s = [2.0, 0.0, 0.0]
[[bodies]]
material = "water"
shape = { box = { min = [0.35, 0.05, 0.0], max = [0.65, 0.35, 0.3] } }
velocity_m_s = [-1.0, 0.5, 0.0]
"#;

/// Pair pressure forces are antisymmetric: colliding blobs keep their momentum.
#[test]
fn colliding_blobs_keep_their_momentum() {
    let mut s = sim(COLLISION);
    let (p0, scale) = momentum(&s);
    run_until(&mut s, 0.2);
    let (p1, _) = momentum(&s);
    assert!((p1 - p0).norm() < 1e-12 * scale, "momentum changed by {:e}", (p1 - p0).norm());
    let report = s.diagnostics().solver.unwrap();
    assert!(report.divergence.iterations >= 1, "{report:?}");
}

/// A rigid body struck by water takes the exact reaction of both solves.
#[test]
fn water_striking_a_rigid_body_keeps_the_total_momentum() {
    let text = COLLISION.replace(
        "shape = { box = { min = [0.35, 0.05, 0.0], max = [0.65, 0.35, 0.3] } }\nvelocity_m_s = [-1.0, 0.5, 0.0]",
        "shape = { box = { min = [0.35, 0.05, 0.0], max = [0.65, 0.35, 0.3] } }",
    );
    let text = text.replacen(
        "material = \"water\"\nshape = { box = { min = [0.35",
        "material = \"oak\"\nshape = { box = { min = [0.35",
        1,
    );
    let mut s = sim(&text);
    assert!(s.particles.phase.contains(&Phase::Rigid));
    let (p0, scale) = momentum(&s);
    run_until(&mut s, 0.2);
    let (p1, _) = momentum(&s);
    assert!((p1 - p0).norm() < 1e-10 * scale, "momentum changed by {:e}", (p1 - p0).norm());
    let body = &s.behaviour::<crate::behaviours::rigid_bodies_baraff1997::RigidBodiesBaraff1997>().unwrap().bodies[0];
    assert!(body.v_cm.x > 0.2, "the struck body moves on at {:?}", body.v_cm);
}

/// Reductions (the solves' error sums) are blocked, so threads do not change results.
#[test]
fn one_and_two_threads_give_the_same_bits() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut s = sim(&COLUMN.replace("max = [0.2, 0.48, 0.2]", "max = [0.12, 0.48, 0.2]"));
            for _ in 0..40 {
                s.step().unwrap();
            }
            let mut by_id: Vec<(u32, Vec3)> =
                s.particles.id.iter().copied().zip(s.particles.x.iter().copied()).collect();
            by_id.sort_by_key(|p| p.0);
            by_id
        })
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn tolerances_are_live_parameters_with_ranges() {
    use crate::params::ParameterValue;
    let mut s = sim(COLUMN);
    let names: Vec<String> = s.parameters().into_iter().map(|p| p.name).collect();
    assert!(names.iter().any(|n| n == "solver.dfsph.max_density_error"), "{names:?}");
    s.set_parameter("solver.dfsph.max_density_error", ParameterValue::Double(0.01)).unwrap();
    s.set_parameter("solver.dfsph.max_iterations", ParameterValue::Double(50.0)).unwrap();
    let e = s.set_parameter("solver.dfsph.max_iterations", ParameterValue::Double(2.5)).unwrap_err().to_string();
    assert!(e.contains("whole numbers"), "{e}");
    let e = s.set_parameter("solver.dfsph.max_divergence_error", ParameterValue::Double(0.0)).unwrap_err().to_string();
    assert!(e.contains("(0, 100]"), "{e}");
    let e = s.set_parameter("solver.dfsph.tolerance", ParameterValue::Double(1.0)).unwrap_err().to_string();
    assert!(e.contains("unknown parameter"), "{e}");
    s.step().unwrap();
}
