//! Uniform-grid neighbour search: cells of size max support + skin, hashed by
//! Morton code into an open-addressing table, 27-cell queries in parallel.

use super::morton::{cell_of, morton};
use super::{NeighbourLists, NeighbourSearch, PairLists, PointSet};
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
    /// The points' coordinates and supports in `sorted` order, so that a
    /// cell's candidates are copied as whole slices.
    sorted_x: Vec<Real>,
    sorted_y: Vec<Real>,
    sorted_z: Vec<Real>,
    sorted_h: Vec<Real>,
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
        // Points the simulation has just put in Z-order of these cells are sorted already.
        if !self.keyed.par_windows(2).all(|w| w[0] <= w[1]) {
            self.keyed.par_sort_unstable();
        }
        self.sorted.clear();
        self.sorted.extend(self.keyed.iter().map(|&(_, i)| i));
        let sorted = &self.sorted;
        let gather = |out: &mut Vec<Real>, coordinate: &(dyn Fn(usize) -> Real + Sync)| {
            out.clear();
            out.par_extend(sorted.par_iter().map(|&i| coordinate(i as usize)));
        };
        gather(&mut self.sorted_x, &|i| target.x[i].x);
        gather(&mut self.sorted_y, &|i| target.x[i].y);
        gather(&mut self.sorted_z, &|i| target.x[i].z);
        gather(&mut self.sorted_h, &|i| target.h[i]);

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

    /// The range of `sorted` that holds the cell's points.
    #[inline]
    fn cell_range(&self, key: u64) -> std::ops::Range<usize> {
        let mut slot = hash(key) & self.mask;
        loop {
            let (k, s, e) = self.table[slot];
            if k == key {
                return s as usize..e as usize;
            }
            if k == EMPTY {
                return 0..0;
            }
            slot = (slot + 1) & self.mask;
        }
    }

    /// The neighbours of the query points `range`, in order: per point its
    /// count, then the neighbour indices.
    fn query_chunk(
        &self,
        query: PointSet,
        exclude_self: bool,
        skin: Real,
        uniform_reach: Option<Real>,
        range: std::ops::Range<usize>,
    ) -> Chunk {
        let inv = 1.0 / self.cell_size;
        let mut out = Chunk { counts: Vec::with_capacity(range.len()), indices: Vec::with_capacity(range.len() * 32) };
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
                            cand.extend(self, self.cell_range(morton([c[0] + dx, c[1] + dy, c[2] + dz])));
                        }
                    }
                }
                cached_cell = Some(c);
            }
            // Distances first (a loop the compiler vectorises) into one bit per
            // candidate, then only the pairs are written, in candidate order.
            cand.inside(&xi, hi, skin, uniform_reach);
            let before = out.indices.len();
            for (word_index, &word) in cand.inside_bits.iter().enumerate() {
                let mut bits = word;
                while bits != 0 {
                    let k = word_index * 64 + bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    let j = cand.j[k];
                    if exclude_self && j as usize == i {
                        continue;
                    }
                    out.indices.push(j);
                }
            }
            let kept = out.indices.len();
            out.counts.push((kept - before) as u32);
        }
        out
    }
}

/// One parallel task's share of a query: its points' neighbour counts and
/// the neighbours in order.
pub(super) struct Chunk {
    pub counts: Vec<u32>,
    pub indices: Vec<u32>,
}

/// Candidate points of one cell's neighbourhood, struct-of-arrays.
#[derive(Default)]
struct Candidates {
    j: Vec<u32>,
    x: Vec<Real>,
    y: Vec<Real>,
    z: Vec<Real>,
    h: Vec<Real>,
    /// Whether each candidate is within reach of the current query point,
    /// one bit per candidate (bit k % 64 of word k / 64).
    inside_bits: Vec<u64>,
}

impl Candidates {
    /// Fills `inside_bits` for the query point `xi` of support `hi`.
    #[inline]
    fn inside(&mut self, xi: &crate::Vec3, hi: Real, skin: Real, uniform_reach: Option<Real>) {
        let n = self.j.len();
        self.inside_bits.clear();
        self.inside_bits.resize(n.div_ceil(64), 0);
        let (x, y, z, h) = (&self.x[..n], &self.y[..n], &self.z[..n], &self.h[..n]);
        // The same sum (x, then y, then z) as `Vec3::norm_squared`, so the
        // test is the one `PairLists::refresh` makes.
        for (word_index, word) in self.inside_bits.iter_mut().enumerate() {
            let start = 64 * word_index;
            for (k, c) in (start..n.min(start + 64)).enumerate() {
                let (dx, dy, dz) = (xi.x - x[c], xi.y - y[c], xi.z - z[c]);
                let reach = match uniform_reach {
                    Some(reach) => reach,
                    None => hi.max(h[c]) + skin,
                };
                *word |= ((dx * dx + dy * dy + dz * dz < reach * reach) as u64) << k;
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

    /// Adds the points `range` of the grid's sorted order.
    #[inline]
    fn extend(&mut self, grid: &GridSearch, range: std::ops::Range<usize>) {
        self.j.extend_from_slice(&grid.sorted[range.clone()]);
        self.x.extend_from_slice(&grid.sorted_x[range.clone()]);
        self.y.extend_from_slice(&grid.sorted_y[range.clone()]);
        self.z.extend_from_slice(&grid.sorted_z[range.clone()]);
        self.h.extend_from_slice(&grid.sorted_h[range]);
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
        let chunks = self.query_chunks(query, target, exclude_self, skin);
        out.fill_from_chunks(&chunks);
    }

    /// [`GridSearch::query`] with no skin, straight into the step's exact
    /// pairs and their distances (what [`PairLists::refresh`] would keep of
    /// candidate lists searched with skin 0 at these positions, bit for bit).
    pub fn query_pairs(&self, query: PointSet, target: PointSet, exclude_self: bool, out: &mut PairLists) {
        let chunks = self.query_chunks(query, target, exclude_self, 0.0);
        out.fill_from_chunks(&chunks, query, target);
    }

    fn query_chunks(&self, query: PointSet, target: PointSet, exclude_self: bool, skin: Real) -> Vec<Chunk> {
        let n = query.x.len();
        let uniform_reach = uniform_h(query, target).map(|h| h + skin);
        (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let range = c * CHUNK..((c + 1) * CHUNK).min(n);
                self.query_chunk(query, exclude_self, skin, uniform_reach, range)
            })
            .collect()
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
