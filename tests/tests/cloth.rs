//! Cloth (thesis 4.4.2): draped on a sphere it stretches less than 10 % and
//! rests on the sphere's top; sheets are only for cloth materials.

use soak_core::Scene;
use soak_validation::cloth_stretch;

#[test]
fn cloth_drapes_on_a_sphere_without_stretching() {
    let report = cloth_stretch::run().unwrap();
    assert!(report.passed, "{:?}", report.metrics);
    let centre = report.metric("lowest_centre_m").unwrap();
    // Sphere top at 0.37 m: the centre rests on it, neither through nor floating.
    assert!((0.355..0.385).contains(&centre), "cloth centre at {centre} m");
}

#[test]
fn a_sheet_of_a_fluid_is_refused_with_its_position() {
    let text = r#"
name = "bad"
[solver]
particle_spacing_m = 0.02
[materials.water]
kind = "fluid"
[[bodies]]
material = "water"
shape = { sheet = { corner = [0.0, 0.0, 0.0], edge_u = [0.2, 0.0, 0.0], edge_v = [0.0, 0.0, 0.2] } }
"#;
    let e = Scene::parse(text, "bad.toml").expect_err("refused").to_string();
    assert!(e.contains("bad.toml:") && e.contains("sheets are cloth"), "{e}");
}
