//! Granular matter after Zhu & Bridson (2005) in SPH, as thesis 5.2 sets it
//! out (Fig 5.1): the pressure is the scene's pressure solver's, as for a
//! fluid; then every sand particle is either shearing, and takes a frictional
//! stress, or rigid, and moves with the rigid cluster it belongs to.
//!
//! At the cluster stage, once every other force is in (after the implicit
//! pressure solve too), for each particle of a material with this table:
//! - the velocity it would have, v* = v + a Δt, and its gradient
//!   ∇v*_i = Σ_j V_j (v*_j − v*_i) ⊗ ∇W_ij over its sand neighbours (Eq 5.2
//!   with the displacement v Δt; the difference form, so a rigid motion gives
//!   zero); D is the deviatoric part of its symmetric part (the pressure
//!   solver takes the compression);
//! - the rigid stress σ_r = ρ D dx²/Δt (Eq 5.3): the shear stress that stops
//!   the particle's shearing within the step. The thesis writes h²; soak takes
//!   the particle's own spacing dx = V^(1/3), which is the area the stress acts
//!   on per particle (with h² = 2.4 dx² every particle would look 2.4 times
//!   stiffer than it is);
//! - the Mohr–Coulomb test (Eq 5.4): the particle is rigid where
//!   |σ_r| ≤ Y = √3 (µ_f p + c), with p its pressure, at least ½ ρ |g| dx
//!   (the weight of a grain on the surface, where the solver clamps the
//!   pressure to 0; [`SURFACE_WEIGHT_SHARE`]), and c the cohesion;
//! - its stress σ = min(β |σ_r|, Y) D/|D|: the frictional stress of Eq 5.1,
//!   σ_f = √3 (µ_f p + c) D/|D|, where it shears, and at most β σ_r, which
//!   keeps the explicit step stable ([`STABLE_SHARE`]);
//! - forces as the elastic force is taken (Eq 4.5): the symmetric
//!   a_i = Σ_j m_j (σ_i/ρ_i² + σ_j/ρ_j²) ∇W_ij, so every pair conserves
//!   momentum; the Spiky gradient, averaged for mixed sizes (Eq 3.20) and
//!   normalised on the sampling lattice as the WCSPH pressure gradient is.
//!
//! Friction angle: in simple shear the stress above yields at τ = √(3/2) µ_f p,
//! so a friction angle φ gives µ_f = √(2/3) tan φ (Coulomb's τ = tan φ p).
//!
//! Rigid clusters (Fig 5.2): rigid particles within h′ = `cluster_radius_ratio`
//! · h of each other belong to one cluster (union–find over the step's
//! neighbour pairs, rebuilt every step). After integration each cluster moves
//! as one rigid body (Eq 4.7–4.10, with the rigid-body model's inertia): its
//! particles take the velocity v_cm + ω × r of the cluster's linear and
//! angular momentum, ω = I⁻¹ L, so the forces on its particles are summed into
//! a force and a torque exactly, and the cluster does not deform.
//!
//! Walls (soak's choice; the thesis is silent): a sand particle pressed on a
//! wall feels Coulomb friction µ_b N, µ_b the boundary particles' `friction` from
//! the scene, opposing the tangential velocity and never reversing it
//! (applied after integration, before the clusters move). N is the wall's
//! normal force in the pressure solver's wall term (Akinci et al. 2012), and
//! at least the particle's own weight where it touches the wall: a layer one
//! or two particles thin has almost no pressure, yet rests on the floor.
//!
//! Solid bodies (soak's choice too): a sand particle touching a body leaves
//! it no faster than a fall through one spacing gives, so grains do not
//! bounce off bodies ([`no_rebound`]); beside a body's particles it feels
//! Coulomb friction µ_s N (the sand's `solid_friction`)
//! against its velocity relative to them, N from the solver's solid term (the
//! wall term with the body particles' volumes) and at least its own weight in
//! contact, as on walls; the body's particles take the reaction, so momentum
//! is kept and a dynamic body is dragged. It acts at the cluster stage, on
//! the predicted velocity, before the rigid-body model sums its forces.
//!
//! Moist sand (thesis 6.6.2): a granular material with a `porous_lenaerts2009`
//! table holds water in its pores, and its saturation S sets
//! - the cohesion, c_dry → c_wet linearly up to the ideal saturation S′, then
//!   c_wet (1 − S)/(1 − S′) down to 0 at S = 1 (Eq 6.12);
//! - the friction µ′_f = µ_f (1 − S)/(1 − S′) above S′;
//! - a viscosity µ′ = µ (S − S′)/(1 − S′) above S′, as a Newtonian stress 2 µ′ D
//!   beside the frictional one: saturated sand flows as a viscous mud.
//!
//! Its particles weigh their water (the porous model) and measure their
//! pressure against their bulk density (Eq 6.10, in the pressure solver).
//!
//! The behaviour weight (thesis 7.2.1) scales the friction and the cohesion: a
//! particle at weight 0 flows as a fluid.
//!
//! Sand at rest sleeps ([`sleep`]): it keeps its place as ground for the
//! rest of the scene and costs only a check for moving neighbours, until
//! something stirs it. This is what makes a resting pile cheaper than a
//! flowing one (the thesis' "a pile at rest is one rigid structure").
//!
//! Collisions between grains: the stress above acts on shear only (the
//! pressure solver takes compression), so a grain striking another meets
//! the pressure alone, which is elastic. The built-in sand scenes therefore
//! give sand the artificial viscosity `viscosity_monaghan1992` (α = 0.1).
//! Measured: without it, a grain of `sand_on_body` struck a grain pressed
//! into the floor at 2 m/s and left at 3.6 m/s, up over the 0.5 m walls;
//! with it, the 25° and 35° piles of `angle_of_repose` settle at 24.3° and
//! 34.2° (without: 23.9° and 33.3°), and at 25.7° and 34.5° with sleeping.

mod sleep;

use crate::behaviours::porous_lenaerts2009::PorousFields;
use super::porous_lenaerts2009::saturation_and_wetness;
use super::rigid_bodies_baraff1997::move_rigidly;
use super::{per_material, BuildContext, Method, Use};
use crate::kernels::{averaged_gradient, Kernel, Spiky};
use crate::geometry::lattice::lattice_gradient_normalisation;
use crate::materials::{Material, MaterialKind};
use crate::neighbours::for_each_neighbour;
use crate::particles::{columns, Columns, Particles};
use crate::pipeline::{Behaviour, Stage, StepContext};
use crate::union_find::{find, union};
use crate::params::ranges::{AcuteAngle, NonNegative, OpenUnit, Ranged, UnitInterval};
use crate::sources::weights::BehaviourWeights;
use crate::{Real, Vec3};
use nalgebra::Matrix3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Scene parameters (`[materials.NAME.sand_zhu2005]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, crate::params::live::Described)]
#[serde(deny_unknown_fields)]
pub struct SandParams {
    /// Internal friction angle φ (degrees) in [0, 90); µ_f = √(2/3) tan φ. Default 30.
    #[serde(default = "default_friction_angle")]
    pub friction_angle_deg: Ranged<AcuteAngle>,
    /// Cohesion c of Eq 5.4 (Pa), ≥ 0. Default 0.
    #[serde(default = "zero")]
    pub cohesion_pa: Ranged<NonNegative>,
    /// h′/h of the rigid clusters (Fig 5.2), in (0, 1]. Default 1.
    #[serde(default = "one")]
    pub cluster_radius_ratio: Ranged<UnitInterval>,
    /// With a porous table (thesis 6.6.2): the ideal saturation S′ at which
    /// moist sand is most cohesive, in (0, 1). Default 0.4.
    #[serde(default = "default_ideal_saturation")]
    pub ideal_saturation: Ranged<OpenUnit>,
    /// The cohesion c_wet at S′ (Pa, Eq 6.12), ≥ 0. Default 0.
    #[serde(default = "zero")]
    pub wet_cohesion_pa: Ranged<NonNegative>,
    /// The mud's viscosity µ (Pa·s), reached at S = 1 and scaled by
    /// (S − S′)/(1 − S′) above S′, ≥ 0. Default 0.
    #[serde(default = "zero")]
    pub mud_viscosity_pa_s: Ranged<NonNegative>,
    /// Coulomb friction coefficient µ_s of the sand on solid bodies (rigid,
    /// elastic, shells), ≥ 0; scaled as µ_f is above S′. Default 0 (smooth,
    /// as walls are by default).
    #[serde(default = "zero")]
    pub solid_friction: Ranged<NonNegative>,
}

fn default_ideal_saturation() -> Ranged<OpenUnit> {
    Ranged::new(0.4)
}

fn default_friction_angle() -> Ranged<AcuteAngle> {
    Ranged::new(30.0)
}

fn zero() -> Ranged<NonNegative> {
    Ranged::new(0.0)
}

fn one() -> Ranged<UnitInterval> {
    Ranged::new(1.0)
}

impl SandParams {
    /// µ_f of Eq 5.1 for the friction angle.
    pub fn friction_coefficient(&self) -> Real {
        (2.0 as Real / 3.0).sqrt() * self.friction_angle_deg.get().to_radians().tan()
    }
}

columns! {
    /// Per sand particle: 1 where it moved rigidly this step, 0 where it
    /// sheared; NaN for particles of other materials.
    pub struct GranularFields for (id, new) {
        pub rigid: Vec<Real> = Real::NAN,
        /// How long (s) the particle has moved slower than its sleep speed;
        /// it sleeps from [`sleep::SLEEP_AFTER_S`] on.
        pub still_s: Vec<Real> = 0.0,
    }
}

#[derive(Clone, Copy, Debug)]
struct Coefficients {
    friction: Real,
    cohesion: Real,
    cluster_ratio: Real,
    ideal_saturation: Real,
    wet_cohesion: Real,
    mud_viscosity: Real,
    solid_friction: Real,
}

impl Coefficients {
    /// Friction coefficient, cohesion (Pa) and viscosity (Pa·s) at saturation
    /// `s` (thesis 6.6.2, Eq 6.12 and Fig 6.4).
    fn at_saturation(&self, s: Real) -> (Real, Real, Real) {
        let ideal = self.ideal_saturation;
        if s <= ideal {
            let share = s / ideal;
            (self.friction, self.cohesion * (1.0 - share) + self.wet_cohesion * share, 0.0)
        } else {
            let dryness = (1.0 - s) / (1.0 - ideal);
            (self.friction * dryness, self.wet_cohesion * dryness, self.mud_viscosity * (1.0 - dryness))
        }
    }
}

/// The share of σ_r a stress may take. σ_r is a viscous stress ρ dx²/Δt D
/// at the explicit limit itself (its viscous number η Δt/(ρ dx²) is 1); SPH
/// viscosity is stable below about 0.125 ρ h²/Δt (Morris et al. 1997), 0.3
/// ρ dx²/Δt at h = 1.55 dx. Measured: with the full σ_r, a column at a
/// friction angle of 45° blew up.
const STABLE_SHARE: Real = 0.25;

/// The least normal stress of a sand particle, as a share of its own weight
/// over its area ρ |g| dx: ½, the stress at the centre of a grain lying on
/// the surface. Measured on `angle_of_repose` (φ = 25°, 35°): with 0 the
/// flanks settled at 22.0° and 29.3°, with ½ at 24.0° and 33.2°, with 1 at
/// 25.1° and 39.8°.
const SURFACE_WEIGHT_SHARE: Real = 0.5;

/// Sub-steps K of the friction (each takes up to β σ_r of its Δt/K, so
/// together up to K β σ_r = σ_r of the step).
const FRICTION_ITERATIONS: usize = 4;

/// A particle touches a wall whose particles are nearer than this many of its spacings.
const CONTACT_SHARE: Real = 1.1;


/// The Δt assumed before the first step has one (s).
const FIRST_DT_S: Real = 1e-4;

pub struct SandZhu2005 {
    table: Vec<Option<Coefficients>>,
    /// 1 / (lattice gradient normalisation of the Spiky kernel).
    gradient_scale: Real,
    /// v* = v + a Δt of this step.
    predicted: Vec<Vec3>,
    /// ∇W_ij of every sand pair this step, one per neighbour slot, normalised.
    gradient: Vec<Vec3>,
    /// σ_i / ρ_i² of this sub-step.
    stress_over_rho2: Vec<Matrix3<Real>>,
    /// The velocity change friction gave over this step's sub-steps.
    friction_dv: Vec<Vec3>,
    /// The velocity change of the contact with solid bodies this step, and
    /// the kernel weight of the body particles it is shared over.
    body_dv: Vec<(Vec3, Real)>,
    /// Saturation S of every particle this step (0 where not porous).
    saturation: Vec<Real>,
    /// Union–find parents over the particles; rigid clusters as runs of `members`.
    parent: Vec<u32>,
    members: Vec<u32>,
    cluster_starts: Vec<usize>,
    /// Per root: its cluster's size, then its next member's place (reused each step).
    cluster_slot: Vec<usize>,
    /// Particles asleep this step ([`sleep`]).
    asleep: Vec<bool>,
    /// Set by a parameter change: every particle wakes at the next step.
    wake_all: bool,
    /// The gravity of the last step (a change wakes every particle too).
    gravity_m_s2: Vec3,
    last_dt_s: Real,
    rigid_particles: usize,
}

impl SandZhu2005 {
    fn coefficients(materials: &[Material]) -> Option<Vec<Option<Coefficients>>> {
        per_material(materials, |_, p: &SandParams| Coefficients {
            friction: p.friction_coefficient(),
            cohesion: p.cohesion_pa.get(),
            cluster_ratio: p.cluster_radius_ratio.get(),
            ideal_saturation: p.ideal_saturation.get(),
            wet_cohesion: p.wet_cohesion_pa.get(),
            mud_viscosity: p.mud_viscosity_pa_s.get(),
            solid_friction: p.solid_friction.get(),
        })
    }

    /// The method for the per-material `table`, its buffers empty.
    fn new(table: Vec<Option<Coefficients>>, gradient_scale: Real) -> Self {
        Self {
        table,
        gradient_scale,
        predicted: Vec::new(),
        gradient: Vec::new(),
        stress_over_rho2: Vec::new(),
        friction_dv: Vec::new(),
        body_dv: Vec::new(),
        saturation: Vec::new(),
        parent: Vec::new(),
        members: Vec::new(),
        cluster_starts: Vec::new(),
        cluster_slot: Vec::new(),
        asleep: Vec::new(),
        wake_all: false,
        gravity_m_s2: Vec3::zeros(),
        last_dt_s: FIRST_DT_S,
        rigid_particles: 0,
        }
    }

    /// Particles that moved rigidly in the last step.
    pub fn rigid_particles(&self) -> usize {
        self.rigid_particles
    }

    /// Particles asleep in the last step ([`sleep`]).
    pub fn asleep_particles(&self) -> usize {
        self.asleep.iter().filter(|&&a| a).count()
    }

    /// Rigid clusters of the last step (of two particles or more).
    pub fn clusters(&self) -> usize {
        self.cluster_starts.len().saturating_sub(1)
    }

    /// Velocity gradients, the Mohr–Coulomb test, the stresses and their forces,
    /// in [`FRICTION_ITERATIONS`] sub-steps of Δt/K: each finds D from the
    /// velocities the sub-steps before left, so a stress up to σ_r stays
    /// stable. The first decides which particles are rigid.
    fn stresses(&mut self, ctx: &mut StepContext) {
        let dt = ctx.dt_s.unwrap_or(self.last_dt_s);
        let sub_dt = dt / FRICTION_ITERATIONS as Real;
        let p = &mut *ctx.particles;
        let n = p.len();
        let fields = p.block_mut::<GranularFields>();
        let (mut state, mut still_s) =
            fields.map(|g| (std::mem::take(&mut g.rigid), std::mem::take(&mut g.still_s))).unwrap_or_default();
        state.resize(n, Real::NAN);
        still_s.resize(n, 0.0);
        // A parameter change or a new gravity wakes every particle.
        if std::mem::take(&mut self.wake_all) || self.gravity_m_s2 != ctx.gravity_m_s2 {
            still_s.fill(0.0);
            self.gravity_m_s2 = ctx.gravity_m_s2;
        }
        self.saturation.resize(n, 0.0);
        if p.optional.block::<PorousFields>().is_some() {
            let (p, materials) = (&*p, ctx.materials);
            self.saturation.par_iter_mut().enumerate().for_each(|(i, s)| *s = saturation_and_wetness(p, materials, i).0);
        }
        let around = sleep::Surroundings {
            neighbours: ctx.neighbours,
            walls: ctx.boundary,
            wall_neighbours: ctx.boundary_neighbours,
            gravity: ctx.gravity_m_s2.norm(),
            saturation: &self.saturation,
            weights: p.optional.block::<BehaviourWeights>().and_then(|w| w.of(Self::NAME)),
        };
        sleep::sleepers(p, &around, &mut still_s, &mut self.asleep);
        // A sleeping particle keeps its place ([`sleep`]).
        let asleep = &self.asleep;
        p.a.par_iter_mut().zip(p.v.par_iter_mut()).zip(asleep.par_iter()).for_each(|((a, v), &sleeps)| {
            if sleeps {
                (*a, *v) = (Vec3::zeros(), Vec3::zeros());
            }
        });
        self.predicted.resize(n, Vec3::zeros());
        self.predicted.par_iter_mut().enumerate().for_each(|(i, vp)| *vp = p.v[i] + p.a[i] * dt);
        self.stress_over_rho2.resize(n, Matrix3::zeros());
        self.friction_dv.clear();
        self.friction_dv.resize(n, Vec3::zeros());
        self.pair_gradients(ctx);
        self.stress_pass(ctx, dt, sub_dt, Some(&mut state));
        // With every particle rigid and every rigid neighbour in its cluster,
        // the stresses only act inside clusters: a pile at rest costs one pass.
        // (Their pair forces are not central, so inside a cluster they still
        // turn it a little; skipping them for the rigid particles beside a
        // shearing region too changed the 35° angle of repose from 33.2° to
        // 30.8°, so only a pile entirely at rest skips them. Skipping only the
        // particles whose sand neighbours are all rigid saved nothing
        // measurable on a resting column at 0.0075 m, 3.1 against 3.0 s per
        // 0.2 s simulated, and was dropped.)
        let all_rigid = state.iter().all(|&s| s != 0.0);
        let whole_clusters = self.table.iter().flatten().all(|c| c.cluster_ratio >= 1.0);
        if !(all_rigid && whole_clusters) {
            for k in 0..FRICTION_ITERATIONS {
                if k > 0 {
                    self.stress_pass(ctx, dt, sub_dt, None);
                }
                self.friction_pass(ctx, sub_dt);
            }
        }
        self.solid_contact(ctx, dt);
        let p = &mut *ctx.particles;
        p.a.par_iter_mut().zip(self.friction_dv.par_iter()).for_each(|(a, dv)| *a += dv / dt);
        self.find_clusters(ctx, &state);
        let fields = ctx.particles.block_or_insert::<GranularFields>();
        (fields.rigid, fields.still_s) = (state, still_s);
    }

    /// The normalised kernel gradient ∇W_ij of every sand pair, once per step
    /// (zero where either particle is not sand; not found for sleeping ones).
    fn pair_gradients(&mut self, ctx: &StepContext) {
        let p = &*ctx.particles;
        let (table, lists, scale) = (&self.table, ctx.neighbours, self.gradient_scale);
        let sand = |i: usize| table[p.material[i] as usize].is_some();
        let asleep = &self.asleep;
        self.gradient.resize(lists.slot_count(), Vec3::zeros());
        lists.par_fill_per_slot(&mut self.gradient, |i, slots| {
            if asleep[i] {
                return;
            }
            let (js, rs) = lists.of(i);
            let kernel = Spiky::new(p.h[i]);
            for ((&j, &r), slot) in js.iter().zip(rs).zip(slots.iter_mut()) {
                let j = j as usize;
                *slot = if sand(i) && sand(j) {
                    averaged_gradient(&kernel, p.h[j], &(p.x[i] - p.x[j]), r) * scale
                } else {
                    Vec3::zeros()
                };
            }
        });
    }

    /// σ_i/ρ_i² of every sand particle from the predicted velocities, for a
    /// sub-step of `sub_dt`; with `state`, the outcome of the Mohr–Coulomb
    /// test, whose σ_r stops the shearing within the step's `dt`.
    fn stress_pass(&mut self, ctx: &StepContext, dt: Real, sub_dt: Real, state: Option<&mut Vec<Real>>) {
        let p = &*ctx.particles;
        let table = &self.table;
        let weights = p.optional.block::<BehaviourWeights>().and_then(|w| w.of(Self::NAME));
        let (mass, rho, pressure, material) = (&p.mass, &p.density, &p.pressure, &p.material);
        let gravity = ctx.gravity_m_s2.norm();
        let (predicted, lists, saturation, pair_gradient) = (&self.predicted, ctx.neighbours, &self.saturation, &self.gradient);
        let asleep = &self.asleep;
        let stress_of = |i: usize| -> (Matrix3<Real>, Real) {
            let Some(c) = table[material[i] as usize] else { return (Matrix3::zeros(), Real::NAN) };
            if asleep[i] {
                return (Matrix3::zeros(), 1.0);
            }
            let mut gradient = Matrix3::zeros();
            let (js, _) = lists.of(i);
            for (&j, grad) in js.iter().zip(lists.per_slot(pair_gradient, i)) {
                let j = j as usize;
                gradient += (predicted[j] - predicted[i]) * grad.transpose() * (mass[j] / rho[j]);
            }
            let d = (gradient + gradient.transpose()) * 0.5;
            let d = d - Matrix3::identity() * (d.trace() / 3.0);
            let d_norm = d.norm();
            let weight = weights.map_or(1.0, |w| w[i]);
            let spacing2 = (mass[i] / rho[i]).powf(2.0 / 3.0);
            let stopping = rho[i] * d_norm * spacing2;
            let (friction, cohesion, viscosity) = c.at_saturation(saturation[i]);
            // A grain at the free surface still rests on the one below with its
            // own weight, where the solver's pressure is clamped to 0.
            let normal_stress = pressure[i].max(SURFACE_WEIGHT_SHARE * rho[i] * gravity * spacing2.sqrt());
            let yield_stress = (3.0 as Real).sqrt() * (friction * normal_stress + cohesion) * weight;
            let rigid = if weight > 0.0 && stopping / dt <= yield_stress { 1.0 } else { 0.0 };
            if d_norm == 0.0 {
                return (Matrix3::zeros(), rigid);
            }
            let flow = yield_stress + 2.0 * viscosity * d_norm;
            (d * ((STABLE_SHARE * stopping / sub_dt).min(flow) / (d_norm * rho[i] * rho[i])), rigid)
        };
        match state {
            Some(state) => {
                self.stress_over_rho2.par_iter_mut().zip(state.par_iter_mut()).enumerate().for_each(
                    |(i, (s, rigid))| (*s, *rigid) = stress_of(i),
                );
            }
            None => self.stress_over_rho2.par_iter_mut().enumerate().for_each(|(i, s)| *s = stress_of(i).0),
        }
    }

    /// The stresses' accelerations (Eq 4.5 form) over one sub-step, added to
    /// the predicted velocities and to the step's friction Δv.
    fn friction_pass(&mut self, ctx: &StepContext, dt: Real) {
        let p = &*ctx.particles;
        let table = &self.table;
        let sand = |i: usize| table[p.material[i] as usize].is_some();
        let mass = &p.mass;
        let (stress, lists, pair_gradient, asleep) = (&self.stress_over_rho2, ctx.neighbours, &self.gradient, &self.asleep);
        self.predicted.par_iter_mut().zip(self.friction_dv.par_iter_mut()).enumerate().for_each(|(i, (v, dv))| {
            if !sand(i) || asleep[i] {
                return;
            }
            let mut acc = Vec3::zeros();
            let (js, _) = lists.of(i);
            for (&j, grad) in js.iter().zip(lists.per_slot(pair_gradient, i)) {
                let j = j as usize;
                // A sleeping neighbour is ground: it holds with the particle's own stress.
                let other = if asleep[j] { &stress[i] } else { &stress[j] };
                acc += (stress[i] + other) * grad * mass[j];
            }
            let change = acc * dt;
            *v += change;
            *dv += change;
        });
    }

    /// Contact with solid bodies: no rebound, and Coulomb friction µ_s N
    /// against the velocity relative to the body's particles, added to the
    /// friction Δv; each body particle takes its share (by kernel weight) of
    /// the reaction, so the rigid-body model, which sums its particles' forces
    /// next, receives it.
    fn solid_contact(&mut self, ctx: &mut StepContext, dt: Real) {
        let p = &*ctx.particles;
        let Some(solid) = p.optional.solid.as_ref() else { return };
        let g = ctx.gravity_m_s2;
        let (x, h, mass, rho, pressure, material, phase) = (&p.x, &p.h, &p.mass, &p.density, &p.pressure, &p.material, &p.phase);
        let (table, materials, lists, scale, saturation) =
            (&self.table, ctx.materials, ctx.neighbours, self.gradient_scale, &self.saturation);
        let is_body = |j: usize| !phase[j].flows();
        let asleep = &self.asleep;
        let mut change = std::mem::take(&mut self.body_dv);
        change.resize(p.len(), (Vec3::zeros(), 0.0));
        change.par_iter_mut().zip(self.predicted.par_iter()).enumerate().for_each(|(i, ((dv, shared), vi))| {
            (*dv, *shared) = (Vec3::zeros(), 0.0);
            let Some(c) = table[material[i] as usize] else { return };
            if asleep[i] {
                return;
            }
            let kernel = Spiky::new(h[i]);
            let psi_scale = materials[material[i] as usize].rest_density_kg_m3 * pressure[i].max(0.0) / (rho[i] * rho[i]);
            let contact_distance = CONTACT_SHARE * (mass[i] / rho[i]).cbrt();
            let (mut away_sum, mut body_v, mut weight, mut contact) = (Vec3::zeros(), Vec3::zeros(), 0.0, false);
            for_each_neighbour(lists, i, &x[i], x, |j, xij, r| {
                if !is_body(j) {
                    return;
                }
                let away = -averaged_gradient(&kernel, h[j], xij, r) * solid.volume_m3[j];
                let w = away.norm();
                away_sum += away;
                body_v += p.v[j] * w;
                weight += w;
                contact |= r < contact_distance;
            });
            let length = away_sum.norm();
            if length == 0.0 {
                return;
            }
            *shared = weight;
            let n = away_sum / length;
            let relative = vi - body_v / weight;
            // A grain does not bounce off a body (see [`no_rebound`]).
            if contact {
                *dv = no_rebound(relative, n, (2.0 * g.norm() * contact_distance / CONTACT_SHARE).sqrt());
            }
            let own_weight = if contact { (-g.dot(&n)).max(0.0) } else { 0.0 };
            let normal = (length * psi_scale * scale).max(own_weight);
            let dry_share = if c.friction > 0.0 { c.at_saturation(saturation[i]).0 / c.friction } else { 1.0 };
            let tangential = relative - n * relative.dot(&n);
            let speed = tangential.norm();
            if speed > 0.0 && c.solid_friction > 0.0 {
                *dv -= tangential * ((c.solid_friction * dry_share * normal * dt).min(speed) / speed);
            }
        });
        // The reactions, shared over each particle's body neighbours by weight.
        let p = &mut *ctx.particles;
        let volume = &p.optional.solid.as_ref().expect("solids").volume_m3;
        for (i, &(dv, weight)) in change.iter().enumerate().filter(|(_, (dv, _))| *dv != Vec3::zeros()) {
            let kernel = Spiky::new(p.h[i]);
            let impulse = dv * p.mass[i];
            for_each_neighbour(ctx.neighbours, i, &p.x[i], &p.x, |j, xij, r| {
                if !p.phase[j].flows() {
                    let w = (averaged_gradient(&kernel, p.h[j], xij, r) * volume[j]).norm();
                    p.a[j] -= impulse * (w / weight) / (p.mass[j] * dt);
                }
            });
            self.predicted[i] += dv;
            self.friction_dv[i] += dv;
        }
        self.body_dv = change;
    }

    /// Rigid particles within h′ of each other, joined (Fig 5.2).
    fn find_clusters(&mut self, ctx: &StepContext, rigid: &[Real]) {
        let p = &*ctx.particles;
        let n = p.len();
        self.parent.clear();
        self.parent.extend(0..n as u32);
        // Sleeping particles keep their place: they join no cluster.
        let asleep = &self.asleep;
        let is_rigid = |i: usize| rigid[i] == 1.0 && !asleep[i];
        for i in (0..n).filter(|&i| is_rigid(i)) {
            let ratio = self.table[p.material[i] as usize].map_or(0.0, |c| c.cluster_ratio);
            let (js, rs) = ctx.neighbours.of(i);
            for (&j, &r) in js.iter().zip(rs) {
                let j = j as usize;
                if j > i && is_rigid(j) && r < ratio * p.h[i].max(p.h[j]) {
                    union(&mut self.parent, i, j);
                }
            }
        }
        // Clusters of two or more as runs of `members`, in index order within
        // each: `slot` holds each root's size, then where its next member goes.
        let slot = &mut self.cluster_slot;
        slot.clear();
        slot.resize(n, 0);
        for i in (0..n).filter(|&i| is_rigid(i)) {
            let root = find(&mut self.parent, i);
            slot[root] += 1;
        }
        self.rigid_particles = rigid.iter().filter(|&&r| r == 1.0).count();
        self.cluster_starts.clear();
        let mut total = 0;
        for s in slot.iter_mut() {
            if *s >= 2 {
                self.cluster_starts.push(total);
                (*s, total) = (total, total + *s);
            } else {
                *s = usize::MAX;
            }
        }
        self.cluster_starts.push(total);
        self.members.clear();
        self.members.resize(total, 0);
        for i in (0..n).filter(|&i| is_rigid(i)) {
            let root = find(&mut self.parent, i);
            if slot[root] != usize::MAX {
                self.members[slot[root]] = i as u32;
                slot[root] += 1;
            }
        }
    }

    /// Coulomb friction against the walls: µ_b N against the tangential velocity.
    fn wall_friction(&self, dt: Real, ctx: &mut StepContext) {
        let walls = ctx.boundary;
        if walls.friction.iter().all(|&f| f == 0.0) {
            return;
        }
        let g = ctx.gravity_m_s2;
        let p = &mut *ctx.particles;
        let (x, h, mass, rho, pressure, material) = (&p.x, &p.h, &p.mass, &p.density, &p.pressure, &p.material);
        let (table, materials, lists, scale) = (&self.table, ctx.materials, ctx.boundary_neighbours, self.gradient_scale);
        p.v.par_iter_mut().enumerate().for_each(|(i, v)| {
            if table[material[i] as usize].is_none() {
                return;
            }
            let kernel = Spiky::new(h[i]);
            let psi_scale = materials[material[i] as usize].rest_density_kg_m3 * pressure[i].max(0.0) / (rho[i] * rho[i]);
            let contact_distance = CONTACT_SHARE * (mass[i] / rho[i]).cbrt();
            // Over the rough boundary particles: the wall's normal (µ-weighted), its
            // pressure push, µ and the wall velocity weighted by kernel gradient.
            let (mut normal, mut push, mut wall_v) = (Vec3::zeros(), Vec3::zeros(), Vec3::zeros());
            let (mut mu, mut weight, mut contact) = (0.0, 0.0, false);
            for_each_neighbour(lists, i, &x[i], &walls.x, |b, xib, r| {
                let friction = walls.friction[b];
                if friction == 0.0 {
                    return;
                }
                let away = -averaged_gradient(&kernel, walls.h[b], xib, r) * walls.volume_m3[b];
                let w = away.norm();
                normal += away * friction;
                push += away * (psi_scale * scale);
                mu += friction * w;
                wall_v += walls.v[b] * w;
                weight += w;
                contact |= r < contact_distance;
            });
            let length = normal.norm();
            if length == 0.0 {
                return;
            }
            let n = normal / length;
            // The normal force per unit mass: the pressure's push, and at least
            // the particle's own weight where it touches the wall.
            let own_weight = if contact { (-g.dot(&n)).max(0.0) } else { 0.0 };
            let friction = mu / weight * push.dot(&n).max(own_weight);
            let relative = *v - wall_v / weight;
            let tangential = relative - n * relative.dot(&n);
            let speed = tangential.norm();
            if speed > 0.0 {
                *v -= tangential * ((friction * dt).min(speed) / speed);
            }
        });
    }

    /// Each cluster moves as one rigid body with its particles' momenta.
    fn move_clusters(&self, dt: Real, p: &mut Particles) {
        for cluster in self.cluster_starts.windows(2) {
            move_rigidly((&mut p.x, &mut p.v, &p.mass), &self.members[cluster[0]..cluster[1]], dt, |_| 1.0);
        }
    }
}

/// The velocity change that keeps a grain touching a surface from leaving it
/// faster than `limit` (its velocity `relative` to the surface, along the
/// surface's outward normal `n`): sand does not bounce. The limit is the
/// speed of a fall through one spacing, √(2 |g| dx), so sliding over the
/// bumps of a particle surface (whose normals tilt by a few degrees) is
/// untouched: removing every separating velocity took a third of a smooth
/// floor's sliding speed. Measured: a lone grain of `sand_on_body` fell
/// 0.23 m onto the sphere at 2.3 m/s and rose back to 0.52 m, over the
/// container's walls, on the pressure of the sphere's particles alone (the
/// solver's contact is elastic). Walls keep their elastic contact: applied
/// against them too, it lowered the 35° pile of `angle_of_repose` from 33.3°
/// to 31.8° (error 3.2° against the bound of 3°).
fn no_rebound(relative: Vec3, n: Vec3, limit: Real) -> Vec3 {
    let separating = relative.dot(&n);
    if separating > limit {
        -n * (separating - limit)
    } else {
        Vec3::zeros()
    }
}

impl Method for SandZhu2005 {
    const NAME: &'static str = "sand_zhu2005";
    const SUMMARY: &'static str = "Granular matter: shearing particles take a frictional stress, the others move with their rigid cluster; water makes it moist and then mud (thesis 5.2, 6.6; Zhu & Bridson 2005).";
    type Params = SandParams;
    const USE: Use =
        Use { kinds: &[MaterialKind::Granular], implied_for: &[], required_for: &[MaterialKind::Granular], has_table: true };

    fn build(ctx: &mut BuildContext) -> Option<Box<dyn Behaviour>> {
        let table = Self::coefficients(ctx.materials)?;
        let h = ctx
            .materials
            .iter()
            .zip(&table)
            .filter_map(|(m, c)| c.map(|_| m.smoothing_length_m))
            .fold(0.0, Real::max);
        let normalisation = lattice_gradient_normalisation::<Spiky>(ctx.spacing_m, h, ctx.lattice_volume_m3);
        let n = ctx.particles.len();
        let fields = ctx.particles.block_or_insert::<GranularFields>();
        debug_assert!(fields.has_len(n));
        Some(Box::new(Self::new(table, 1.0 / normalisation)))
    }
}

impl Behaviour for SandZhu2005 {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    /// The coefficients are read again, and every sleeping particle wakes;
    /// the clusters are rebuilt every step anyway.
    fn update_parameters(&mut self, materials: &[Material]) {
        self.table = Self::coefficients(materials).unwrap_or_default();
        self.wake_all = true;
    }

    fn stages(&self) -> &'static [Stage] {
        &[Stage::Clusters]
    }

    fn run(&mut self, _stage: Stage, ctx: &mut StepContext) {
        self.stresses(ctx);
    }

    fn after_integrate(&mut self, dt: Real, ctx: &mut StepContext) {
        self.last_dt_s = dt;
        // The velocity changes below move the particles by the same change over Δt.
        let p = &mut *ctx.particles;
        self.predicted.resize(p.len(), Vec3::zeros());
        self.predicted.copy_from_slice(&p.v);
        self.wall_friction(dt, ctx);
        let p = &mut *ctx.particles;
        for ((x, v), old) in p.x.iter_mut().zip(&p.v).zip(&self.predicted) {
            *x += (v - old) * dt;
        }
        self.move_clusters(dt, p);
        let Some(mut still_s) = p.block_mut::<GranularFields>().map(|g| std::mem::take(&mut g.still_s)) else { return };
        let table = &self.table;
        self.asleep.resize(p.len(), false);
        let sand = |material: usize| table[material].is_some();
        sleep::settle(p, &mut still_s, &self.asleep, sand, dt, ctx.gravity_m_s2.norm());
        if let Some(g) = p.block_mut::<GranularFields>() {
            g.still_s = still_s;
        }
    }

    fn published<'p>(&self, p: &'p Particles) -> Vec<(&'static str, &'p [Real])> {
        p.block::<GranularFields>().map(|g| vec![("granular_rigid", &g.rigid[..])]).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests;
