//! Exact pair lists, refreshed every step from the Verlet candidate lists.
//!
//! The candidate lists hold every pair within max(hi, hj) + skin and live for
//! several steps; each step [`PairLists::refresh`] keeps, branch-free, the
//! candidates now within max(hi, hj) together with their distance, so every
//! later pass of the step walks only true pairs and never tests a distance.
//! Without a skin (DFSPH, whose lists are built every step) there are no
//! candidates: the search writes the pairs and their distances straight away
//! ([`super::GridSearch::query_pairs`]), the same bits a refresh would keep.

use super::{NeighbourLists, PointSet};
use crate::{Real, Vec3};
use rayon::prelude::*;

/// Query points per parallel task.
const BLOCK: usize = 256;

/// For each query point i: its neighbours `j` and distances `r`, stored in the
/// slot range of its candidate list, of which the first `count[i]` are valid.
#[derive(Clone, Debug, Default)]
pub struct PairLists {
    offsets: Vec<u32>,
    count: Vec<u32>,
    j: Vec<u32>,
    r: Vec<Real>,
}

impl PairLists {
    /// Neighbours of `i` and their distances.
    #[inline]
    pub fn of(&self, i: usize) -> (&[u32], &[Real]) {
        let start = self.offsets[i] as usize;
        let end = start + self.count[i] as usize;
        (&self.j[start..end], &self.r[start..end])
    }

    /// Number of true pairs.
    pub fn pair_count(&self) -> usize {
        self.count.iter().map(|&c| c as usize).sum()
    }

    /// Length of a buffer with one value per slot ([`PairLists::per_slot`]).
    pub fn slot_count(&self) -> usize {
        self.j.len()
    }

    /// The values of `buffer` (one per slot, [`PairLists::slot_count`] long)
    /// that line up with `of(i)`.
    #[inline]
    pub fn per_slot<'a, T>(&self, buffer: &'a [T], i: usize) -> &'a [T] {
        let start = self.offsets[i] as usize;
        &buffer[start..start + self.count[i] as usize]
    }

    /// Calls `f(i, values)` for every query point in parallel, with `values`
    /// the part of `buffer` (one value per slot) that lines up with `of(i)`:
    /// a pass that stores something per pair for later passes of the step.
    pub fn par_fill_per_slot<T: Send>(&self, buffer: &mut [T], f: impl Fn(usize, &mut [T]) + Sync) {
        let mut nothing = vec![(); self.count.len()];
        self.par_fill_per_slot_and_point(buffer, &mut nothing, |i, slots, _| f(i, slots));
    }

    /// [`PairLists::par_fill_per_slot`] over the query points `rows` only
    /// (ascending): a pass that stores something per pair where it changed.
    pub fn par_fill_rows<T: Send>(&self, buffer: &mut [T], rows: &[u32], f: impl Fn(usize, &mut [T]) + Sync) {
        assert_eq!(buffer.len(), self.slot_count(), "one value per slot");
        assert!(rows.windows(2).all(|w| w[0] < w[1]), "rows ascending");
        let mut pieces = Vec::with_capacity(rows.len());
        let (mut rest, mut consumed) = (buffer, 0);
        for &i in rows {
            let i = i as usize;
            let start = self.offsets[i] as usize;
            let (_, from_start) = rest.split_at_mut(start - consumed);
            let (piece, tail) = from_start.split_at_mut(self.count[i] as usize);
            pieces.push((i, piece));
            consumed = start + self.count[i] as usize;
            rest = tail;
        }
        pieces.into_par_iter().for_each(|(i, piece)| f(i, piece));
    }

    /// [`PairLists::par_fill_per_slot`] that also writes one value per query
    /// point: `f(i, slot values of i, value of i)`.
    pub fn par_fill_per_slot_and_point<T: Send, U: Send>(
        &self,
        buffer: &mut [T],
        per_point: &mut [U],
        f: impl Fn(usize, &mut [T], &mut U) + Sync,
    ) {
        assert_eq!(buffer.len(), self.slot_count(), "one value per slot");
        assert_eq!(per_point.len(), self.count.len(), "one value per query point");
        let n = self.count.len();
        let mut pieces = Vec::with_capacity(n.div_ceil(BLOCK));
        let (mut rest, mut points) = (buffer, per_point);
        for block_start in (0..n).step_by(BLOCK) {
            let block_end = (block_start + BLOCK).min(n);
            let len = (self.offsets[block_end] - self.offsets[block_start]) as usize;
            let (piece, tail) = rest.split_at_mut(len);
            let (point_piece, point_tail) = points.split_at_mut(block_end - block_start);
            pieces.push((block_start, piece, point_piece));
            (rest, points) = (tail, point_tail);
        }
        pieces.into_par_iter().for_each(|(block_start, piece, point_piece)| {
            let base = self.offsets[block_start] as usize;
            for (k, value) in point_piece.iter_mut().enumerate() {
                let i = block_start + k;
                let start = self.offsets[i] as usize - base;
                f(i, &mut piece[start..start + self.count[i] as usize], value);
            }
        });
    }

    /// The exact pairs of consecutive query chunks searched with no skin
    /// ([`super::GridSearch::query_pairs`]), with their distances
    /// |x_query − x_target| computed as [`PairLists::refresh`] computes them.
    pub(super) fn fill_from_chunks(&mut self, chunks: &[super::grid::Chunk], query: PointSet, target: PointSet) {
        super::assemble(chunks, &mut self.offsets, &mut self.j);
        self.count.clear();
        self.count.par_extend(self.offsets.par_windows(2).map(|w| w[1] - w[0]));
        let mut r = std::mem::take(&mut self.r);
        r.resize(self.j.len(), 0.0);
        self.par_fill_per_slot(&mut r, |i, distances| {
            let xi: Vec3 = query.x[i];
            for (r, &j) in distances.iter_mut().zip(self.per_slot(&self.j, i)) {
                *r = (xi - target.x[j as usize]).norm_squared().sqrt();
            }
        });
        self.r = r;
    }

    /// Keeps the candidates of `lists` that lie within max(h_query, h_target).
    pub fn refresh(&mut self, lists: &NeighbourLists, query: PointSet, target: PointSet) {
        let n = lists.len();
        self.offsets.clone_from(&lists.offsets);
        self.count.resize(n, 0);
        let slots = lists.indices.len();
        self.j.resize(slots, 0);
        self.r.resize(slots, 0.0);

        // Split the slot arrays into one disjoint piece per block of query points.
        let mut pieces = Vec::with_capacity(n.div_ceil(BLOCK));
        let (mut j_rest, mut r_rest, mut c_rest) = (&mut self.j[..], &mut self.r[..], &mut self.count[..]);
        for block_start in (0..n).step_by(BLOCK) {
            let block_end = (block_start + BLOCK).min(n);
            let len = (lists.offsets[block_end] - lists.offsets[block_start]) as usize;
            let (jb, jr) = j_rest.split_at_mut(len);
            let (rb, rr) = r_rest.split_at_mut(len);
            let (cb, cr) = c_rest.split_at_mut(block_end - block_start);
            pieces.push((block_start, jb, rb, cb));
            (j_rest, r_rest, c_rest) = (jr, rr, cr);
        }
        pieces.into_par_iter().for_each(|(block_start, jb, rb, cb)| {
            let base = lists.offsets[block_start] as usize;
            for (k, count) in cb.iter_mut().enumerate() {
                let i = block_start + k;
                let (xi, hi): (Vec3, Real) = (query.x[i], query.h[i]);
                let start = lists.offsets[i] as usize - base;
                let mut kept = 0usize;
                for &j in lists.of(i) {
                    let ju = j as usize;
                    let r2 = (xi - target.x[ju]).norm_squared();
                    let reach = hi.max(target.h[ju]);
                    // Write always, advance only for a true pair: no branch to mispredict.
                    jb[start + kept] = j;
                    rb[start + kept] = r2;
                    kept += (r2 < reach * reach) as usize;
                }
                // Square roots only of the pairs kept.
                for r in &mut rb[start..start + kept] {
                    *r = r.sqrt();
                }
                *count = kept as u32;
            }
        });
    }
}
