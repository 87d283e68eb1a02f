//! Porous flow inside porous solids (thesis 6.3–6.4): each porous particle
//! holds absorbed fluid mass m_p in its pore volume φV, with saturation
//! S = m_p/(ρ_f φ V) (Eq 6.1), and the mass moves between particles by the
//! capillary-driven Darcy flow of Eq 6.2–6.9:
//! - capillary potential P^c = k_c (1 − S)^α (Eq 6.3) and its SPH gradient
//!   (Eq 6.2), in the difference form Σ_j V_j (P^c_j − P^c_i) ∇W_ij over porous
//!   neighbours: the thesis' Σ_j V_j P^c_j ∇W_ij is not zero for a uniform
//!   potential at the surface of a body, where it would drive mass out into the
//!   air;
//! - porosity following the matrix density φ = φ0 ρ^s_0/ρ^s (Eq 6.4) and the
//!   pore pressure P^p = k_p S ((ρ^s/ρ^s_0)^γ − 1) (Eq 6.5) of deformable
//!   (elastic, cloth) bodies, ρ^s by SPH over their solid masses;
//! - pore velocity v_p = K/(φ µ) (∇P^c − ∇P^p + ρ_f g) (Eq 6.6), ∇P^p in the
//!   same difference form;
//! - diffusion (Eq 6.7–6.8): mass flows from j to i at the rate
//!   d_ji V_j m_pj ∇²W_ij with d_ji = max(0, v_pj · (x_i − x_j)) S_j^β. The thesis
//!   writes d_ij = v_pj · x̂ S_j^β, a velocity, where Eq 6.7 needs a diffusivity
//!   (m²/s): soak keeps the offset's length, and keeps only the downstream
//!   direction of the source's pore velocity, so every flow is an upwind flow
//!   from its source. ∇²W is the viscosity kernel's Laplacian (positive), the
//!   one Müller et al. 2005 diffuse with; sizes mix by Eq 3.20. Between two
//!   media the source's velocity is scaled to the pair's harmonic-mean
//!   permeability, 2 K_i/(K_i + K_j): with the source's alone, water would
//!   enter a 500× tighter medium from a permeable neighbour as fast as it moves
//!   inside the permeable one (measured in `heterogeneous_tank`: the tight
//!   region's bottom then filled 0.02 s after the channel's);
//! - explicit Euler (Eq 6.9), made exact: each pair's transfer is computed once
//!   by the same expression for both particles and moves mass from one to the
//!   other, so the total is conserved to round-off; a source's transfers are
//!   scaled down so that together they never exceed its absorbed mass, and a
//!   receiver's inflows so that they never exceed its free pore volume
//!   (1 − S)φVρ_f, the thesis' explicit check against the free and occupied
//!   volumes. A sub-step keeps the fastest particle's raw outflow below
//!   what it holds ([`MAX_OUTFLOW_SHARE_PER_STEP`]). Every pair's raw rates
//!   are evaluated once per sub-step and kept per neighbour slot;
//! - multi-rate stepping both ways (soak's choice, its cost measured by the
//!   `porous_cost` case): the exchange runs over several mechanical steps at
//!   once where its own bound allows (`schedule.rs`), and in sub-steps where
//!   one mechanical step is longer than one evaluation allows, so the porous
//!   flow never shortens the mechanical step (an implicit solver's steps are
//!   10–50× WCSPH's). Only the pairs of the particles whose own bound is
//!   shorter than the interval take the sub-steps, and only their region is
//!   evaluated again between them (`local.rs`).
//!
//! Free fluid (6.5): a fluid particle beside a porous particle takes part as a
//! saturated pore (φ = 1, S = 1, P^c = 0) in the medium of its most permeable
//! porous neighbour, and exchanges mass with porous particles only. Its V is the
//! volume of a full particle (m0/ρ0) however much it still holds: with its
//! current volume the source weight V m would fall as m², and a draining
//! particle would approach empty ever more slowly instead of being absorbed.
//! - absorption (6.5.1): it gives mass, its h follows its mass (Eq 3.19:
//!   h = h0 (m/m0)^(1/3)); transfers stop at [`MIN_FLUID_MASS_SHARE`] of its full
//!   mass, and there it hands the rest to the porous neighbour with the most
//!   room and is removed (ids of the others stay), so no particle is ever
//!   smaller than that share and the time step keeps a floor;
//! - emission into existing fluid (6.5.2): a shrunk fluid particle takes mass back
//!   up to its full mass, when the pore velocity points at it (gravity on a
//!   saturated body: capillary suction holds water in anything less).
//!
//! Wet bodies get heavier (thesis 6.6): a porous particle's mass is its solid
//! mass plus its absorbed mass, so gravity, inertia and the rigid bodies' mass
//! properties follow the water (the bulk rest density of Eq 6.10 would enter an
//! equation of state; solids here have none, they are boundary volumes to the
//! fluid).
//!
//! Split over ranks ([`crate::decomposition`]), a ghost holds its owner's
//! fields at the start of the exchange, but what is derived from its
//! neighbours is right only as deep as those neighbours reach. So each value
//! a particle reads of its neighbours is made right on every ghost before it
//! is read: the sources' and the receivers' scales of a sub-step, the masses
//! after it (with who exchanged and who is doomed, which the next evaluation
//! and the hand-over read), and the expulsion velocities emission reads. The
//! bounds on the sub-steps and the exchange interval are maxima over every
//! rank's own particles, and a hand-over or an emission anywhere is known
//! everywhere, so every rank takes the same sub-steps on the same steps, and
//! one rank's run is the same.
//!
//! New fluid particles where no fluid is there to take emitted water (6.5.2)
//! are made in `emission.rs`; the effective stress of wet elastic bodies
//! (Eq 6.11) is applied by the elastic model; the wetness field (6.7) is
//! sampled in [`wetness`].

mod emission;
mod evaluation;
mod fields;
mod initial;
mod local;
mod schedule;
pub mod wetness;

pub use fields::{absorbed_mass_kg, own_masses, PorousFields};
pub use initial::{PorousBodyKeys, PorousRegion};

use super::body_keys::BodyKeys;
use super::{per_material, BuildContext, Method, Use};
use crate::kernels::{averaged_laplacian, Kernel, ViscosityKernel};
use crate::materials::{Material, MaterialKind};
use crate::neighbours::for_each_neighbour;
use crate::pipeline::{Behaviour, Stage, StepContext};
use crate::params::ranges::{Fraction, Initial, NonNegative, Positive, Ranged, UnitInterval};
use crate::{Real, Vec3};
use serde::{Deserialize, Serialize};

/// Scene parameters (`[materials.NAME.porous_lenaerts2009]`), thesis values as defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, crate::params::live::Described)]
#[serde(deny_unknown_fields)]
pub struct PorousParams {
    /// Rest porosity φ0, in (0, 1]. Default 0.7 (the thesis' sponge).
    #[serde(default = "default_porosity")]
    pub porosity: Initial<UnitInterval>,
    /// Permeability K (m²), > 0. Default 1e-12.
    #[serde(default = "default_permeability")]
    pub permeability_m2: Initial<Positive>,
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
    pub fluid_density_kg_m3: Initial<Positive>,
    /// Saturation the particles start with, in [0, 1]. Default 0 (dry).
    #[serde(default = "default_initial_saturation")]
    pub initial_saturation: Initial<Fraction>,
    /// k_p of Eq 6.5 (Pa), ≥ 0: pore pressure of squeezed pores in deformable
    /// (elastic, cloth) porous bodies. Default 5e4 (the thesis' sponge).
    #[serde(default = "default_pore_pressure")]
    pub pore_pressure_pa: Initial<NonNegative>,
    /// η of Eq 6.11, ≥ 0: how much of the pore pressure k_p S offsets the stress
    /// of a wet elastic body (it swells and weakens). Default 1.
    #[serde(default = "default_effective_stress")]
    pub effective_stress_factor: Initial<NonNegative>,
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
            pore_pressure_pa: default_pore_pressure(),
            effective_stress_factor: default_effective_stress(),
        }
    }
}

fn default_porosity() -> Initial<UnitInterval> {
    Initial::new(0.7)
}
fn default_permeability() -> Initial<Positive> {
    Initial::new(1e-12)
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
fn default_fluid_density() -> Initial<Positive> {
    Initial::new(1000.0)
}
fn default_initial_saturation() -> Initial<Fraction> {
    Initial::new(0.0)
}
fn default_wet_darkening() -> Ranged<UnitInterval> {
    Ranged::new(0.4)
}
fn default_pore_pressure() -> Initial<NonNegative> {
    Initial::new(5e4)
}
fn default_effective_stress() -> Initial<NonNegative> {
    Initial::new(1.0)
}

/// Saturation S (Eq 6.1) and wetness S·φ (Eq 6.13) of particle `i`; 0 for
/// particles that are not porous.
pub fn saturation_and_wetness(p: &crate::particles::Particles, materials: &[Material], i: usize) -> (Real, Real) {
    let Some(porous) = p.optional.block::<PorousFields>() else { return (0.0, 0.0) };
    let capacity = capacity_in(porous, p, materials, i);
    if capacity > 0.0 {
        let s = (porous.absorbed_mass_kg[i] / capacity).clamp(0.0, 1.0);
        (s, s * porous.porosity[i])
    } else {
        (0.0, 0.0)
    }
}

/// Fluid mass the rest pores of particle `i` hold when full, ρ_f φ0 V (kg); 0 if not porous.
pub fn pore_capacity_kg(p: &crate::particles::Particles, materials: &[Material], i: usize) -> Real {
    p.optional.block::<PorousFields>().map_or(0.0, |porous| capacity_in(porous, p, materials, i))
}

/// [`pore_capacity_kg`] with the porous block already found (it is looked up once per call).
fn capacity_in(porous: &PorousFields, p: &crate::particles::Particles, materials: &[Material], i: usize) -> Real {
    if porous.porosity[i] > 0.0 {
        materials[p.material[i] as usize]
            .params::<PorousParams>()
            .map_or(0.0, |params| params.fluid_density_kg_m3.get() * porous.pore_volume_m3(i))
    } else {
        0.0
    }
}

/// The wet look of Eq 6.13 applied to a colour: w δ c + (1 − w) c for wetness w.
pub fn wet_colour(rgb: [u8; 3], wetness: Real, darkening: Real) -> [u8; 3] {
    let factor = 1.0 - wetness.clamp(0.0, 1.0) * (1.0 - darkening);
    rgb.map(|c| (c as Real * factor).round().clamp(0.0, 255.0) as u8)
}

/// How a particle of `material` with wetness S·φ is shown: its material's
/// colour, darkened by Eq 6.13 with the material's δ where it is porous and wet.
pub fn shown_colour(material: &crate::materials::Material, wetness: Real) -> [u8; 3] {
    // Only a wet particle looks up its material's porous table.
    match (wetness > 0.0).then(|| material.params::<PorousParams>()).flatten() {
        Some(params) => wet_colour(material.colour_rgb, wetness, params.wet_darkening.get()),
        None => material.colour_rgb,
    }
}

#[derive(Clone, Copy, Debug)]
struct Coefficients {
    pore_pressure: Real,
    capillary_pressure: Real,
    capillary_exponent: Real,
    saturation_exponent: Real,
    viscosity: Real,
    fluid_density: Real,
}

/// Fluid particles shrink to this share of their full mass at most; there the
/// rest goes into the absorbing neighbour at once, or the particle waits at this
/// size until one has room (thesis 6.5.1: "down to 1 % of the original size").
pub const MIN_FLUID_MASS_SHARE: Real = 0.01;

/// A sub-step of the exchange lets no particle's raw outflow exceed this
/// share of what it holds (the limiters keep every particle in bounds for any
/// step; this keeps the explicit Euler step of Eq 6.9 accurate).
pub const MAX_OUTFLOW_SHARE_PER_STEP: Real = 1.0;

/// Sub-steps of one exchange at most; the last takes what remains (the
/// limiters keep it exact).
const MAX_SUB_STEPS: u32 = 64;

/// An exchange over several steps (`schedule.rs`) covers at most the time in
/// which the fastest particle's raw outflow reaches this share of what it
/// holds (never less than one step). With 1, as for a single step, the
/// channel of `heterogeneous_tank` reached its bottom 0.6 s later than with
/// an exchange every step: the limiters then clip many transfers.
pub const MAX_OUTFLOW_SHARE_PER_INTERVAL: Real = 0.25;

/// Neither the step nor the interval between exchanges lets a porous
/// particle's raw inflow exceed this share of its capacity. An empty particle
/// passes nothing on until the rates are evaluated again, so the wet front
/// moves at most one neighbour per exchange, and a coarse exchange slows it.
/// In `heterogeneous_tank` the channel's bottom reached S = 0.5 after 1.52 s
/// with 0.02, 1.62 s with 0.05, and not within 2 s with 0.1 or without the
/// bound. `porous_cost` pays 29×, 13× and 5.6× (measured).
const MAX_FILL_SHARE: Real = 0.05;

/// The step bound measures a particle's outflow against at least this share
/// of its capacity; the exchange interval against what it holds (measured
/// against the floor too, the S channel of `heterogeneous_tank` did not reach
/// its bottom in 2 s: the limiters clipped the transfers of its nearly empty
/// front).
const RATE_HOLDING_SHARE: Real = 0.1;

/// A fluid particle this close above its floor is absorbed whole.
const FLOOR_TOLERANCE: Real = 1e-3;

/// The longest sub-step for an outflow rate over what is held and a fill
/// rate over the capacity (1/s; ∞ when both are 0).
fn sub_step_bound_s(outflow_rate: Real, fill_rate: Real) -> Real {
    (MAX_OUTFLOW_SHARE_PER_STEP / outflow_rate).min(MAX_FILL_SHARE / fill_rate)
}

/// How a particle takes part in the exchange this step.
#[derive(Clone, Copy, Debug, Default)]
struct Participant {
    /// Capillary potential P^c (Eq 6.3); 0 for free fluid, which is saturated.
    capillary: Real,
    /// Pore pressure P^p (Eq 6.5); 0 for rigid porous bodies and free fluid.
    pore_pressure: Real,
    /// S^β V m_p: what the particle's outflows scale with (Eq 6.7–6.8); 0 if it gives nothing.
    source_weight: Real,
    /// Mass it holds (kg): m_p for porous particles, the particle mass for fluid.
    held: Real,
    /// Most it can hold (kg): ρ_f φ V, or the full particle mass for fluid.
    capacity: Real,
    /// Least it keeps through transfers (kg): 0, or [`MIN_FLUID_MASS_SHARE`] of a full fluid particle.
    floor: Real,
    /// V (m³).
    volume: Real,
    /// K/(φ µ) (m³ s/kg) and ρ_f of the medium it flows in; 0 for non-participants.
    mobility: Real,
    /// K (m²) of that medium.
    permeability: Real,
    fluid_density: Real,
    porous: bool,
    fluid: bool,
}

pub struct PorousLenaerts2009 {
    /// Per material; `None` where the material is not porous.
    table: Vec<Option<Coefficients>>,
    participants: Vec<Participant>,
    pore_velocity: Vec<Vec3>,
    /// The part of the pore velocity that presses water out (pore pressure and
    /// gravity, Eq 6.6 without ∇P^c): what drives emission into empty space.
    expulsion_velocity: Vec<Vec3>,
    /// Per neighbour slot of each particle (aligned with the step's pair
    /// lists): the raw rates to and from that neighbour, evaluated once.
    pair_rates: Vec<PairRates>,
    /// Per particle: the sum of its raw outflow rates (kg/s).
    total_out: Vec<Real>,
    /// Per source: the share of its raw transfers it can afford this step.
    source_scale: Vec<Real>,
    /// Per receiver: the share of its (source-scaled) inflows it can hold.
    receiver_scale: Vec<Real>,
    /// Largest raw outflow of a particle over what it holds, at least
    /// [`RATE_HOLDING_SHARE`] of its capacity (1/s): the sub-step's bound.
    max_outflow_rate: Real,
    /// Largest raw outflow of a particle over what it holds (1/s): the exchange interval's bound.
    max_interval_outflow_rate: Real,
    /// Largest raw inflow of a porous particle over its capacity (1/s): the
    /// sub-step's bound (over the fast particles between local sub-steps).
    max_fill_rate: Real,
    /// The same over every particle at the full evaluation: the exchange interval's bound.
    max_interval_fill_rate: Real,
    scratch: crate::particles::PermuteScratch,
    /// Per particle: the SPH density of the solid matrix this exchange (reused).
    solid_density: Vec<Real>,
    /// Per particle: its net mass change this exchange (reused).
    change: Vec<Real>,
    /// Per particle: whether it goes at the end of this exchange (reused).
    doomed: Vec<bool>,
    /// Per particle: whether its pore velocity is evaluated again between
    /// local sub-steps (reused; right in the region only).
    near: Vec<bool>,
    /// Per particle: whether its own rates bound it to sub-steps shorter than
    /// the exchange (`local.rs`; reused).
    fast: Vec<bool>,
    /// The particles of a pair with a fast particle, ascending (reused).
    region: Vec<u32>,
    /// dx: how far downstream emitted particles are placed.
    spacing_m: Real,
    schedule: schedule::ExchangeSchedule,
}

impl PorousLenaerts2009 {
    pub fn for_materials(materials: &[Material], spacing_m: Real) -> Option<Self> {
        per_material(materials, |_, p: &PorousParams| Coefficients {
            pore_pressure: p.pore_pressure_pa.get(),
            capillary_pressure: p.capillary_pressure_pa.get(),
            capillary_exponent: p.capillary_exponent.get(),
            saturation_exponent: p.saturation_exponent.get(),
            viscosity: p.fluid_viscosity_pa_s.get(),
            fluid_density: p.fluid_density_kg_m3.get(),
        })
        .map(|table| Self {
            table,
            participants: Vec::new(),
            pore_velocity: Vec::new(),
            expulsion_velocity: Vec::new(),
            pair_rates: Vec::new(),
            total_out: Vec::new(),
            source_scale: Vec::new(),
            receiver_scale: Vec::new(),
            max_outflow_rate: 0.0,
            max_interval_outflow_rate: 0.0,
            max_fill_rate: 0.0,
            max_interval_fill_rate: 0.0,
            scratch: Default::default(),
            solid_density: Vec::new(),
            change: Vec::new(),
            doomed: Vec::new(),
            near: Vec::new(),
            fast: Vec::new(),
            region: Vec::new(),
            spacing_m,
            schedule: Default::default(),
        })
    }

    /// Eq 6.7–6.9 over an exchange interval `dt`, conserving the total (free +
    /// absorbed) mass exactly and keeping every particle between empty and
    /// full; fluid particles shrink and grow with their mass (Eq 3.19) and go
    /// when absorbed. Where an interval is longer than the rates of the last
    /// evaluation allow ([`Self::sub_step_bound_s`]), the pairs of the
    /// particles it binds are taken in local sub-steps (`local.rs`): the
    /// porous flow never shortens the mechanical step. Particles leave and new ones are emitted once, at
    /// the end (the step's neighbour lists hold until then).
    fn apply(&mut self, dt: Real, ctx: &mut StepContext) {
        let n = ctx.particles.len();
        if self.participants.len() != n || ctx.particles.optional.block::<PorousFields>().is_none() {
            return;
        }
        let mut doomed = std::mem::take(&mut self.doomed);
        doomed.clear();
        doomed.resize(n, false);
        if self.sub_step_bound_s() >= dt {
            self.exchange_masses(dt, ctx, &mut doomed, local::Pairs::All);
        } else {
            self.exchange_locally(dt, ctx, &mut doomed);
        }
        let any_doomed = ctx.on_any_rank(doomed.iter().any(|&d| d));
        if any_doomed {
            self.hand_over_remainders(&mut doomed, ctx);
        }
        // New fluid particles where water is pushed into empty space (6.5.2).
        let before = ctx.particles.len();
        let created = emission::emit_into_void(&self.participants, &mut self.expulsion_velocity, dt, self.spacing_m, ctx);
        let p = &mut *ctx.particles;
        let porous = p.optional.block::<PorousFields>().expect("checked above");
        for i in 0..before {
            if self.participants[i].porous {
                p.mass[i] = porous.solid_mass_kg[i] + porous.absorbed_mass_kg[i];
            }
        }
        doomed.resize(p.len(), false);
        if any_doomed {
            ctx.remove_particles(&doomed, &mut self.scratch);
        }
        if created > 0 {
            if let Some(d) = ctx.decomposition.as_deref_mut() {
                d.adopt_pushed(ctx.particles);
            }
        }
        self.doomed = doomed;
    }

    /// The longest sub-step of an exchange: no particle's raw outflow exceeds
    /// [`MAX_OUTFLOW_SHARE_PER_STEP`] of what it holds (at least
    /// [`RATE_HOLDING_SHARE`] of its capacity), no porous particle's raw
    /// inflow [`MAX_FILL_SHARE`] of its capacity: the bound the mechanical
    /// step had before the exchange was sub-stepped.
    fn sub_step_bound_s(&self) -> Real {
        sub_step_bound_s(self.max_outflow_rate, self.max_fill_rate)
    }

    /// The longest interval one evaluation of the rates covers: the fastest
    /// particle's raw outflow reaches [`MAX_OUTFLOW_SHARE_PER_INTERVAL`] of
    /// what it holds, or a porous particle's raw inflow [`MAX_FILL_SHARE`] of
    /// its capacity (∞ when nothing flows).
    fn interval_bound_s(&self) -> Real {
        (MAX_OUTFLOW_SHARE_PER_INTERVAL / self.max_interval_outflow_rate).min(MAX_FILL_SHARE / self.max_interval_fill_rate)
    }

    /// One sub-step of the exchange over `dt` and `pairs` with the rates of
    /// the last evaluation: the masses change, fluid particles that reach
    /// their floor are marked in `doomed` (they give nothing more).
    fn exchange_masses(&mut self, dt: Real, ctx: &mut StepContext, doomed: &mut [bool], pairs: local::Pairs) {
        let n = ctx.particles.len();
        let mut change = std::mem::take(&mut self.change);
        self.transfers(dt, ctx, &mut change, pairs);
        let p = &mut *ctx.particles;
        let porous = p.optional.block_mut::<PorousFields>().expect("checked by apply");
        for i in 0..n {
            let part = self.participants[i];
            if change[i] == 0.0 {
                continue;
            }
            if part.porous {
                porous.absorbed_mass_kg[i] += change[i];
            } else if part.fluid {
                p.mass[i] += change[i];
                // Transfers stop at the floor; there the particle goes whole.
                if p.mass[i] <= part.floor * (1.0 + FLOOR_TOLERANCE) {
                    doomed[i] = true;
                }
            }
        }
        // Bulk mass (thesis 6.6): the solid mass plus what the pores hold.
        let porous = p.optional.block::<PorousFields>().expect("checked by apply");
        for (i, m) in p.mass.iter_mut().enumerate() {
            if self.participants[i].porous {
                *m = porous.solid_mass_kg[i] + porous.absorbed_mass_kg[i];
            }
        }
        for i in 0..n {
            if self.participants[i].fluid && change[i] != 0.0 && !doomed[i] {
                let m = &ctx.materials[p.material[i] as usize];
                p.h[i] = m.smoothing_length_m * (p.mass[i] / m.particle_mass_kg).cbrt();
            }
        }
        // Ghosts: what their owners hold now, and who exchanged (the next evaluation reads it).
        if let Some(d) = ctx.decomposition.as_deref_mut() {
            let porous = p.optional.block_mut::<PorousFields>().expect("checked by apply");
            let values: &mut [&mut [Real]] = &mut [&mut porous.absorbed_mass_kg, &mut p.mass, &mut p.h, &mut change];
            d.refresh_fields(&mut [], values, &mut [doomed]);
        }
        self.change = change;
    }

    /// The net mass change of every particle over `dt` and `pairs` (kg), from
    /// the pair rates of the last evaluation.
    fn transfers(&mut self, dt: Real, ctx: &mut StepContext, change: &mut Vec<Real>, pairs: local::Pairs) {
        let n = ctx.particles.len();
        let (parts, rates, total_out) = (&self.participants, &self.pair_rates, &self.total_out);
        let lists = ctx.neighbours;
        // The slots of `i` that this sub-step moves mass over.
        let moved = |i: usize| {
            let (js, _) = lists.of(i);
            js.iter().zip(lists.per_slot(rates, i)).filter(move |(&j, _)| pairs.moves(i, j as usize))
        };
        // Sources: their transfers together at most what they hold above their floor.
        local::fill_at(&mut self.source_scale, n, 1.0, pairs.rows(), |i| {
            let total = match pairs {
                local::Pairs::All => total_out[i],
                _ => moved(i).map(|(_, r)| r.out).sum(),
            };
            let (out, available) = (total * dt, (parts[i].held - parts[i].floor).max(0.0));
            if out > available { available / out } else { 1.0 }
        });
        // Each scale is right where its particle is own; a receiver reads its sources' and a
        // transfer both particles', so the ghosts take their owners' after each.
        ctx.refresh_ghosts(&mut [], &mut [&mut self.source_scale], &mut []);
        // Receivers: their inflows together at most their free room.
        let source_scale = &self.source_scale;
        local::fill_at(&mut self.receiver_scale, n, 1.0, pairs.rows(), |i| {
            if parts[i].mobility == 0.0 {
                return 1.0;
            }
            let inflow: Real = moved(i).map(|(&j, r)| source_scale[j as usize] * r.inflow * dt).sum();
            let free = (parts[i].capacity - parts[i].held).max(0.0);
            if inflow > free { free / inflow } else { 1.0 }
        });
        ctx.refresh_ghosts(&mut [], &mut [&mut self.receiver_scale], &mut []);
        let source_scale = &self.source_scale;
        // Each pair's amount leaves one particle and enters the other: the two
        // particles of a pair evaluate the same product of the same numbers.
        let receiver_scale = &self.receiver_scale;
        let transfer = |from: usize, to: usize, rate: Real| source_scale[from] * receiver_scale[to] * rate * dt;
        local::fill_at(change, n, 0.0, pairs.rows(), |i| {
            if parts[i].mobility == 0.0 {
                return 0.0;
            }
            moved(i).map(|(&j, r)| transfer(j as usize, i, r.inflow) - transfer(i, j as usize, r.out)).sum()
        });
    }

    /// A fluid particle at its floor gives what it has left to the porous
    /// neighbour with the most room, and goes; if no neighbour has room for it,
    /// it stays (and is not doomed) until one has. A porous particle asked by
    /// several takes them in index order while they fit in the room it had
    /// before: each choice reads only the particle's neighbourhood, so a split
    /// run chooses as one rank does.
    fn hand_over_remainders(&self, doomed: &mut [bool], ctx: &mut StepContext) {
        let lists = ctx.neighbours;
        let p = &mut *ctx.particles;
        let porous = p.optional.block_mut::<PorousFields>().expect("porous scene");
        let room = |j: usize| self.participants[j].capacity - porous.absorbed_mass_kg[j];
        let asked: Vec<Option<usize>> = (0..doomed.len())
            .map(|i| {
                if !doomed[i] {
                    return None;
                }
                let mut best: Option<(usize, Real)> = None;
                for_each_neighbour(lists, i, &p.x[i], &p.x, |j, _, _| {
                    if self.participants[j].porous && room(j) >= p.mass[i] && best.is_none_or(|(_, r)| room(j) > r) {
                        best = Some((j, room(j)));
                    }
                });
                best.map(|(j, _)| j)
            })
            .collect();
        let mut taken: Vec<Real> = vec![0.0; doomed.len()];
        for (i, asked) in asked.into_iter().enumerate() {
            let Some(j) = asked.filter(|&j| taken[j] + p.mass[i] <= room(j)) else {
                doomed[i] = false;
                continue;
            };
            taken[j] += p.mass[i];
        }
        for (j, &t) in taken.iter().enumerate() {
            if t > 0.0 {
                porous.absorbed_mass_kg[j] += t;
            }
        }
        for (i, &d) in doomed.iter().enumerate() {
            if d {
                p.mass[i] = 0.0;
            }
        }
        if let Some(d) = ctx.decomposition.as_deref_mut() {
            d.refresh_fields(&mut [], &mut [&mut porous.absorbed_mass_kg], &mut [doomed]);
        }
    }
}

/// The raw rates (kg/s) between a particle and one of its neighbours.
#[derive(Clone, Copy, Debug, Default)]
struct PairRates {
    /// From the particle to the neighbour.
    out: Real,
    /// From the neighbour to the particle.
    inflow: Real,
}

/// What the pairwise transfers read.
struct Flow<'a> {
    parts: &'a [Participant],
    x: &'a [Vec3],
    h: &'a [Real],
    pore_velocity: &'a [Vec3],
}

impl Flow<'_> {
    /// Eq 6.7–6.8 from `source` to a virtual empty neighbour one `spacing`
    /// along its pore velocity `vp` (kg/s).
    fn void_rate(source: Participant, vp: Vec3, spacing: Real, h: Real) -> Real {
        let laplacian = ViscosityKernel::new(h).laplacian(spacing);
        vp.norm() * spacing * source.source_weight * laplacian.max(0.0)
    }

    /// The raw rates between `i` and its neighbour `j`, both ways: the
    /// transfer of Eq 6.7–6.8 from each to the other, one expression whichever
    /// of the two particles evaluates it (the offset, its length and the
    /// kernel Laplacian, symmetric in the pair, are computed once). Free fluid
    /// exchanges only with porous particles.
    #[inline]
    fn rates(&self, i: usize, j: usize) -> PairRates {
        let (a, b) = (self.parts[i], self.parts[j]);
        let (i_gives, j_gives) =
            (a.source_weight > 0.0 && b.mobility != 0.0, b.source_weight > 0.0 && a.mobility != 0.0);
        if !(i_gives || j_gives) || !(a.porous || b.porous) {
            return PairRates::default();
        }
        let offset = self.x[j] - self.x[i];
        // Each flows only downstream of its source's pore velocity.
        let out = if i_gives { self.pore_velocity[i].dot(&offset) } else { 0.0 };
        let inflow = if j_gives { -self.pore_velocity[j].dot(&offset) } else { 0.0 };
        if out <= 0.0 && inflow <= 0.0 {
            return PairRates::default();
        }
        let laplacian = averaged_laplacian(&ViscosityKernel::new(self.h[i]), self.h[j], offset.norm()).max(0.0);
        // Between two media the flow takes their harmonic-mean permeability (1 when they are alike).
        let between = |source: Participant, receiver: Participant| {
            2.0 * receiver.permeability / (source.permeability + receiver.permeability)
        };
        PairRates {
            out: if out > 0.0 { out * a.source_weight * laplacian * between(a, b) } else { 0.0 },
            inflow: if inflow > 0.0 { inflow * b.source_weight * laplacian * between(b, a) } else { 0.0 },
        }
    }
}

impl Method for PorousLenaerts2009 {
    const NAME: &'static str = "porous_lenaerts2009";
    const SUMMARY: &'static str = "Porous solids absorb fluid, carry it by capillary Darcy flow and emit it again, getting heavier and darker as they fill (thesis 6.3–6.6; Eq 6.1–6.13).";
    type Params = PorousParams;
    const USE: Use = Use {
        kinds: &[MaterialKind::Rigid, MaterialKind::Elastic, MaterialKind::Cloth, MaterialKind::Granular],
        implied_for: &[],
        required_for: &[],
        has_table: true,
    };

    const BODY_KEYS: Option<BodyKeys> = Some(BodyKeys::of::<PorousBodyKeys>());

    /// Sets the sampled particles' porous fields first (the registry builds it
    /// before the body methods, which read them).
    fn build(ctx: &mut BuildContext) -> Option<Box<dyn Behaviour>> {
        initial::set_initial_fields(ctx);
        Self::for_materials(ctx.materials, ctx.spacing_m).map(|b| Box::new(b) as Box<dyn Behaviour>)
    }
}

impl Behaviour for PorousLenaerts2009 {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    /// The coefficients are read again; the exchange schedule keeps the time it gathered.
    fn update_parameters(&mut self, materials: &[Material]) {
        if let Some(fresh) = Self::for_materials(materials, self.spacing_m) {
            self.table = fresh.table;
        }
    }

    fn stages(&self) -> &'static [Stage] {
        &[Stage::MassExchange]
    }

    /// Split over ranks, every ghost a neighbour reads is refreshed from its
    /// owner first (module docs). Deformable porous bodies split with their
    /// elastic and cloth models, which do not yet.
    fn decomposes(&self) -> bool {
        true
    }

    fn run(&mut self, stage: Stage, ctx: &mut StepContext) {
        if stage == Stage::MassExchange && self.schedule.due() {
            self.prepare(ctx);
        }
    }

    /// The transfers need the step's Δt, chosen after the mass-exchange stage,
    /// and they remove and create fluid particles. They run over the time since
    /// the last exchange, on the steps the [`schedule`] picks, in sub-steps
    /// where that is longer than the rates allow.
    fn change_particles(&mut self, dt: Real, ctx: &mut StepContext) {
        if let Some(interval) = self.schedule.end_step(dt, self.interval_bound_s()) {
            self.apply(interval, ctx);
        }
    }
}

#[cfg(test)]
mod tests;
