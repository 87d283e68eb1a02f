use crate::particles::Phase;
use crate::scene::Scene;
use crate::validation::hydrostatic::{profile_errors, surface_height};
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
    let settled = surface_height(&s);
    let mut worst_compression: Real = 0.0;
    while s.time_s() < 1.0 {
        s.step().unwrap();
        worst_compression = worst_compression.max(s.diagnostics().mean_density_error);
    }
    let surface = surface_height(&s);
    // The solve stops at a mean error of 0.05 %; what integration adds stays within twice that.
    assert!(worst_compression < 0.001, "mean compression {worst_compression}");
    assert!((surface - settled).abs() < 0.005, "surface moved {} m", surface - settled);
    assert!(s.diagnostics().max_speed_m_s < 0.5, "max speed {}", s.diagnostics().max_speed_m_s);
    let report = s.diagnostics().solver.expect("DFSPH reports its iterations");
    assert!(report.density_iterations >= 2 && report.density_error <= 0.0005, "{report:?}");
    // Steps follow the flow, not the speed of sound (WCSPH: 0.35 ms here).
    assert!(s.diagnostics().dt_s > 4e-3, "dt {}", s.diagnostics().dt_s);
    let e = profile_errors(&s, surface);
    assert!(e.mean_density < 0.02, "density error {}", e.mean_density);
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
    assert!(report.divergence_iterations >= 1, "{report:?}");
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
    let body = &s.rigid.as_ref().unwrap().bodies[0];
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
    use crate::parameters::ParameterValue;
    let mut s = sim(COLUMN);
    let names: Vec<String> = s.parameters().into_iter().map(|p| p.name).collect();
    assert!(names.iter().any(|n| n == "solver.dfsph.max_density_error"), "{names:?}");
    s.set_parameter("solver.dfsph.max_density_error", ParameterValue::Double(0.01)).unwrap();
    s.set_parameter("solver.dfsph.max_iterations", ParameterValue::Double(50.0)).unwrap();
    let e = s.set_parameter("solver.dfsph.max_iterations", ParameterValue::Double(2.5)).unwrap_err();
    assert!(e.contains("whole numbers"), "{e}");
    let e = s.set_parameter("solver.dfsph.max_divergence_error", ParameterValue::Double(0.0)).unwrap_err();
    assert!(e.contains("(0, 100]"), "{e}");
    let e = s.set_parameter("solver.dfsph.tolerance", ParameterValue::Double(1.0)).unwrap_err();
    assert!(e.contains("unknown parameter"), "{e}");
    s.step().unwrap();
}

#[test]
#[ignore]
fn debug_column() {
    let mut s = sim(COLUMN);
    for k in 0..400 {
        s.step().unwrap();
        let d = s.diagnostics();
        if k % 20 == 0 {
            let surface = surface_height(&s);
            let e = profile_errors(&s, surface);
            println!("t {:.3} dt {:.2e} vmax {:.3} comp {:.2e} maxc {:.2e} absdens {:.2e} p_l2 {:.3} layer {:.3} surf {:.4} {:?}", s.time_s(), d.dt_s, d.max_speed_m_s, d.mean_density_error, d.max_density_error, e.mean_density, e.pressure_rel_l2, e.layer_profile_rel_l2, surface, d.solver);
        }
    }
}

#[test]
#[ignore]
fn debug_layers() {
    let mut s = sim(COLUMN);
    run_until(&mut s, 1.0);
    let p = &s.particles;
    let surface = surface_height(&s);
    let mut layers = std::collections::BTreeMap::new();
    for i in 0..p.len() {
        let k = (p.x[i].y / 0.04).floor() as i64;
        let e = layers.entry(k).or_insert((0.0, 0.0, 0.0, 0usize));
        e.0 += p.pressure[i];
        e.1 += p.density[i];
        e.2 += p.v[i].norm();
        e.3 += 1;
    }
    for (k, (pr, rho, v, n)) in layers {
        let y = (k as Real + 0.5) * 0.04;
        println!(
            "layer {k} n {n} p {:.1} expected {:.1} rho {:.2} |v| {:.3}",
            pr / n as Real,
            1000.0 * 9.81 * (surface - y),
            rho / n as Real,
            v / n as Real
        );
    }
}

#[test]
#[ignore]
fn debug_hydrostatic() {
    let text = crate::scene::builtin_text("hydrostatic").unwrap();
    let mut overrides = vec!["solver.pressure=\"dfsph_bender2017\"".to_string()];
    if let Ok(extra) = std::env::var("SET") {
        overrides.extend(extra.split(';').map(String::from));
    }
    let mut s = Scene::parse_with_overrides(text, "h", &overrides).unwrap().instantiate().unwrap();
    let mut iters = 0u64;
    let steps: usize = std::env::var("STEPS").ok().and_then(|v| v.parse().ok()).unwrap_or(600);
    for k in 0..steps {
        if let Err(e) = s.step() {
            println!("step error {e}");
            return;
        }
        let d = s.diagnostics();
        iters += d.solver.unwrap().density_iterations as u64;
        if k % (steps / 12).max(1) == (steps / 12).max(1) - 1 {
            let surface = surface_height(&s);
            let e = profile_errors(&s, surface);
            let fast = s.particles.v.iter().filter(|v| v.norm() > 0.1).count();
            let ke = d.kinetic_energy_j;
            let top_fast = s
                .particles
                .v
                .iter()
                .zip(&s.particles.x)
                .filter(|(v, _)| v.norm() > 0.1)
                .map(|(_, x)| x.y)
                .fold(0.0, Real::max);
            println!("t {:.3} dt {:.2e} vmax {:.3} fast {fast} top_fast {top_fast:.2} ke {ke:.3e} comp {:.2e} maxc {:.2e} p_l2 {:.3} layer {:.3} surf {:.4} iters/step {:.1}", s.time_s(), d.dt_s, d.max_speed_m_s, d.mean_density_error, d.max_density_error, e.pressure_rel_l2, e.layer_profile_rel_l2, surface, iters as f64 / (steps / 12) as f64);
            iters = 0;
        }
    }
}

#[test]
#[ignore]
fn debug_first_solve() {
    let text = crate::scene::builtin_text("hydrostatic").unwrap();
    for iters in [10, 30, 100, 300, 1000, 3000] {
        let mut overrides = vec![
            "solver.pressure=\"dfsph_bender2017\"".to_string(),
            format!("solver.dfsph.max_iterations={iters}"),
            "solver.dfsph.max_density_error=1e-7".into(),
        ];
        if let Ok(extra) = std::env::var("SET") {
            overrides.extend(extra.split(';').map(String::from));
        }
        let mut s = Scene::parse_with_overrides(text, "h", &overrides).unwrap().instantiate().unwrap();
        s.step().unwrap();
        let e = profile_errors(&s, 1.0);
        let amax = s.particles.v.iter().map(|v| v.norm()).fold(0.0, Real::max) / s.diagnostics().dt_s;
        println!("iters {iters} report {:?} p_l2 {:.4} max|a| {amax:.2}", s.diagnostics().solver, e.pressure_rel_l2);
    }
    let mut s = Scene::parse_with_overrides(
        text,
        "h",
        &[
            "solver.pressure=\"dfsph_bender2017\"".into(),
            "solver.particle_spacing_m=0.05".into(),
            "solver.dfsph.max_iterations=10000".into(),
            "solver.dfsph.max_density_error=1e-7".into(),
        ],
    )
    .unwrap()
    .instantiate()
    .unwrap();
    s.step().unwrap();
    let surface = 1.0;
    let e = profile_errors(&s, surface);
    println!("p_l2 {:.4} layer {:.4}", e.pressure_rel_l2, e.layer_profile_rel_l2);
    let p = &s.particles;
    for i in (0..p.len()).filter(|&i| (p.x[i].x - 0.125).abs() < 0.03 && (p.x[i].z - 0.125).abs() < 0.03) {
        println!(
            "y {:.3} p {:.1} expected {:.1} ay {:.3}",
            p.x[i].y,
            p.pressure[i],
            1000.0 * 9.81 * (surface - p.x[i].y),
            p.v[i].y / s.diagnostics().dt_s
        );
    }
}

#[test]
#[ignore]
fn debug_dam_break() {
    let dx: Real = std::env::var("DX").ok().and_then(|v| v.parse().ok()).unwrap_or(0.05);
    let mut overrides = vec!["solver.pressure=\"dfsph_bender2017\"".to_string()];
    if let Ok(extra) = std::env::var("SET") {
        overrides.extend(extra.split(';').map(String::from));
    }
    let s = crate::validation::dam_break::scene(dx, &overrides).unwrap().instantiate().unwrap();
    let r = crate::validation::dam_break::run(s, 0.5).unwrap();
    println!(
        "dx {dx} particles {} steps {} wall {:.2} s rms_mm {:.3} rms_ko {:.3} escaped {} iters/step {:.1} {:.1}",
        r.particles,
        r.steps,
        r.wall_s,
        r.rms_martin_moyce,
        r.rms_koshizuka_oka,
        r.escaped,
        r.density_iterations as f64 / r.steps as f64,
        r.divergence_iterations as f64 / r.steps as f64
    );
    let stages: Vec<String> = crate::behaviours::Stage::ALL
        .iter()
        .zip(r.stage_seconds)
        .map(|(s, t)| format!("{} {:.2}", s.name(), t))
        .collect();
    println!("{}", stages.join(", "));
    let pts: Vec<String> =
        r.front.iter().step_by((r.front.len() / 10).max(1)).map(|(t, z)| format!("({t:.2},{z:.2})")).collect();
    println!("{}", pts.join(" "));
}

#[test]
#[ignore]
fn debug_neighbour_costs() {
    use crate::neighbours::{zorder_permutation, GridSearch, NeighbourLists, NeighbourSearch, PairLists, PointSet};
    use crate::particles::PermuteScratch;
    let mut s = crate::validation::dam_break::scene(0.025, &[]).unwrap().instantiate().unwrap();
    for _ in 0..300 {
        s.step().unwrap();
    }
    let h = s.particles.max_h();
    let t = std::time::Instant::now();
    let reps = 20;
    for _ in 0..reps {
        let _ = zorder_permutation(&s.particles.x, 1.25 * h);
    }
    println!("zorder {:.2} ms", t.elapsed().as_secs_f64() * 1e3 / reps as f64);
    let order = zorder_permutation(&s.particles.x, 1.25 * h);
    let mut scratch = PermuteScratch::default();
    let t = std::time::Instant::now();
    for _ in 0..reps {
        s.particles.permute(&order, &mut scratch);
    }
    println!("permute {:.2} ms", t.elapsed().as_secs_f64() * 1e3 / reps as f64);
    for skin in [0.25, 0.0] {
        let set = PointSet { x: &s.particles.x, h: &s.particles.h };
        let mut lists = NeighbourLists::default();
        let mut grid = GridSearch::default();
        let t = std::time::Instant::now();
        for _ in 0..reps {
            grid.search(set, set, true, skin * h, &mut lists);
        }
        println!(
            "search skin {skin} {:.2} ms, {} candidates",
            t.elapsed().as_secs_f64() * 1e3 / reps as f64,
            lists.pair_count()
        );
        let mut pairs = PairLists::default();
        let t = std::time::Instant::now();
        for _ in 0..reps {
            pairs.refresh(&lists, set, set);
        }
        println!("refresh {:.2} ms, {} pairs", t.elapsed().as_secs_f64() * 1e3 / reps as f64, pairs.pair_count());
    }
}

#[test]
#[ignore]
fn debug_all_scenes() {
    let until: Real = std::env::var("UNTIL").ok().and_then(|v| v.parse().ok()).unwrap_or(0.3);
    let only = std::env::var("ONLY").ok();
    for name in crate::scene::builtin_names() {
        if only.as_deref().is_some_and(|o| !o.split(',').any(|n| n == name)) {
            continue;
        }
        let solvers = std::env::var("SOLVERS").unwrap_or("wcsph_becker2007,dfsph_bender2017".into());
        for solver in solvers.split(',') {
            let set = [format!("solver.pressure=\"{solver}\"")];
            let scene = Scene::parse_with_overrides(crate::scene::builtin_text(name).unwrap(), name, &set).unwrap();
            let mut s = scene.instantiate().unwrap();
            let m0 = s.particles.free_fluid_mass_kg() + s.particles.absorbed_mass_kg();
            let t = std::time::Instant::now();
            let mut vmax: Real = 0.0;
            let mut err = String::new();
            let mut iters = 0u64;
            while s.time_s() < until {
                if let Err(e) = s.step() {
                    err = e.to_string();
                    break;
                }
                vmax = vmax.max(s.diagnostics().max_speed_m_s);
                iters += s.diagnostics().solver.map_or(0, |r| r.density_iterations as u64);
            }
            let m1 = s.particles.free_fluid_mass_kg() + s.particles.absorbed_mass_kg();
            println!(
                "{name:28} {solver:17} n {:6} steps {:6} wall {:6.2} s vmax {:6.2} it/step {:5.1} drift {:.1e} {err}",
                s.particles.len(),
                s.step_count(),
                t.elapsed().as_secs_f64(),
                vmax,
                iters as f64 / s.step_count() as f64,
                (m1 - m0) / m0.max(1e-30)
            );
        }
    }
}

#[test]
#[ignore]
fn debug_scene_steps() {
    let name = std::env::var("SCENE").unwrap();
    let steps: usize = std::env::var("STEPS").ok().and_then(|v| v.parse().ok()).unwrap_or(30);
    let mut set = vec!["solver.pressure=\"dfsph_bender2017\"".to_string()];
    if let Ok(extra) = std::env::var("SET") {
        set.extend(extra.split(';').map(String::from));
    }
    let scene = Scene::parse_with_overrides(crate::scene::builtin_text(&name).unwrap(), &name, &set).unwrap();
    let mut s = scene.instantiate().unwrap();
    for _ in 0..steps {
        if let Err(e) = s.step() {
            println!("error {e}");
            break;
        }
        let d = s.diagnostics();
        let p = &s.particles;
        let fastest = (0..p.len()).max_by(|&a, &b| p.v[a].norm().total_cmp(&p.v[b].norm())).unwrap();
        let min_m = (0..p.len()).filter(|&i| p.phase[i] == Phase::Fluid).map(|i| p.mass[i]).fold(Real::MAX, Real::min);
        println!("step {} t {:.4} dt {:.2e} vmax {:.3} (phase {:?} m {:.2e} h {:.2e} rho {:.0} p {:.0} x {:.3?}) minm {:.2e} n {} {:?}", d.step, d.time_s, d.dt_s, d.max_speed_m_s, p.phase[fastest], p.mass[fastest], p.h[fastest], p.density[fastest], p.pressure[fastest], p.x[fastest].as_slice(), min_m, p.len(), d.solver.map(|r| (r.density_iterations, r.divergence_iterations)));
    }
}
