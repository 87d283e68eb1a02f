//! Weakly compressible SPH after Becker & Teschner (2007) as the thesis uses it.
//!
//! - Density: raw sum ρ*_i = Σ_j m_j W_ij (Eq 3.4), walls adding Ψ_b = ρ0 V_b,
//!   then CNSPH normalisation ρ_i = ρ*_i / Σ_j (m_j/ρ*_j) W_ij (Eq 3.5), walls
//!   adding V_b; Poly6 kernel (Eq 2.4) by default (`solver.kernel`), averaged
//!   for mixed sizes (Eq 3.20).
//! - Pressure: Tait, P = B((ρ/ρ0)^γ − 1), γ = 7, B = ρ0 c_s²/γ (Eq 3.6–3.7),
//!   clamped to P ≥ 0 (thesis 3.2, "Surface Tension").
//! - Force: the symmetric a_i = −Σ_j m_j (P_i/ρ_i² + P_j/ρ_j²) ∇W_ij (Eq 3.10),
//!   Spiky gradient (Eq 3.16) with Poly6 densities, the density kernel's own
//!   gradient with the others. At the thesis' h = 1.55 dx the Spiky gradient
//!   summed over the sampling lattice is 23 % short of the true gradient (see
//!   [`crate::geometry::lattice::lattice_gradient_normalisation`]); measured, a resting
//!   column then sinks at 2.2 m/s² until it disorders. soak divides the pressure
//!   gradient by that lattice constant (computed once per scene, like the mass),
//!   which keeps every pair force antisymmetric.
//! - Walls: boundary particles with mass Ψ_b = ρ0 V_b and Akinci et al.'s (2012)
//!   single term −Ψ_b (P_i/ρ_i²) ∇W_ib. Measured alternatives, both dropped: full
//!   mirroring (P_b = P_i) and Adami et al.'s (2012) pressure extrapolated along
//!   gravity hold the bottom layer of a resting column better at the first step,
//!   but pump energy into it (a 500-particle column reaches 110 J of kinetic
//!   energy in 2 s against 0.15 J with Akinci's term).
//! - Solids (ch. 4): a solid particle is a boundary particle to the fluid with
//!   its own volume V_b, so fluid next to a filled body sees the neighbourhood
//!   it would see next to fluid; the solid particle takes the reaction
//!   +Ψ_b (P_i/ρ_i²) ∇W_ib m_i of every such pair, computed from its own side
//!   with the same kernel value, so momentum is exchanged exactly and buoyancy
//!   follows from the pressure. Scenes without solids take a path compiled
//!   without these checks (`MIXED = false`).
//! - Water and sand (two flowing phases): a neighbour of the other phase counts
//!   in the density as its rest volume m_j/ρ0_j filled with the particle's own
//!   matter, as walls and solids do, and in the Shepard sum of Eq 3.5 with its
//!   own volume m_j/ρ*_j only. With its mass instead, a small drop the sand
//!   emits among mud twice its density measured twice its rest density and
//!   was shot out at 20 m/s (`moist_column` saturated; 3 m/s with this rule).
//!   Sand neighbours of sand count the same way: wet sand particles differ in
//!   mass by the water they hold, and a dry particle among wet ones summing
//!   their masses measures itself compressed by their water. Measured on
//!   `moist_column` at 0.01 m over 2 s: when such a neighbour also entered the
//!   Shepard sum through the walls' share (counted twice), single water and
//!   sand particles were thrown out of the interface at up to 13 m/s, sand to
//!   1 m and water to 4 m (the walls are 0.5 m high); with it counted once
//!   and sand counted by volume, no particle changed speed by more than 3 m/s
//!   in a step, the sand stayed below 0.21 m and the water below 0.84 m (with
//!   the Shepard fix alone, one kick of 10 m/s remained). Fluids of one phase
//!   with different densities (`layered_densities`) sum masses as before.
//! - Wet granular particles (porous sand, thesis 6.6.2) measure their
//!   pressure against their bulk density (Eq 6.10): water they absorb makes
//!   them heavier, not compressed.
//! - Time step: 0.4 h / (c_s (1 + 0.6 α) + |v|max) (Eq 3.15; the |v| term is
//!   soak's guard for flows that approach the speed of sound).

use crate::behaviours::porous_lenaerts2009::PorousFields;
use super::{PressureMethod, PressureSolver, SolverBuild};
use crate::geometry::boundary::WallVolumes;
use crate::behaviours::viscosity_monaghan1992::ViscosityParams;
use crate::kernels::{averaged_gradient, averaged_w, CubicSpline, Kernel, Poly6, SolverKernel, Spiky, WendlandC2};
use crate::geometry::lattice::lattice_gradient_normalisation;
use crate::materials::{Material, TAIT_GAMMA};
use crate::neighbours::{for_each_neighbour, PointSet};
use crate::particles::{bulk_rest_density, Phase};
use crate::pipeline::StepContext;
use crate::timestep::FlowLimits;
use crate::{Real, Vec3};
use rayon::prelude::*;

/// The solver with density kernel `D` and pressure-gradient kernel `G`.
pub struct WcsphBecker2007<D: Kernel = Poly6, G: Kernel = Spiky> {
    raw_density: Vec<Real>,
    /// Σ_b V_b W_ib of each particle: the walls' share of the Shepard sum of Eq 3.5.
    wall_shepard: Vec<Real>,
    /// m_i / ρ*_i, the volumes of Eq 3.5 (one division per particle, not per pair).
    raw_volume: Vec<Real>,
    /// m_i / ρ0_i (bulk ρ0 for wet sand), for neighbours counted by rest volume.
    rest_volume: Vec<Real>,
    /// P_i / ρ_i² of Eq 3.10.
    pressure_over_rho2: Vec<Real>,
    /// 1 / (lattice gradient normalisation of the gradient kernel).
    gradient_scale: Real,
    kernels: std::marker::PhantomData<fn() -> (D, G)>,
}

impl<D: Kernel, G: Kernel> WcsphBecker2007<D, G> {
    pub fn new(lattice: &crate::geometry::lattice::LatticeCalibration) -> Self {
        let (dx, h) = (lattice.spacing_m, lattice.support_m);
        Self {
            raw_density: Vec::new(),
            wall_shepard: Vec::new(),
            raw_volume: Vec::new(),
            rest_volume: Vec::new(),
            pressure_over_rho2: Vec::new(),
            gradient_scale: 1.0 / lattice_gradient_normalisation::<G>(dx, h, lattice.particle_volume_m3),
            kernels: std::marker::PhantomData,
        }
    }
}

impl PressureMethod for WcsphBecker2007 {
    const NAME: &'static str = "wcsph_becker2007";
    const SUMMARY: &'static str = "Weakly compressible SPH: CNSPH density and Tait's equation of state, explicit pressure forces (thesis ch. 3; Eq 3.4–3.7).";
    const LABEL: &'static str = "WCSPH";
    type Params = crate::behaviours::NoTable;
    /// Lists last several of its short acoustic steps.
    const DEFAULT_SKIN_RATIO: Real = 0.25;
    const COMPRESSIBLE: bool = true;
    const DEFAULT_KERNEL: SolverKernel = SolverKernel::Poly6;
    /// Its Shepard-normalised density evens out the kernel-sum volumes at a
    /// container's edges (with lattice volumes a resting column flowed
    /// faster: pressure L2 0.42 against 0.32, measured).
    const WALL_VOLUMES: WallVolumes = WallVolumes::KernelSum;

    fn build(ctx: &SolverBuild) -> Box<dyn PressureSolver> {
        let lattice = &ctx.lattice;
        match lattice.kernel {
            SolverKernel::Poly6 => Box::new(WcsphBecker2007::<Poly6, Spiky>::new(lattice)),
            SolverKernel::CubicSpline => Box::new(WcsphBecker2007::<CubicSpline, CubicSpline>::new(lattice)),
            SolverKernel::WendlandC2 => Box::new(WcsphBecker2007::<WendlandC2, WendlandC2>::new(lattice)),
        }
    }
}

impl<D: Kernel, G: Kernel> WcsphBecker2007<D, G> {
    /// Eq 3.4–3.6; with `MIXED`, solid neighbours count as boundary particles
    /// and solid particles keep their rest density and no pressure.
    fn density_of<const MIXED: bool>(&mut self, ctx: &mut StepContext) {
        let p = &mut *ctx.particles;
        let n = p.len();
        let (x, h, mass, material, phase) = (&p.x, &p.h, &p.mass, &p.material, &p.phase);
        let solid_volume: &[Real] = p.optional.solid.as_ref().map(|s| &s.volume_m3[..]).unwrap_or(&[]);
        let is_solid = |j: usize| MIXED && !phase[j].flows();
        let walls = PointSet { x: &ctx.boundary.x, h: &ctx.boundary.h };
        let wall_volume = &ctx.boundary.volume_m3;
        let (lists, wall_lists, materials) = (ctx.neighbours, ctx.boundary_neighbours, ctx.materials);
        let porous_solid_mass = p.optional.block::<PorousFields>().map(|q| &q.solid_mass_kg[..]);
        let rest_of =
            |i: usize| bulk_rest_density(materials[material[i] as usize].rest_density_kg_m3, phase[i], mass[i], porous_solid_mass, i);

        self.rest_volume.resize(n, 0.0);
        self.rest_volume.par_iter_mut().enumerate().for_each(|(i, v)| *v = mass[i] / rest_of(i));
        let rest_volume = &self.rest_volume;

        // Eq 3.4, walls and solids included; their Shepard share is kept for Eq 3.5.
        self.raw_density.resize(n, 0.0);
        self.wall_shepard.resize(n, 0.0);
        self.raw_density.par_iter_mut().zip(self.wall_shepard.par_iter_mut()).enumerate().for_each(
            |(i, (raw, wall_share))| {
                let rest = rest_of(i);
                if is_solid(i) {
                    (*raw, *wall_share) = (rest, 0.0);
                    return;
                }
                let (xi, hi) = (x[i], h[i]);
                let kernel = D::new(hi);
                let mut sum = mass[i] * kernel.w(0.0);
                // Walls and solids (in the Shepard sum through `share`), and flowing
                // neighbours counted by rest volume (in it through their own volumes).
                let (mut share, mut by_volume) = (0.0, 0.0);
                for_each_neighbour(lists, i, &xi, x, |j, _, r| {
                    let w = averaged_w(&kernel, h[j], r);
                    if is_solid(j) {
                        share += solid_volume[j] * w;
                    } else if phase[j] != phase[i] || phase[i] == Phase::Granular {
                        by_volume += rest_volume[j] * w;
                    } else {
                        sum += mass[j] * w;
                    }
                });
                for_each_neighbour(wall_lists, i, &xi, walls.x, |b, _, r| {
                    share += wall_volume[b] * averaged_w(&kernel, walls.h[b], r);
                });
                *raw = sum + rest * (share + by_volume);
                *wall_share = share;
            },
        );

        self.raw_volume.resize(n, 0.0);
        self.raw_volume
            .par_iter_mut()
            .zip(self.raw_density.par_iter())
            .zip(mass.par_iter())
            .for_each(|((v, raw), m)| *v = m / raw);

        // Eq 3.5, then Eq 3.6 with the positive clamp.
        let (raw, raw_volume, wall_share) = (&self.raw_density, &self.raw_volume, &self.wall_shepard);
        self.pressure_over_rho2.resize(n, 0.0);
        p.density
            .par_iter_mut()
            .zip(p.pressure.par_iter_mut())
            .zip(self.pressure_over_rho2.par_iter_mut())
            .enumerate()
            .for_each(|(i, ((rho, pressure), p_rho2))| {
                if is_solid(i) {
                    (*rho, *pressure, *p_rho2) = (raw[i], 0.0, 0.0);
                    return;
                }
                let (xi, hi) = (x[i], h[i]);
                let kernel = D::new(hi);
                let mut shepard = raw_volume[i] * kernel.w(0.0) + wall_share[i];
                for_each_neighbour(lists, i, &xi, x, |j, _, r| {
                    if !is_solid(j) {
                        shepard += raw_volume[j] * averaged_w(&kernel, h[j], r);
                    }
                });
                *rho = raw[i] / shepard;
                let m = &materials[material[i] as usize];
                let ratio = *rho / rest_of(i);
                *pressure = (m.tait_stiffness_pa() * (ratio.powi(TAIT_GAMMA) - 1.0)).max(0.0);
                *p_rho2 = *pressure / (*rho * *rho);
            });
    }

    /// Eq 3.10 and the walls; with `MIXED`, the solid–fluid pairs both ways.
    fn pressure_accelerations_of<const MIXED: bool>(&mut self, ctx: &mut StepContext) {
        let p = &mut *ctx.particles;
        let (x, h, mass, phase) = (&p.x, &p.h, &p.mass, &p.phase);
        let solid_volume: &[Real] = p.optional.solid.as_ref().map(|s| &s.volume_m3[..]).unwrap_or(&[]);
        let is_solid = |j: usize| MIXED && !phase[j].flows();
        let p_rho2 = &self.pressure_over_rho2;
        let walls = PointSet { x: &ctx.boundary.x, h: &ctx.boundary.h };
        let wall_volume = &ctx.boundary.volume_m3;
        let (lists, wall_lists, materials, material) =
            (ctx.neighbours, ctx.boundary_neighbours, ctx.materials, &p.material);
        let porous_solid_mass = p.optional.block::<PorousFields>().map(|q| &q.solid_mass_kg[..]);
        let rest =
            |j: usize| bulk_rest_density(materials[material[j] as usize].rest_density_kg_m3, phase[j], mass[j], porous_solid_mass, j);
        let scale = self.gradient_scale;
        p.a.par_iter_mut().enumerate().for_each(|(i, ai)| {
            let (xi, hi) = (x[i], h[i]);
            let kernel = G::new(hi);
            let mut acc = Vec3::zeros();
            if is_solid(i) {
                // The reaction of every fluid neighbour's boundary force on this particle.
                let vi = solid_volume[i];
                for_each_neighbour(lists, i, &xi, x, |j, xij, r| {
                    if !is_solid(j) && p_rho2[j] > 0.0 {
                        acc -= averaged_gradient(&kernel, h[j], xij, r) * (mass[j] * rest(j) * vi * p_rho2[j]);
                    }
                });
                *ai += acc * (scale / mass[i]);
                return;
            }
            let pi_rho2 = p_rho2[i];
            let psi_scale = rest(i) * pi_rho2;
            for_each_neighbour(lists, i, &xi, x, |j, xij, r| {
                let grad = averaged_gradient(&kernel, h[j], xij, r);
                if is_solid(j) {
                    acc -= grad * (solid_volume[j] * psi_scale);
                } else {
                    acc -= grad * (mass[j] * (pi_rho2 + p_rho2[j]));
                }
            });
            if pi_rho2 > 0.0 {
                for_each_neighbour(wall_lists, i, &xi, walls.x, |b, xib, r| {
                    acc -= averaged_gradient(&kernel, walls.h[b], xib, r) * (wall_volume[b] * psi_scale);
                });
            }
            *ai += acc * scale;
        });
    }
}

impl<D: Kernel, G: Kernel> PressureSolver for WcsphBecker2007<D, G> {
    fn name(&self) -> &'static str {
        <WcsphBecker2007 as PressureMethod>::NAME
    }

    fn density(&mut self, ctx: &mut StepContext) {
        if ctx.particles.has_solids() {
            self.density_of::<true>(ctx)
        } else {
            self.density_of::<false>(ctx)
        }
    }

    fn pressure_accelerations(&mut self, ctx: &mut StepContext) {
        if ctx.particles.has_solids() {
            self.pressure_accelerations_of::<true>(ctx)
        } else {
            self.pressure_accelerations_of::<false>(ctx)
        }
    }

    fn max_dt_s(&self, materials: &[Material], limits: &FlowLimits) -> Real {
        let cs = materials.iter().map(|m| m.speed_of_sound_m_s).fold(0.0, Real::max);
        // The largest viscosity α of any material (Eq 3.15), read each step so that a
        // changed parameter takes effect at once.
        let alpha =
            materials.iter().filter_map(|m| m.params::<ViscosityParams>().map(|v| v.alpha.get())).fold(0.0, Real::max);
        0.4 * limits.min_h_m / (cs * (1.0 + 0.6 * alpha) + limits.max_speed_m_s)
    }
}
