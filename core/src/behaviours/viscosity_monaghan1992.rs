//! Artificial viscosity of Monaghan (1992), as the thesis gives it (Eq 3.11–3.13):
//! a_i −= Σ_j m_j Π_ij ∇W_ij for approaching pairs (v_ij·x_ij < 0), with
//! Π_ij = −ν (v_ij·x_ij)/(|x_ij|² + ε h²), ν = 2 α h c_s/(ρ_i + ρ_j), ε = 0.01.
//! Walls (boundary particles, Akinci et al. 2012) act the same way with their own
//! coefficient `wall_alpha` and mass Ψ_b = ρ0 V_b; 0 gives free-slip walls.
//! Π_ij is symmetric and ∇W antisymmetric, so fluid pairs conserve momentum exactly.
//! Pair coefficients: the means of the two materials' α and c_s. Across an
//! interface of two flowing materials (fluid, sand) where only one has this
//! table, the pair takes that one's α, and both particles take the force.
//! Without it, water striking sand (or a second fluid) had no dissipation at
//! the interface and WCSPH's impact gained energy: two equal water columns,
//! one with the table and one without, went from 4.53 J to 6.38 J at their
//! collision and threw water 2.3 m up, against 4.53 J to 3.72 J and 0.83 m
//! with the same table on both (soak's `moist_column` threw sand to 3 m).
//! Solids and shells without the table still take no viscosity.
//! Kernel: Spiky gradient (Eq 3.16), averaged for mixed sizes (Eq 3.20).
//!
//! The term is explicit, so it bounds the step: its kinematic viscosity is
//! ν = α (h/2) c_s / 10 in 3D (Monaghan 2005, h/2 the smoothing length of
//! soak's support h), and explicit diffusion is stable for
//! Δt ≤ (1/8)(h/2)²/ν = 1.25 (h/2)/(α c_s) ([`VISCOUS_DT_FACTOR`]). WCSPH's acoustic step
//! is always below it; an implicit solver's flow step need not be:
//! two blobs colliding at 0.5 m/s with α = 1 on DFSPH (16 ms steps against a
//! bound of 0.8 ms) gained ten times their kinetic energy (measured
//! 2026-12-20, `soak validate keyframe_weights`).

use super::{per_material, BuildContext, Method};
use crate::kernels::{averaged_gradient, Kernel, Spiky};
use crate::materials::Material;
use crate::neighbours::{for_each_neighbour, PointSet};
use crate::pipeline::{Behaviour, Stage, StepContext};
use crate::sources::weights::{pair_weight, BehaviourWeights};
use crate::params::ranges::{NonNegative, Ranged};
use crate::{Real, Vec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Scene parameters (`[materials.NAME.viscosity_monaghan1992]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, crate::params::live::Described)]
#[serde(deny_unknown_fields)]
pub struct ViscosityParams {
    /// Viscosity constant α (dimensionless, called µ in Eq 3.13), ≥ 0. Default 0.02.
    #[serde(default = "default_alpha")]
    pub alpha: Ranged<NonNegative>,
    /// α against walls, ≥ 0. Default 0 (free slip: walls neither stick nor leak).
    #[serde(default = "default_wall_alpha")]
    pub wall_alpha: Ranged<NonNegative>,
}

fn default_alpha() -> Ranged<NonNegative> {
    Ranged::new(0.02)
}

fn default_wall_alpha() -> Ranged<NonNegative> {
    Ranged::new(0.0)
}

impl Default for ViscosityParams {
    fn default() -> Self {
        Self { alpha: default_alpha(), wall_alpha: default_wall_alpha() }
    }
}

const EPSILON: Real = 0.01;
/// Δt ≤ this × (h/2)/(α c_s): explicit diffusion's 1/8 with ν = α (h/2) c_s / 10.
const VISCOUS_DT_FACTOR: Real = 1.25;

#[derive(Clone, Copy, Debug)]
struct Coefficients {
    alpha: Real,
    wall_alpha: Real,
    speed_of_sound: Real,
    rest_density: Real,
}

pub struct ViscosityMonaghan1992 {
    table: Vec<Option<Coefficients>>,
    /// c_s of every material, for a flowing neighbour without the table.
    speed_of_sound: Vec<Real>,
}

impl ViscosityMonaghan1992 {
    pub fn for_materials(materials: &[Material]) -> Option<Self> {
        per_material(materials, |m, p: &ViscosityParams| Coefficients {
            alpha: p.alpha.get(),
            wall_alpha: p.wall_alpha.get(),
            speed_of_sound: m.speed_of_sound_m_s,
            rest_density: m.rest_density_kg_m3,
        })
        .map(|table| Self { table, speed_of_sound: materials.iter().map(|m| m.speed_of_sound_m_s).collect() })
    }

    /// α and c_s of a pair (see the module docs); `None` when the pair takes no viscosity.
    fn pair_coefficients(
        &self,
        (mi, ci, flows_i): (u16, Option<Coefficients>, bool),
        (mj, cj, flows_j): (u16, Option<Coefficients>, bool),
    ) -> Option<(Real, Real)> {
        match (ci, cj) {
            (Some(ci), Some(cj)) => Some((0.5 * (ci.alpha + cj.alpha), 0.5 * (ci.speed_of_sound + cj.speed_of_sound))),
            (Some(c), None) | (None, Some(c)) if flows_i && flows_j => {
                Some((c.alpha, 0.5 * (self.speed_of_sound[mi as usize] + self.speed_of_sound[mj as usize])))
            }
            _ => None,
        }
    }
}

impl Method for ViscosityMonaghan1992 {
    const NAME: &'static str = "viscosity_monaghan1992";
    const SUMMARY: &'static str = "Artificial viscosity between approaching particles and at walls (Monaghan 1992; Eq 3.11–3.13).";
    type Params = ViscosityParams;

    fn build(ctx: &mut BuildContext) -> Option<Box<dyn Behaviour>> {
        Self::for_materials(ctx.materials).map(|b| Box::new(b) as Box<dyn Behaviour>)
    }
}

impl Behaviour for ViscosityMonaghan1992 {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    /// No state: the coefficients are read again.
    fn update_parameters(&mut self, materials: &[Material]) {
        if let Some(rebuilt) = Self::for_materials(materials) {
            *self = rebuilt;
        }
    }

    /// Pair forces from neighbours (or control points) onto the particle itself alone.
    fn decomposes(&self) -> bool {
        true
    }

    fn stages(&self) -> &'static [Stage] {
        &[Stage::PairForces]
    }

    /// The explicit-diffusion bound (module docs), for α scaled by the largest
    /// behaviour weight: a viscosity weighted 0 does not act and bounds nothing.
    fn max_dt_s(&self, ctx: &StepContext) -> Option<Real> {
        let p = &*ctx.particles;
        let weights = p.optional.block::<BehaviourWeights>().and_then(|w| w.of(Self::NAME));
        let largest_weight = weights.map_or(1.0, |w| w.par_iter().copied().reduce(|| 0.0, Real::max));
        let table = &self.table;
        let bound = (0..p.len())
            .into_par_iter()
            .filter_map(|i| {
                let c = table[p.material[i] as usize]?;
                let alpha = c.alpha.max(c.wall_alpha) * largest_weight;
                (alpha > 0.0).then(|| VISCOUS_DT_FACTOR * 0.5 * p.h[i] / (alpha * c.speed_of_sound))
            })
            .reduce(|| Real::INFINITY, Real::min);
        bound.is_finite().then_some(bound)
    }

    fn run(&mut self, _stage: Stage, ctx: &mut StepContext) {
        let p = &mut *ctx.particles;
        let (x, v, h, mass, rho, material, phase) = (&p.x, &p.v, &p.h, &p.mass, &p.density, &p.material, &p.phase);
        let walls = PointSet { x: &ctx.boundary.x, h: &ctx.boundary.h };
        let (wall_v, wall_volume) = (&ctx.boundary.v, &ctx.boundary.volume_m3);
        let table = &self.table;
        let (lists, wall_lists) = (ctx.neighbours, ctx.boundary_neighbours);
        let weights = p.optional.block::<BehaviourWeights>().and_then(|w| w.of(Self::NAME));
        p.a.par_iter_mut().enumerate().for_each(|(i, ai)| {
            let (mi, flows_i) = (material[i], phase[i].flows());
            let own = table[mi as usize];
            if own.is_none() && !flows_i {
                return;
            }
            let (xi, vi, hi, rhoi) = (x[i], v[i], h[i], rho[i]);
            let kernel = Spiky::new(hi);
            let mut acc = Vec3::zeros();
            for_each_neighbour(lists, i, &xi, x, |j, xij, r| {
                let mj = material[j];
                let theirs = if mj == mi { own } else { table[mj as usize] };
                let Some((alpha, cs)) = self.pair_coefficients((mi, own, flows_i), (mj, theirs, phase[j].flows())) else {
                    return;
                };
                // Only approaching pairs (Eq 3.11); min() instead of a branch that mispredicts half the time.
                let vx = (vi - v[j]).dot(xij).min(0.0);
                let hij = 0.5 * (hi + h[j]);
                let nu = 2.0 * alpha * hij * cs / (rhoi + rho[j]);
                let pi_ij = -nu * vx / (r * r + EPSILON * hij * hij);
                acc -= averaged_gradient(&kernel, h[j], xij, r) * (mass[j] * pi_ij * pair_weight(weights, i, j));
            });
            let Some(ci) = own else {
                *ai += acc;
                return;
            };
            let own_weight = weights.map_or(1.0, |w| w[i]);
            if ci.wall_alpha > 0.0 {
                for_each_neighbour(wall_lists, i, &xi, walls.x, |b, xib, r| {
                    let vx = (vi - wall_v[b]).dot(xib);
                    if vx >= 0.0 {
                        return;
                    }
                    let nu = 2.0 * ci.wall_alpha * hi * ci.speed_of_sound / (rhoi + ci.rest_density);
                    let pi_ib = -nu * vx / (r * r + EPSILON * hi * hi);
                    let psi = ci.rest_density * wall_volume[b];
                    acc -= averaged_gradient(&kernel, walls.h[b], xib, r) * (psi * pi_ib * own_weight);
                });
            }
            *ai += acc;
        });
    }
}
