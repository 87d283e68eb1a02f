//! Elastic bodies (thesis 4.2, corotated after Becker et al. 2009) in small,
//! fast cases: a coarse cantilever plate swings near its beam-theory period,
//! elastic forces conserve momentum, and an elastic scene without its
//! parameters is refused with the position.

use soak_core::{Scene, Vec3};
use soak_validation::plate;

#[test]
fn a_coarse_clamped_plate_swings_near_the_beam_theory_period() {
    // Four particles through the thickness (soak validate uses eight: 3.5 %).
    let report = plate::run_at(0.005, 1.3).unwrap();
    let error = report.metric("period_rel_error").unwrap();
    assert!(error < 0.12, "period error {error} at 4 layers; metrics {:?}", report.metrics);
    let amplitude = report.metric("tip_amplitude_m").unwrap();
    // v_tip / ω = 0.05 · 44.7 / 24.7 m for the reference.
    assert!((0.06..0.12).contains(&amplitude), "tip amplitude {amplitude}");
}

const BLOB: &str = r#"
name = "blob"
[solver]
particle_spacing_m = 0.02
gravity_m_s2 = [0.0, 0.0, 0.0]
[materials.jelly]
kind = "elastic"
rest_density_kg_m3 = 1100.0
[materials.jelly.elastic_becker2009]
youngs_modulus_pa = 5e4
poisson_ratio = 0.3
[[bodies]]
material = "jelly"
shape = { sphere = { centre = [0.0, 0.0, 0.0], radius_m = 0.1 } }
"#;

#[test]
fn elastic_forces_conserve_momentum() {
    let mut sim = Scene::parse(BLOB, "blob").unwrap().instantiate().unwrap();
    // Shear the blob and give it a spin: large strains and rotations.
    for (x, v) in sim.particles.x.iter().zip(sim.particles.v.iter_mut()) {
        *v = Vec3::new(2.0 * x.y, -x.x, 0.5 * x.z) + Vec3::new(0.1, 0.0, 0.0);
    }
    let momentum = |sim: &soak_core::Simulation| -> Vec3 {
        sim.particles.v.iter().zip(&sim.particles.mass).map(|(v, m)| v * *m).sum()
    };
    let p0 = momentum(&sim);
    let scale: f64 = sim.particles.v.iter().zip(&sim.particles.mass).map(|(v, m)| v.norm() * m).sum();
    for _ in 0..500 {
        sim.step().unwrap();
    }
    let drift = (momentum(&sim) - p0).norm() / scale;
    assert!(drift < 1e-12, "momentum drift {drift:e}");
    assert!(sim.diagnostics().max_speed_m_s < 1.0, "the blob should hold together");
}

#[test]
fn an_elastic_material_needs_its_moduli() {
    let text = BLOB.replace("[materials.jelly.elastic_becker2009]\nyoungs_modulus_pa = 5e4\npoisson_ratio = 0.3\n", "");
    let e = Scene::parse(&text, "blob.toml").expect_err("refused").to_string();
    assert!(e.contains("blob.toml:") && e.contains("elastic_becker2009"), "{e}");
}
