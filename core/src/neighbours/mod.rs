//! Neighbour search (thesis 2.3 and 3.4).
//!
//! Pairs are accepted when |xi − xj| < max(hi, hj) (+ a Verlet skin), as the
//! shooting–gathering scheme of Eq 3.20 needs. [`GridSearch`] is the fast
//! uniform-grid search; [`NaiveSearch`] is an O(N²) oracle for tests.
//! [`zorder_permutation`] sorts particles by the Z-order (Morton) code of their
//! grid cell so that neighbours are close in memory. The search runs in
//! parallel chunks of query points whose lists are then copied into place in
//! parallel; points already in the grid's cell order skip its sort.

mod grid;
mod morton;
mod naive;
mod pairs;

pub use grid::GridSearch;
pub use morton::zorder_permutation;
pub use naive::NaiveSearch;
pub use pairs::PairLists;

use crate::{Real, Vec3};
use rayon::prelude::*;

/// Positions and support radii of a set of points.
#[derive(Clone, Copy)]
pub struct PointSet<'a> {
    pub x: &'a [Vec3],
    pub h: &'a [Real],
}

/// Compressed neighbour lists: the neighbours of query point `i` are
/// `indices[offsets[i]..offsets[i + 1]]`, indices into the target set.
#[derive(Clone, Debug, Default)]
pub struct NeighbourLists {
    offsets: Vec<u32>,
    indices: Vec<u32>,
}

impl NeighbourLists {
    #[inline]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.indices[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// Number of query points.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Total number of stored pairs.
    pub fn pair_count(&self) -> usize {
        self.indices.len()
    }

    pub(crate) fn clear(&mut self) {
        self.offsets.clear();
        self.offsets.push(0);
        self.indices.clear();
    }

    /// Follows a removal of query points (and, with `remap_targets`, of the same
    /// points as targets): row k becomes old row `kept[k]`; targets that were
    /// removed go and the others take their new index. What the lists promise
    /// (every pair within reach + skin at the last build) still holds.
    pub(crate) fn retain(&mut self, kept: &[u32], remap_targets: bool) {
        let old_len = self.len();
        let mut new_index = vec![u32::MAX; if remap_targets { old_len } else { 0 }];
        for (k, &old) in kept.iter().enumerate().filter(|_| remap_targets) {
            new_index[old as usize] = k as u32;
        }
        let (offsets, indices) = (std::mem::take(&mut self.offsets), std::mem::take(&mut self.indices));
        self.clear();
        for &old in kept {
            let row = &indices[offsets[old as usize] as usize..offsets[old as usize + 1] as usize];
            if remap_targets {
                self.indices.extend(row.iter().map(|&j| new_index[j as usize]).filter(|&j| j != u32::MAX));
            } else {
                self.indices.extend_from_slice(row);
            }
            self.offsets.push(self.indices.len() as u32);
        }
    }

    pub(crate) fn push_list(&mut self, neighbours: &[u32]) {
        self.indices.extend_from_slice(neighbours);
        self.offsets.push(self.indices.len() as u32);
    }

    /// The lists of consecutive query chunks.
    fn fill_from_chunks(&mut self, chunks: &[grid::Chunk]) {
        assemble(chunks, &mut self.offsets, &mut self.indices);
    }
}

/// Compressed lists (`offsets`, `indices`, as [`NeighbourLists`] keeps them)
/// of consecutive query chunks, each chunk copied into place in parallel.
fn assemble(chunks: &[grid::Chunk], offsets: &mut Vec<u32>, indices: &mut Vec<u32>) {
    let points: usize = chunks.iter().map(|c| c.counts.len()).sum();
    let slots: usize = chunks.iter().map(|c| c.indices.len()).sum();
    offsets.resize(points + 1, 0);
    indices.resize(slots, 0);
    offsets[0] = 0;
    let starts: Vec<u32> = chunks
        .iter()
        .scan(0u32, |next, c| {
            let start = *next;
            *next += c.indices.len() as u32;
            Some(start)
        })
        .collect();
    let offset_pieces = split_by(&mut offsets[1..], chunks.iter().map(|c| c.counts.len()));
    let index_pieces = split_by(indices, chunks.iter().map(|c| c.indices.len()));
    chunks.par_iter().zip(offset_pieces).zip(index_pieces).zip(starts).for_each(
        |(((chunk, offsets), indices), start)| {
            indices.copy_from_slice(&chunk.indices);
            let mut end = start;
            for (offset, &count) in offsets.iter_mut().zip(&chunk.counts) {
                end += count;
                *offset = end;
            }
        },
    );
}

/// Splits `buffer` into consecutive pieces of `lengths` (which sum to its length).
fn split_by<T>(mut buffer: &mut [T], lengths: impl Iterator<Item = usize>) -> Vec<&mut [T]> {
    let mut pieces = Vec::new();
    for len in lengths {
        let (piece, rest) = std::mem::take(&mut buffer).split_at_mut(len);
        pieces.push(piece);
        buffer = rest;
    }
    pieces
}

/// A neighbour search: fills `out` with, for every query point, the target
/// points within max(h_query, h_target) + `skin`. With `exclude_self` the query
/// and target are the same set and a point is not its own neighbour.
pub trait NeighbourSearch {
    fn search(&mut self, query: PointSet, target: PointSet, exclude_self: bool, skin: Real, out: &mut NeighbourLists);
}

#[cfg(test)]
mod tests;

/// Calls `f(j, xi − xj, |xi − xj|)` for every neighbour `j` of query `i`
/// (every `j` with |xi − xj| < max(hi, hj)).
#[inline(always)]
pub fn for_each_neighbour(
    pairs: &PairLists,
    i: usize,
    xi: &Vec3,
    target: &[Vec3],
    mut f: impl FnMut(usize, &Vec3, Real),
) {
    let (js, rs) = pairs.of(i);
    for (&j, &r) in js.iter().zip(rs) {
        let j = j as usize;
        f(j, &(xi - target[j]), r);
    }
}
