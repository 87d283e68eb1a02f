//! Surface tension of Becker & Teschner (2007), Eq 3.14: a cohesion force
//! a_i = −(κ/m_i) Σ_j m_j (x_i − x_j) W(x_ij). It replaces the negative pressures
//! that the clamp P+ = max(0, P) removes (thesis 3.2).
//! For particles of unequal mass soak uses the symmetric pair mass
//! 2 m_i m_j/(m_i + m_j) in place of m_i m_j/m_i (identical for equal masses), so
//! the pair forces are equal and opposite and momentum is conserved.
//! Kernel: Poly6 (Eq 2.4), averaged for mixed sizes (Eq 3.20). κ in m³/s².

use super::{per_material, BuildContext, Method};
use crate::kernels::{averaged_w, Kernel, Poly6};
use crate::materials::Material;
use crate::neighbours::for_each_neighbour;
use crate::pipeline::{Behaviour, Stage, StepContext};
use crate::sources::weights::{pair_weight, BehaviourWeights};
use crate::params::ranges::{NonNegative, Ranged};
use crate::{Real, Vec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Scene parameters (`[materials.NAME.surface_tension_becker2007]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, crate::params::live::Described)]
#[serde(deny_unknown_fields)]
pub struct SurfaceTensionParams {
    /// Cohesion coefficient κ (m³/s²), ≥ 0.
    pub kappa: Ranged<NonNegative>,
}

pub struct SurfaceTensionBecker2007 {
    kappa: Vec<Option<Real>>,
}

impl SurfaceTensionBecker2007 {
    pub fn for_materials(materials: &[Material]) -> Option<Self> {
        per_material(materials, |_, p: &SurfaceTensionParams| p.kappa.get()).map(|kappa| Self { kappa })
    }
}

impl Method for SurfaceTensionBecker2007 {
    const NAME: &'static str = "surface_tension_becker2007";
    const SUMMARY: &'static str = "Cohesion between particles of a material, in place of the clamped negative pressures (Becker & Teschner 2007; Eq 3.14).";
    type Params = SurfaceTensionParams;

    fn build(ctx: &mut BuildContext) -> Option<Box<dyn Behaviour>> {
        Self::for_materials(ctx.materials).map(|b| Box::new(b) as Box<dyn Behaviour>)
    }
}

impl Behaviour for SurfaceTensionBecker2007 {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    /// No state: κ is read again.
    fn update_parameters(&mut self, materials: &[Material]) {
        self.kappa = Self::for_materials(materials).map_or_else(Vec::new, |b| b.kappa);
    }

    /// Pair forces from neighbours (or control points) onto the particle itself alone.
    fn decomposes(&self) -> bool {
        true
    }

    fn stages(&self) -> &'static [Stage] {
        &[Stage::PairForces]
    }

    fn run(&mut self, _stage: Stage, ctx: &mut StepContext) {
        let p = &mut *ctx.particles;
        let (x, h, mass, material) = (&p.x, &p.h, &p.mass, &p.material);
        let kappa = &self.kappa;
        let lists = ctx.neighbours;
        let weights = p.optional.block::<BehaviourWeights>().and_then(|w| w.of(Self::NAME));
        p.a.par_iter_mut().enumerate().for_each(|(i, ai)| {
            let Some(ki) = kappa[material[i] as usize] else { return };
            let kernel = Poly6::new(h[i]);
            let mut acc = Vec3::zeros();
            for_each_neighbour(lists, i, &x[i], x, |j, xij, r| {
                let Some(kj) = kappa[material[j] as usize] else { return };
                let pair_mass = 2.0 * mass[i] * mass[j] / (mass[i] + mass[j]);
                acc -= xij * (0.5 * (ki + kj) * pair_mass * averaged_w(&kernel, h[j], r) * pair_weight(weights, i, j));
            });
            *ai += acc / mass[i];
        });
    }
}
