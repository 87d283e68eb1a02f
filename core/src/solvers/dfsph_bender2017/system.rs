//! The linear system both DFSPH solves share, and its relaxed Jacobi iteration.
//!
//! Unknowns β_i = p_i/ρ_i² of the fluid particles. The density of particle i
//! depends on its position through A_i = Σ_j m_j ∇W_ij + Σ_k Ψ_k ∇W_ik over
//! fluid neighbours j and boundary neighbours k (walls and solid particles,
//! Ψ_k = ρ0_i V_k). The pressure acceleration is
//! a_i = −Σ_j m_j (β_i + β_j) ∇W_ij − Σ_k Ψ_k (β_i + β_k) ∇W_ik, a boundary
//! particle taking the pressure of the fluid particle beside it carried along
//! gravity, β_k = max(0, β_i + c_ik) with c_ik = −g·(x_i − x_k)/ρ0 (Band et
//! al. 2018's pressure boundaries, Adami et al. 2012's hydrostatic
//! extrapolation), while the particle is pressed (β_i > 0), so a drop
//! sliding past a wall is not held up by it and a wall above a particle near
//! the free surface does not pull it up. With B_i = Σ_k Ψ_k ∇W_ik and
//! C_i = Σ_k Ψ_k c_ik ∇W_ik, where every β_i + c_ik ≥ 0:
//! a_i = −β_i (A_i + B_i) − Σ_j m_j β_j ∇W_ij − [β_i > 0] C_i.
//! A boundary particle with the mirrored pressure is the mirror image of the
//! fluid particle, which approaches the particle from the other side as fast
//! as the particle approaches the boundary: the density rate counts each
//! boundary twice, Dρ_i/Dt = v_i·Ã_i − Σ_j m_j v_j·∇W_ij − 2 Σ_k Ψ_k v_k·∇W_ik
//! with Ã_i = A_i + B_i, the transpose of the pressure force's β_i term, so
//! the system is symmetric. (Counting the boundary once, the resting column
//! settled with twice the kinetic energy, 5.0e-4 J against 2.6e-4 J after 3 s,
//! and a pressure profile error per layer of 0.033 against 0.015, measured.)
//! The change of Dρ_i/Dt the accelerations cause over one unit of time is
//! M_i(β) = a_i·Ã_i − Σ_j m_j a_j·∇W_ij (boundaries do not respond inside the
//! solve). The density solve asks M(β) = (ρ0 − ρ_adv)/Δt², the divergence
//! solve M(γ) = −Dρ/Dt with γ = β Δt and β_k = β_i (Bender & Koschier 2017,
//! Eq 9–12). The diagonal of M is −D_i with D_i = |Ã_i|² +
//! m_i Σ_j m_j |∇W_ij|², BK17's 1/α_i (Eq 11) in mass form with the mirrored
//! boundary, exact for mixed masses. Jacobi update
//! β_i ← max(0, β_i + ω (M_i − r_i)/D_i); the clamp keeps pressures
//! non-negative (no tensile forces at the free surface).
//!
//! The iteration works on single-precision copies (m_j β_j, m_j a_j and the
//! pair gradients): it only has to find β, and half the bytes per pair make it
//! about twice as fast. The accelerations the step applies are computed once
//! from the final β in full precision ([`System::accelerations`]).

use crate::decomposition::exact::{fixed, unfixed};
use crate::decomposition::{Decomposition, Reduce};
use crate::diagnostics::SolveReport;
use crate::neighbours::PairLists;
use crate::particles::Phase;
use crate::{Real, Vec3};
use rayon::prelude::*;

/// The pair gradient ∇W_ij in single precision (exactly −∇W_ji).
pub(super) type Gradient = [f32; 3];

/// Particles per block of the parallel update.
const SUM_BLOCK: usize = 4096;

// The error sums are in fixed point ([`crate::decomposition::exact`]): the
// same in any order, so is the number of iterations, whatever the thread count
// and however the particles are split over ranks.

/// Per particle, computed once per step (zero for solids): A_i, 1/D_i (0
/// without a neighbourhood), the density and the neighbour count.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Factor {
    pub gradient_sum: Vec3,
    /// B_i = Σ_k Ψ_k ∇W_ik over walls and solids.
    pub boundary_gradient_sum: Vec3,
    /// C_i = Σ_k Ψ_k c_ik ∇W_ik.
    pub hydrostatic_boundary: Vec3,
    /// max_k (−c_ik): below this β_i some boundary neighbour's extrapolated
    /// β_i + c_ik would be negative, and the linear C_i does not hold.
    pub extrapolation_floor: Real,
    pub rest_density: Real,
    pub inverse_diagonal: Real,
    /// The largest β the particle may take: ρ0 c_s² / ρ², the pressure that
    /// stops a flow at the speed of sound, a bound where the solve runs away
    /// on a trapped particle.
    pub max_stiffness: Real,
    pub density: Real,
    /// Dρ_i/Dt of the velocities at the density stage (the divergence solve's source).
    pub density_rate: Real,
    pub neighbours: u32,
}

impl Factor {
    /// Ã_i = A_i + B_i: the gradient of the particle's density with its
    /// boundaries counted twice (their mirror images move against it).
    #[inline]
    pub fn mirrored_gradient(&self) -> Vec3 {
        self.gradient_sum + self.boundary_gradient_sum
    }
}

/// What the iteration reads: the step's pairs with their gradients.
pub(super) struct System<'a> {
    pub lists: &'a PairLists,
    /// ∇W_ij per slot of `lists`.
    pub gradient: &'a [Gradient],
    pub mass: &'a [Real],
    pub phase: &'a [Phase],
    pub factor: &'a [Factor],
    /// ω of the Jacobi update.
    pub relaxation: Real,
    pub boundaries: Boundaries<'a>,
    /// Which particles this rank owns, when the simulation is split: only
    /// theirs count in the error sums (a ghost is its owner's to count).
    pub owned: Option<&'a [bool]>,
}

/// What the boundary pressure of a fluid particle near the free surface
/// needs: its wall and solid neighbours one by one.
pub(super) struct Boundaries<'a> {
    pub wall_lists: &'a PairLists,
    pub wall_gradient: &'a [Gradient],
    pub wall_x: &'a [Vec3],
    pub wall_volume: &'a [Real],
    pub x: &'a [Vec3],
    /// Per particle, empty without solids.
    pub solid_volume: &'a [Real],
    pub gravity: Vec3,
}

/// The unknowns and the buffers of one solve.
#[derive(Default)]
pub(super) struct Unknowns {
    pub stiffness: Vec<Real>,
    /// r_i of M(β) = r.
    pub source: Vec<Real>,
    /// What turns a particle's residual M_i − r_i into its share of the
    /// error (a relative compression); 0 where it does not count.
    pub error_weight: Vec<Real>,
    mass_stiffness: Vec<f32>,
    accel: Vec<[f32; 3]>,
    mass_accel: Vec<[f32; 3]>,
    partial_sums: Vec<Residuals>,
    /// Split over ranks: whether a particle's sweep values are read on this
    /// rank (it is own, or a neighbour of an own particle); empty when not split.
    read_here: Vec<bool>,
}

/// How a solve stops.
pub(super) struct Stopping {
    /// Mean weighted complementarity residual (a relative compression) below which the solve stops.
    pub tolerance: Real,
    pub min_iterations: u32,
    pub max_iterations: u32,
    /// Fluid particles the mean is taken over.
    pub fluid_count: usize,
    /// The unknowns' cap is `max_stiffness` times this (1 for β, Δt for γ = β Δt).
    pub cap_scale: Real,
}

/// The weighted residuals of one iteration, summed over a block of particles.
#[derive(Clone, Copy, Debug, Default)]
struct Residuals {
    /// Σ max(0, M_i − r_i) w_i: compression the pressures leave (fixed point).
    compression: i128,
    /// Σ max(0, r_i − M_i) w_i where β_i > 0: expansion a pressure causes
    /// beyond what the source asks (over-pressure; fixed point).
    over_pressure: i128,
    /// max |complementarity residual| w_i: compression anywhere, expansion where β_i > 0.
    largest: Real,
}

impl Residuals {
    fn join(self, other: Self) -> Self {
        Self {
            compression: self.compression.saturating_add(other.compression),
            over_pressure: self.over_pressure.saturating_add(other.over_pressure),
            largest: self.largest.max(other.largest),
        }
    }
}

#[inline(always)]
fn to_vec(g: &Gradient) -> Vec3 {
    Vec3::new(g[0] as Real, g[1] as Real, g[2] as Real)
}

#[inline(always)]
fn to_f32(v: &Vec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

impl System<'_> {
    /// The pressure accelerations a_i of `stiffness` in full precision (0 for
    /// non-fluid particles).
    pub fn accelerations(&self, stiffness: &[Real], accel: &mut Vec<Vec3>, hydrostatic: bool) {
        accel.resize(self.phase.len(), Vec3::zeros());
        accel.par_iter_mut().enumerate().for_each(|(i, ai)| {
            if !self.phase[i].flows() {
                *ai = Vec3::zeros();
                return;
            }
            let (js, _) = self.lists.of(i);
            let mut sum = Vec3::zeros();
            for (&j, g) in js.iter().zip(self.lists.per_slot(self.gradient, i)) {
                let j = j as usize;
                sum += to_vec(g) * (self.mass[j] * stiffness[j]);
            }
            *ai = -self.factor[i].gradient_sum * stiffness[i] - sum + self.boundary_acceleration(i, stiffness[i], hydrostatic);
        });
    }

    /// The acceleration of fluid particle i from its boundaries' mirrored
    /// pressure, −Σ_k Ψ_k β_k ∇W_ik with β_k = max(0, β_i + c_ik) (the
    /// hydrostatic extrapolation, `hydrostatic`) or β_k = β_i, while β_i > 0:
    /// −β_i B_i − C_i, or pair by pair near the free surface, where a wall
    /// above the particle would otherwise pull it up.
    #[inline]
    fn boundary_acceleration(&self, i: usize, beta: Real, hydrostatic: bool) -> Vec3 {
        let f = &self.factor[i];
        if beta <= 0.0 {
            return Vec3::zeros();
        }
        if !hydrostatic {
            return -f.boundary_gradient_sum * beta;
        }
        if beta >= f.extrapolation_floor {
            return -f.boundary_gradient_sum * beta - f.hydrostatic_boundary;
        }
        let b = &self.boundaries;
        let (xi, rest) = (b.x[i], f.rest_density);
        let mut sum = Vec3::zeros();
        let (ks, _) = b.wall_lists.of(i);
        for (&k, g) in ks.iter().zip(b.wall_lists.per_slot(b.wall_gradient, i)) {
            let k = k as usize;
            let offset = super::hydrostatic_offset(b.gravity, &(xi - b.wall_x[k]), rest);
            sum += to_vec(g) * (b.wall_volume[k] * (beta + offset).max(0.0));
        }
        if !b.solid_volume.is_empty() {
            let (js, _) = self.lists.of(i);
            for (&j, g) in js.iter().zip(self.lists.per_slot(self.gradient, i)) {
                let j = j as usize;
                if !self.phase[j].flows() {
                    let offset = super::hydrostatic_offset(b.gravity, &(xi - b.x[j]), rest);
                    sum += to_vec(g) * (b.solid_volume[j] * (beta + offset).max(0.0));
                }
            }
        }
        -sum * rest
    }

    /// Runs the relaxed Jacobi iteration on `u` until the mean complementarity
    /// residual (compression left, and expansion where a pressure acts) is
    /// within the tolerance; reports the iterations and the last residuals.
    /// On a rank of a split simulation (`split`) the sums are over every
    /// rank, and the ghosts take their owners' unknowns after every sweep.
    pub fn iterate(
        &self,
        u: &mut Unknowns,
        stop: &Stopping,
        hydrostatic: bool,
        mut split: Option<&mut Decomposition>,
    ) -> SolveReport {
        // A ghost's starting β comes from its source, which reads velocities
        // deeper than the halo holds right: its owner's, as after every sweep.
        if let Some(d) = split.as_deref_mut() {
            d.refresh_values(&mut u.stiffness);
        }
        self.mark_read_here(u);
        self.refresh_mass_stiffness(u);
        let mut iterations = 0;
        let count = stop.fluid_count.max(1) as Real;
        loop {
            let mut residuals = self.jacobi_sweep(u, stop.cap_scale, hydrostatic);
            if let Some(d) = split.as_deref_mut() {
                residuals.compression = d.sum_exact(residuals.compression);
                residuals.over_pressure = d.sum_exact(residuals.over_pressure);
                residuals.largest = d.reduce(crate::real_to_f64(residuals.largest), Reduce::Max) as Real;
                d.refresh_values(&mut u.stiffness);
                self.refresh_mass_stiffness(u);
            }
            iterations += 1;
            // The error is the complementarity residual: compression left,
            // and expansion where a pressure acts (a pressure the flow does
            // not need does work on it).
            let mean = unfixed(residuals.compression.saturating_add(residuals.over_pressure)) / count;
            let converged = mean <= stop.tolerance && iterations >= stop.min_iterations;
            if converged || iterations >= stop.max_iterations {
                return SolveReport {
                    iterations,
                    error: unfixed(residuals.compression) / count,
                    over_pressure: unfixed(residuals.over_pressure) / count,
                    largest_residual: residuals.largest,
                };
            }
        }
    }

    /// Split over ranks, a sweep works on own particles and their ghost
    /// neighbours only: deeper ghosts' accelerations are read by nobody here,
    /// and every ghost's β comes from its owner after the sweep.
    fn mark_read_here(&self, u: &mut Unknowns) {
        u.read_here.clear();
        let Some(owned) = self.owned else { return };
        u.read_here.resize(owned.len(), false);
        u.read_here.par_iter_mut().enumerate().for_each(|(i, read)| {
            *read = owned[i] || self.lists.of(i).0.iter().any(|&j| owned[j as usize]);
        });
    }

    /// m_i β_i in single precision, from `u.stiffness`.
    fn refresh_mass_stiffness(&self, u: &mut Unknowns) {
        let n = self.phase.len();
        u.accel.resize(n, [0.0; 3]);
        u.mass_accel.resize(n, [0.0; 3]);
        u.mass_stiffness.resize(n, 0.0);
        u.mass_stiffness
            .par_iter_mut()
            .zip(u.stiffness.par_iter().zip(self.mass.par_iter()))
            .for_each(|(mb, (b, m))| *mb = (m * b) as f32);
    }

    /// One projected Jacobi iteration: the accelerations of the current β,
    /// then the update; returns the residuals of the β it started from.
    fn jacobi_sweep(&self, u: &mut Unknowns, cap_scale: Real, hydrostatic: bool) -> Residuals {
        self.accelerations_single(u, hydrostatic);
        self.update(u, cap_scale)
    }

    /// Σ_j ∇W_ij (m_j x_j) in single precision over particle i's pairs.
    #[inline]
    fn pair_sum(&self, i: usize, mass_x: &[f32]) -> Vec3 {
        let (js, _) = self.lists.of(i);
        let mut sum = [0.0f32; 3];
        for (&j, g) in js.iter().zip(self.lists.per_slot(self.gradient, i)) {
            let mb = mass_x[j as usize];
            sum[0] += g[0] * mb;
            sum[1] += g[1] * mb;
            sum[2] += g[2] * mb;
        }
        to_vec(&sum)
    }

    /// M_i: the change of Dρ_i/Dt per unit time the accelerations `accel`
    /// cause, a_i·Ã_i − Σ_j m_j a_j·∇W_ij.
    #[inline]
    fn rate_change(&self, i: usize, accel: &[[f32; 3]], mass_accel: &[[f32; 3]]) -> Real {
        let (js, _) = self.lists.of(i);
        let mut reaction = 0.0f32;
        for (&j, g) in js.iter().zip(self.lists.per_slot(self.gradient, i)) {
            let ma = &mass_accel[j as usize];
            reaction += g[0] * ma[0] + g[1] * ma[1] + g[2] * ma[2];
        }
        to_vec(&accel[i]).dot(&self.factor[i].mirrored_gradient()) - reaction as Real
    }

    /// a_i (and m_i a_i) of the current β, in single precision.
    fn accelerations_single(&self, u: &mut Unknowns, hydrostatic: bool) {
        let (mass_stiffness, stiffness, read_here) = (&u.mass_stiffness, &u.stiffness, &u.read_here);
        u.accel.par_iter_mut().zip(u.mass_accel.par_iter_mut()).enumerate().for_each(|(i, (ai, mai))| {
            if !read_here.is_empty() && !read_here[i] {
                return;
            }
            if !self.phase[i].flows() {
                (*ai, *mai) = ([0.0; 3], [0.0; 3]);
                return;
            }
            let a = -self.factor[i].gradient_sum * stiffness[i] - self.pair_sum(i, mass_stiffness)
                + self.boundary_acceleration(i, stiffness[i], hydrostatic);
            *ai = to_f32(&a);
            *mai = to_f32(&(a * self.mass[i]));
        });
    }

    /// One Jacobi update of every (own) β from the accelerations of the last
    /// one; returns the residuals of the β it started from. Split over ranks,
    /// a ghost's β comes from its owner after the sweep.
    fn update(&self, u: &mut Unknowns, cap_scale: Real) -> Residuals {
        let (accel, mass_accel, source, weight) = (&u.accel, &u.mass_accel, &u.source, &u.error_weight);
        let omega = self.relaxation;
        let owned = self.owned;
        u.stiffness
            .par_chunks_mut(SUM_BLOCK)
            .zip(u.mass_stiffness.par_chunks_mut(SUM_BLOCK))
            .enumerate()
            .map(|(block, (betas, mass_betas))| {
                let mut sums = Residuals::default();
                for (k, (beta, mass_beta)) in betas.iter_mut().zip(mass_betas.iter_mut()).enumerate() {
                    let i = block * SUM_BLOCK + k;
                    let f = &self.factor[i];
                    if !self.phase[i].flows() || f.inverse_diagonal == 0.0 {
                        continue;
                    }
                    if owned.is_some_and(|o| !o[i]) {
                        continue;
                    }
                    let change = self.rate_change(i, accel, mass_accel) - source[i];
                    let compression = change.max(0.0) * weight[i];
                    let over = if *beta > 0.0 { (-change).max(0.0) * weight[i] } else { 0.0 };
                    sums.compression = sums.compression.saturating_add(fixed(compression));
                    sums.over_pressure = sums.over_pressure.saturating_add(fixed(over));
                    sums.largest = sums.largest.max(compression.max(over));
                    *beta = (*beta + omega * change * f.inverse_diagonal).clamp(0.0, f.max_stiffness * cap_scale);
                    *mass_beta = (*beta * self.mass[i]) as f32;
                }
                sums
            })
            .collect_into_vec(&mut u.partial_sums);
        u.partial_sums.iter().fold(Residuals::default(), |a, b| a.join(*b))
    }
}
