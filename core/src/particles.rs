//! Struct-of-arrays particle storage with stable ids.
//!
//! Every particle has the fields every model needs (position, velocity,
//! acceleration, mass, smoothing length, density, pressure, material, phase).
//! Fields that only some materials need live in optional blocks that are
//! allocated only when a scene uses them (see [`OptionalFields`]).
//! Sorting (Z-order reordering for the neighbour search), deletion and creation
//! keep `id` attached to the same physical particle.

use crate::{Real, Vec3};
use rayon::prelude::*;

/// Material kind of a particle (the `phase` code of PLY and PointCloud2 output).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[repr(u8)]
pub enum Phase {
    Fluid = 0,
    /// Code 1 of the contract (DESIGN.md "Phase codes"); walls are not
    /// particles of this set but [`crate::geometry::boundary::BoundaryParticles`].
    Boundary = 1,
    Rigid = 2,
    Elastic = 3,
    /// Cloth and thin shells (thesis 4.4), code 4 "shell/cloth".
    Cloth = 4,
    Granular = 5,
    /// Code 6 of the contract; control particles are not particles of this
    /// set but [`crate::sources::control::ControlParticles`].
    Control = 6,
}

impl Phase {
    pub const ALL: [Phase; 7] =
        [Phase::Fluid, Phase::Boundary, Phase::Rigid, Phase::Elastic, Phase::Cloth, Phase::Granular, Phase::Control];

    /// Whether the pressure solver gives the particle a pressure of its own
    /// (fluid and granular matter flow; the others are boundary volumes to them).
    pub fn flows(self) -> bool {
        matches!(self, Phase::Fluid | Phase::Granular)
    }
}

/// Declares a struct of per-particle columns once: the struct, how a new
/// particle fills each column (`= expr`, with the new particle `$new` and its
/// id `$id` in scope) and the one `select` that keeps or reorders all of them,
/// so that push, permute and remove cannot miss a field.
macro_rules! columns {
    (
        $(#[$meta:meta])*
        pub struct $name:ident for ($id:ident, $new:ident) {
            $( $(#[$field_meta:meta])* pub $field:ident: Vec<$ty:ty> = $default:expr, )*
        }
        $( and { $( $(#[$extra_meta:meta])* $extra_vis:vis $extra:ident: $extra_ty:ty, )* } )?
    ) => {
        $(#[$meta])*
        #[derive(Clone, Debug, Default)]
        pub struct $name {
            $( $(#[$field_meta])* pub $field: Vec<$ty>, )*
            $( $( $(#[$extra_meta])* $extra_vis $extra: $extra_ty, )* )?
        }

        impl $crate::particles::Columns for $name {
            #[allow(unused_variables)]
            fn push_entry(&mut self, $id: u32, $new: &$crate::particles::NewParticle) {
                $( self.$field.push($default); )*
            }

            fn select(&mut self, order: &[u32], scratch: &mut $crate::particles::PermuteScratch) {
                $( $crate::particles::permute_field(
                    &mut self.$field,
                    order,
                    $crate::particles::ScratchBuffer::<$ty>::buffer(scratch),
                ); )*
            }

            fn has_len(&self, n: usize) -> bool {
                true $( && self.$field.len() == n )*
            }

            fn encode_entry(&self, k: usize, out: &mut Vec<u8>) {
                $( $crate::particles::ColumnValue::put(&self.$field[k], out); )*
            }

            fn decode_push(&mut self, bytes: &mut &[u8]) -> Result<(), $crate::particles::WireError> {
                $( let $field = <$ty as $crate::particles::ColumnValue>::get(bytes)?; )*
                $( self.$field.push($field); )*
                Ok(())
            }

            fn decode_into(&mut self, k: usize, bytes: &mut &[u8]) -> Result<(), $crate::particles::WireError> {
                $( self.$field[k] = <$ty as $crate::particles::ColumnValue>::get(bytes)?; )*
                Ok(())
            }
        }
    };
}
#[allow(unused_imports)]
pub(crate) use columns;

/// A struct of per-particle columns ([`columns!`]): each particle has one
/// entry in every column, kept in step through pushes, permutations and removals.
pub trait Columns: Clone + std::fmt::Debug + Default + Send + Sync + 'static {
    /// Appends the new particle's entry to every column.
    fn push_entry(&mut self, id: u32, new: &NewParticle);
    /// Keeps entries `order[k]`, in that order, in every column.
    fn select(&mut self, order: &[u32], scratch: &mut PermuteScratch);
    /// Whether every column has `n` entries.
    fn has_len(&self, n: usize) -> bool;
    /// Appends entry `k` of every column to `out` (a particle sent to another rank).
    fn encode_entry(&self, k: usize, out: &mut Vec<u8>);
    /// Appends an entry read from the front of `bytes` (which it advances) to every column.
    fn decode_push(&mut self, bytes: &mut &[u8]) -> Result<(), WireError>;
    /// Overwrites entry `k` of every column with one read from the front of `bytes`.
    fn decode_into(&mut self, k: usize, bytes: &mut &[u8]) -> Result<(), WireError>;
}

/// A particle's bytes ended early (they come from another rank of the same run).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WireError;

impl std::fmt::Display for WireError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "a particle's bytes ended early or held an unknown phase code")
    }
}

/// A column's element as bytes (native little-endian layout of the run's ranks).
pub trait ColumnValue: Copy {
    fn put(&self, out: &mut Vec<u8>);
    fn get(bytes: &mut &[u8]) -> Result<Self, WireError>;
}

fn take<const N: usize>(bytes: &mut &[u8]) -> Result<[u8; N], WireError> {
    let (head, rest) = bytes.split_first_chunk::<N>().ok_or(WireError)?;
    *bytes = rest;
    Ok(*head)
}

macro_rules! column_numbers {
    ($($ty:ty),*) => {
        $(impl ColumnValue for $ty {
            fn put(&self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
            fn get(bytes: &mut &[u8]) -> Result<Self, WireError> {
                Ok(<$ty>::from_le_bytes(take(bytes)?))
            }
        })*
    };
}

column_numbers!(u16, u32, f32, f64);

impl ColumnValue for Vec3 {
    fn put(&self, out: &mut Vec<u8>) {
        for c in self.iter() {
            c.put(out);
        }
    }
    fn get(bytes: &mut &[u8]) -> Result<Self, WireError> {
        Ok(Vec3::new(Real::get(bytes)?, Real::get(bytes)?, Real::get(bytes)?))
    }
}

impl ColumnValue for Phase {
    fn put(&self, out: &mut Vec<u8>) {
        out.push(*self as u8);
    }
    fn get(bytes: &mut &[u8]) -> Result<Self, WireError> {
        let [code] = take::<1>(bytes)?;
        Phase::ALL.into_iter().find(|p| *p as u8 == code).ok_or(WireError)
    }
}

/// A method's own block of columns with its type erased (a temperature, a weight):
/// allocated only when a scene uses the method, reached by type ([`Particles::block`]).
pub trait MethodColumns: std::any::Any + Send + Sync + std::fmt::Debug {
    fn push_dyn(&mut self, id: u32, new: &NewParticle);
    fn select_dyn(&mut self, order: &[u32], scratch: &mut PermuteScratch);
    fn encode_dyn(&self, k: usize, out: &mut Vec<u8>);
    fn decode_push_dyn(&mut self, bytes: &mut &[u8]) -> Result<(), WireError>;
    fn decode_into_dyn(&mut self, k: usize, bytes: &mut &[u8]) -> Result<(), WireError>;
    fn clone_box(&self) -> Box<dyn MethodColumns>;
    fn as_any(&self) -> &dyn std::any::Any;
    fn as_any_mut(&mut self) -> &mut dyn std::any::Any;
}

impl<T: Columns> MethodColumns for T {
    fn push_dyn(&mut self, id: u32, new: &NewParticle) {
        Columns::push_entry(self, id, new)
    }

    fn select_dyn(&mut self, order: &[u32], scratch: &mut PermuteScratch) {
        Columns::select(self, order, scratch)
    }

    fn encode_dyn(&self, k: usize, out: &mut Vec<u8>) {
        Columns::encode_entry(self, k, out)
    }

    fn decode_push_dyn(&mut self, bytes: &mut &[u8]) -> Result<(), WireError> {
        Columns::decode_push(self, bytes)
    }

    fn decode_into_dyn(&mut self, k: usize, bytes: &mut &[u8]) -> Result<(), WireError> {
        Columns::decode_into(self, k, bytes)
    }

    fn clone_box(&self) -> Box<dyn MethodColumns> {
        Box::new(self.clone())
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }

    fn as_any_mut(&mut self) -> &mut dyn std::any::Any {
        self
    }
}

impl Clone for Box<dyn MethodColumns> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// Fields allocated only when a scene needs them. `None` costs nothing.
#[derive(Clone, Debug, Default)]
pub struct OptionalFields {
    /// Per-particle colour override (0xRRGGBBAA), used by scenes that tint bodies.
    pub tint: Option<TintFields>,
    /// Solid bodies (ch. 4); absent in fluid-only scenes.
    pub solid: Option<SolidFields>,
    /// Blocks the scene's methods bring, one per type.
    pub method_blocks: Vec<Box<dyn MethodColumns>>,
}

impl OptionalFields {
    /// The method block of type `B`, if a method added it (borrows only the
    /// optional fields, so a method may write `a` while reading it).
    pub fn block<B: Columns>(&self) -> Option<&B> {
        self.method_blocks.iter().find_map(|b| (**b).as_any().downcast_ref::<B>())
    }

    /// The method block of type `B`, if a method added it (borrows only the optional fields).
    pub fn block_mut<B: Columns>(&mut self) -> Option<&mut B> {
        self.method_blocks.iter_mut().find_map(|b| (**b).as_any_mut().downcast_mut::<B>())
    }
}

/// Runs `$body` on every optional block present (the one list of blocks), and
/// `$dyn_body` on every method block.
macro_rules! each_optional_block {
    ($optional:expr, |$block:ident| $body:expr, |$dyn_block:ident| $dyn_body:expr) => {{
        let o = $optional;
        if let Some($block) = &mut o.tint {
            $body;
        }
        if let Some($block) = &mut o.solid {
            $body;
        }
        for $dyn_block in &mut o.method_blocks {
            $dyn_body;
        }
    }};
}

columns! {
    /// A per-particle colour override (0xRRGGBBAA).
    pub struct TintFields for (id, new) {
        pub rgba: Vec<u32> = 0,
    }
}

columns! {
    /// What solid particles carry beside the common fields.
    pub struct SolidFields for (id, new) {
        /// Index of the particle's body, [`NO_BODY`] for fluid particles.
        pub body: Vec<u32> = NO_BODY,
        /// Position in the body's frame (rigid bodies: x = x_cm + R · rest_offset).
        pub rest_offset: Vec<Vec3> = Vec3::zeros(),
        /// Volume the particle stands for as a boundary to fluid (Akinci et al. 2012's V_b).
        pub volume_m3: Vec<Real> = 0.0,
    }
}

/// `SolidFields::body` of a particle that belongs to no body.
pub const NO_BODY: u32 = u32::MAX;

columns! {
    /// All dynamic particles of a simulation (boundary particles live in
    /// [`crate::geometry::boundary::BoundaryParticles`]): the fields every particle has,
    /// and the optional blocks.
    pub struct Particles for (id, new) {
        pub id: Vec<u32> = id,
        pub x: Vec<Vec3> = new.x,
        pub v: Vec<Vec3> = new.v,
        /// Acceleration accumulated by the force stages of the current step.
        pub a: Vec<Vec3> = Vec3::zeros(),
        pub mass: Vec<Real> = new.mass,
        /// Support radius h of the particle's kernels (Eq 3.19).
        pub h: Vec<Real> = new.h,
        /// Density: WCSPH writes the CNSPH-normalised ρ' (Eq 3.5), DFSPH the
        /// raw sum Σ_j m_j W_ij its density solve corrects.
        pub density: Vec<Real> = new.rest_density,
        pub pressure: Vec<Real> = 0.0,
        /// Index into the scene's material table.
        pub material: Vec<u16> = new.material,
        pub phase: Vec<Phase> = new.phase,
    }
    and {
        pub optional: OptionalFields,
        next_id: u32,
        /// Counts pushes and removals, so that index-based caches (neighbour lists) know to rebuild.
        version: u64,
        /// The indices the last change kept, if it was a removal (see [`Particles::kept_by_last_change`]).
        kept_by_last_removal: Option<Vec<u32>>,
    }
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
        self.push_as(id, p);
        id
    }

    /// The id the next [`Particles::push`] gives.
    pub fn next_id(&self) -> u32 {
        self.next_id
    }

    /// Ids below `next` are taken (by particles made on other ranks, say).
    pub fn reserve_ids_below(&mut self, next: u32) {
        self.next_id = self.next_id.max(next);
    }

    /// Appends a particle with the given `id`, which no particle has (the
    /// ranks of a split run agree on the ids of what they make).
    pub fn push_as(&mut self, id: u32, p: NewParticle) {
        self.next_id = self.next_id.max(id + 1);
        self.version += 1;
        self.kept_by_last_removal = None;
        Columns::push_entry(self, id, &p);
        each_optional_block!(&mut self.optional, |block| Columns::push_entry(block, id, &p), |block| block
            .push_dyn(id, &p));
    }

    /// The particle `i` as it would be pushed now (what an optional block
    /// added later fills its entry from).
    fn as_new(&self, i: usize) -> NewParticle {
        let c = self;
        NewParticle {
            x: c.x[i],
            v: c.v[i],
            mass: c.mass[i],
            h: c.h[i],
            rest_density: c.density[i],
            material: c.material[i],
            phase: c.phase[i],
        }
    }

    /// Reorders every field so that new index `k` holds old index `order[k]`.
    /// `order` must be a permutation of `0..len()`; `scratch` avoids allocation.
    pub fn permute(&mut self, order: &[u32], scratch: &mut PermuteScratch) {
        debug_assert_eq!(order.len(), self.len());
        self.keep(order, scratch);
    }

    /// Removes every particle `i` with `doomed[i]`; the others keep their ids and order.
    pub fn remove(&mut self, doomed: &[bool], scratch: &mut PermuteScratch) {
        debug_assert_eq!(doomed.len(), self.len());
        let keep: Vec<u32> = (0..self.len() as u32).filter(|&i| !doomed[i as usize]).collect();
        if keep.len() != self.len() {
            self.keep(&keep, scratch);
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
    fn keep(&mut self, order: &[u32], scratch: &mut PermuteScratch) {
        Columns::select(self, order, scratch);
        each_optional_block!(&mut self.optional, |block| Columns::select(block, order, scratch), |block| block
            .select_dyn(order, scratch));
        debug_assert!(self.has_len(order.len()));
    }

    /// A new optional block with every present particle's entry, as if each had been pushed now.
    fn block_for_existing<B: Default>(&self, push: impl Fn(&mut B, u32, &NewParticle)) -> B {
        let mut block = B::default();
        for i in 0..self.len() {
            push(&mut block, self.id[i], &self.as_new(i));
        }
        block
    }

    /// The method block of type `B`, if a method added it.
    pub fn block<B: Columns>(&self) -> Option<&B> {
        self.optional.block::<B>()
    }

    /// The method block of type `B`, if a method added it.
    pub fn block_mut<B: Columns>(&mut self) -> Option<&mut B> {
        self.optional.block_mut::<B>()
    }

    /// The method block of type `B`, added (every particle's entry as if pushed now) if absent.
    pub fn block_or_insert<B: Columns>(&mut self) -> &mut B {
        if self.block::<B>().is_none() {
            let block: B = self.block_for_existing(|b: &mut B, id, new| Columns::push_entry(b, id, new));
            self.optional.method_blocks.push(Box::new(block));
        }
        self.block_mut::<B>().expect("just added")
    }

    /// Adds the solid fields (fluid particles get [`NO_BODY`]) if absent.
    pub fn solid_mut(&mut self) -> &mut SolidFields {
        if self.optional.solid.is_none() {
            self.optional.solid = Some(self.block_for_existing(<SolidFields as Columns>::push_entry));
        }
        self.optional.solid.as_mut().expect("just added")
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

    /// Every particle's position indexed by its id (NaN for ids no particle
    /// has): what a measurement keeps across steps, since indices move.
    pub fn positions_by_id(&self) -> Vec<Vec3> {
        let mut by_id = vec![Vec3::repeat(Real::NAN); self.next_id as usize];
        for (&id, x) in self.id.iter().zip(&self.x) {
            by_id[id as usize] = *x;
        }
        by_id
    }

    /// Index of the particle with the given id (linear scan; for tests and tools).
    pub fn index_of(&self, id: u32) -> Option<usize> {
        self.id.iter().position(|&k| k == id)
    }

    /// Mass of the free fluid: the fluid particles' masses (kg).
    pub fn free_fluid_mass_kg(&self) -> Real {
        (0..self.len()).filter(|&i| self.phase[i] == Phase::Fluid).map(|i| self.mass[i]).sum()
    }

    /// Largest support radius, or 0 without particles.
    pub fn max_h(&self) -> Real {
        self.h.iter().copied().fold(0.0, Real::max)
    }

    /// Appends particle `k`, every column and optional block, to `out`: what
    /// another rank of the same run (the same scene, so the same blocks) reads
    /// with [`Particles::push_encoded`] or [`Particles::overwrite_encoded`].
    pub fn encode(&self, k: usize, out: &mut Vec<u8>) {
        Columns::encode_entry(self, k, out);
        let o = &self.optional;
        if let Some(block) = &o.tint {
            block.encode_entry(k, out);
        }
        if let Some(block) = &o.solid {
            block.encode_entry(k, out);
        }
        for block in &o.method_blocks {
            block.encode_dyn(k, out);
        }
    }

    /// Appends the particle read from the front of `bytes`, with its own id.
    pub fn push_encoded(&mut self, bytes: &mut &[u8]) -> Result<(), WireError> {
        Columns::decode_push(self, bytes)?;
        let id = *self.id.last().expect("just pushed");
        self.next_id = self.next_id.max(id + 1);
        self.version += 1;
        self.kept_by_last_removal = None;
        let mut result = Ok(());
        each_optional_block!(
            &mut self.optional,
            |block| result = result.and_then(|()| Columns::decode_push(block, bytes)),
            |block| result = result.and_then(|()| block.decode_push_dyn(bytes))
        );
        result
    }

    /// Overwrites particle `k` with the one read from the front of `bytes` (a
    /// ghost refreshed from its owner; indices and ids stay where they are).
    pub fn overwrite_encoded(&mut self, k: usize, bytes: &mut &[u8]) -> Result<(), WireError> {
        Columns::decode_into(self, k, bytes)?;
        let mut result = Ok(());
        each_optional_block!(
            &mut self.optional,
            |block| result = result.and_then(|()| Columns::decode_into(block, k, bytes)),
            |block| result = result.and_then(|()| block.decode_into_dyn(k, bytes))
        );
        result
    }
}

/// The rest density a flowing particle's pressure is measured against: its
/// material's, and for wet granular matter the bulk density of Eq 6.10,
/// ρ_s + S φ ρ_f = ρ_s m/m_s (the absorbed water adds mass, not volume).
#[inline]
pub fn bulk_rest_density(rest: Real, phase: Phase, mass: Real, solid_mass: Option<&[Real]>, i: usize) -> Real {
    match solid_mass {
        Some(solid) if phase == Phase::Granular && solid[i] > 0.0 => rest * mass / solid[i],
        _ => rest,
    }
}

/// Reusable buffers for [`Particles::permute`], one per column type.
#[derive(Default, Debug)]
pub struct PermuteScratch {
    u32s: Vec<u32>,
    u16s: Vec<u16>,
    reals: Vec<Real>,
    vecs: Vec<Vec3>,
    phases: Vec<Phase>,
}

/// The scratch buffer of a column type.
pub trait ScratchBuffer<T> {
    fn buffer(&mut self) -> &mut Vec<T>;
}

macro_rules! scratch_buffers {
    ($($ty:ty => $field:ident),*) => {
        $(impl ScratchBuffer<$ty> for PermuteScratch {
            fn buffer(&mut self) -> &mut Vec<$ty> {
                &mut self.$field
            }
        })*
    };
}

scratch_buffers!(u32 => u32s, u16 => u16s, Real => reals, Vec3 => vecs, Phase => phases);

/// Columns shorter than this are reordered on one thread.
const PARALLEL_PERMUTE: usize = 8192;

pub(crate) fn permute_field<T: Copy + Send + Sync>(field: &mut Vec<T>, order: &[u32], scratch: &mut Vec<T>) {
    scratch.clear();
    if order.len() < PARALLEL_PERMUTE {
        scratch.extend(order.iter().map(|&k| field[k as usize]));
    } else {
        let source = &field[..];
        scratch.par_extend(order.par_iter().map(|&k| source[k as usize]));
    }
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
        p.block_or_insert::<TintFields>().rgba[3] = 7;
        let before = p.version();
        p.remove(&[false, true, false, false, true], &mut PermuteScratch::default());
        assert_eq!(p.id, vec![0, 2, 3]);
        assert_eq!(p.x[2].x, 3.0);
        assert_eq!(p.block::<TintFields>().unwrap().rgba, vec![0, 0, 7]);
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
