//! The porous fields of freshly sampled particles (thesis 6.3): φ0, K and the
//! initial absorbed mass from their material, or from a region of their body
//! (`porous_regions`, heterogeneous media); V = m/ρ0, the lattice volume of a
//! sampled particle; the particle's mass becomes its bulk mass, solid plus
//! absorbed (thesis 6.6).

use super::PorousFields;
use super::PorousParams;
use crate::behaviours::BuildContext;
use crate::params::ranges::{Positive, Ranged, UnitInterval};
use crate::geometry::shapes::Shape;
use crate::Real;
use serde::{Deserialize, Serialize};

/// A porous body's keys on its `[[bodies]]` table.
#[derive(Clone, Debug, Default, Deserialize, Serialize, crate::params::live::Described)]
#[serde(default, deny_unknown_fields)]
pub struct PorousBodyKeys {
    /// Regions with their own permeability or porosity; a later region wins where they overlap.
    pub porous_regions: Vec<PorousRegion>,
}

/// A region of a porous body with its own medium.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PorousRegion {
    pub shape: Shape,
    /// K (m²) inside the region, > 0. Default: the material's.
    #[serde(default)]
    pub permeability_m2: Option<Ranged<Positive>>,
    /// φ0 inside the region, in (0, 1]. Default: the material's.
    #[serde(default)]
    pub porosity: Option<Ranged<UnitInterval>>,
}

/// Sets the porous fields of every particle of a porous material. Runs before
/// the body methods are built: the rigid bodies sum bulk masses, and elastic
/// reference volumes come from the dry masses.
pub(super) fn set_initial_fields(ctx: &mut BuildContext) {
    let materials = ctx.materials;
    if materials.iter().all(|m| m.params::<PorousParams>().is_none()) {
        return;
    }
    let medium: Vec<Option<(&PorousParams, Real, Real)>> = (0..ctx.particles.len())
        .map(|i| {
            let material = &materials[ctx.particles.material[i] as usize];
            let params = material.params::<PorousParams>()?;
            let (mut porosity, mut permeability) = (params.porosity.get(), params.permeability_m2.get());
            let regions = ctx.body_of(i).params::<PorousBodyKeys>().map_or(&[][..], |k| &k.porous_regions);
            for region in regions.iter().filter(|r| r.shape.contains(&ctx.particles.x[i])) {
                porosity = region.porosity.map_or(porosity, |v| v.get());
                permeability = region.permeability_m2.map_or(permeability, |v| v.get());
            }
            Some((params, porosity, permeability))
        })
        .collect();
    let p = &mut *ctx.particles;
    let (mass, material) = (p.mass.clone(), p.material.clone());
    let porous = p.block_or_insert::<PorousFields>();
    for (i, medium) in medium.iter().enumerate() {
        let Some((params, porosity, permeability)) = *medium else { continue };
        let volume = mass[i] / materials[material[i] as usize].rest_density_kg_m3;
        porous.porosity[i] = porosity;
        porous.permeability_m2[i] = permeability;
        porous.volume_m3[i] = volume;
        porous.absorbed_mass_kg[i] =
            params.initial_saturation.get() * params.fluid_density_kg_m3.get() * porosity * volume;
    }
    let bulk: Vec<Real> = (0..mass.len()).map(|i| porous.solid_mass_kg[i] + porous.absorbed_mass_kg[i]).collect();
    p.mass = bulk;
}


