use super::*;

const GOOD: &str = r#"
name = "t"
[solver]
particle_spacing_m = 0.05
[materials.water]
kind = "fluid"
[[bodies]]
material = "water"
shape = { box = { min = [0.0, 0.0, 0.0], max = [0.2, 0.2, 0.2] } }
[[walls]]
container = { min = [0.0, 0.0, 0.0], max = [0.4, 0.4, 0.4], open_top = true }
"#;

fn error_of(text: &str) -> SceneError {
    match Scene::parse(text, "bad.toml") {
        Ok(_) => panic!("scene should have been refused:\n{text}"),
        Err(e) => e,
    }
}

#[test]
fn every_builtin_scene_parses_and_instantiates() {
    for name in builtin_names() {
        let scene = builtin(name).unwrap().unwrap_or_else(|e| panic!("{name}: {e}"));
        let sim = scene.instantiate().unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(sim.particles.len() + sim.boundary.len() > 0, "{name} is empty");
    }
}

/// Every built-in scene steps with either pressure solver.
#[test]
fn every_builtin_scene_steps_and_stays_finite_with_both_solvers() {
    for solver in ["wcsph_becker2007", "dfsph_bender2017"] {
        for name in builtin_names() {
            let set = [format!("solver.pressure=\"{solver}\"")];
            let scene = Scene::parse_with_overrides(builtin_text(name).unwrap(), name, &set).unwrap();
            let mut sim = scene.instantiate().unwrap();
            for _ in 0..10 {
                sim.step().unwrap_or_else(|e| panic!("{name} with {solver}: {e}"));
            }
            assert!(sim.time_s() > 0.0, "{name} with {solver} did not advance");
            assert_eq!(sim.pipeline()[0], solver);
        }
    }
}

const FUNNEL: &str = "shape = { funnel = { outlet = [0.5, 0.2, 0.5], outlet_radius_m = 0.1, rim_radius_m = 0.4, height_m = 0.3, thickness_m = 0.05 } }";

/// A funnel body fills its conical wall: every particle within half the
/// thickness of the mid-surface, and as many as the wall's volume holds.
#[test]
fn funnel_bodies_fill_the_conical_wall() {
    let text = GOOD
        .replace("shape = { box = { min = [0.0, 0.0, 0.0], max = [0.2, 0.2, 0.2] } }", FUNNEL)
        .replace("0.05 } }", "0.1 } }");
    let text = text
        .replace("particle_spacing_m = 0.05", "particle_spacing_m = 0.02")
        .replace("[0.4, 0.4, 0.4]", "[1.0, 1.0, 1.0]");
    let sim = Scene::parse(&text, "funnel.toml").unwrap().instantiate().unwrap();
    let (r0, r1, height, thickness, dx): (Real, Real, Real, Real, Real) = (0.1, 0.4, 0.3, 0.1, 0.02);
    for x in &sim.particles.x {
        let (_, _, d) = crate::geometry::colliders::funnel_nearest(x, &[0.5, 0.2, 0.5], r0, r1, height);
        assert!(d <= 0.5 * thickness + 1e-9, "particle at {x:?} is {d} m from the mid-surface");
    }
    // The shell π (r0 + r1) s t plus the rounded rims (half-discs swept around the axis).
    let slant: Real = (r1 - r0).hypot(height);
    let rims = std::f64::consts::PI as Real * (r0 + r1) * std::f64::consts::PI as Real * (0.5 * thickness).powi(2);
    let expected = (std::f64::consts::PI as Real * (r0 + r1) * slant * thickness + rims) / dx.powi(3);
    let n = sim.particles.len() as Real;
    assert!((n / expected - 1.0).abs() < 0.05, "{n} particles against {expected:.0} for the wall's volume");
}

#[test]
fn dam_break_has_the_canonical_particle_count() {
    let sim = builtin("dam_break").unwrap().unwrap().instantiate().unwrap();
    assert_eq!(sim.particles.len(), 20 * 40 * 20);
}

#[test]
fn good_scene_parses() {
    let s = Scene::parse(GOOD, "good.toml").unwrap();
    assert_eq!(s.instantiate().unwrap().particles.len(), 64);
}

#[test]
fn overrides_change_values_and_are_checked() {
    let s = Scene::parse_with_overrides(GOOD, "good.toml", &["solver.cfl_factor=0.5".into()]).unwrap();
    assert_eq!(s.solver.base.cfl_factor.get(), 0.5);
    let e = Scene::parse_with_overrides(GOOD, "good.toml", &["solver.cfl_factor=2.0".into()]).unwrap_err();
    assert!(e.message.contains("(0, 1]"), "{e}");
}

/// Each malformed scene must be refused with its position and a useful message.
#[test]
fn malformed_scenes_get_clear_errors() {
    let cases: &[(&str, usize, &str)] = &[
        // (text, expected line, text the message must contain)
        ("name = \"t\"\n[solver\nparticle_spacing_m = 0.05\n", 2, ""),
        (&GOOD.replace("particle_spacing_m = 0.05", "particle_spacing_m = -0.05"), 4, "(0, inf)"),
        (&GOOD.replace("particle_spacing_m = 0.05", "particle_spacing_m = \"fine\""), 4, "expected f64"),
        (&GOOD.replace("particle_spacing_m = 0.05", "particle_spacing_m = 0.05\ncfl_factor = 1.5"), 5, "(0, 1]"),
        (&GOOD.replace("particle_spacing_m = 0.05", "particle_spacing_m = nan"), 4, "out of range"),
        (&GOOD.replace("kind = \"fluid\"", "kind = \"lava\""), 6, "fluid"),
        (&GOOD.replace("kind = \"fluid\"", "kind = \"fluid\"\nviscosity = 3"), 7, "viscosity_monaghan1992"),
        (&GOOD.replace("material = \"water\"", "material = \"oil\""), 7, "unknown material \"oil\""),
        (&GOOD.replace("max = [0.2, 0.2, 0.2]", "max = [-0.2, 0.2, 0.2]"), 7, "at least one particle spacing"),
        (&GOOD.replace("max = [0.2, 0.2, 0.2]", "max = [0.2, 0.2]"), 9, "3"),
        (&GOOD.replace("max = [0.2, 0.2, 0.2]", "max = [0.2, inf, 0.2]"), 9, "non-finite"),
        (&GOOD.replace("shape = { box", "shape = { cube"), 9, "box"),
        (&GOOD.replace("particle_spacing_m = 0.05", "particle_spacing_m = 0.0001"), 1, "limit"),
        (&GOOD.replace("[solver]\nparticle_spacing_m = 0.05\n", ""), 1, "solver"),
        (&format!("{GOOD}[[emitters]]\nmaterial = \"water\"\njet = {{ origin = [0,1,0], direction = [0,0,0], radius_m = 0.1, speed_m_s = 1 }}\n"), 12, "direction is zero"),
        (&format!("{GOOD}[[colliders]]\nsphere = {{ centre = [0,0,0], radius_m = -1 }}\n"), 12, "radius"),
        (&format!("{GOOD}[materials.water.viscosity_monaghan1992]\nalpha = -0.1\n"), 13, "[0, inf)"),
        (&format!("unknown_key = 1\n{GOOD}"), 1, "unknown field"),
        (
            &GOOD.replace("shape = { box", "porous_regions = [{ shape = { sphere = { centre = [0,0,0], radius_m = 0.1 } } }]\nshape = { box"),
            7,
            "porous_regions on a body apply to materials that use porous_lenaerts2009",
        ),
        (&format!("{GOOD}[materials.water.porous_lenaerts2009]\nporosity = 0.5\n"), 12, "a fluid"),
        (
            &GOOD.replace("shape = { box", "grips = [{ shape = { sphere = { centre = [0,0,0], radius_m = 0.1 } } }]\nshape = { box"),
            7,
            "grips on a body apply to materials that use elastic_becker2009 or cloth_lenaerts2009; \"water\" is fluid and uses",
        ),
        (&GOOD.replace("shape = { box", "grips = [{ shape = { sphere = { centre = [0,0,0], radius_m = 0.1 } }, duration_s = -1 }]\nshape = { box"), 9, "(0, inf)"),
        (&format!("{GOOD}[materials.water.thin_boundary_lenaerts2009]\nfriction = 0.5\n"), 12, "elastic and cloth"),
        (&GOOD.replace("shape = { box = { min = [0.0, 0.0, 0.0], max = [0.2, 0.2, 0.2] } }", FUNNEL).replace("0.05 } }", "0.01 } }"), 7, "at least one spacing"),
        (&format!("{GOOD}[materials.skin]\nkind = \"cloth\"\n[materials.skin.thin_boundary_lenaerts2009]\nfriction = 2\n"), 15, "[0, 1]"),
    ];
    assert!(cases.len() >= 10);
    let mut wrong = Vec::new();
    for (text, line, needle) in cases {
        let e = error_of(text);
        if e.file != "bad.toml" || e.line != *line || e.column < 1 || !e.message.contains(needle) {
            wrong.push(format!("expected line {line} and {needle:?}, got: {e}"));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// `solver.kernel` picks the kernel, its default ε and the calibration; an
/// unknown kernel is refused with the known ones.
#[test]
fn the_solver_kernel_sets_the_support_and_the_masses() {
    use crate::kernels::SolverKernel;
    let wcsph = Scene::parse(GOOD, "t.toml").unwrap();
    assert_eq!(wcsph.kernel(), SolverKernel::Poly6);
    assert!((wcsph.smoothing_length_m() - 1.55 * 0.05).abs() < 1e-12);
    let dfsph = GOOD.replace("[solver]", "[solver]\npressure = \"dfsph_bender2017\"");
    let dfsph = Scene::parse(&dfsph, "t.toml").unwrap();
    assert_eq!(dfsph.kernel(), SolverKernel::CubicSpline);
    assert!((dfsph.smoothing_length_m() - 2.0 * 0.05).abs() < 1e-12);
    let wendland = GOOD.replace("[solver]", "[solver]\nkernel = \"wendland_c2\"\nsmoothing_ratio = 3.0");
    let wendland = Scene::parse(&wendland, "t.toml").unwrap();
    assert_eq!(wendland.kernel(), SolverKernel::WendlandC2);
    assert!((wendland.smoothing_length_m() - 0.15).abs() < 1e-12);
    // Each kernel's masses make the interior of a sampled block sum to ρ0.
    for kernel in SolverKernel::ALL {
        let text = format!(
            "name = \"block\"\n[solver]\npressure = \"dfsph_bender2017\"\nkernel = \"{}\"\nparticle_spacing_m = 0.05\ngravity_m_s2 = [0.0, 0.0, 0.0]\n[materials.water]\nkind = \"fluid\"\n[[bodies]]\nmaterial = \"water\"\nshape = {{ box = {{ min = [0.0, 0.0, 0.0], max = [0.5, 0.5, 0.5] }} }}\n",
            kernel.name()
        );
        let mut sim = Scene::parse(&text, "block.toml").unwrap().instantiate().unwrap();
        sim.step().unwrap();
        let p = &sim.particles;
        let centre = crate::Vec3::repeat(0.25);
        let i = (0..p.len()).min_by(|&a, &b| (p.x[a] - centre).norm().total_cmp(&(p.x[b] - centre).norm())).unwrap();
        assert!((p.density[i] / 1000.0 - 1.0).abs() < 1e-9, "{}: {}", kernel.name(), p.density[i]);
    }
    let e = error_of(&GOOD.replace("[solver]", "[solver]\nkernel = \"gaussian\""));
    let text = e.to_string();
    assert!(text.contains("unknown kernel \"gaussian\"") && text.contains("cubic_spline, wendland_c2"), "{text}");
}
