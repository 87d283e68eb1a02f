//! Porous flow inside porous solids (thesis 6.3–6.4): each porous particle
//! holds absorbed fluid mass m_p in its pore volume φV, with saturation
//! S = m_p/(ρ_f φ V) (Eq 6.1), and the mass moves between particles by the
//! capillary-driven Darcy flow of Eq 6.2–6.9:
//! - capillary potential P^c = k_c (1 − S)^α (Eq 6.3) and its SPH gradient
//!   (Eq 6.2), in the difference form Σ_j V_j (P^c_j − P^c_i) ∇W_ij over porous
//!   neighbours: the thesis' Σ_j V_j P^c_j ∇W_ij is not zero for a uniform
//!   potential at the surface of a body, where it would drive mass out into the
//!   air;
//! - pore velocity v_p = K/(φ µ) (∇P^c + ρ_f g) (Eq 6.6 without the pore
//!   pressure of Eq 6.5, which is not built yet);
//! - diffusion (Eq 6.7–6.8): mass flows from j to i at the rate
//!   d_ji V_j m_pj ∇²W_ij with d_ji = max(0, v_pj · (x_i − x_j)) S_j^β. The thesis
//!   writes d_ij = v_pj · x̂ S_j^β, a velocity, where Eq 6.7 needs a diffusivity
//!   (m²/s): soak keeps the offset's length, and keeps only the downstream
//!   direction of the source's pore velocity, so every flow is an upwind flow
//!   from its source. ∇²W is the viscosity kernel's Laplacian (positive), the
//!   one Müller et al. 2005 diffuse with; sizes mix by Eq 3.20;
//! - explicit Euler (Eq 6.9), made exact: each pair's transfer is computed once
//!   by the same expression for both particles and moves mass from one to the
//!   other, so the total is conserved to round-off; a source's transfers are
//!   scaled down so that together they never exceed its absorbed mass, and a
//!   receiver's inflows so that they never exceed its free pore volume
//!   (1 − S)φVρ_f, the thesis' explicit check against the free and occupied
//!   volumes. The time step keeps the fastest particle's outflow below half its
//!   mass per step.
//!
//! Porosity stays at its rest value φ0 and the pore pressure of Eq 6.4–6.5 is
//! not built yet; neither are absorption from and emission into free fluid
//! (6.5), nor the material changes of 6.6.

use super::{per_material, Behaviour, Stage, StepContext};
use crate::kernels::{averaged_gradient, averaged_laplacian, Kernel, Spiky, ViscosityKernel};
use crate::materials::Material;
use crate::neighbours::for_each_neighbour;
use crate::particles::PorousFields;
use crate::scene::ranges::{Fraction, NonNegative, Positive, Ranged, UnitInterval};
use crate::{Real, Vec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Scene parameters (`[materials.NAME.porous_lenaerts2009]`), thesis values as defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PorousParams {
    /// Rest porosity φ0, in (0, 1]. Default 0.7 (the thesis' sponge).
    #[serde(default = "default_porosity")]
    pub porosity: Ranged<UnitInterval>,
    /// Permeability K (m²), > 0. Default 1e-12.
    #[serde(default = "default_permeability")]
    pub permeability_m2: Ranged<Positive>,
    /// k_c of Eq 6.3 (Pa), ≥ 0. Default 15 000.
    #[serde(default = "default_capillary_pressure")]
    pub capillary_pressure_pa: Ranged<NonNegative>,
    /// α of Eq 6.3, in (0, 1]. Default 0.1.
    #[serde(default = "default_capillary_exponent")]
    pub capillary_exponent: Ranged<UnitInterval>,
    /// β of Eq 6.8, > 0. Default 7.
    #[serde(default = "default_saturation_exponent")]
    pub saturation_exponent: Ranged<Positive>,
    /// Viscosity µ of the absorbed fluid (Pa·s), > 0. Default 1e-3 (water).
    #[serde(default = "default_viscosity")]
    pub fluid_viscosity_pa_s: Ranged<Positive>,
    /// Density ρ_f of the absorbed fluid (kg/m³), > 0. Default 1000.
    #[serde(default = "default_fluid_density")]
    pub fluid_density_kg_m3: Ranged<Positive>,
    /// Saturation the particles start with, in [0, 1]. Default 0 (dry).
    #[serde(default = "default_initial_saturation")]
    pub initial_saturation: Ranged<Fraction>,
    /// Darkening factor δ of Eq 6.13: a fully wet particle shows δ × its dry
    /// colour, in (0, 1]. Default 0.4.
    #[serde(default = "default_wet_darkening")]
    pub wet_darkening: Ranged<UnitInterval>,
}

impl Default for PorousParams {
    fn default() -> Self {
        Self {
            porosity: default_porosity(),
            permeability_m2: default_permeability(),
            capillary_pressure_pa: default_capillary_pressure(),
            capillary_exponent: default_capillary_exponent(),
            saturation_exponent: default_saturation_exponent(),
            fluid_viscosity_pa_s: default_viscosity(),
            fluid_density_kg_m3: default_fluid_density(),
            initial_saturation: default_initial_saturation(),
            wet_darkening: default_wet_darkening(),
        }
    }
}

fn default_porosity() -> Ranged<UnitInterval> {
    Ranged::new(0.7)
}
fn default_permeability() -> Ranged<Positive> {
    Ranged::new(1e-12)
}
fn default_capillary_pressure() -> Ranged<NonNegative> {
    Ranged::new(15_000.0)
}
fn default_capillary_exponent() -> Ranged<UnitInterval> {
    Ranged::new(0.1)
}
fn default_saturation_exponent() -> Ranged<Positive> {
    Ranged::new(7.0)
}
fn default_viscosity() -> Ranged<Positive> {
    Ranged::new(1e-3)
}
fn default_fluid_density() -> Ranged<Positive> {
    Ranged::new(1000.0)
}
fn default_initial_saturation() -> Ranged<Fraction> {
    Ranged::new(0.0)
}
fn default_wet_darkening() -> Ranged<UnitInterval> {
    Ranged::new(0.4)
}

/// Saturation S (Eq 6.1) and wetness S·φ (Eq 6.13) of particle `i`; 0 for
/// particles that are not porous.
pub fn saturation_and_wetness(p: &crate::particles::Particles, materials: &[Material], i: usize) -> (Real, Real) {
    let (Some(porous), Some(params)) = (p.optional.porous.as_ref(), materials[p.material[i] as usize].porous.as_ref())
    else {
        return (0.0, 0.0);
    };
    let capacity = params.fluid_density_kg_m3.get() * porous.pore_volume_m3(i);
    if capacity <= 0.0 {
        return (0.0, 0.0);
    }
    let s = (porous.absorbed_mass_kg[i] / capacity).clamp(0.0, 1.0);
    (s, s * porous.porosity[i])
}

/// The wet look of Eq 6.13 applied to a colour: w δ c + (1 − w) c for wetness w.
pub fn wet_colour(rgb: [u8; 3], wetness: Real, darkening: Real) -> [u8; 3] {
    let factor = 1.0 - wetness.clamp(0.0, 1.0) * (1.0 - darkening);
    rgb.map(|c| (c as Real * factor).round().clamp(0.0, 255.0) as u8)
}

#[derive(Clone, Copy, Debug)]
struct Coefficients {
    capillary_pressure: Real,
    capillary_exponent: Real,
    saturation_exponent: Real,
    viscosity: Real,
    fluid_density: Real,
}

pub struct PorousLenaerts2009 {
    /// Per material; `None` where the material is not porous.
    table: Vec<Option<Coefficients>>,
    saturation: Vec<Real>,
    capillary: Vec<Real>,
    /// S^β V m_p of every particle: what its outflows scale with (Eq 6.7–6.8).
    source_weight: Vec<Real>,
    pore_velocity: Vec<Vec3>,
    /// Per source: the share of its raw transfers it can afford this step.
    source_scale: Vec<Real>,
    /// Per receiver: the share of its (source-scaled) inflows it can hold.
    receiver_scale: Vec<Real>,
    /// Largest raw outflow of a particle over its absorbed mass (1/s), last step.
    max_outflow_rate: Real,
}

impl PorousLenaerts2009 {
    pub fn for_materials(materials: &[Material]) -> Option<Self> {
        per_material(materials, |m| {
            m.porous.as_ref().map(|p| Coefficients {
                capillary_pressure: p.capillary_pressure_pa.get(),
                capillary_exponent: p.capillary_exponent.get(),
                saturation_exponent: p.saturation_exponent.get(),
                viscosity: p.fluid_viscosity_pa_s.get(),
                fluid_density: p.fluid_density_kg_m3.get(),
            })
        })
        .map(|table| Self {
            table,
            saturation: Vec::new(),
            capillary: Vec::new(),
            source_weight: Vec::new(),
            pore_velocity: Vec::new(),
            source_scale: Vec::new(),
            receiver_scale: Vec::new(),
            max_outflow_rate: 0.0,
        })
    }

    /// Eq 6.1–6.6: saturation, capillary potential, pore velocity, and the
    /// fastest outflow (for the time step).
    fn prepare(&mut self, ctx: &mut StepContext) {
        let p = &*ctx.particles;
        let Some(porous) = p.optional.porous.as_ref() else { return };
        let (x, h, material) = (&p.x, &p.h, &p.material);
        let lists = ctx.neighbours;
        let table = &self.table;
        let n = x.len();
        let coefficients = |i: usize| porous_coefficients(table, porous, material, i);

        self.saturation.resize(n, 0.0);
        self.capillary.resize(n, 0.0);
        self.source_weight.resize(n, 0.0);
        self.saturation
            .par_iter_mut()
            .zip(self.capillary.par_iter_mut())
            .zip(self.source_weight.par_iter_mut())
            .enumerate()
            .for_each(|(i, ((s, pc), weight))| {
                let Some(c) = coefficients(i) else { return };
                let m = porous.absorbed_mass_kg[i];
                *s = (m / (c.fluid_density * porous.pore_volume_m3(i))).clamp(0.0, 1.0);
                *pc = c.capillary_pressure * (1.0 - *s).powf(c.capillary_exponent);
                *weight = s.powf(c.saturation_exponent) * porous.volume_m3[i] * m;
            });

        let capillary = &self.capillary;
        let gravity = ctx.gravity_m_s2;
        self.pore_velocity.resize(n, Vec3::zeros());
        self.pore_velocity.par_iter_mut().enumerate().for_each(|(i, vp)| {
            let Some(c) = coefficients(i) else { return };
            let kernel = Spiky::new(h[i]);
            let mut gradient = Vec3::zeros();
            for_each_neighbour(lists, i, &x[i], x, |j, xij, r| {
                if coefficients(j).is_some() {
                    gradient += averaged_gradient(&kernel, h[j], xij, r)
                        * (porous.volume_m3[j] * (capillary[j] - capillary[i]));
                }
            });
            *vp = (gradient + gravity * c.fluid_density)
                * (porous.permeability_m2[i] / (porous.porosity[i] * c.viscosity));
        });

        let flow = Flow {
            table,
            porous,
            material,
            x,
            h,
            source_weight: &self.source_weight,
            pore_velocity: &self.pore_velocity,
        };
        self.max_outflow_rate = (0..n)
            .into_par_iter()
            .filter(|&i| porous.absorbed_mass_kg[i] > 0.0)
            .map(|i| {
                let mut out = 0.0;
                for_each_neighbour(lists, i, &x[i], x, |j, _, _| out += flow.rate(i, j));
                out / porous.absorbed_mass_kg[i]
            })
            .reduce(|| 0.0, Real::max);
    }

    /// Eq 6.7–6.9 over `dt`, conserving the absorbed mass exactly and keeping
    /// every particle between empty and full.
    fn apply(&mut self, dt: Real, ctx: &mut StepContext) {
        let p = &mut *ctx.particles;
        let Some(porous) = p.optional.porous.as_mut() else { return };
        let (x, h, material) = (&p.x, &p.h, &p.material);
        let lists = ctx.neighbours;
        let n = x.len();
        if self.source_weight.len() != n {
            return;
        }
        let change: Vec<Real> = {
            let porous = &*porous;
            let flow = Flow {
                table: &self.table,
                porous,
                material,
                x,
                h,
                source_weight: &self.source_weight,
                pore_velocity: &self.pore_velocity,
            };
            // Sources: their transfers together at most their absorbed mass.
            self.source_scale.resize(n, 1.0);
            self.source_scale.par_iter_mut().enumerate().for_each(|(i, scale)| {
                let mut out = 0.0;
                for_each_neighbour(lists, i, &x[i], x, |j, _, _| out += flow.rate(i, j) * dt);
                let m = porous.absorbed_mass_kg[i];
                *scale = if out > m { m / out } else { 1.0 };
            });
            // Receivers: their inflows together at most their free pore volume.
            let source_scale = &self.source_scale;
            self.receiver_scale.resize(n, 1.0);
            self.receiver_scale.par_iter_mut().enumerate().for_each(|(i, scale)| {
                *scale = 1.0;
                let Some(c) = flow.coefficients(i) else { return };
                let mut inflow = 0.0;
                for_each_neighbour(lists, i, &x[i], x, |j, _, _| inflow += source_scale[j] * flow.rate(j, i) * dt);
                let free = (c.fluid_density * porous.pore_volume_m3(i) - porous.absorbed_mass_kg[i]).max(0.0);
                if inflow > free {
                    *scale = free / inflow;
                }
            });
            // Each pair's amount leaves one particle and enters the other.
            let receiver_scale = &self.receiver_scale;
            let transfer = |from: usize, to: usize| source_scale[from] * receiver_scale[to] * flow.rate(from, to) * dt;
            (0..n)
                .into_par_iter()
                .map(|i| {
                    let mut net = 0.0;
                    for_each_neighbour(lists, i, &x[i], x, |j, _, _| net += transfer(j, i) - transfer(i, j));
                    net
                })
                .collect()
        };
        for (m, d) in porous.absorbed_mass_kg.iter_mut().zip(change) {
            *m += d;
        }
    }
}

fn porous_coefficients(
    table: &[Option<Coefficients>],
    porous: &PorousFields,
    material: &[u16],
    i: usize,
) -> Option<Coefficients> {
    table[material[i] as usize].filter(|_| porous.porosity[i] > 0.0)
}

/// What the pairwise transfers read.
struct Flow<'a> {
    table: &'a [Option<Coefficients>],
    porous: &'a PorousFields,
    material: &'a [u16],
    x: &'a [Vec3],
    h: &'a [Real],
    source_weight: &'a [Real],
    pore_velocity: &'a [Vec3],
}

impl Flow<'_> {
    fn coefficients(&self, i: usize) -> Option<Coefficients> {
        porous_coefficients(self.table, self.porous, self.material, i)
    }

    /// The raw transfer from `from` to `to` (kg/s) of Eq 6.7–6.8: one
    /// expression, whichever of the two particles evaluates it.
    #[inline]
    fn rate(&self, from: usize, to: usize) -> Real {
        let weight = self.source_weight[from];
        if weight <= 0.0 || self.coefficients(from).is_none() || self.coefficients(to).is_none() {
            return 0.0;
        }
        let offset = self.x[to] - self.x[from];
        let downstream = self.pore_velocity[from].dot(&offset);
        if downstream <= 0.0 {
            return 0.0;
        }
        let laplacian = averaged_laplacian(&ViscosityKernel::new(self.h[from]), self.h[to], offset.norm());
        downstream * weight * laplacian.max(0.0)
    }
}

impl Behaviour for PorousLenaerts2009 {
    fn name(&self) -> &'static str {
        "porous_lenaerts2009"
    }

    fn stages(&self) -> &'static [Stage] {
        &[Stage::MassExchange]
    }

    fn run(&mut self, stage: Stage, ctx: &mut StepContext) {
        if stage == Stage::MassExchange {
            self.prepare(ctx);
        }
    }

    fn max_dt_s(&self, _ctx: &StepContext) -> Option<Real> {
        (self.max_outflow_rate > 0.0).then(|| 0.5 / self.max_outflow_rate)
    }

    /// The transfers need the step's Δt, chosen after the mass-exchange stage.
    fn after_integrate(&mut self, dt: Real, ctx: &mut StepContext) {
        self.apply(dt, ctx);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Simulation;

    /// Two static porous blocks, one on the other, 4 × 4 × 4 particles each.
    fn blocks(gravity: Real, wet_saturation: Real, dry_saturation: Real) -> Simulation {
        let text = format!(
            r#"
name = "t"
[solver]
particle_spacing_m = 0.01
gravity_m_s2 = [0.0, {gravity}, 0.0]
max_dt_s = 0.01
[materials.wet]
kind = "rigid"
[materials.wet.porous_lenaerts2009]
permeability_m2 = 1e-9
initial_saturation = {wet_saturation}
[materials.dry]
kind = "rigid"
[materials.dry.porous_lenaerts2009]
permeability_m2 = 1e-9
initial_saturation = {dry_saturation}
[[bodies]]
material = "dry"
motion = "static"
shape = {{ box = {{ min = [0.0, 0.0, 0.0], max = [0.04, 0.04, 0.04] }} }}
[[bodies]]
material = "wet"
motion = "static"
shape = {{ box = {{ min = [0.0, 0.04, 0.0], max = [0.04, 0.08, 0.04] }} }}
"#
        );
        crate::Scene::parse(&text, "t").unwrap().instantiate().unwrap()
    }

    fn absorbed(sim: &Simulation) -> &[Real] {
        &sim.particles.optional.porous.as_ref().unwrap().absorbed_mass_kg
    }

    #[test]
    fn water_moves_into_the_dry_block_and_the_total_stays_exact() {
        let mut sim = blocks(-9.81, 1.0, 0.0);
        let total: Real = absorbed(&sim).iter().sum();
        for _ in 0..300 {
            sim.step().unwrap();
        }
        let p = &sim.particles;
        let porous = p.optional.porous.as_ref().unwrap();
        let now: Real = porous.absorbed_mass_kg.iter().sum();
        assert!((now - total).abs() <= 1e-13 * total, "total {total} → {now}");
        for i in 0..p.len() {
            let capacity = 1000.0 * porous.pore_volume_m3(i);
            let m = porous.absorbed_mass_kg[i];
            assert!((0.0..=capacity * (1.0 + 1e-12)).contains(&m), "particle {i}: {m} of {capacity} kg");
        }
        let in_dry: Real = (0..p.len()).filter(|&i| p.x[i].y < 0.04).map(|i| porous.absorbed_mass_kg[i]).sum();
        assert!(in_dry > 0.05 * total, "only {in_dry} of {total} kg moved down");
    }

    #[test]
    fn uniform_saturation_without_gravity_does_not_flow() {
        let mut sim = blocks(0.0, 0.5, 0.5);
        let before = absorbed(&sim).to_vec();
        for _ in 0..20 {
            sim.step().unwrap();
        }
        assert_eq!(absorbed(&sim), before.as_slice());
    }

    #[test]
    fn wet_colour_darkens_by_delta_at_full_wetness() {
        assert_eq!(wet_colour([200, 100, 50], 0.0, 0.4), [200, 100, 50]);
        assert_eq!(wet_colour([200, 100, 50], 1.0, 0.4), [80, 40, 20]);
    }
}
