//! Particles made and removed between redistributions (porous flow absorbs
//! fluid particles and emits new ones): the ghost lists follow, so the next
//! refresh still pairs every ghost with its owner's particle.

use super::{Decomposition, Reduce};
use crate::particles::{Particles, PermuteScratch};
use crate::{Real, Vec3};

impl Decomposition {
    /// Removes the `doomed` particles, own and ghosts alike. The caller makes
    /// sure every rank dooms the same particles (an owner's flag refreshed
    /// onto its ghosts), so no rank keeps a ghost of a particle its owner removed.
    pub fn remove(&mut self, particles: &mut Particles, doomed: &[bool], scratch: &mut PermuteScratch) {
        let index = &self.index_by_id;
        for ids in self.ghosts_sent.iter_mut().chain(self.ghosts_received.iter_mut()) {
            ids.retain(|&id| !doomed[index[id as usize] as usize]);
        }
        self.owned = self.owned.iter().zip(doomed).filter(|(_, &d)| !d).map(|(&o, _)| o).collect();
        particles.remove(doomed, scratch);
        particles.index_by_id(&mut self.index_by_id);
    }

    /// Particles pushed since the last call are this rank's own (they are
    /// nobody's ghosts until the next redistribution).
    pub fn adopt_pushed(&mut self, particles: &Particles) {
        self.owned.resize(particles.len(), true);
        particles.index_by_id(&mut self.index_by_id);
    }

    /// Every rank's `values`, by rank, on every rank.
    pub fn share(&mut self, values: &[u32]) -> Vec<Vec<u32>> {
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let ranks = self.ranks();
        let received = self.exchanging(|e| e.all_to_all(vec![bytes; ranks]));
        received
            .iter()
            .map(|part| part.chunks_exact(4).map(|c| u32::from_le_bytes(c.try_into().expect("4 bytes"))).collect())
            .collect()
    }

    /// Whether `local` holds on any rank.
    pub fn any(&mut self, local: bool) -> bool {
        self.reduce(local as u8 as f64, Reduce::Max) > 0.0
    }

    /// Overwrites every ghost's entry of `vectors`, `values` and `flags`
    /// (one per local particle each) with its owner's, in one exchange.
    pub fn refresh_fields(
        &mut self,
        vectors: &mut [&mut [Vec3]],
        values: &mut [&mut [Real]],
        flags: &mut [&mut [bool]],
    ) {
        let mut copies: Vec<Vec<Real>> = vectors
            .iter()
            .flat_map(|v| (0..3).map(move |k| v.iter().map(|x| x[k]).collect()))
            .chain(flags.iter().map(|f| f.iter().map(|&b| b as u8 as Real).collect()))
            .collect();
        let mut columns: Vec<&mut [Real]> = copies.iter_mut().map(|c| &mut c[..]).collect();
        columns.extend(values.iter_mut().map(|v| &mut **v));
        self.refresh_columns(&mut columns);
        let (components, flag_values) = copies.split_at(3 * vectors.len());
        for (v, c) in vectors.iter_mut().zip(components.chunks_exact(3)) {
            for (i, x) in v.iter_mut().enumerate() {
                *x = Vec3::new(c[0][i], c[1][i], c[2][i]);
            }
        }
        for (f, values) in flags.iter_mut().zip(flag_values) {
            for (b, &v) in f.iter_mut().zip(values) {
                *b = v != 0.0;
            }
        }
    }
}
