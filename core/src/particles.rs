//! Struct-of-arrays particle storage with stable ids.
//!
//! Every particle has the fields every model needs (position, velocity,
//! acceleration, mass, smoothing length, density, pressure, material, phase).
//! Fields that only some materials need live in optional blocks that are
//! allocated only when a scene uses them (see [`OptionalFields`]).
//! Sorting (Z-order reordering for the neighbour search), deletion and creation
//! keep `id` attached to the same physical particle.

use crate::{Real, Vec3};

/// Material kind of a particle (the `phase` code of PLY and PointCloud2 output).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[repr(u8)]
pub enum Phase {
    Fluid = 0,
    Boundary = 1,
    Rigid = 2,
    Elastic = 3,
    Shell = 4,
    Granular = 5,
    Control = 6,
}

/// Fields allocated only when a scene needs them. `None` costs nothing.
#[derive(Clone, Debug, Default)]
pub struct OptionalFields {
    /// Per-particle colour override (0xRRGGBBAA), used by scenes that tint bodies.
    pub tint: Option<Vec<u32>>,
    /// Solid bodies (ch. 4); absent in fluid-only scenes.
    pub solid: Option<SolidFields>,
    /// Porous particles (thesis 6.3); absent in scenes without porous materials.
    pub porous: Option<PorousFields>,
    /// The divergence-free solve's last stiffness per particle (its warm start,
    /// [`crate::solvers::dfsph_bender2017`]); absent with other pressure solvers.
    pub divergence_stiffness: Option<Vec<Real>>,
}

/// What porous particles carry (thesis 6.3). Particles of non-porous materials
/// have zero porosity and hold nothing.
#[derive(Clone, Debug, Default)]
pub struct PorousFields {
    /// Porosity φ (void volume fraction), in [0, 1).
    pub porosity: Vec<Real>,
    /// Permeability K (m²), isotropic.
    pub permeability_m2: Vec<Real>,
    /// Absorbed fluid mass m_p (kg), in [0, ρ_fluid φ V].
    pub absorbed_mass_kg: Vec<Real>,
    /// Volume V the particle stands for (m³): its solid mass over its material's rest density.
    pub volume_m3: Vec<Real>,
    /// The particle's own (dry) mass; `Particles::mass` is the bulk mass, this
    /// plus the absorbed mass (thesis 6.6: "the solid mass and absorbed fluid
    /// mass should be used in all computations").
    pub solid_mass_kg: Vec<Real>,
    /// SPH density of the solid matrix at rest ρ^s_0 (Eq 6.4), of deformable
    /// porous particles; 0 until the porous model has measured it.
    pub rest_solid_density: Vec<Real>,
    /// Water owed to empty space by emission, not yet made into a particle (kg;
    /// a count, the water is still in `absorbed_mass_kg`).
    pub emission_due_kg: Vec<Real>,
}

impl PorousFields {
    /// Pore volume φ V (m³) of particle `i`.
    pub fn pore_volume_m3(&self, i: usize) -> Real {
        self.porosity[i] * self.volume_m3[i]
    }
}

/// What solid particles carry beside the common fields.
#[derive(Clone, Debug, Default)]
pub struct SolidFields {
    /// Index of the particle's body, [`NO_BODY`] for fluid particles.
    pub body: Vec<u32>,
    /// Position in the body's frame (rigid bodies: x = x_cm + R · rest_offset).
    pub rest_offset: Vec<Vec3>,
    /// Volume the particle stands for as a boundary to fluid (Akinci et al. 2012's V_b).
    pub volume_m3: Vec<Real>,
}

/// `SolidFields::body` of a particle that belongs to no body.
pub const NO_BODY: u32 = u32::MAX;

/// All dynamic particles of a simulation (boundary particles live in
/// [`crate::boundary::BoundaryParticles`]).
#[derive(Clone, Debug, Default)]
pub struct Particles {
    pub id: Vec<u32>,
    pub x: Vec<Vec3>,
    pub v: Vec<Vec3>,
    /// Acceleration accumulated by the force stages of the current step.
    pub a: Vec<Vec3>,
    pub mass: Vec<Real>,
    /// Support radius h of the particle's kernels (Eq 3.19).
    pub h: Vec<Real>,
    /// CNSPH-normalised density ρ' (Eq 3.5).
    pub density: Vec<Real>,
    pub pressure: Vec<Real>,
    /// Index into the scene's material table.
    pub material: Vec<u16>,
    pub phase: Vec<Phase>,
    pub optional: OptionalFields,
    next_id: u32,
    /// Counts pushes and removals, so that index-based caches (neighbour lists) know to rebuild.
    version: u64,
    /// The indices the last change kept, if it was a removal (see [`Particles::kept_by_last_change`]).
    kept_by_last_removal: Option<Vec<u32>>,
}

/// What a new particle starts with.
#[derive(Clone, Copy, Debug)]
pub struct NewParticle {
    pub x: Vec3,
    pub v: Vec3,
    pub mass: Real,
    pub h: Real,
    pub rest_density: Real,
    pub material: u16,
    pub phase: Phase,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Appends a particle with a fresh id and returns that id.
    pub fn push(&mut self, p: NewParticle) -> u32 {
        let id = self.next_id;
        self.next_id += 1;
        self.version += 1;
        self.kept_by_last_removal = None;
        self.id.push(id);
        self.x.push(p.x);
        self.v.push(p.v);
        self.a.push(Vec3::zeros());
        self.mass.push(p.mass);
        self.h.push(p.h);
        self.density.push(p.rest_density);
        self.pressure.push(0.0);
        self.material.push(p.material);
        self.phase.push(p.phase);
        if let Some(tint) = &mut self.optional.tint {
            tint.push(0);
        }
        if let Some(solid) = &mut self.optional.solid {
            solid.body.push(NO_BODY);
            solid.rest_offset.push(Vec3::zeros());
            solid.volume_m3.push(0.0);
        }
        if let Some(porous) = &mut self.optional.porous {
            porous.porosity.push(0.0);
            porous.permeability_m2.push(0.0);
            porous.absorbed_mass_kg.push(0.0);
            porous.volume_m3.push(0.0);
            porous.solid_mass_kg.push(p.mass);
            porous.rest_solid_density.push(0.0);
            porous.emission_due_kg.push(0.0);
        }
        if let Some(stiffness) = &mut self.optional.divergence_stiffness {
            stiffness.push(0.0);
        }
        id
    }

    /// Reorders every field so that new index `k` holds old index `order[k]`.
    /// `order` must be a permutation of `0..len()`; `scratch` avoids allocation.
    pub fn permute(&mut self, order: &[u32], scratch: &mut PermuteScratch) {
        debug_assert_eq!(order.len(), self.len());
        self.select(order, scratch);
    }

    /// Removes every particle `i` with `doomed[i]`; the others keep their ids and order.
    pub fn remove(&mut self, doomed: &[bool], scratch: &mut PermuteScratch) {
        debug_assert_eq!(doomed.len(), self.len());
        let keep: Vec<u32> = (0..self.len() as u32).filter(|&i| !doomed[i as usize]).collect();
        if keep.len() != self.len() {
            self.select(&keep, scratch);
            self.version += 1;
            self.kept_by_last_removal = Some(keep);
        }
    }

    /// If the last push or removal was a removal: the old indices it kept, in
    /// order (new index k was old index `kept[k]`), so index-based caches can
    /// follow it instead of being rebuilt.
    pub fn kept_by_last_change(&self) -> Option<&[u32]> {
        self.kept_by_last_removal.as_deref()
    }

    /// Pushes and removals so far (a change means indices moved or appeared).
    pub fn version(&self) -> u64 {
        self.version
    }

    /// Keeps the particles `order[k]`, in that order.
    fn select(&mut self, order: &[u32], scratch: &mut PermuteScratch) {
        permute_field(&mut self.id, order, &mut scratch.u32s);
        permute_field(&mut self.x, order, &mut scratch.vecs);
        permute_field(&mut self.v, order, &mut scratch.vecs);
        permute_field(&mut self.a, order, &mut scratch.vecs);
        permute_field(&mut self.mass, order, &mut scratch.reals);
        permute_field(&mut self.h, order, &mut scratch.reals);
        permute_field(&mut self.density, order, &mut scratch.reals);
        permute_field(&mut self.pressure, order, &mut scratch.reals);
        permute_field(&mut self.material, order, &mut scratch.u16s);
        permute_field(&mut self.phase, order, &mut scratch.phases);
        if let Some(tint) = &mut self.optional.tint {
            permute_field(tint, order, &mut scratch.u32s);
        }
        if let Some(solid) = &mut self.optional.solid {
            permute_field(&mut solid.body, order, &mut scratch.u32s);
            permute_field(&mut solid.rest_offset, order, &mut scratch.vecs);
            permute_field(&mut solid.volume_m3, order, &mut scratch.reals);
        }
        if let Some(porous) = &mut self.optional.porous {
            permute_field(&mut porous.porosity, order, &mut scratch.reals);
            permute_field(&mut porous.permeability_m2, order, &mut scratch.reals);
            permute_field(&mut porous.absorbed_mass_kg, order, &mut scratch.reals);
            permute_field(&mut porous.volume_m3, order, &mut scratch.reals);
            permute_field(&mut porous.solid_mass_kg, order, &mut scratch.reals);
            permute_field(&mut porous.rest_solid_density, order, &mut scratch.reals);
            permute_field(&mut porous.emission_due_kg, order, &mut scratch.reals);
        }
        if let Some(stiffness) = &mut self.optional.divergence_stiffness {
            permute_field(stiffness, order, &mut scratch.reals);
        }
    }

    /// Adds the porous fields (every particle starts non-porous) if absent.
    pub fn porous_mut(&mut self) -> &mut PorousFields {
        let n = self.len();
        let mass = &self.mass;
        self.optional.porous.get_or_insert_with(|| PorousFields {
            porosity: vec![0.0; n],
            permeability_m2: vec![0.0; n],
            absorbed_mass_kg: vec![0.0; n],
            volume_m3: vec![0.0; n],
            solid_mass_kg: mass.clone(),
            rest_solid_density: vec![0.0; n],
            emission_due_kg: vec![0.0; n],
        })
    }

    /// Adds the divergence-free solve's stiffness (0 for every particle) if absent.
    pub fn divergence_stiffness_mut(&mut self) -> &mut Vec<Real> {
        let n = self.len();
        self.optional.divergence_stiffness.get_or_insert_with(|| vec![0.0; n])
    }

    /// Adds the solid fields (fluid particles get [`NO_BODY`]) if absent.
    pub fn solid_mut(&mut self) -> &mut SolidFields {
        let n = self.len();
        self.optional.solid.get_or_insert_with(|| SolidFields {
            body: vec![NO_BODY; n],
            rest_offset: vec![Vec3::zeros(); n],
            volume_m3: vec![0.0; n],
        })
    }

    /// Whether any particle is not fluid (the solvers then take their mixed path).
    pub fn has_solids(&self) -> bool {
        self.optional.solid.is_some()
    }

    /// Fills `index` so that `index[id]` is the particle's current index (ids are
    /// stable, indices move with Z-ordering); ids no particle has map to `u32::MAX`.
    pub fn index_by_id(&self, index: &mut Vec<u32>) {
        index.clear();
        index.resize(self.next_id as usize, u32::MAX);
        for (i, &id) in self.id.iter().enumerate() {
            index[id as usize] = i as u32;
        }
    }

    /// Index of the particle with the given id (linear scan; for tests and tools).
    pub fn index_of(&self, id: u32) -> Option<usize> {
        self.id.iter().position(|&k| k == id)
    }

    /// Mass of the free fluid: the fluid particles' masses (kg).
    pub fn free_fluid_mass_kg(&self) -> Real {
        (0..self.len()).filter(|&i| self.phase[i] == Phase::Fluid).map(|i| self.mass[i]).sum()
    }

    /// Fluid mass held in porous particles (kg).
    pub fn absorbed_mass_kg(&self) -> Real {
        self.optional.porous.as_ref().map_or(0.0, |q| q.absorbed_mass_kg.iter().sum())
    }

    /// A particle's own mass: a porous particle's dry (solid) mass, the mass otherwise.
    pub fn own_mass_kg(&self, i: usize) -> Real {
        self.optional.porous.as_ref().map_or(self.mass[i], |q| q.solid_mass_kg[i])
    }

    /// Largest support radius, or 0 without particles.
    pub fn max_h(&self) -> Real {
        self.h.iter().copied().fold(0.0, Real::max)
    }
}

/// Reusable buffers for [`Particles::permute`].
#[derive(Default, Debug)]
pub struct PermuteScratch {
    u32s: Vec<u32>,
    u16s: Vec<u16>,
    reals: Vec<Real>,
    vecs: Vec<Vec3>,
    phases: Vec<Phase>,
}

fn permute_field<T: Copy>(field: &mut Vec<T>, order: &[u32], scratch: &mut Vec<T>) {
    scratch.clear();
    scratch.extend(order.iter().map(|&k| field[k as usize]));
    std::mem::swap(field, scratch);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn particle(x: Real) -> NewParticle {
        NewParticle {
            x: Vec3::new(x, 0.0, 0.0),
            v: Vec3::zeros(),
            mass: 1.0,
            h: 0.1,
            rest_density: 1000.0,
            material: 0,
            phase: Phase::Fluid,
        }
    }

    #[test]
    fn permute_keeps_ids_with_their_particles() {
        let mut p = Particles::default();
        for k in 0..5 {
            p.push(particle(k as Real));
        }
        let mut scratch = PermuteScratch::default();
        p.permute(&[4, 2, 0, 1, 3], &mut scratch);
        for i in 0..5 {
            assert_eq!(p.x[i].x, p.id[i] as Real, "id {} moved without its position", p.id[i]);
        }
        assert_eq!(p.index_of(4), Some(0));
    }

    #[test]
    fn remove_keeps_the_ids_of_the_others() {
        let mut p = Particles::default();
        for k in 0..5 {
            p.push(particle(k as Real));
        }
        p.porous_mut().absorbed_mass_kg[3] = 7.0;
        let before = p.version();
        p.remove(&[false, true, false, false, true], &mut PermuteScratch::default());
        assert_eq!(p.id, vec![0, 2, 3]);
        assert_eq!(p.x[2].x, 3.0);
        assert_eq!(p.optional.porous.as_ref().unwrap().absorbed_mass_kg, vec![0.0, 0.0, 7.0]);
        assert!(p.version() > before);
        assert_eq!(p.push(particle(9.0)), 5, "ids are never reused");
    }

    #[test]
    fn optional_fields_are_absent_unless_asked_for() {
        let mut p = Particles::default();
        p.push(particle(0.0));
        assert!(p.optional.tint.is_none());
    }
}
