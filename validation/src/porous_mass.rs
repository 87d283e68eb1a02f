//! `porous_mass` case (VALIDATION.md "Mass conservation"): free plus absorbed
//! water must stay constant to round-off through absorption, diffusion and
//! emission. A dry porous block (dynamic, rigid) is dropped into a shallow tank
//! beside a saturated static one standing in the water, and a wet elastic porous
//! ball drops onto the static block: fluid particles are absorbed (shrinking,
//! and removed when empty), water diffuses between the bodies, and saturated
//! pores give water back to shrunk fluid particles. The metric is the largest
//! relative change of the total per 10⁴ steps.
//!
//! Not covered yet: emission by creating new fluid particles (not built).

use super::{CaseReport, Check};
use soak_core::behaviours::porous_lenaerts2009::{absorbed_mass_kg, PorousFields};
use soak_core::particles::Phase;
use soak_core::{Real, Simulation};
use std::time::Instant;

const SCENE: &str = r#"
name = "porous_mass"
[solver]
particle_spacing_m = 0.02
[materials.water]
kind = "fluid"
speed_of_sound_m_s = 25.0
[materials.water.viscosity_monaghan1992]
alpha = 0.1
[materials.dry]
kind = "rigid"
rest_density_kg_m3 = 300.0
[materials.dry.porous_lenaerts2009]
permeability_m2 = 1e-9
[materials.wet]
kind = "rigid"
rest_density_kg_m3 = 300.0
[materials.wet.porous_lenaerts2009]
permeability_m2 = 3e-10
porosity = 0.5
initial_saturation = 1.0
[materials.foam]
kind = "elastic"
rest_density_kg_m3 = 400.0
[materials.foam.elastic_becker2009]
youngs_modulus_pa = 1e5
[materials.foam.porous_lenaerts2009]
permeability_m2 = 1e-9
initial_saturation = 0.8
[[bodies]]
material = "water"
shape = { box = { min = [0.0, 0.0, 0.0], max = [0.5, 0.06, 0.2] } }
[[bodies]]
material = "dry"
shape = { box = { min = [0.04, 0.1, 0.04], max = [0.2, 0.2, 0.16] } }
[[bodies]]
material = "wet"
motion = "static"
shape = { box = { min = [0.3, 0.0, 0.04], max = [0.44, 0.12, 0.16] } }
[[bodies]]
material = "foam"
shape = { sphere = { centre = [0.37, 0.22, 0.1], radius_m = 0.05 } }
[[walls]]
container = { min = [0.0, 0.0, 0.0], max = [0.5, 0.4, 0.2], open_top = true }
"#;

pub const STEPS: u64 = 10_000;
pub const MAX_DRIFT: Real = 1e-12;
/// The water the dry block must have taken in the run (kg): it takes 1.42 kg
/// (2026-12-19), so a model that exchanges nothing, which conserves mass
/// trivially, fails.
const MIN_ABSORBED_KG: Real = 0.1;

/// Free fluid mass plus the mass absorbed in porous particles (kg).
pub(super) fn water_total(sim: &Simulation) -> Real {
    sim.particles.free_fluid_mass_kg() + absorbed_mass_kg(&sim.particles)
}

/// Steps a porous scene and keeps what the porous cases report about its water.
pub(super) struct WaterWatch {
    /// Free + absorbed water at the start (kg).
    pub total: Real,
    /// Largest |M(t) − M(0)|/M(0) seen.
    pub drift: Real,
    /// Smallest fluid particle seen, as a share of a full one.
    pub smallest: Real,
    /// Most particles at once.
    pub most_particles: usize,
}

impl WaterWatch {
    pub fn new(sim: &Simulation) -> Self {
        Self { total: water_total(sim), drift: 0.0, smallest: 1.0, most_particles: sim.particles.len() }
    }

    /// One step of `sim`, then the water's figures.
    pub fn step(&mut self, sim: &mut Simulation) -> Result<(), String> {
        sim.step().map_err(|e| e.to_string())?;
        self.drift = self.drift.max((water_total(sim) - self.total).abs() / self.total);
        self.smallest = self.smallest.min(smallest_fluid_share(sim));
        self.most_particles = self.most_particles.max(sim.particles.len());
        Ok(())
    }
}

/// The smallest fluid particle, as a share of the full particle mass (1 without fluid).
pub(super) fn smallest_fluid_share(sim: &Simulation) -> Real {
    let p = &sim.particles;
    (0..p.len())
        .filter(|&i| p.phase[i] == Phase::Fluid)
        .map(|i| p.mass[i] / sim.materials[p.material[i] as usize].particle_mass_kg)
        .fold(1.0, Real::min)
}

pub fn run() -> Result<CaseReport, String> {
    run_with(&[])
}

/// The case at spacing `dx` (the scene's is 0.02 m).
pub fn run_at(dx: Real) -> Result<CaseReport, String> {
    run_with(&[super::spacing_override(dx)])
}

fn run_with(overrides: &[String]) -> Result<CaseReport, String> {
    let scene = super::parse_scene_with(SCENE, "validation:porous_mass", overrides).map_err(|e| e.to_string())?;
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    let mut watch = WaterWatch::new(&sim);
    let (fluid_particles, dry_start) = (sim.particles.len(), dry_mass(&sim));
    let start = Instant::now();
    for _ in 0..STEPS {
        watch.step(&mut sim)?;
    }
    let moved = dry_mass(&sim) - dry_start;
    let removed = fluid_particles - sim.particles.len();
    Ok(CaseReport::from_checks(
        "porous_mass",
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!(
            "|M(t) − M(0)|/M(0) of free + absorbed water ≤ {MAX_DRIFT:e} over {STEPS} steps, with at least \
             {MIN_ABSORBED_KG} kg taken in by the dry block"
        ),
        vec![
            Check::bounded("mass_drift_rel", watch.drift, MAX_DRIFT),
            // Conservation is trivial if nothing moves: the dry block must take water.
            Check::at_least("absorbed_by_dry_block_kg", moved, MIN_ABSORBED_KG),
            Check::reported("water_kg", watch.total),
            Check::reported("fluid_particles_removed", removed as Real),
            Check::reported("smallest_fluid_particle_share", watch.smallest),
            Check::reported("simulated_s", sim.time_s()),
        ],
    )
    .simulated(sim.time_s()))
}

/// Absorbed mass in the initially dry block (material "dry"); 0 without porous flow.
fn dry_mass(sim: &Simulation) -> Real {
    let p = &sim.particles;
    let dry = sim.materials.iter().position(|m| m.name == "dry").unwrap_or(usize::MAX) as u16;
    let Some(porous) = p.optional.block::<PorousFields>() else { return 0.0 };
    (0..p.len()).filter(|&i| p.material[i] == dry).map(|i| porous.absorbed_mass_kg[i]).sum()
}
