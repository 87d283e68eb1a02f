//! Boundary particles for solid walls (Akinci et al. 2012, "Versatile rigid–fluid
//! coupling for incompressible SPH").
//!
//! One name per thing: a *wall* is the scene's static geometry (`[[walls]]`,
//! a container); its *boundary particles* are the one layer of particles that
//! sample it (phase code 1, "boundary", in the clouds and PLY files). Thin
//! solids (cloth, shells) are not walls; their fluid coupling is the
//! `thin_boundary_lenaerts2009` method.
//!
//! Walls are sampled into one layer of particles, each with its own volume
//! V_b ([`WallVolumes`], the pressure solver's choice):
//! - by kernel sum, V_b = c / Σ_k W(x_b − x_k, h) over the boundary
//!   neighbours k (self included), W the scene's density kernel, so that
//!   unevenly sampled walls contribute evenly. Akinci takes c = 1; soak takes
//!   c = Σ_plane W / Σ_lattice W of the sampling spacing
//!   ([`LatticeCalibration::planar_share`]), so that a flat layer at spacing dx
//!   has exactly the volume of a fluid particle of the same lattice and a wall
//!   looks to the fluid like more fluid of the same density (no gap, no
//!   clumping). At a container's edges and corners it differs from the
//!   lattice volume; a Shepard-normalised density (WCSPH, Eq 3.5) evens that out;
//! - by lattice, V_b = 1/Σ_lattice W: a container's shell is the next layer of
//!   the fluid's sampling lattice (dx/2 outside each face, edges and corners
//!   included), so a sampled fluid beside it sums to exactly ρ0 with raw
//!   summation (DFSPH), edges and corners included. Measured on a resting
//!   column with DFSPH: the kernel-sum volumes at the container's vertical
//!   edges set it flowing (0.86 J of kinetic energy after 3 s at Δt 2 ms),
//!   the lattice volumes let it settle (3.5e-4 J).
//!
//! A fluid particle sees the wall as mass Ψ_b = ρ0,i V_b in its density (Eq 3.5)
//! and in its pressure force as the solver says: WCSPH with Akinci's single
//! term −Ψ_b (P_i/ρ_i²) ∇W_ib, DFSPH with the mirrored pressure
//! ([`crate::solvers::dfsph_bender2017`]).

use crate::geometry::lattice::LatticeCalibration;
use crate::kernels::{averaged_w, Kernel, KernelFn};
use crate::neighbours::{GridSearch, NeighbourLists, NeighbourSearch, PointSet};
use crate::{Real, Vec3};
use rayon::prelude::*;

/// How boundary particles of a container get their volumes (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WallVolumes {
    KernelSum,
    Lattice,
}

/// Boundary particles: position, velocity, volume V_b (m³), kernel support h and
/// the Coulomb friction coefficient granular matter feels against the wall.
#[derive(Clone, Debug, Default)]
pub struct BoundaryParticles {
    pub x: Vec<Vec3>,
    pub v: Vec<Vec3>,
    pub volume_m3: Vec<Real>,
    pub h: Vec<Real>,
    pub friction: Vec<Real>,
}

impl BoundaryParticles {
    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Adds static boundary particles sampled at spacing `dx` with support `h`,
    /// each with the friction coefficient `friction` gives its position.
    pub fn extend_static(&mut self, points: &[Vec3], h: Real, friction: impl Fn(&Vec3) -> Real) {
        self.x.extend_from_slice(points);
        self.v.extend(points.iter().map(|_| Vec3::zeros()));
        self.volume_m3.extend(points.iter().map(|_| 0.0));
        self.h.extend(points.iter().map(|_| h));
        self.friction.extend(points.iter().map(friction));
    }

    /// Computes every V_b (call after all walls are added) for the kernel and
    /// spacing of `lattice`, by `rule`.
    pub fn compute_volumes(&mut self, lattice: &LatticeCalibration, rule: WallVolumes) {
        if rule == WallVolumes::Lattice {
            self.volume_m3.iter_mut().for_each(|v| *v = lattice.particle_volume_m3);
            return;
        }
        if self.is_empty() {
            return;
        }
        let set = PointSet { x: &self.x, h: &self.h };
        let mut lists = NeighbourLists::default();
        GridSearch::default().search(set, set, true, 0.0, &mut lists);
        struct KernelSums<'a>(&'a BoundaryParticles, &'a NeighbourLists);
        impl KernelFn for KernelSums<'_> {
            type Output = Vec<Real>;
            fn call<K: Kernel>(self) -> Vec<Real> {
                let (walls, lists) = (self.0, self.1);
                (0..walls.len())
                    .into_par_iter()
                    .map(|b| {
                        let kernel = K::new(walls.h[b]);
                        let others = lists.of(b).iter().map(|&k| k as usize);
                        kernel.w(0.0)
                            + others
                                .map(|k| averaged_w(&kernel, walls.h[k], (walls.x[b] - walls.x[k]).norm()))
                                .sum::<Real>()
                    })
                    .collect()
            }
        }
        let sums = lattice.kernel.dispatch(KernelSums(self, &lists));
        for (volume, sum) in self.volume_m3.iter_mut().zip(sums) {
            *volume = lattice.planar_share / sum;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::lattice::box_shell;
    use crate::kernels::SolverKernel;

    #[test]
    fn flat_wall_particle_has_fluid_lattice_volume() {
        let dx = 0.025;
        for &kernel in SolverKernel::ALL {
            let h = kernel.default_smoothing_ratio() * dx;
            let mut b = BoundaryParticles::default();
            b.extend_static(&box_shell(Vec3::zeros(), Vec3::repeat(0.5), dx, false), h, |_| 0.0);
            let lattice = LatticeCalibration::new(kernel, dx, h);
            b.compute_volumes(&lattice, WallVolumes::KernelSum);
            // A particle in the middle of the bottom face.
            let centre = Vec3::new(0.25, -0.0125, 0.25);
            let i =
                (0..b.len()).min_by(|&p, &q| (b.x[p] - centre).norm().total_cmp(&(b.x[q] - centre).norm())).unwrap();
            let fluid_volume = lattice.particle_volume_m3;
            assert!((b.volume_m3[i] / fluid_volume - 1.0).abs() < 1e-9, "{}", kernel.name());
            // Edges and corners see other faces but miss half their own: similar volumes.
            for v in &b.volume_m3 {
                assert!(
                    (0.5..1.5).contains(&(v / fluid_volume)),
                    "{}: volume ratio {}",
                    kernel.name(),
                    v / fluid_volume
                );
            }
            b.compute_volumes(&lattice, WallVolumes::Lattice);
            assert!(b.volume_m3.iter().all(|&v| v == fluid_volume));
        }
    }
}
