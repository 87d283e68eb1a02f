//! Z-order (Morton) codes of grid cells.

use crate::{Real, Vec3};
use rayon::prelude::*;

const BIAS: i64 = 1 << 20;
const MASK: i64 = (1 << 21) - 1;

/// Integer cell coordinates of `x` for cells of size `cell`.
#[inline]
pub(crate) fn cell_of(x: &Vec3, inv_cell: Real) -> [i64; 3] {
    [(x.x * inv_cell).floor() as i64, (x.y * inv_cell).floor() as i64, (x.z * inv_cell).floor() as i64]
}

/// Morton code of a cell; coordinates are wrapped into 21 bits each, so cells
/// more than 2²⁰ apart may share a code (they then share a hash bucket, which
/// costs time but never a missed pair: candidates are distance-tested).
#[inline]
pub(crate) fn morton(c: [i64; 3]) -> u64 {
    spread(((c[0] + BIAS) & MASK) as u64)
        | (spread(((c[1] + BIAS) & MASK) as u64) << 1)
        | (spread(((c[2] + BIAS) & MASK) as u64) << 2)
}

#[inline]
fn spread(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | (x << 32)) & 0x1f00000000ffff;
    x = (x | (x << 16)) & 0x1f0000ff0000ff;
    x = (x | (x << 8)) & 0x100f00f00f00f00f;
    x = (x | (x << 4)) & 0x10c30c30c30c30c3;
    x = (x | (x << 2)) & 0x1249249249249249;
    x
}

/// The order that sorts points by the Morton code of their cell, and within a
/// cell by their ids. The key is a point's own, not its place in `x`: any
/// subset of the points (a rank's slab and halo) comes out in the order the
/// whole set does, which keeps every neighbour sum in the same order however
/// the particles are split (`crate::decomposition`).
pub fn zorder_permutation(x: &[Vec3], ids: &[u32], cell_size: Real) -> Vec<u32> {
    let inv = 1.0 / cell_size;
    let mut keyed: Vec<(u64, u32, u32)> =
        x.par_iter().zip(ids).enumerate().map(|(i, (p, &id))| (morton(cell_of(p, inv)), id, i as u32)).collect();
    // Keys are unique (ids are), so a stable sort gives the same order; its
    // merges run through the long sorted runs that last step's order leaves.
    keyed.par_sort();
    keyed.into_par_iter().map(|(_, _, i)| i).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn morton_interleaves_bits() {
        let base = morton([0, 0, 0]);
        assert_eq!(morton([1, 0, 0]) - base, 1);
        assert_eq!(morton([0, 1, 0]) - base, 2);
        assert_eq!(morton([0, 0, 1]) - base, 4);
    }
}
