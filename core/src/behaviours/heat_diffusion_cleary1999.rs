//! Heat conduction in SPH after Cleary & Monaghan (1999, "Conduction modelling
//! using smoothed particle hydrodynamics"), beyond the thesis, for the
//! temperature dimension of its behaviours (thesis 7.2.2: weights w(T)).
//!
//! Each particle of a material with this table carries a temperature T (K,
//! [`ThermalFields`], allocated only when a scene uses the method). Its heat
//! Q_i = m_i c_i T_i changes by the pair flows
//!
//!   dQ_i/dt = Σ_j F_ij,  F_ij = s · 4 k_i k_j/(k_i + k_j) · (m_i m_j)/(ρ_i ρ_j)
//!             · (T_i − T_j) · x_ij·∇_i W_ij / (|x_ij|² + η²),
//!
//! the form of their Eq 19 written for the heat of a particle. Every factor is
//! formed from the pair symmetrically (products and sums of the two sides in
//! either order, x_ij·∇W_ij unchanged when i and j swap), so F_ji = −F_ij
//! exactly and conduction conserves the total heat pair by pair. Choices:
//! - ρ is the material's rest density (the volume a particle stands for), so a
//!   static body conducts the same whatever its pressure does;
//! - the Spiky gradient (Eq 3.16), averaged for mixed sizes (Eq 3.20), with
//!   η² = 0.01 h²;
//! - s makes the operator exact for a quadratic field inside the sampling
//!   lattice: the sum of Eq 19 over the lattice applied to T = x² is ∇²T = 2
//!   times 1/s (computed once per scene, as the pressure gradient's normalisation
//!   in `wcsph_becker2007`); at h = 1.55 dx the uncorrected operator gives 0.757 ∇²T, s = 1.32;
//! - walls and particles of materials without the table are insulators;
//! - explicit in time: the flows are found at the mass-exchange stage and
//!   applied once the step's Δt is known; Δt ≤ 0.1 ρ c h²/k (their bound).
//!
//! Heat sources (`sources = [{ shape, temperature_k | power_w, start_s, end_s }]`)
//! act on the material's particles inside their shape while active: a set
//! temperature holds them at it, a power is shared by their masses. What the
//! sources put in is counted ([`HeatDiffusionCleary1999::energy_in_j`]), so the
//! heat gained can be checked against it.

use super::{BuildContext, Method};
use crate::kernels::{averaged_gradient_factor, Kernel, Spiky};
use crate::materials::Material;
use crate::neighbours::for_each_neighbour;
use crate::particles::{columns, Particles};
use crate::pipeline::{Behaviour, Stage, StepContext};
use crate::params::ranges::{AnyFinite, Initial, NonNegative, Positive, Ranged};
use crate::sources::timeline::Dimension;
use crate::geometry::shapes::Shape;
use crate::{Real, Vec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Scene parameters (`[materials.NAME.heat_diffusion_cleary1999]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, crate::params::live::Described)]
#[serde(deny_unknown_fields)]
pub struct HeatParams {
    /// Thermal conductivity k (W/(m·K)), > 0. Default 0.6 (water).
    #[serde(default = "default_conductivity")]
    pub conductivity_w_m_k: Ranged<Positive>,
    /// Specific heat capacity c (J/(kg·K)), > 0. Default 4186 (water).
    #[serde(default = "default_heat_capacity")]
    pub heat_capacity_j_kg_k: Ranged<Positive>,
    /// Temperature the particles start with (K), > 0. Default 293.15.
    #[serde(default = "default_initial_temperature")]
    pub initial_temperature_k: Initial<Positive>,
    /// Heat sources acting on this material's particles.
    #[serde(default)]
    pub sources: Vec<HeatSource>,
}

/// A region that holds the material's particles at a temperature or heats them with a power.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, try_from = "HeatSourceSpec", into = "HeatSourceSpec")]
pub struct HeatSource {
    pub shape: Shape,
    pub action: SourceAction,
    /// Active from this time on (s).
    pub start_s: Real,
    /// Active until this time (s); `None`: for good.
    pub end_s: Option<Real>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SourceAction {
    /// Holds the particles inside at this temperature (K).
    Temperature(Real),
    /// Puts in this power (W; negative: draws it out), shared by mass.
    Power(Real),
}

/// A source as the scene writes it: a shape with exactly one of `temperature_k` and `power_w`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct HeatSourceSpec {
    shape: Shape,
    /// Held temperature (K), > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    temperature_k: Option<Ranged<Positive>>,
    /// Power (W), any finite number.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    power_w: Option<Ranged<AnyFinite>>,
    /// Active from (s), ≥ 0. Default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    start_s: Option<Ranged<NonNegative>>,
    /// Active until (s), ≥ 0. Default: for good.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    end_s: Option<Ranged<NonNegative>>,
}

impl TryFrom<HeatSourceSpec> for HeatSource {
    type Error = String;

    fn try_from(s: HeatSourceSpec) -> Result<Self, String> {
        let action = match (s.temperature_k, s.power_w) {
            (Some(t), None) => SourceAction::Temperature(t.get()),
            (None, Some(p)) => SourceAction::Power(p.get()),
            _ => return Err("a heat source takes exactly one of temperature_k and power_w".into()),
        };
        let (start_s, end_s) = (s.start_s.map_or(0.0, |t| t.get()), s.end_s.map(|t| t.get()));
        if end_s.is_some_and(|end| end <= start_s) {
            return Err(format!("a heat source's end_s must come after its start_s ({start_s} s)"));
        }
        Ok(Self { shape: s.shape, action, start_s, end_s })
    }
}

impl From<HeatSource> for HeatSourceSpec {
    fn from(s: HeatSource) -> Self {
        let (temperature_k, power_w) = match s.action {
            SourceAction::Temperature(t) => (Some(Ranged::new(t)), None),
            SourceAction::Power(p) => (None, Some(Ranged::new(p))),
        };
        Self {
            shape: s.shape,
            temperature_k,
            power_w,
            start_s: Some(Ranged::new(s.start_s)),
            end_s: s.end_s.map(Ranged::new),
        }
    }
}

impl HeatSource {
    /// Whether the source's shape holds `x`.
    pub fn contains(&self, x: &crate::Vec3) -> bool {
        self.shape.contains(x)
    }

    fn active(&self, t: Real) -> bool {
        t >= self.start_s && self.end_s.is_none_or(|end| t < end)
    }
}

fn default_conductivity() -> Ranged<Positive> {
    Ranged::new(0.6)
}
fn default_heat_capacity() -> Ranged<Positive> {
    Ranged::new(4186.0)
}
fn default_initial_temperature() -> Initial<Positive> {
    Initial::new(293.15)
}

columns! {
    /// Temperature of every particle (K); NaN for particles of materials
    /// without heat conduction (they have none).
    pub struct ThermalFields for (id, new) {
        pub temperature_k: Vec<Real> = Real::NAN,
    }
}

/// η² of the pair term as a share of h².
const ETA_SHARE: Real = 0.01;
/// Δt ≤ this × ρ c h²/k.
const STEP_SHARE: Real = 0.1;

#[derive(Clone, Copy, Debug)]
struct Coefficients {
    conductivity: Real,
    heat_capacity: Real,
    rest_density: Real,
    initial_temperature: Real,
}

pub struct HeatDiffusionCleary1999 {
    /// Per material; `None` where the material does not conduct.
    table: Vec<Option<Coefficients>>,
    /// Per material: its sources.
    sources: Vec<Vec<HeatSource>>,
    /// s: the lattice normalisation of the conduction operator.
    scale: Real,
    /// dQ_i/dt of this step (W), per particle.
    heat_rate: Vec<Real>,
    /// Per particle: the temperature a source holds it at this step, NaN if none.
    held: Vec<Real>,
    /// Per particle: its share of its power sources (W).
    source_power: Vec<Real>,
    energy_in_j: Real,
    min_dt_s: Real,
}

/// Σ m c T over the particles whose material has a heat capacity
/// (`capacity(material)`, J/(kg·K)); 0 without temperatures.
pub fn heat_j(p: &Particles, capacity: impl Fn(usize) -> Option<Real>) -> Real {
    let Some(thermal) = p.block::<ThermalFields>() else { return 0.0 };
    (0..p.len())
        .filter_map(|i| capacity(p.material[i] as usize).map(|c| p.mass[i] * c * thermal.temperature_k[i]))
        .sum()
}

impl HeatDiffusionCleary1999 {
    fn coefficients(materials: &[Material]) -> Vec<Option<Coefficients>> {
        materials
            .iter()
            .map(|m| {
                m.params::<HeatParams>().map(|p| Coefficients {
                    conductivity: p.conductivity_w_m_k.get(),
                    heat_capacity: p.heat_capacity_j_kg_k.get(),
                    rest_density: m.rest_density_kg_m3,
                    initial_temperature: p.initial_temperature_k.get(),
                })
            })
            .collect()
    }

    fn step_bound(table: &[Option<Coefficients>], materials: &[Material]) -> Real {
        table
            .iter()
            .zip(materials)
            .filter_map(|(c, m)| c.map(|c| (c, m.smoothing_length_m)))
            .map(|(c, h)| STEP_SHARE * c.rest_density * c.heat_capacity * h * h / c.conductivity)
            .fold(Real::INFINITY, Real::min)
    }

    /// Total heat Σ m c T of the conducting particles (J).
    pub fn total_heat_j(&self, p: &Particles) -> Real {
        heat_j(p, |material| self.table[material].map(|c| c.heat_capacity))
    }

    /// Heat the sources have put in so far (J): power over time, and what
    /// holding particles at a temperature added or took.
    pub fn energy_in_j(&self) -> Real {
        self.energy_in_j
    }

    /// Gives new particles their material's initial temperature, and finds
    /// which particles the active sources hold or heat.
    fn apply_sources(&mut self, ctx: &mut StepContext) {
        let p = &mut *ctx.particles;
        let n = p.len();
        let (table, sources) = (&self.table, &self.sources);
        let (material, x, mass) = (&p.material, &p.x, &p.mass);
        let thermal = p.optional.block_mut::<ThermalFields>();
        let Some(thermal) = thermal else { return };
        for (i, t) in thermal.temperature_k.iter_mut().enumerate() {
            if t.is_nan() {
                if let Some(c) = table[material[i] as usize] {
                    *t = c.initial_temperature;
                }
            }
        }
        self.held.clear();
        self.held.resize(n, Real::NAN);
        self.source_power.clear();
        self.source_power.resize(n, 0.0);
        for (m, own) in sources.iter().enumerate() {
            for source in own.iter().filter(|s| s.active(ctx.time_s)) {
                let inside = |i: usize| material[i] as usize == m && source.shape.contains(&x[i]);
                match source.action {
                    SourceAction::Temperature(t) => (0..n).filter(|&i| inside(i)).for_each(|i| self.held[i] = t),
                    SourceAction::Power(power) => {
                        let total: Real = (0..n).filter(|&i| inside(i)).map(|i| mass[i]).sum();
                        if total > 0.0 {
                            (0..n).filter(|&i| inside(i)).for_each(|i| self.source_power[i] += power * mass[i] / total);
                        }
                    }
                }
            }
        }
    }

    /// dQ_i/dt of every conducting particle from its neighbours (Eq 19 of Cleary & Monaghan).
    fn conduct(&mut self, ctx: &StepContext) {
        let p = &*ctx.particles;
        let Some(thermal) = p.block::<ThermalFields>() else { return };
        let (x, h, mass, material, t) = (&p.x, &p.h, &p.mass, &p.material, &thermal.temperature_k);
        let (table, scale, lists) = (&self.table, self.scale, ctx.neighbours);
        self.heat_rate.resize(p.len(), 0.0);
        self.heat_rate.par_iter_mut().enumerate().for_each(|(i, rate)| {
            *rate = 0.0;
            let Some(ci) = table[material[i] as usize] else { return };
            let kernel = Spiky::new(h[i]);
            for_each_neighbour(lists, i, &x[i], x, |j, _xij, r| {
                let Some(cj) = table[material[j] as usize] else { return };
                let hij = 0.5 * (h[i] + h[j]);
                let x_dot_gradient = averaged_gradient_factor(&kernel, h[j], r) * (r * r);
                let conductance = 4.0 * (ci.conductivity * cj.conductivity) / (ci.conductivity + cj.conductivity);
                let volumes = (mass[i] * mass[j]) / (ci.rest_density * cj.rest_density);
                *rate += scale * conductance * volumes * (t[i] - t[j]) * x_dot_gradient
                    / (r * r + ETA_SHARE * hij * hij);
            });
        });
    }

    /// T += Δt dQ/dt / (m c), and the sources' part.
    fn advance(&mut self, dt: Real, p: &mut Particles) {
        let (table, rate, held, power) = (&self.table, &self.heat_rate, &self.held, &self.source_power);
        let (mass, material) = (&p.mass, &p.material);
        let thermal = p.optional.block_mut::<ThermalFields>();
        let Some(thermal) = thermal else { return };
        let mut energy_in = 0.0;
        for (i, t) in thermal.temperature_k.iter_mut().enumerate() {
            let Some(c) = table[material[i] as usize] else { continue };
            let heat = mass[i] * c.heat_capacity;
            let conducted = *t + dt * rate.get(i).copied().unwrap_or(0.0) / heat;
            let powered = conducted + dt * power[i] / heat;
            energy_in += dt * power[i];
            *t = if held[i].is_nan() {
                powered
            } else {
                energy_in += heat * (held[i] - conducted);
                held[i]
            };
        }
        self.energy_in_j += energy_in;
    }
}

/// 1/s: the conduction operator (with s = 1) applied to T = x² at a particle
/// inside the lattice of spacing dx, over ∇²T = 2.
fn lattice_operator_share(dx: Real, h: Real, volume: Real) -> Real {
    let kernel = Spiky::new(h);
    let reach = (h / dx).ceil() as i32 + 1;
    let mut sum = 0.0;
    for a in -reach..=reach {
        for b in -reach..=reach {
            for c in -reach..=reach {
                let xj = Vec3::new(a as Real, b as Real, c as Real) * dx;
                let r = xj.norm();
                if r == 0.0 || r >= h {
                    continue;
                }
                // x_ij = −x_j, T_i − T_j = −x_j², and each pair term carries 2 k m_j/ρ_j.
                let x_dot_gradient = averaged_gradient_factor(&kernel, h, r) * (r * r);
                sum += 2.0 * volume * (-xj.x * xj.x) * x_dot_gradient / (r * r + ETA_SHARE * h * h);
            }
        }
    }
    sum / 2.0
}

impl Method for HeatDiffusionCleary1999 {
    const NAME: &'static str = "heat_diffusion_cleary1999";
    const SUMMARY: &'static str = "Heat conduction between particles with sources, for weights keyed on temperature (Cleary & Monaghan 1999; thesis 7.2.2).";
    type Params = HeatParams;
    const EVOLVES: &'static [Dimension] = &[Dimension::TemperatureK];

    fn build(ctx: &mut BuildContext) -> Option<Box<dyn Behaviour>> {
        let table = Self::coefficients(ctx.materials);
        let sources = ctx
            .materials
            .iter()
            .map(|m| m.params::<HeatParams>().map_or_else(Vec::new, |p| p.sources.clone()))
            .collect();
        let conducting = ctx.materials.iter().zip(&table).find(|(_, c)| c.is_some()).map(|(m, _)| m)?;
        let (h, volume) = (conducting.smoothing_length_m, conducting.particle_mass_kg / conducting.rest_density_kg_m3);
        let scale = 1.0 / lattice_operator_share(ctx.spacing_m, h, volume);
        // The starting temperatures, before any source acts.
        let p = &mut *ctx.particles;
        p.block_or_insert::<ThermalFields>();
        if let Some(thermal) = p.optional.block_mut::<ThermalFields>() {
            for (t, m) in thermal.temperature_k.iter_mut().zip(&p.material) {
                *t = table[*m as usize].map_or(Real::NAN, |c| c.initial_temperature);
            }
        }
        let min_dt_s = Self::step_bound(&table, ctx.materials);
        Some(Box::new(Self {
            table,
            sources,
            scale,
            heat_rate: Vec::new(),
            held: Vec::new(),
            source_power: Vec::new(),
            energy_in_j: 0.0,
            min_dt_s,
        }))
    }
}

impl Behaviour for HeatDiffusionCleary1999 {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    fn stages(&self) -> &'static [Stage] {
        &[Stage::MassExchange, Stage::Integrate]
    }

    fn run(&mut self, stage: Stage, ctx: &mut StepContext) {
        if stage == Stage::MassExchange {
            self.apply_sources(ctx);
            self.conduct(ctx);
        }
    }

    fn max_dt_s(&self, _ctx: &StepContext) -> Option<Real> {
        self.min_dt_s.is_finite().then_some(self.min_dt_s)
    }

    fn after_integrate(&mut self, dt: Real, ctx: &mut StepContext) {
        self.advance(dt, ctx.particles);
    }

    /// The conductivities and capacities are read again; temperatures and the
    /// energy put in so far stay (the sources are the scene's, not live).
    fn update_parameters(&mut self, materials: &[Material]) {
        self.table = Self::coefficients(materials);
        self.min_dt_s = Self::step_bound(&self.table, materials);
    }

    fn published<'p>(&self, p: &'p Particles) -> Vec<(&'static str, &'p [Real])> {
        p.block::<ThermalFields>().map(|t| vec![("temperature", &t.temperature_k[..])]).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_uncorrected_operator_falls_short_of_the_laplacian() {
        let (dx, h) = (0.01, 0.0155);
        let volume = 1.0 / crate::geometry::lattice::lattice_kernel_sum::<crate::kernels::Poly6>(dx, h);
        let share = lattice_operator_share(dx, h, volume);
        assert!(share > 0.3 && share < 1.0, "the uncorrected operator reaches {share} of ∇²T");
    }

    /// Two touching blocks at 400 and 300 K: heat flows from hot to cold and
    /// the total stays exact (pair flows are antisymmetric bit for bit).
    #[test]
    fn heat_flows_from_hot_to_cold_and_is_conserved() {
        let text = r#"
name = "two_blocks"
[solver]
particle_spacing_m = 0.02
gravity_m_s2 = [0.0, 0.0, 0.0]
[materials.cold]
kind = "rigid"
heat_diffusion_cleary1999 = { conductivity_w_m_k = 400.0, heat_capacity_j_kg_k = 400.0, initial_temperature_k = 300.0 }
[materials.hot]
kind = "rigid"
heat_diffusion_cleary1999 = { conductivity_w_m_k = 400.0, heat_capacity_j_kg_k = 400.0, initial_temperature_k = 400.0 }
[[bodies]]
material = "cold"
motion = "static"
shape = { box = { min = [0.0, 0.0, 0.0], max = [0.08, 0.06, 0.06] } }
[[bodies]]
material = "hot"
motion = "static"
shape = { box = { min = [0.08, 0.0, 0.0], max = [0.16, 0.06, 0.06] } }
"#;
        let mut sim = crate::Scene::parse(text, "two_blocks").unwrap().instantiate().unwrap();
        let heat = |sim: &crate::Simulation| sim.behaviour::<HeatDiffusionCleary1999>().unwrap().total_heat_j(&sim.particles);
        let mean_of = |sim: &crate::Simulation, m: u16| {
            let t = &sim.particles.block::<ThermalFields>().unwrap().temperature_k;
            let mine: Vec<Real> = (0..t.len()).filter(|&i| sim.particles.material[i] == m).map(|i| t[i]).collect();
            mine.iter().sum::<Real>() / mine.len() as Real
        };
        let q0 = heat(&sim);
        for _ in 0..30 {
            sim.step().unwrap();
        }
        assert!(((heat(&sim) - q0) / q0).abs() < 1e-13, "{} against {q0}", heat(&sim));
        // Materials in name order: cold = 0, hot = 1.
        let (cold, hot) = (mean_of(&sim, 0), mean_of(&sim, 1));
        assert!(cold > 300.1 && hot < 399.9 && hot > cold, "cold {cold} K, hot {hot} K");
        assert_eq!(sim.published_fields().len(), 1);
    }
}
