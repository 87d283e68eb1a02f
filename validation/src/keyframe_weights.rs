//! `keyframe_weights` case (issue 14, thesis 7.2.1–7.2.3): a water box whose
//! viscosity weight is keyframed 0 → 1 → 0 on the time line (smoothstep) and
//! whose viscosity α is keyframed 0.02 → 0.3 → 0.02 (linear), beside a warm
//! block of another fluid whose viscosity weight follows each particle's own
//! temperature, w(T) = 1 below 310 K falling linearly to 0 at 330 K (its
//! bottom layer held at 340 K, so the temperatures spread through it).
//! At five times every particle's weight and the material's α must equal the
//! keyframes' values, worked out here from the keys (not by the simulator's
//! interpolation), to 1e-12: a weight held at a key, a missing smoothstep or a
//! temperature read from the wrong particle all fail.
//!
//! The weights must also act (bookkeeping alone passes for a method that
//! ignores its column): two water blobs collide head-on in zero gravity
//! (`collision`), with viscosity α = 1 weighted 1, unweighted, weighted 0, and
//! without viscosity. Their kinetic energy after the collision must be the
//! same, to 1e-9, for weight 1 and no weights, and for weight 0 and no
//! viscosity, while viscosity takes away at least [`MIN_VISCOUS_LOSS`] of it
//! (else the comparison says nothing).

use super::{CaseReport, Check};
use soak_core::params::live::ParameterValue;
use soak_core::simulation::Simulation;
use soak_core::sources::weights::BehaviourWeights;
use soak_core::Real;
use std::time::Instant;

pub const MAX_ERROR: Real = 1e-12;
/// Largest relative difference of the collisions' kinetic energies that must agree.
const MAX_WEIGHTED_DIFFERENCE: Real = 1e-9;
/// Least share of the inviscid collision's kinetic energy the viscous one must lose.
const MIN_VISCOUS_LOSS: Real = 0.1;
const COLLISION_S: Real = 0.4;

/// Two 0.1 m water blobs at ±0.5 m/s in zero gravity; `viscosity` is the
/// water's viscosity table line or nothing.
fn collision(viscosity: &str) -> String {
    format!(
        r#"
name = "keyframe_weights_collision"
[solver]
particle_spacing_m = 0.02
gravity_m_s2 = [0.0, 0.0, 0.0]
pressure = "dfsph_bender2017"
[materials.water]
kind = "fluid"
{viscosity}
[[bodies]]
material = "water"
shape = {{ box = {{ min = [0.0, 0.0, 0.0], max = [0.1, 0.1, 0.1] }} }}
velocity_m_s = [0.5, 0.0, 0.0]
[[bodies]]
material = "water"
shape = {{ box = {{ min = [0.14, 0.0, 0.0], max = [0.24, 0.1, 0.1] }} }}
velocity_m_s = [-0.5, 0.0, 0.0]
"#
    )
}

/// The kinetic energy after [`COLLISION_S`] of the collision with `viscosity`.
fn collision_energy_j(viscosity: &str) -> Result<(Real, u64), String> {
    let mut sim = super::parse_scene(&collision(viscosity), "keyframe_weights_collision")
        .map_err(|e| e.to_string())?
        .instantiate()
        .map_err(|e| e.to_string())?;
    while sim.time_s() < COLLISION_S {
        sim.step().map_err(|e| e.to_string())?;
    }
    Ok((sim.diagnostics().kinetic_energy_j, sim.step_count()))
}

/// The collision's checks: weights 1 and 0 against no weights and no viscosity.
fn collision_checks() -> Result<(Vec<Check>, u64), String> {
    let viscous = "viscosity_monaghan1992 = { alpha = 1.0 }";
    let weighted =
        |w: Real| format!("{viscous}\nweights.viscosity_monaghan1992 = {{ keys = [[0.0, {w:?}], [1.0, {w:?}]] }}");
    let (on, s1) = collision_energy_j(&weighted(1.0))?;
    let (unweighted, s2) = collision_energy_j(viscous)?;
    let (off, s3) = collision_energy_j(&weighted(0.0))?;
    let (inviscid, s4) = collision_energy_j("")?;
    let relative = |a: Real, b: Real| (a - b).abs() / b.abs().max(Real::MIN_POSITIVE);
    Ok((
        vec![
            Check::bounded("weight_1_against_unweighted_rel", relative(on, unweighted), MAX_WEIGHTED_DIFFERENCE),
            Check::bounded("weight_0_against_inviscid_rel", relative(off, inviscid), MAX_WEIGHTED_DIFFERENCE),
            Check::at_least("viscous_loss_share", 1.0 - unweighted / inviscid, MIN_VISCOUS_LOSS),
            Check::reported("collision_energy_inviscid_j", inviscid),
            Check::reported("collision_energy_viscous_j", unweighted),
        ],
        s1 + s2 + s3 + s4,
    ))
}
const TIMES_S: [Real; 5] = [0.2, 0.6, 1.0, 1.4, 1.8];
const METHOD: &str = "viscosity_monaghan1992";

const SCENE: &str = r#"
name = "keyframe_weights"
[solver]
particle_spacing_m = 0.02
pressure = "dfsph_bender2017"

[materials.water]
kind = "fluid"
viscosity_monaghan1992 = { alpha = 0.02 }
weights.viscosity_monaghan1992 = { interpolation = "smoothstep", keys = [[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]] }
properties."viscosity_monaghan1992.alpha" = { keys = [[0.0, 0.02], [1.0, 0.3], [2.0, 0.02]] }

[materials.wax]
kind = "fluid"
rest_density_kg_m3 = 900.0
viscosity_monaghan1992 = { alpha = 0.5 }
weights.viscosity_monaghan1992 = { on = "temperature_k", keys = [[310.0, 1.0], [330.0, 0.0]] }
[materials.wax.heat_diffusion_cleary1999]
conductivity_w_m_k = 2000.0
heat_capacity_j_kg_k = 1000.0
initial_temperature_k = 300.0
sources = [{ shape = { box = { min = [0.3, 0.0, 0.0], max = [0.5, 0.025, 0.2] } }, temperature_k = 340.0 }]

[[walls]]
container = { min = [0.0, 0.0, 0.0], max = [0.5, 0.4, 0.2] }

[[bodies]]
material = "water"
shape = { box = { min = [0.0, 0.0, 0.0], max = [0.2, 0.2, 0.2] } }

[[bodies]]
material = "wax"
shape = { box = { min = [0.3, 0.0, 0.0], max = [0.5, 0.2, 0.2] } }
"#;

/// The time-line weight: smoothstep between (0, 0), (1, 1), (2, 0).
fn water_weight(t: Real) -> Real {
    let (s, rising) = if t < 1.0 { (t.max(0.0), true) } else { ((t - 1.0).min(1.0), false) };
    let smooth = s * s * (3.0 - 2.0 * s);
    if rising {
        smooth
    } else {
        1.0 - smooth
    }
}

/// α: linear between (0, 0.02), (1, 0.3), (2, 0.02).
fn water_alpha(t: Real) -> Real {
    let t = t.clamp(0.0, 2.0);
    if t < 1.0 {
        0.02 + 0.28 * t
    } else {
        0.3 - 0.28 * (t - 1.0)
    }
}

/// w(T): 1 up to 310 K, 0 from 330 K, linear between.
fn wax_weight(temperature: Real) -> Real {
    ((330.0 - temperature) / 20.0).clamp(0.0, 1.0)
}

fn alpha_of(sim: &Simulation) -> Real {
    let name = format!("materials.water.{METHOD}.alpha");
    match sim.parameters().into_iter().find(|p| p.name == name).map(|p| p.value) {
        Some(ParameterValue::Double(v)) => v,
        _ => Real::NAN,
    }
}

pub fn run() -> Result<CaseReport, String> {
    let start = Instant::now();
    let mut sim = super::parse_scene(SCENE, "keyframe_weights")
        .map_err(|e| e.to_string())?
        .instantiate()
        .map_err(|e| e.to_string())?;
    let water = sim.materials.iter().position(|m| m.name == "water").ok_or("no water")? as u16;
    let (mut weight_error, mut alpha_error, mut warm_share): (Real, Real, Real) = (0.0, 0.0, 0.0);
    let mut checks = Vec::new();
    for target in TIMES_S {
        while sim.time_s() < target {
            sim.step().map_err(|e| e.to_string())?;
        }
        // The next step evaluates its keyframes at its start time, from the temperatures then.
        let t = sim.time_s();
        // By id: the step may reorder the particles.
        let (_, values) =
            sim.published_fields().into_iter().find(|(n, _)| *n == "temperature").ok_or("no temperatures")?;
        let mut temperature = vec![Real::NAN; sim.particles.id.iter().map(|&id| id as usize + 1).max().unwrap_or(0)];
        for (&id, &v) in sim.particles.id.iter().zip(values) {
            temperature[id as usize] = v;
        }
        sim.step().map_err(|e| e.to_string())?;
        let p = &sim.particles;
        let weights = p.block::<BehaviourWeights>().and_then(|w| w.of(METHOD)).ok_or("no viscosity weights")?;
        let mut warm = 0usize;
        for i in 0..p.len() {
            let expected =
                if p.material[i] == water { water_weight(t) } else { wax_weight(temperature[p.id[i] as usize]) };
            warm += (p.material[i] != water && expected < 1.0) as usize;
            weight_error = weight_error.max((weights[i] - expected).abs());
        }
        alpha_error = alpha_error.max((alpha_of(&sim) - water_alpha(t)).abs());
        warm_share = warm_share.max(warm as Real / p.len() as Real);
        checks.push(Check::reported(format!("water_weight_at_{t:.3}s"), water_weight(t)));
    }
    let mut all = vec![
        Check::bounded("max_weight_error", weight_error, MAX_ERROR),
        Check::bounded("max_property_error", alpha_error, MAX_ERROR),
        // The temperature track must act on some particles, or it was not tested.
        Check::bounded("warm_particles_missing", if warm_share > 0.0 { 0.0 } else { 1.0 }, 0.0),
        Check::reported("warm_particle_share", warm_share),
    ];
    all.extend(checks);
    let (collision, collision_steps) = collision_checks()?;
    all.extend(collision);
    Ok(CaseReport::from_checks(
        "keyframe_weights",
        sim.particles.len(),
        sim.step_count() + collision_steps,
        start.elapsed().as_secs_f64(),
        format!(
            "keyframed weights (time line, smoothstep; temperature, linear) and a keyframed property at {TIMES_S:?} s \
             against the keys: exact to {MAX_ERROR:e}; a viscous collision weighted 1 and 0 as unweighted and \
             inviscid to {MAX_WEIGHTED_DIFFERENCE:e}"
        ),
        all,
    ))
}
