//! Divergence-free SPH after Bender & Koschier ("Divergence-free smoothed
//! particle hydrodynamics", SCA 2015; "Divergence-free SPH for incompressible
//! and viscous fluids", TVCG 2017): an implicit pressure solver whose time step
//! follows the flow's speed, not the speed of sound. Beyond the thesis (ch. 3
//! uses WCSPH); SPlisHSPlasH's DFSPH was read to understand the method.
//!
//! One step, in soak's stages:
//! - density stage: ρ_i = Σ_j m_j W_ij + Σ_k Ψ_k W_ik (raw summation, Eq 3.4,
//!   the scene's kernel, averaged for mixed sizes by Eq 3.20; walls and solid
//!   particles k as boundary particles with Ψ_k = ρ0 V_k, Akinci et al. 2012),
//!   the factor D_i = 1/α_i once per step, the kernel gradient of every pair
//!   kept for the step; then the divergence-free solve (BK17 Alg. 2) corrects
//!   the velocities so that Dρ/Dt = 0 where the fluid is compressing;
//! - pair forces and stresses (viscosity, surface tension, control, elastic
//!   forces) are added to the accelerations by the behaviours;
//! - pressure-solve stage: Δt from the velocity CFL, the velocities predicted
//!   with every other force, and the constant-density solve (BK17 Alg. 3) finds
//!   the pressures under which the predicted density is ρ0; their accelerations
//!   are added, so integration moves the fluid incompressibly.
//!
//! Choices, written down (measured on a resting 1 m column, `hydrostatic`,
//! and the dam break at 0.025 m; bench/results/dfsph-2026-12-19 has the runs):
//! - One kernel (`solver.kernel`, the cubic spline at h = 2 dx by default, as
//!   SPlisHSPlasH) for the density and every gradient, so the predicted
//!   density is the derivative of the summed one and the system is the same
//!   both ways. Masses, wall and solid volumes are calibrated on that
//!   kernel's lattice sums ([`crate::geometry::lattice::LatticeCalibration`]); a
//!   container's boundary particles take the fluid lattice's volume
//!   ([`crate::geometry::boundary::WallVolumes::Lattice`]).
//! - Walls and solids mirror the pressure of the fluid particle beside them,
//!   carried along gravity and never below 0 (Band et al. 2018's pressure
//!   boundaries with Adami et al. 2012's hydrostatic extrapolation; see
//!   [`system`]). Measured against the symmetric boundary, whose force is the
//!   transpose of its density term (the boundary takes no pressure): with
//!   solves converged to 1e-8, a resting column beside symmetric walls
//!   pressed its side layers into the walls and sank (pressure L2 0.81), the
//!   mirrored one held (0.04).
//!   Solids take the exact reaction of every pressure acceleration, in both
//!   solves; the divergence solve's impulses reach them as an acceleration
//!   over the step's Δt.
//! - Relaxation ω from the system's spectrum on the sampling lattice: the
//!   Jacobi iteration diverges for ω λ_max ≥ 2 ([`crate::geometry::lattice::lattice_jacobi_spectral_radius`]:
//!   λ_max = 2.82 for the cubic spline at 2 dx, 2.14 for Poly6 at 1.55 dx),
//!   and ω is `relaxation_share` of that limit (default 0.7: ω = 0.50 for the
//!   cubic spline at 2 dx, SPlisHSPlasH's value).
//! - Warm starts (as SPlisHSPlasH): each solve starts from half its last
//!   value, and only where its source compresses the particle; elsewhere
//!   from 0. A solve that stops at its tolerance leaves an error in the slow
//!   modes of a deep column, and a warm start w carries it on like an
//!   integrator: measured on the resting column at Δt 2 ms, w = 0.75 and 1
//!   set it flowing (1–2 J of kinetic energy after 3 s), w = 0.5 let it
//!   settle; with the symmetric system below, w = 1 still flowed (0.1–0.27 J
//!   at Δt 1.6 and 5 ms).
//! - Tried and dropped: conjugate gradients on the active set (the mean
//!   residual stops a deep column's solve before the pressure reaches the
//!   top, and iterates stopped early overshot: a resting column blew up), and
//!   the Shepard-normalised density (Eq 3.5) as the solve's present density
//!   (a resting column flowed at 0.43 m/s).
//! - The error both solves stop on is the complementarity residual: the
//!   compression left, and the expansion where a pressure acts (a pressure
//!   the flow does not need does work on it); `/soak/stats` reports both and
//!   the largest per-particle residual.
//! - The time step: Δt = λ · 0.4 min_i dx_i/|v_i| (dx_i = h_i/ε, the
//!   particle's spacing), and the sag bound of [`PressureSolver::max_dt_s`]
//!   (a resting fluid carries half its weight into each step), capped by
//!   `max_dt_s` and every behaviour's bound.
//! - The divergence solve skips particles with fewer neighbours than 3/4 of a
//!   full lattice neighbourhood (SPlisHSPlasH: 20 of 26), where the velocity
//!   divergence of a thin splash is not a compression.
//! - At least 2 density iterations and 1 divergence iteration per step
//!   (SPlisHSPlasH's defaults).

mod system;

use crate::particles::columns;
use super::{PressureMethod, PressureSolver, SolverBuild, SolverReport};
use crate::geometry::boundary::WallVolumes;
use crate::kernels::{averaged_gradient_factor, averaged_w, Kernel, KernelFn, SolverKernel};
use crate::geometry::lattice::{
    lattice_gradient_normalisation, lattice_gradient_square_sum, lattice_jacobi_spectral_radius,
    lattice_neighbour_count, LatticeCalibration,
};
use crate::params::live::ParameterSpec;
use crate::materials::Material;
use crate::decomposition::Reduce;
use crate::diagnostics::SolveReport;
use crate::pipeline::StepContext;
use crate::params::ranges::{IterationCount, Percent, Ranged, StableShare};

use crate::timestep::FlowLimits;
use crate::{Real, Vec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use system::{Boundaries, Factor, Gradient, Stopping, System, Unknowns};

columns! {
    /// The divergence-free solve's last stiffness per particle (its warm start).
    pub struct DivergenceFields for (id, new) {
        pub stiffness: Vec<Real> = 0.0,
    }
}

/// Scene parameters (`[solver.dfsph]`), also live parameters `solver.dfsph.*`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, crate::params::live::Described)]
#[serde(deny_unknown_fields)]
pub struct DfsphParams {
    /// Largest mean compression the constant-density solve leaves, in percent
    /// of ρ0, in (0, 100]. Default 0.05 (SPlisHSPlasH's 0.01 is tighter; 0.05 is
    /// what its dam-break scenes use).
    #[serde(default = "default_density_error")]
    pub max_density_error: Ranged<Percent>,
    /// Largest mean compression rate the divergence-free solve leaves, in percent
    /// of ρ0 per time step, in (0, 100]. Default 0.1 (SPlisHSPlasH's).
    #[serde(default = "default_divergence_error")]
    pub max_divergence_error: Ranged<Percent>,
    /// Most iterations of each solve per step, a whole number in [1, 10000]. Default 100.
    #[serde(default = "default_max_iterations")]
    pub max_iterations: Ranged<IterationCount>,
    /// The Jacobi relaxation ω as a share of its stability limit 2/λ_max on
    /// the sampling lattice, in (0, 0.9]. Default 0.7.
    #[serde(default = "default_relaxation_share")]
    pub relaxation_share: Ranged<StableShare>,
}

fn default_density_error() -> Ranged<Percent> {
    Ranged::new(0.05)
}
fn default_divergence_error() -> Ranged<Percent> {
    Ranged::new(0.1)
}
fn default_max_iterations() -> Ranged<IterationCount> {
    Ranged::new(100.0)
}
fn default_relaxation_share() -> Ranged<StableShare> {
    Ranged::new(0.7)
}

impl Default for DfsphParams {
    fn default() -> Self {
        Self {
            max_density_error: default_density_error(),
            max_divergence_error: default_divergence_error(),
            max_iterations: default_max_iterations(),
            relaxation_share: default_relaxation_share(),
        }
    }
}

const MIN_DENSITY_ITERATIONS: u32 = 2;
const MIN_DIVERGENCE_ITERATIONS: u32 = 1;
/// Share of its last value each solve starts from where its source
/// compresses the particle (SPlisHSPlasH's 0.5).
const WARM_START: Real = 0.5;
/// Velocity CFL number on the particle spacing (BK17, SPlisHSPlasH: 0.4).
const CFL: Real = 0.4;
/// Share of a full lattice neighbourhood a particle needs for the divergence solve.
const DIVERGENCE_NEIGHBOUR_SHARE: Real = 0.75;
/// Share of ρ0 of a particle's present compression one step takes out. A
/// particle whose density jumped, because it shrank as a porous body absorbed
/// it (thesis 6.5) and slipped between the body's particles, is otherwise
/// pushed out within one step: 42 m/s in heterogeneous_tank (measured with
/// Poly6 and 5 ms steps). Measured on the dam break at 0.025 m: with 0.01 a
/// share of 1.06e-3 of the water was above 1.1 ρ0 after the far-wall impact
/// (`piled_share`), 1.0e-3 with 0.03, 4.4e-4 with 0.1; the front is the same.
const MAX_CORRECTION: Real = 0.1;
/// The Jacobi scaling 1/D_i never exceeds the inverse of this share of what a
/// particle of its mass has inside a full neighbourhood of sampled particles
/// (m_i m0 Σ_lattice |∇W|²): for a small particle (absorbed remainders,
/// thesis 6.5) squeezed between a boundary and the fluid the true D_i is a
/// few % of that, and the update blew it up (measured in heterogeneous_tank:
/// 1.9e8 m/s in one step).
const DIAGONAL_FLOOR_SHARE: Real = 0.25;

/// A particle's walls, from the wall pass: Σ_b V_b W_ib, Σ_b V_b ∇W_ib (times
/// ρ0 these join Factor) and their count.
#[derive(Clone, Copy, Debug, Default)]
struct WallTerms {
    share: Real,
    gradient: Vec3,
    hydrostatic: Vec3,
    /// max_b (−c_ib): how far above the particle its highest wall neighbour's
    /// extrapolated β would fall below the particle's own.
    extrapolation_floor: Real,
    count: u32,
}

/// What the solver keeps of the scene's lattice for its kernel `K`.
#[derive(Clone, Copy, Debug)]
struct LatticeConstants {
    /// 1 / the lattice normalisation of the gradient: reported pressures are divided by it.
    gradient_scale: Real,
    /// Neighbours a particle needs to take part in the divergence solve.
    min_neighbours: u32,
    /// Σ_lattice |∇W|²: the diagonal floor's scale.
    gradient_square: Real,
    /// ω of the Jacobi update at relaxation share 1 (2/λ_max).
    relaxation_limit: Real,
    /// ε = h/dx: the CFL is on the spacing h/ε.
    smoothing_ratio: Real,
}

impl LatticeConstants {
    fn of<K: Kernel>(lattice: &LatticeCalibration) -> Self {
        let (dx, h) = (lattice.spacing_m, lattice.support_m);
        Self {
            gradient_scale: 1.0 / lattice_gradient_normalisation::<K>(dx, h, lattice.particle_volume_m3),
            min_neighbours: (DIVERGENCE_NEIGHBOUR_SHARE * lattice_neighbour_count(dx, h) as Real).ceil() as u32,
            gradient_square: lattice_gradient_square_sum::<K>(dx, h),
            relaxation_limit: 2.0 / lattice_jacobi_spectral_radius::<K>(dx, h),
            smoothing_ratio: lattice.smoothing_ratio(),
        }
    }
}

pub struct DfsphBender2017<K: Kernel> {
    params: DfsphParams,
    lattice: LatticeConstants,
    /// ∇W of every particle pair and wall pair of this step.
    gradient: Vec<Gradient>,
    wall_gradient: Vec<Gradient>,
    walls: Vec<WallTerms>,
    factor: Vec<Factor>,
    unknowns: Unknowns,
    /// The pressure accelerations of a finished solve.
    accel: Vec<Vec3>,
    predicted_v: Vec<Vec3>,
    /// The divergence solve's impulse on each solid particle (kg m/s), paid out
    /// as an acceleration once the step's Δt is known.
    solid_impulse: Vec<Vec3>,
    last_dt_s: Real,
    report: SolverReport,
    kernel: std::marker::PhantomData<fn() -> K>,
}

impl<K: Kernel> DfsphBender2017<K> {
    fn new(params: DfsphParams, lattice: LatticeConstants) -> Self {
        Self {
            params,
            lattice,
            gradient: Vec::new(),
            wall_gradient: Vec::new(),
            walls: Vec::new(),
            factor: Vec::new(),
            unknowns: Unknowns::default(),
            accel: Vec::new(),
            predicted_v: Vec::new(),
            solid_impulse: Vec::new(),
            last_dt_s: 0.0,
            report: SolverReport::default(),
            kernel: std::marker::PhantomData,
        }
    }

    /// ω of the Jacobi update.
    fn relaxation(&self) -> Real {
        self.params.relaxation_share.get() * self.lattice.relaxation_limit
    }

    /// Wall pairs: their gradient factors and each fluid particle's wall terms.
    fn wall_pass(&mut self, ctx: &StepContext) {
        let p = &*ctx.particles;
        let (x, h, phase) = (&p.x, &p.h, &p.phase);
        let (walls, lists) = (ctx.boundary, ctx.boundary_neighbours);
        let (g, materials, material) = (ctx.gravity_m_s2, ctx.materials, &p.material);
        self.wall_gradient.resize(lists.slot_count(), [0.0; 3]);
        self.walls.resize(p.len(), WallTerms::default());
        lists.par_fill_per_slot_and_point(&mut self.wall_gradient, &mut self.walls, |i, grads, terms| {
            *terms = WallTerms::default();
            if !phase[i].flows() {
                return;
            }
            let kernel = K::new(h[i]);
            let (js, rs) = lists.of(i);
            for ((&b, &r), slot) in js.iter().zip(rs).zip(grads.iter_mut()) {
                let b = b as usize;
                let (volume, xib) = (walls.volume_m3[b], x[i] - walls.x[b]);
                // The rounded gradient everywhere, so pair forces stay exactly antisymmetric.
                *slot = single(&(xib * averaged_gradient_factor(&kernel, walls.h[b], r)));
                terms.share += volume * averaged_w(&kernel, walls.h[b], r);
                terms.gradient += double(slot) * volume;
                let rest = materials[material[i] as usize].rest_density_kg_m3;
                let offset = hydrostatic_offset(g, &xib, rest);
                terms.hydrostatic += double(slot) * (volume * offset);
                terms.extrapolation_floor = terms.extrapolation_floor.max(-offset);
            }
            terms.count = js.len() as u32;
        });
    }

    /// ρ_i, A_i, D_i and the gradient factor of every particle pair, and
    /// Dρ_i/Dt of the present velocities (the divergence solve's source, in
    /// the same pass and the same order of terms as [`Self::density_rate`]).
    /// With `MIXED`, solid particles are boundary particles and keep their rest density.
    fn factor_pass<const MIXED: bool>(&mut self, ctx: &mut StepContext) {
        let p = &mut *ctx.particles;
        let (x, v, h, mass, phase, material) = (&p.x, &p.v, &p.h, &p.mass, &p.phase, &p.material);
        let (wall_lists, wall_gradient, wall_v, wall_volume) =
            (ctx.boundary_neighbours, &self.wall_gradient, &ctx.boundary.v, &ctx.boundary.volume_m3);
        let solid_volume: &[Real] = p.optional.solid.as_ref().map(|s| &s.volume_m3[..]).unwrap_or(&[]);
        let is_solid = |j: usize| MIXED && !phase[j].flows();
        let (lists, materials, walls) = (ctx.neighbours, ctx.materials, &self.walls);
        let floor_scale = DIAGONAL_FLOOR_SHARE * self.lattice.gradient_square;
        self.gradient.resize(lists.slot_count(), [0.0; 3]);
        self.factor.resize(p.len(), Factor::default());
        lists.par_fill_per_slot_and_point(&mut self.gradient, &mut self.factor, |i, grads, f| {
            let rest = materials[material[i] as usize].rest_density_kg_m3;
            let kernel = K::new(h[i]);
            let (js, rs) = lists.of(i);
            let xi = x[i];
            if is_solid(i) {
                for ((&j, &r), slot) in js.iter().zip(rs).zip(grads.iter_mut()) {
                    let j = j as usize;
                    *slot = single(&((xi - x[j]) * averaged_gradient_factor(&kernel, h[j], r)));
                }
                *f = Factor { density: rest, neighbours: js.len() as u32, ..Factor::default() };
                return;
            }
            let wall = walls[i];
            let mut density = mass[i] * kernel.w(0.0) + rest * wall.share;
            let mut gradient_sum = wall.gradient * rest;
            let mut boundary_gradient = wall.gradient * rest;
            let mut hydrostatic_boundary = wall.hydrostatic * rest;
            let mut extrapolation_floor = wall.extrapolation_floor;
            let g = ctx.gravity_m_s2;
            let mut own_sum = 0.0;
            let (flows, vi) = (phase[i].flows(), v[i]);
            let mut rate = 0.0;
            for ((&j, &r), slot) in js.iter().zip(rs).zip(grads.iter_mut()) {
                let j = j as usize;
                *slot = single(&((xi - x[j]) * averaged_gradient_factor(&kernel, h[j], r)));
                let gradient = double(slot);
                let w = averaged_w(&kernel, h[j], r);
                let rate_weight = if is_solid(j) { mirrored_weight(rest, solid_volume[j]) } else { mass[j] };
                rate += rate_weight * (vi - v[j]).dot(&gradient);
                if is_solid(j) {
                    let psi = rest * solid_volume[j];
                    density += psi * w;
                    gradient_sum += gradient * psi;
                    boundary_gradient += gradient * psi;
                    let offset = hydrostatic_offset(g, &(xi - x[j]), rest);
                    hydrostatic_boundary += gradient * (psi * offset);
                    extrapolation_floor = extrapolation_floor.max(-offset);
                } else {
                    density += mass[j] * w;
                    gradient_sum += gradient * mass[j];
                    own_sum += mass[j] * gradient.norm_squared();
                }
            }
            let (bs, _) = wall_lists.of(i);
            for (&b, gb) in bs.iter().zip(wall_lists.per_slot(wall_gradient, i)) {
                let b = b as usize;
                rate += mirrored_weight(rest, wall_volume[b]) * (vi - wall_v[b]).dot(&double(gb));
            }
            let diagonal = (gradient_sum + boundary_gradient).norm_squared() + mass[i] * own_sum;
            let m = &materials[material[i] as usize];
            let floor = floor_scale * mass[i] * m.particle_mass_kg;
            let alone = js.is_empty() && wall.count == 0;
            *f = Factor {
                max_stiffness: rest * m.speed_of_sound_m_s.powi(2) / (density * density),
                gradient_sum,
                boundary_gradient_sum: boundary_gradient,
                hydrostatic_boundary,
                extrapolation_floor,
                rest_density: rest,
                inverse_diagonal: if alone { 0.0 } else { 1.0 / diagonal.max(floor) },
                density,
                density_rate: if flows { rate } else { 0.0 },
                neighbours: js.len() as u32 + wall.count,
            };
        });
        p.density.par_iter_mut().zip(self.factor.par_iter()).for_each(|(rho, f)| *rho = f.density);
    }

    /// Dρ_i/Dt = Σ_j m_j (v_i − v_j)·∇W_ij + Σ_k Ψ_k (v_i − v_k)·∇W_ik for the
    /// velocities `v` (solid particles included as boundaries), into `out`.
    fn density_rate<const MIXED: bool>(&self, ctx: &StepContext, v: &[Vec3], out: &mut Vec<Real>) {
        let p = &*ctx.particles;
        let (mass, phase, material) = (&p.mass, &p.phase, &p.material);
        let solid_volume: &[Real] = p.optional.solid.as_ref().map(|s| &s.volume_m3[..]).unwrap_or(&[]);
        let (lists, wall_lists, walls, materials) =
            (ctx.neighbours, ctx.boundary_neighbours, ctx.boundary, ctx.materials);
        let (gradient, wall_gradient) = (&self.gradient, &self.wall_gradient);
        out.resize(p.len(), 0.0);
        out.par_iter_mut().enumerate().for_each(|(i, rate)| {
            *rate = 0.0;
            if !phase[i].flows() {
                return;
            }
            let rest = materials[material[i] as usize].rest_density_kg_m3;
            let vi = v[i];
            let (js, _) = lists.of(i);
            for (&j, g) in js.iter().zip(lists.per_slot(gradient, i)) {
                let j = j as usize;
                let weight = if MIXED && !phase[j].flows() { mirrored_weight(rest, solid_volume[j]) } else { mass[j] };
                *rate += weight * (vi - v[j]).dot(&double(g));
            }
            let (bs, _) = wall_lists.of(i);
            for (&b, g) in bs.iter().zip(wall_lists.per_slot(wall_gradient, i)) {
                let b = b as usize;
                *rate += mirrored_weight(rest, walls.volume_m3[b]) * (vi - walls.v[b]).dot(&double(g));
            }
        });
    }

    fn system<'a>(&'a self, ctx: &'a StepContext) -> System<'a> {
        let p = &*ctx.particles;
        System {
            lists: ctx.neighbours,
            gradient: &self.gradient,
            mass: &p.mass,
            phase: &p.phase,
            factor: &self.factor,
            relaxation: self.relaxation(),
            boundaries: Boundaries {
                wall_lists: ctx.boundary_neighbours,
                wall_gradient: &self.wall_gradient,
                wall_x: &ctx.boundary.x,
                wall_volume: &ctx.boundary.volume_m3,
                x: &p.x,
                solid_volume: p.optional.solid.as_ref().map(|s| &s.volume_m3[..]).unwrap_or(&[]),
                gravity: ctx.gravity_m_s2,
            },
            owned: None,
        }
    }

    /// Runs the Jacobi iteration on `u`; on a rank of a split simulation, with
    /// the error sums over every rank and the ghosts' unknowns refreshed.
    fn iterate(
        &self,
        ctx: &mut StepContext,
        u: &mut Unknowns,
        max_error_percent: Real,
        min_iterations: u32,
        cap_scale: Real,
        hydrostatic: bool,
    ) -> SolveReport {
        let mut split = ctx.decomposition.take();
        let owned: Option<Vec<bool>> = split.as_deref().map(|d| d.owned().to_vec());
        let own = |i: usize| owned.as_deref().is_none_or(|o| o[i]);
        let fluid = ctx.particles.phase.par_iter().enumerate().filter(|(i, ph)| ph.flows() && own(*i)).count();
        let fluid_count = match split.as_deref_mut() {
            Some(d) => d.reduce(fluid as f64, Reduce::Sum) as usize,
            None => fluid,
        };
        let stop = Stopping {
            cap_scale,
            tolerance: 0.01 * max_error_percent,
            min_iterations,
            max_iterations: self.params.max_iterations.get() as u32,
            fluid_count,
        };
        let system = System { owned: owned.as_deref(), ..self.system(ctx) };
        let report = system.iterate(u, &stop, hydrostatic, split.as_deref_mut());
        ctx.decomposition = split;
        report
    }

    /// BK17 Alg. 2 on the current velocities: M(γ) = −max(0, Dρ/Dt) where the
    /// neighbourhood is full, then v += a(γ) on the fluid; the solids' share is
    /// kept as an impulse until the step's Δt is known.
    fn divergence_solve<const MIXED: bool>(&mut self, ctx: &mut StepContext) {
        let n = ctx.particles.len();
        self.solid_impulse.clear();
        self.solid_impulse.resize(n, Vec3::zeros());
        let dt = self.last_dt_s;
        let mut warm = std::mem::take(&mut ctx.particles.block_or_insert::<DivergenceFields>().stiffness);
        if dt <= 0.0 {
            // The first step: no Δt to measure a rate against, and nothing moved yet.
            self.report.divergence = Default::default();
            ctx.particles.block_or_insert::<DivergenceFields>().stiffness = warm;
            return;
        }
        let mut u = std::mem::take(&mut self.unknowns);
        u.source.clear();
        u.source.par_extend(self.factor.par_iter().map(|f| f.density_rate));
        u.stiffness.resize(n, 0.0);
        u.error_weight.resize(n, 0.0);
        let (phase, material, materials) = (&ctx.particles.phase, &ctx.particles.material, ctx.materials);
        let (min_neighbours, factor) = (self.lattice.min_neighbours, &self.factor);
        u.source
            .par_iter_mut()
            .zip(u.stiffness.par_iter_mut())
            .zip(u.error_weight.par_iter_mut())
            .enumerate()
            .for_each(|(i, ((source, stiffness), weight))| {
                let full = phase[i].flows() && factor[i].neighbours >= min_neighbours;
                let compressing = full && *source > 0.0;
                *weight = if full { dt / materials[material[i] as usize].rest_density_kg_m3 } else { 0.0 };
                *stiffness = if compressing { WARM_START * warm[i] } else { 0.0 };
                *source = if compressing { -*source } else { 0.0 };
            });
        let max_error = self.params.max_divergence_error.get();
        self.report.divergence = self.iterate(ctx, &mut u, max_error, MIN_DIVERGENCE_ITERATIONS, dt, false);
        let mut accel = std::mem::take(&mut self.accel);
        self.system(ctx).accelerations(&u.stiffness, &mut accel, false);
        if MIXED {
            add_reaction_on_solids(ctx, &self.gradient, &u.stiffness, &mut self.solid_impulse, false);
        }
        let p = &mut *ctx.particles;
        p.v.par_iter_mut().zip(accel.par_iter()).for_each(|(v, dv)| *v += dv);
        self.accel = accel;
        warm.copy_from_slice(&u.stiffness);
        p.block_or_insert::<DivergenceFields>().stiffness = warm;
        self.unknowns = u;
    }

    /// BK17 Alg. 3 for a step of `dt`: velocities predicted with every other
    /// force, M(β) = (ρ0 − ρ_adv)/Δt², then the pressure accelerations (and the
    /// solids' reactions, with the divergence impulses) join `a`.
    fn density_solve<const MIXED: bool>(&mut self, ctx: &mut StepContext, dt: Real) {
        let n = ctx.particles.len();
        let mut u = std::mem::take(&mut self.unknowns);
        let mut predicted = std::mem::take(&mut self.predicted_v);
        predicted.resize(n, Vec3::zeros());
        predicted
            .par_iter_mut()
            .zip(ctx.particles.v.par_iter().zip(ctx.particles.a.par_iter()))
            .for_each(|(vp, (v, a))| *vp = v + a * dt);
        self.density_rate::<MIXED>(ctx, &predicted, &mut u.source);
        self.predicted_v = predicted;
        u.stiffness.resize(n, 0.0);
        u.error_weight.resize(n, 0.0);
        let p = &*ctx.particles;
        let (phase, material, materials, pressure) = (&p.phase, &p.material, ctx.materials, &p.pressure);
        let (factor, scale) = (&self.factor, self.lattice.gradient_scale);
        u.source
            .par_iter_mut()
            .zip(u.stiffness.par_iter_mut())
            .zip(u.error_weight.par_iter_mut())
            .enumerate()
            .for_each(|(i, ((source, stiffness), weight))| {
                if !phase[i].flows() {
                    (*source, *stiffness, *weight) = (0.0, 0.0, 0.0);
                    return;
                }
                let rest = materials[material[i] as usize].rest_density_kg_m3;
                let rho = factor[i].density;
                *weight = dt * dt / rest;
                // The compression a particle already has is taken out by at most
                // MAX_CORRECTION of ρ0 per step; what its velocity would add, always.
                let predicted = rho.min(rest * (1.0 + MAX_CORRECTION)) + dt * *source;
                *source = (rest - predicted) / (dt * dt);
                // Warm only where the particle would compress (SPlisHSPlasH).
                // Also warming those within the tolerance of ρ0 set a resting
                // column flowing (1.3 J after 1.5 s, measured).
                let compressed = predicted > rest;
                *stiffness = if compressed { WARM_START * pressure[i] * scale / (rho * rho) } else { 0.0 };
            });
        let max_error = self.params.max_density_error.get();
        self.report.density = self.iterate(ctx, &mut u, max_error, MIN_DENSITY_ITERATIONS, 1.0, true);
        let mut accel = std::mem::take(&mut self.accel);
        self.system(ctx).accelerations(&u.stiffness, &mut accel, true);
        if MIXED {
            // The divergence impulses over this step, then the density solve's reaction.
            let inv_dt = 1.0 / dt;
            self.solid_impulse.par_iter_mut().for_each(|j| *j *= inv_dt);
            add_reaction_on_solids(ctx, &self.gradient, &u.stiffness, &mut self.solid_impulse, true);
        }
        let p = &mut *ctx.particles;
        let (factor, solid_force) = (&self.factor, &self.solid_impulse);
        p.a.par_iter_mut()
            .zip(p.pressure.par_iter_mut())
            .zip(p.phase.par_iter().zip(p.mass.par_iter()))
            .enumerate()
            .for_each(|(i, ((a, pressure), (phase, m)))| {
                if phase.flows() {
                    *a += accel[i];
                    let rho = factor[i].density;
                    *pressure = u.stiffness[i] * rho * rho / scale;
                } else {
                    *pressure = 0.0;
                    if MIXED {
                        *a += solid_force[i] / *m;
                    }
                }
            });
        self.accel = accel;
        self.unknowns = u;
        self.last_dt_s = dt;
    }

}

/// Adds to `out[s]` of every solid particle s the reaction of the pressure
/// accelerations of stiffness `beta` its fluid neighbours j take from it,
/// −Σ_j m_j Ψ_js β_j ∇W_js (a force; an impulse for the divergence solve's γ).
fn add_reaction_on_solids(ctx: &StepContext, gradient: &[Gradient], beta: &[Real], out: &mut [Vec3], hydrostatic: bool) {
    let g = ctx.gravity_m_s2;
    let x = &ctx.particles.x;
    let p = &*ctx.particles;
    let Some(solid) = p.optional.solid.as_ref() else { return };
    let (mass, phase, material, materials) = (&p.mass, &p.phase, &p.material, ctx.materials);
    let lists = ctx.neighbours;
    out.par_iter_mut().enumerate().for_each(|(s, out)| {
        if phase[s].flows() {
            return;
        }
        let (js, _) = lists.of(s);
        let mut sum = Vec3::zeros();
        for (&j, gsj) in js.iter().zip(lists.per_slot(gradient, s)) {
            let j = j as usize;
            if phase[j].flows() && beta[j] > 0.0 {
                let rest = materials[material[j] as usize].rest_density_kg_m3;
                // ∇W_js = −∇W_sj
                let offset = if hydrostatic { hydrostatic_offset(g, &(x[j] - x[s]), rest) } else { 0.0 };
                let mirrored = (beta[j] + offset).max(0.0);
                sum -= double(gsj) * (mass[j] * rest * (beta[j] + mirrored));
            }
        }
        *out += sum * solid.volume_m3[s];
    });
}

/// A boundary's weight in Dρ_i/Dt, 2 ρ0 V_k: its mirrored pressure is that
/// of a mirror image of the particle, which approaches it as fast from the
/// other side (see `system`), so it counts twice.
#[inline(always)]
fn mirrored_weight(rest: Real, volume: Real) -> Real {
    2.0 * rest * volume
}

/// c_ik = −g·(x_i − x_k)/ρ0: how much higher β is at a boundary particle at
/// offset −x_ik from a fluid particle at rest density ρ0 (hydrostatics).
#[inline]
pub(super) fn hydrostatic_offset(g: Vec3, xik: &Vec3, rest: Real) -> Real {
    -g.dot(xik) / rest
}

#[inline(always)]
fn single(v: &Vec3) -> Gradient {
    [v.x as f32, v.y as f32, v.z as f32]
}

#[inline(always)]
fn double(g: &Gradient) -> Vec3 {
    Vec3::new(g[0] as Real, g[1] as Real, g[2] as Real)
}

/// The live parameters are `solver.dfsph.<field>` of [`DfsphParams`].
const PARAMETER_PREFIX: &str = "solver.dfsph.";

/// The registry's entry: the solver for the scene's kernel.
pub struct DfsphBender2017Method;

impl PressureMethod for DfsphBender2017Method {
    const NAME: &'static str = "dfsph_bender2017";
    const SUMMARY: &'static str = "Divergence-free SPH: an implicit solve for constant density and a divergence-free velocity, with a time step from the flow's speed (Bender & Koschier 2015, 2017).";
    const LABEL: &'static str = "DFSPH";
    const TABLE: Option<&'static str> = Some("dfsph");
    type Params = DfsphParams;
    /// Its velocity CFL moves the fastest particle 0.4 dx per step, so lists
    /// are rebuilt every step and a skin only adds candidates.
    const DEFAULT_SKIN_RATIO: Real = 0.0;
    const COMPRESSIBLE: bool = false;
    const DEFAULT_KERNEL: SolverKernel = SolverKernel::CubicSpline;
    /// Raw summation needs the container to be the lattice's continuation.
    const WALL_VOLUMES: WallVolumes = WallVolumes::Lattice;

    fn build(ctx: &SolverBuild) -> Box<dyn PressureSolver> {
        struct Build<'a>(&'a SolverBuild<'a>);
        impl KernelFn for Build<'_> {
            type Output = Box<dyn PressureSolver>;
            fn call<K: Kernel>(self) -> Box<dyn PressureSolver> {
                let lattice = LatticeConstants::of::<K>(&self.0.lattice);
                Box::new(DfsphBender2017::<K>::new(self.0.params::<DfsphParams>(), lattice))
            }
        }
        ctx.lattice.kernel.dispatch(Build(ctx))
    }
}

impl<K: Kernel> PressureSolver for DfsphBender2017<K> {
    fn name(&self) -> &'static str {
        DfsphBender2017Method::NAME
    }

    fn density(&mut self, ctx: &mut StepContext) {
        self.wall_pass(ctx);
        if ctx.particles.has_solids() {
            self.factor_pass::<true>(ctx);
            self.divergence_solve::<true>(ctx);
        } else {
            self.factor_pass::<false>(ctx);
            self.divergence_solve::<false>(ctx);
        }
    }

    /// Split over ranks, the iterations exchange the ghosts' unknowns and sum
    /// their errors exactly over every rank ([`System::iterate`]).
    fn decomposes(&self) -> bool {
        true
    }

    fn is_implicit(&self) -> bool {
        true
    }

    fn solve(&mut self, ctx: &mut StepContext, dt_s: Real) {
        if ctx.particles.has_solids() {
            self.density_solve::<true>(ctx, dt_s)
        } else {
            self.density_solve::<false>(ctx, dt_s)
        }
    }

    fn max_dt_s(&self, _materials: &[Material], limits: &FlowLimits) -> Real {
        let ratio = self.lattice.smoothing_ratio;
        let flow = CFL * limits.min_h_over_speed_s / ratio;
        // The sag bound: a resting fluid starts each step with WARM_START of
        // the pressure that carries its weight, and the rest lets it fall
        // (1 − w)|g|Δt²/2 before the solve catches it; that fall stays within
        // half the density tolerance η of a spacing dx:
        // Δt ≤ √(η dx / ((1 − w)|g|)), 1.6 ms at 0.025 m. Measured on a
        // resting 1 m column: at the 5 ms cap the solve stopped at 100
        // iterations every step and the column never settled (0.45 m/s); at
        // 2.26 ms (the fall a whole η dx) it flowed at up to 1.9 m/s for 2 s
        // before it settled; at 2 ms and 1.5 ms it settled.
        let eta = 0.01 * self.params.max_density_error.get();
        let dx = limits.min_h_m / ratio;
        let sag = if limits.gravity_m_s2 > 0.0 {
            (eta * dx / ((1.0 - WARM_START) * limits.gravity_m_s2)).sqrt()
        } else {
            Real::INFINITY
        };
        flow.min(sag)
    }

    fn parameters(&self) -> Vec<ParameterSpec> {
        crate::params::live::specs(&self.params, PARAMETER_PREFIX)
    }

    fn set_parameter(&mut self, name: &str, value: Real) -> Option<Result<(), crate::params::live::ParameterError>> {
        let field = name.strip_prefix(PARAMETER_PREFIX)?;
        match crate::params::live::with_value(&self.params, field, value) {
            Ok(Some(params)) => {
                self.params = params;
                Some(Ok(()))
            }
            Ok(None) => None,
            Err(e) => Some(Err(e.renamed(name))),
        }
    }

    fn report(&self) -> Option<SolverReport> {
        Some(self.report)
    }
}

#[cfg(test)]
mod tests;
