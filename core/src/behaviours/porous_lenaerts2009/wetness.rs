//! The wetness field of Eq 6.14 sampled at porous surfaces (thesis 6.7), for
//! `/soak/wetness`: one sample half a spacing outside each porous particle at
//! the surface of its body, where a viewer sees the material.
//!
//! A porous particle is at the surface when the SPH gradient of its body's
//! colour field, |Σ_j V_j ∇W_ij| over porous neighbours, is above
//! [`SURFACE_GRADIENT`]/h (inside a lattice it is 0, at a flat face about
//! 1.2/h); the outward normal is minus that gradient. At the sample x the
//! field w(x) = Σ_j V_j w_j W(x − x_j) (Eq 6.14, w = S φ) is divided by
//! Σ_j V_j W(x − x_j): half outside the body the plain sum would count the
//! missing half as dry. S and the absorbed mass are interpolated alike.

use super::PorousFields;
use super::saturation_and_wetness;
use crate::kernels::{Kernel, Poly6};
use crate::materials::Material;
use crate::neighbours::{GridSearch, NeighbourLists, NeighbourSearch, PointSet};
use crate::particles::Particles;
use crate::{Real, Vec3};

/// Colour-field gradient (× h) above which a porous particle is at a surface.
pub const SURFACE_GRADIENT: Real = 0.4;

/// One sample of the wetness field.
#[derive(Clone, Copy, Debug)]
pub struct WetnessSample {
    pub x: Vec3,
    pub saturation: Real,
    /// S φ (Eq 6.13–6.14).
    pub wetness: Real,
    /// Absorbed mass per particle around the sample (kg).
    pub absorbed_mass_kg: Real,
    /// The surface particle the sample belongs to (its material gives the colour).
    pub particle: usize,
}

/// Samples of the wetness field at the surfaces of every porous body.
pub fn surface_wetness(p: &Particles, materials: &[Material]) -> Vec<WetnessSample> {
    let Some(porous) = p.optional.block::<PorousFields>() else { return Vec::new() };
    let porous_material: Vec<bool> = materials.iter().map(|m| m.params::<super::PorousParams>().is_some()).collect();
    let members: Vec<usize> =
        (0..p.len()).filter(|&i| porous.porosity[i] > 0.0 && porous_material[p.material[i] as usize]).collect();
    if members.is_empty() {
        return Vec::new();
    }
    let x: Vec<Vec3> = members.iter().map(|&i| p.x[i]).collect();
    let h: Vec<Real> = members.iter().map(|&i| p.h[i]).collect();
    let set = PointSet { x: &x, h: &h };
    let mut lists = NeighbourLists::default();
    GridSearch::default().search(set, set, true, 0.0, &mut lists);
    let values: Vec<(Real, Real, Real)> = members
        .iter()
        .map(|&i| {
            let (s, w) = saturation_and_wetness(p, materials, i);
            (s, w, porous.absorbed_mass_kg[i])
        })
        .collect();
    let mut samples = Vec::new();
    for (k, &i) in members.iter().enumerate() {
        let kernel = Poly6::new(h[k]);
        let neighbours = lists.of(k);
        let gradient: Vec3 = neighbours
            .iter()
            .map(|&c| {
                let j = members[c as usize];
                let d = p.x[i] - p.x[j];
                kernel.gradient(&d, d.norm()) * porous.volume_m3[j]
            })
            .sum();
        if gradient.norm() * h[k] < SURFACE_GRADIENT {
            continue;
        }
        let outward = -gradient.normalize();
        let at = p.x[i] + outward * (h[k] / 3.1);
        let (mut weight, mut sum) = (kernel.w((at - p.x[i]).norm()) * porous.volume_m3[i], (0.0, 0.0, 0.0));
        sum.0 += weight * values[k].0;
        sum.1 += weight * values[k].1;
        sum.2 += weight * values[k].2;
        for &c in neighbours {
            let j = members[c as usize];
            let wj = kernel.w((at - p.x[j]).norm()) * porous.volume_m3[j];
            let v = values[c as usize];
            weight += wj;
            sum = (sum.0 + wj * v.0, sum.1 + wj * v.1, sum.2 + wj * v.2);
        }
        if weight <= 0.0 {
            continue;
        }
        samples.push(WetnessSample {
            x: at,
            saturation: sum.0 / weight,
            wetness: sum.1 / weight,
            absorbed_mass_kg: sum.2 / weight,
            particle: i,
        });
    }
    samples
}
