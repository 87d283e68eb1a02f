//! `hard_cases` (issue 13): numerical stability on the cases that break
//! simulators, each run for [`STEPS`] steps at a coarse spacing:
//!
//! - `density_ratio_1000`: a rigid ball 1000 times denser than water dropped into it;
//! - `one_percent_mass`: a dam break where every tenth particle has 1 % of a full mass;
//! - `jet_20_m_s`: a 20 m/s jet on a tank wall (for 0.5 s, then the water settles);
//! - `stiff_elastic`: an elastic ball of E = 1e9 Pa dropped into water;
//! - `cloth_stretched_3x`: a cloth whose particles start three times as far apart as its rest lengths;
//! - `every_behaviour`: water with viscosity, surface tension and control, a rigid box, an elastic ball,
//!   a cloth, a porous sponge and a jet, all at once;
//! - `random_parameters`: a dam break whose live parameters change every 100 steps, at random within their ranges.
//!
//! Checks per case: no non-finite value (a step that makes one fails and names
//! its stage), no particle outside the closed tank grown by one spacing (the
//! scene's domain is the tank grown by 1 m, far too loose a box), the kinetic
//! energy bounded by twice the energy the scene has or is given: Σ m (½ v² +
//! |g|max · H) over its particles and every emitted one, H the tank's height,
//! plus what a stretched cloth stores in its bonds at the start,
//! and at least [`MIN_SIMULATED_S`] simulated (a case whose step collapses
//! would otherwise take its steps without getting anywhere). Reported: wall
//! time and the smallest time step.

use super::{CaseReport, Check};
use rand::{Rng, SeedableRng};
use soak_core::behaviours::cloth_lenaerts2009::ClothLenaerts2009;
use soak_core::params::{ParameterBound, ParameterValue};
use soak_core::simulation::Simulation;
use soak_core::{Real, Vec3};
use std::time::Instant;

/// Steps per case.
pub const STEPS: u64 = 100_000;

const WATER: &str = r#"
[materials.water]
kind = "fluid"
speed_of_sound_m_s = 25.0
[materials.water.viscosity_monaghan1992]
alpha = 0.1
"#;

/// The tank every case runs in: closed, so that a 20 m/s splash stays in
/// (the cases test stability, not where spray lands).
const TANK_MAX_M: [Real; 3] = [0.6, 0.6, 0.3];
const SPACING_M: Real = 0.04;
/// Every case's events (the jets, the drops, the stretched cloth's release) happen within this.
pub const MIN_SIMULATED_S: Real = 1.0;

fn tank_text() -> String {
    let [x, y, z] = TANK_MAX_M;
    format!("[[walls]]\ncontainer = {{ min = [0.0, 0.0, 0.0], max = [{x:?}, {y:?}, {z:?}], open_top = false }}\n")
}

/// Whether `x` is inside the tank grown by one spacing.
fn in_tank(x: &Vec3) -> bool {
    (0..3).all(|a| x[a] >= -SPACING_M && x[a] <= TANK_MAX_M[a] + SPACING_M)
}

fn scene_text(case: &str) -> String {
    let solver = format!("[solver]\nparticle_spacing_m = {SPACING_M:?}\nend_time_s = 1000.0\n");
    let pool = "[[bodies]]\nmaterial = \"water\"\nshape = { box = { min = [0.0, 0.0, 0.0], max = [0.6, 0.2, 0.3] } }\ninitial_state = \"hydrostatic\"\n";
    let column =
        "[[bodies]]\nmaterial = \"water\"\nshape = { box = { min = [0.0, 0.0, 0.0], max = [0.2, 0.4, 0.3] } }\n";
    let body = match case {
        "density_ratio_1000" => format!(
            "{pool}[materials.steel]\nkind = \"rigid\"\nrest_density_kg_m3 = 1.0e6\n\
             [[bodies]]\nmaterial = \"steel\"\nshape = {{ sphere = {{ centre = [0.3, 0.4, 0.15], radius_m = 0.07 }} }}\n"
        ),
        "one_percent_mass" | "random_parameters" => column.to_string(),
        "jet_20_m_s" => "[[emitters]]\nmaterial = \"water\"\n\
             jet = { origin = [0.1, 0.3, 0.15], direction = [1, 0, 0], radius_m = 0.05, speed_m_s = 20.0, stop_s = 0.5 }\n"
            .to_string(),
        "stiff_elastic" => format!(
            "{pool}[materials.stiff]\nkind = \"elastic\"\nrest_density_kg_m3 = 900.0\n\
             [materials.stiff.elastic_becker2009]\nyoungs_modulus_pa = 1e9\npoisson_ratio = 0.3\n\
             [[bodies]]\nmaterial = \"stiff\"\nshape = {{ sphere = {{ centre = [0.3, 0.4, 0.15], radius_m = 0.08 }} }}\n"
        ),
        "cloth_stretched_3x" => "[materials.linen]\nkind = \"cloth\"\nrest_density_kg_m3 = 300.0\n\
             [materials.linen.cloth_lenaerts2009]\nstretch_stiffness_n_m = 2000.0\ndamping_ratio = 0.5\n\
             [[bodies]]\nmaterial = \"linen\"\n\
             shape = { sheet = { corner = [0.2, 0.4, 0.1], edge_u = [0.2, 0.0, 0.0], edge_v = [0.0, 0.0, 0.1] } }\n"
            .to_string(),
        _ => format!(
            // every_behaviour
            "[materials.water.surface_tension_becker2007]\nkappa = 0.02\n\
             [materials.water.control_thuerey2006]\nstrength_m_s2 = 20.0\nvelocity_rate_1_s = 50.0\nradius_m = 0.12\n\
             [materials.pine]\nkind = \"rigid\"\nrest_density_kg_m3 = 500.0\n\
             [materials.jelly]\nkind = \"elastic\"\nrest_density_kg_m3 = 900.0\n\
             [materials.jelly.elastic_becker2009]\nyoungs_modulus_pa = 5e4\npoisson_ratio = 0.35\n\
             [materials.linen]\nkind = \"cloth\"\nrest_density_kg_m3 = 300.0\n\
             [materials.linen.cloth_lenaerts2009]\nstretch_stiffness_n_m = 2000.0\ndamping_ratio = 0.5\n\
             [materials.sponge]\nkind = \"rigid\"\nrest_density_kg_m3 = 400.0\n\
             [materials.sponge.porous_lenaerts2009]\nporosity = 0.7\npermeability_m2 = 1e-9\n\
             {pool}\
             [[bodies]]\nmaterial = \"pine\"\nshape = {{ box = {{ min = [0.05, 0.3, 0.1], max = [0.17, 0.38, 0.2] }} }}\n\
             [[bodies]]\nmaterial = \"jelly\"\nshape = {{ sphere = {{ centre = [0.3, 0.38, 0.15], radius_m = 0.07 }} }}\n\
             [[bodies]]\nmaterial = \"sponge\"\nshape = {{ box = {{ min = [0.42, 0.3, 0.08], max = [0.54, 0.38, 0.22] }} }}\n\
             [[bodies]]\nmaterial = \"linen\"\n\
             shape = {{ sheet = {{ corner = [0.05, 0.5, 0.05], edge_u = [0.5, 0.0, 0.0], edge_v = [0.0, 0.0, 0.2] }} }}\n\
             [[emitters]]\nmaterial = \"water\"\n\
             jet = {{ origin = [0.3, 0.55, 0.15], direction = [0, -1, 0], radius_m = 0.04, speed_m_s = 2.0, stop_s = 1.0 }}\n\
             [[control_particles]]\n\
             keyframes = [{{ time_s = 0.0, position = [0.1, 0.1, 0.15] }}, {{ time_s = 3.0, position = [0.5, 0.1, 0.15] }}]\n"
        ),
    };
    format!("name = \"{case}\"\n{solver}{WATER}{body}{}", tank_text())
}

pub const CASE_NAMES: [&str; 7] = [
    "density_ratio_1000",
    "one_percent_mass",
    "jet_20_m_s",
    "stiff_elastic",
    "cloth_stretched_3x",
    "every_behaviour",
    "random_parameters",
];

/// What one hard case did.
#[derive(Debug, Clone)]
pub struct HardCaseResult {
    pub name: &'static str,
    pub particles: usize,
    pub steps: u64,
    pub wall_s: f64,
    pub smallest_dt_s: Real,
    pub simulated_s: Real,
    /// Set when a step failed (a non-finite value, with its stage).
    pub failure: Option<String>,
    /// Particles outside the tank grown by one spacing (most at once).
    pub outside_tank: usize,
    /// Largest kinetic energy over the energy budget.
    pub energy_ratio: Real,
}

/// Builds the case's simulation, with its special start (masses, stretch).
pub fn build(name: &str) -> Result<Simulation, String> {
    let scene =
        super::parse_scene(&scene_text(name), &format!("validation:hard_cases:{name}")).map_err(|e| e.to_string())?;
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    match name {
        "one_percent_mass" => {
            let p = &mut sim.particles;
            for i in (0..p.len()).step_by(10) {
                p.mass[i] *= 0.01;
            }
        }
        "cloth_stretched_3x" => {
            let p = &mut sim.particles;
            let n = p.len() as Real;
            let centre = p.x.iter().fold(Vec3::zeros(), |a, x| a + x) / n;
            for x in &mut p.x {
                *x = centre + (*x - centre) * 3.0;
            }
        }
        _ => {}
    }
    Ok(sim)
}

/// Runs one case for `steps` steps.
pub fn run_one(name: &'static str, steps: u64) -> Result<HardCaseResult, String> {
    let mut sim = build(name)?;
    let height = TANK_MAX_M[1];
    let mut g_max = sim.settings.gravity_m_s2.norm();
    let energy_of = |sim: &Simulation, i: usize, g: Real| {
        let p = &sim.particles;
        p.mass[i] * (0.5 * p.v[i].norm_squared() + g * height)
    };
    // The energy the start stores in stretched cloth is energy the scene has.
    let stretch = sim.behaviour::<ClothLenaerts2009>().map_or(0.0, |c| c.stretch_energy_j(&sim.particles));
    let mut budget: Real = stretch + (0..sim.particles.len()).map(|i| energy_of(&sim, i, g_max)).sum::<Real>();
    let mut seen_ids: std::collections::HashSet<u32> = sim.particles.id.iter().copied().collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
    let (mut smallest_dt, mut energy_ratio, mut outside): (Real, Real, usize) = (Real::MAX, 0.0, 0);
    let start = Instant::now();
    let mut failure = None;
    let mut changes: Vec<String> = Vec::new();
    let initial = sim.parameters();
    for step in 0..steps {
        if name == "random_parameters" && step % 100 == 0 {
            changes.extend(change_a_parameter(&mut sim, &initial, &mut rng));
            g_max = g_max.max(sim.settings.gravity_m_s2.norm());
        }
        match sim.step() {
            Ok(d) => smallest_dt = smallest_dt.min(d.dt_s),
            Err(e) => {
                let last: Vec<&str> = changes.iter().rev().take(3).map(String::as_str).collect();
                let recent =
                    if last.is_empty() { String::new() } else { format!(" (last changes: {})", last.join(", ")) };
                failure = Some(format!("step {step}: {e}{recent}"));
                break;
            }
        }
        if step % 100 == 0 || step + 1 == steps {
            // Emitted particles bring their energy with them.
            for i in 0..sim.particles.len() {
                if seen_ids.insert(sim.particles.id[i]) {
                    budget += energy_of(&sim, i, g_max);
                }
            }
            let d = sim.diagnostics();
            energy_ratio = energy_ratio.max(d.kinetic_energy_j / budget.max(Real::MIN_POSITIVE));
            outside = outside.max(sim.particles.x.iter().filter(|x| !in_tank(x)).count());
        }
    }
    Ok(HardCaseResult {
        name,
        particles: sim.particles.len(),
        steps: sim.step_count(),
        wall_s: start.elapsed().as_secs_f64(),
        smallest_dt_s: smallest_dt,
        simulated_s: sim.time_s(),
        failure,
        outside_tank: outside,
        energy_ratio,
    })
}

/// Sets one live parameter, picked at random, to a random value inside its
/// range: between half and twice its value in the scene (not a random walk,
/// which wanders off to a speed of sound of 100 km/s within 200 changes, where
/// the step rightly stops as collapsed); says which and to what when accepted.
fn change_a_parameter(
    sim: &mut Simulation,
    initial: &[soak_core::params::ParameterSpec],
    rng: &mut impl Rng,
) -> Option<String> {
    let spec = &initial[rng.gen_range(0..initial.len())];
    let ParameterValue::Double(now) = spec.value else { return None };
    let value = match spec.bound {
        ParameterBound::UnitInterval => rng.gen_range(0.05..=1.0),
        ParameterBound::AnyFinite => rng.gen_range(-20.0..=0.0),
        _ if now > 0.0 => now * rng.gen_range(0.5..=2.0),
        _ => rng.gen_range(0.0..=1.0),
    };
    // A value its range refuses (an integer count, a tolerance's own bounds) is
    // refused here as it would be from outside, and the case goes on.
    sim.set_parameter(&spec.name, ParameterValue::Double(value))
        .ok()
        .map(|()| format!("{} = {value:.4} at t = {:.4} s", spec.name, sim.time_s()))
}

/// The `hard_cases` validation case: every hard case, [`STEPS`] steps each.
pub fn run() -> Result<CaseReport, String> {
    run_with(STEPS)
}

pub fn run_with(steps: u64) -> Result<CaseReport, String> {
    let start = Instant::now();
    let mut checks = Vec::new();
    let (mut particles, mut total_steps) = (0, 0);
    let mut failures = Vec::new();
    for name in CASE_NAMES {
        let r = run_one(name, steps)?;
        particles += r.particles;
        total_steps += r.steps;
        checks.push(Check::bounded(format!("{name}.failed_steps"), r.failure.is_some() as u8 as Real, 0.0));
        checks.push(Check::bounded(format!("{name}.steps_short"), (steps - r.steps) as Real, 0.0));
        checks.push(Check::bounded(format!("{name}.outside_tank"), r.outside_tank as Real, 0.0));
        checks.push(Check::bounded(format!("{name}.energy_ratio"), r.energy_ratio, 2.0));
        checks.push(Check::at_least(format!("{name}.simulated_s"), r.simulated_s, MIN_SIMULATED_S));
        checks.push(Check::reported(format!("{name}.wall_s"), r.wall_s as Real));
        checks.push(Check::reported(format!("{name}.smallest_dt_s"), r.smallest_dt_s));
        if let Some(f) = r.failure {
            failures.push(format!("{name}: {f}"));
        }
    }
    Ok(CaseReport::from_checks(
        "hard_cases",
        particles,
        total_steps,
        start.elapsed().as_secs_f64(),
        format!(
            "{} hard cases, {steps} steps each: no non-finite value, no particle out of the tank grown by a spacing, kinetic energy ≤ 2 × the energy given, ≥ {MIN_SIMULATED_S} s simulated{}",
            CASE_NAMES.len(),
            if failures.is_empty() { String::new() } else { format!("; failed: {}", failures.join("; ")) }
        ),
        checks,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_hard_case_builds_and_takes_a_few_steps() {
        for name in CASE_NAMES {
            let r = run_one(name, 20).unwrap();
            assert!(r.failure.is_none() && r.steps == 20, "{name}: {r:?}");
            assert_eq!(r.outside_tank, 0, "{name}");
        }
    }

    #[test]
    fn the_special_starts_are_what_they_say() {
        let sim = build("one_percent_mass").unwrap();
        let p = &sim.particles;
        assert!((p.mass[0] / p.mass[1] - 0.01).abs() < 1e-9);
        let cloth = build("cloth_stretched_3x").unwrap();
        let stretch = cloth.behaviour::<ClothLenaerts2009>().unwrap().max_stretch(&cloth.particles);
        assert!((stretch - 2.0).abs() < 0.05, "3 × the rest length is a stretch of 2: {stretch}");
    }
}
