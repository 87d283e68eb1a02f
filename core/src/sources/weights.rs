//! Behaviour weights per particle (thesis 7.2.1): for every method some
//! material's timeline weights, each particle carries its weight in [0, 1],
//! set at the timeline stage of every step from its material's track (on the
//! time line, or on the particle's temperature). A method reads its column and
//! scales what it does to the particle by it; a method without a column acts
//! with weight 1. Scenes without weight tracks have no weights at all.

use crate::particles::{permute_field, ColumnValue, Columns, NewParticle, PermuteScratch, ScratchBuffer, WireError};
use crate::Real;

/// The weight columns, one per weighted method.
#[derive(Clone, Debug, Default)]
pub struct BehaviourWeights {
    columns: Vec<(&'static str, Vec<Real>)>,
}

impl BehaviourWeights {
    /// Columns for `methods`, every one of `n` particles at weight 1.
    pub fn new(methods: &[&'static str], n: usize) -> Self {
        Self { columns: methods.iter().map(|&m| (m, vec![1.0; n])).collect() }
    }

    /// The weights of `method`'s particles, if some material weights it.
    pub fn of(&self, method: &str) -> Option<&[Real]> {
        self.columns.iter().find(|(m, _)| *m == method).map(|(_, w)| &w[..])
    }

    /// Every weighted method with its column.
    pub fn columns_mut(&mut self) -> impl Iterator<Item = (&'static str, &mut Vec<Real>)> {
        self.columns.iter_mut().map(|(m, w)| (*m, w))
    }

    pub fn methods(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.columns.iter().map(|(m, _)| *m)
    }
}

impl Columns for BehaviourWeights {
    /// A new particle weighs 1 until the next timeline stage sets it.
    fn push_entry(&mut self, _id: u32, _new: &NewParticle) {
        for (_, w) in &mut self.columns {
            w.push(1.0);
        }
    }

    fn select(&mut self, order: &[u32], scratch: &mut PermuteScratch) {
        for (_, w) in &mut self.columns {
            permute_field(w, order, ScratchBuffer::<Real>::buffer(scratch));
        }
    }

    fn has_len(&self, n: usize) -> bool {
        self.columns.iter().all(|(_, w)| w.len() == n)
    }

    fn encode_entry(&self, k: usize, out: &mut Vec<u8>) {
        for (_, w) in &self.columns {
            w[k].put(out);
        }
    }

    fn decode_push(&mut self, bytes: &mut &[u8]) -> Result<(), WireError> {
        let values = self.columns.iter().map(|_| Real::get(bytes)).collect::<Result<Vec<_>, _>>()?;
        for ((_, w), v) in self.columns.iter_mut().zip(values) {
            w.push(v);
        }
        Ok(())
    }

    fn decode_into(&mut self, k: usize, bytes: &mut &[u8]) -> Result<(), WireError> {
        for (_, w) in &mut self.columns {
            w[k] = Real::get(bytes)?;
        }
        Ok(())
    }
}

/// The weight of a pair for a force both particles take (momentum stays exact): the mean.
#[inline]
pub fn pair_weight(weights: Option<&[Real]>, i: usize, j: usize) -> Real {
    weights.map_or(1.0, |w| 0.5 * (w[i] + w[j]))
}
