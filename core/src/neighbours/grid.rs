//! Uniform-grid neighbour search: cells of size max support + skin, hashed by
//! Morton code into an open-addressing table, 27-cell queries in parallel.

use super::morton::{cell_of, morton};
use super::{NeighbourLists, NeighbourSearch, PointSet};
use crate::Real;
use rayon::prelude::*;

/// Cell coordinates are clamped here so that neighbouring cells never wrap
/// around the 21-bit Morton range (far-away particles share edge cells).
const CELL_LIMIT: i64 = (1 << 20) - 2;
const EMPTY: u64 = u64::MAX;
/// Query points per parallel task.
const CHUNK: usize = 512;

/// Reusable uniform-grid search (keeps its buffers between calls).
#[derive(Default, Debug)]
pub struct GridSearch {
    keyed: Vec<(u64, u32)>,
    sorted: Vec<u32>,
    table: Vec<(u64, u32, u32)>,
    mask: usize,
    cell_size: Real,
}

impl GridSearch {
    /// Hashes `target` into cells of `cell_size`; [`GridSearch::query`] then
    /// finds neighbours among these points until the next build.
    pub fn build(&mut self, target: PointSet, cell_size: Real) {
        self.cell_size = cell_size;
        let inv = 1.0 / cell_size;
        self.keyed.clear();
        self.keyed.par_extend(target.x.par_iter().enumerate().map(|(i, x)| (morton(clamp(cell_of(x, inv))), i as u32)));
        self.keyed.par_sort_unstable();
        self.sorted.clear();
        self.sorted.extend(self.keyed.iter().map(|&(_, i)| i));

        let cells = self.keyed.chunk_by(|a, b| a.0 == b.0).count();
        let capacity = (2 * cells).next_power_of_two().max(16);
        self.mask = capacity - 1;
        self.table.clear();
        self.table.resize(capacity, (EMPTY, 0, 0));
        let mut start = 0usize;
        for run in self.keyed.chunk_by(|a, b| a.0 == b.0) {
            let key = run[0].0;
            let mut slot = hash(key) & self.mask;
            while self.table[slot].0 != EMPTY {
                slot = (slot + 1) & self.mask;
            }
            self.table[slot] = (key, start as u32, (start + run.len()) as u32);
            start += run.len();
        }
    }

    #[inline]
    fn cell_range(&self, key: u64) -> &[u32] {
        let mut slot = hash(key) & self.mask;
        loop {
            let (k, s, e) = self.table[slot];
            if k == key {
                return &self.sorted[s as usize..e as usize];
            }
            if k == EMPTY {
                return &[];
            }
            slot = (slot + 1) & self.mask;
        }
    }

    fn query_chunk(
        &self,
        query: PointSet,
        target: PointSet,
        exclude_self: bool,
        skin: Real,
        uniform_reach: Option<Real>,
        range: std::ops::Range<usize>,
    ) -> (Vec<u32>, Vec<u32>) {
        let inv = 1.0 / self.cell_size;
        let mut counts = Vec::with_capacity(range.len());
        let mut indices = Vec::with_capacity(range.len() * 32);
        // Query points sorted by cell share their candidates: gather the 27
        // neighbouring cells' points once per cell into flat arrays, then test
        // each query point against them in a tight loop.
        let mut cached_cell = None;
        let mut cand = Candidates::default();
        for i in range {
            let xi = query.x[i];
            let hi = query.h[i];
            let c = clamp(cell_of(&xi, inv));
            if cached_cell != Some(c) {
                cand.clear();
                for dx in -1..=1 {
                    for dy in -1..=1 {
                        for dz in -1..=1 {
                            for &j in self.cell_range(morton([c[0] + dx, c[1] + dy, c[2] + dz])) {
                                cand.push(j, &target.x[j as usize], target.h[j as usize]);
                            }
                        }
                    }
                }
                cached_cell = Some(c);
            }
            // Distances first (a loop the compiler vectorises), then a branch-free
            // compaction: write every candidate, advance only for a pair.
            cand.inside(&xi, hi, skin, uniform_reach);
            let before = indices.len();
            indices.resize(before + cand.j.len(), 0);
            let mut kept = before;
            for (&j, &inside) in cand.j.iter().zip(&cand.keep) {
                indices[kept] = j;
                kept += (inside & !(exclude_self & (j as usize == i))) as usize;
            }
            indices.truncate(kept);
            counts.push((indices.len() - before) as u32);
        }
        (counts, indices)
    }
}

/// Candidate points of one cell's neighbourhood, struct-of-arrays.
#[derive(Default)]
struct Candidates {
    j: Vec<u32>,
    x: Vec<Real>,
    y: Vec<Real>,
    z: Vec<Real>,
    h: Vec<Real>,
    /// Whether each candidate is within reach of the current query point.
    keep: Vec<bool>,
}

impl Candidates {
    /// Fills `keep` for the query point `xi` of support `hi`.
    #[inline]
    fn inside(&mut self, xi: &crate::Vec3, hi: Real, skin: Real, uniform_reach: Option<Real>) {
        self.keep.resize(self.j.len(), false);
        let (x, y, z) = (&self.x[..], &self.y[..], &self.z[..]);
        let keep = &mut self.keep[..x.len()];
        match uniform_reach {
            Some(reach) => {
                let reach2 = reach * reach;
                for k in 0..keep.len() {
                    let (dx, dy, dz) = (xi.x - x[k], xi.y - y[k], xi.z - z[k]);
                    keep[k] = dx * dx + dy * dy + dz * dz < reach2;
                }
            }
            None => {
                let h = &self.h[..x.len()];
                for k in 0..keep.len() {
                    let reach = hi.max(h[k]) + skin;
                    let (dx, dy, dz) = (xi.x - x[k], xi.y - y[k], xi.z - z[k]);
                    keep[k] = dx * dx + dy * dy + dz * dz < reach * reach;
                }
            }
        }
    }

    fn clear(&mut self) {
        self.j.clear();
        self.x.clear();
        self.y.clear();
        self.z.clear();
        self.h.clear();
    }

    #[inline]
    fn push(&mut self, j: u32, x: &crate::Vec3, h: Real) {
        self.j.push(j);
        self.x.push(x.x);
        self.y.push(x.y);
        self.z.push(x.z);
        self.h.push(h);
    }
}

impl NeighbourSearch for GridSearch {
    fn search(&mut self, query: PointSet, target: PointSet, exclude_self: bool, skin: Real, out: &mut NeighbourLists) {
        let max_h = |s: PointSet| s.h.iter().copied().fold(0.0, Real::max);
        let cell_size = (max_h(query).max(max_h(target)) + skin).max(Real::MIN_POSITIVE);
        self.build(target, cell_size);
        self.query(query, target, exclude_self, skin, out);
    }
}

impl GridSearch {
    /// Neighbours in the points of the last [`GridSearch::build`] (`target` must be
    /// those points) within max(hi, hj) + `skin`; the cell size must cover that reach.
    pub fn query(&self, query: PointSet, target: PointSet, exclude_self: bool, skin: Real, out: &mut NeighbourLists) {
        out.clear();
        if query.x.is_empty() {
            return;
        }
        let n = query.x.len();
        let uniform_reach = uniform_h(query, target).map(|h| h + skin);
        let this = self;
        let chunks: Vec<(Vec<u32>, Vec<u32>)> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let range = c * CHUNK..((c + 1) * CHUNK).min(n);
                this.query_chunk(query, target, exclude_self, skin, uniform_reach, range)
            })
            .collect();
        out.indices.reserve(chunks.iter().map(|c| c.1.len()).sum());
        for (counts, indices) in chunks {
            let mut at = 0usize;
            for count in counts {
                out.push_list(&indices[at..at + count as usize]);
                at += count as usize;
            }
        }
    }
}

/// The common support radius when every query and target point has the same one.
fn uniform_h(query: PointSet, target: PointSet) -> Option<Real> {
    let first = *query.h.first()?;
    let same = |s: &[Real]| s.iter().all(|&h| h == first);
    (same(query.h) && same(target.h)).then_some(first)
}

#[inline]
fn clamp(c: [i64; 3]) -> [i64; 3] {
    c.map(|v| v.clamp(-CELL_LIMIT, CELL_LIMIT))
}

#[inline]
fn hash(key: u64) -> usize {
    (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 17) as usize
}
