//! Union–find over particle indices (parents as `u32`), for the rigid sand
//! clusters and the rigid transition bodies. The smaller index is always the
//! root, so the sets and their roots do not depend on the order of the pairs.

/// The root of `i`'s set, halving the path on the way.
pub fn find(parent: &mut [u32], mut i: usize) -> usize {
    while parent[i] as usize != i {
        parent[i] = parent[parent[i] as usize];
        i = parent[i] as usize;
    }
    i
}

/// Joins the sets of `i` and `j`; the smaller root becomes the root.
pub fn union(parent: &mut [u32], i: usize, j: usize) {
    let (a, b) = (find(parent, i), find(parent, j));
    if a != b {
        let (lo, hi) = (a.min(b), a.max(b));
        parent[hi] = lo as u32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_join_under_their_smallest_index_whatever_the_order() {
        for pairs in [[(3, 1), (4, 3), (0, 5)], [(0, 5), (3, 4), (1, 4)]] {
            let mut parent: Vec<u32> = (0..6).collect();
            for (i, j) in pairs {
                union(&mut parent, i, j);
            }
            let roots: Vec<usize> = (0..6).map(|i| find(&mut parent, i)).collect();
            assert_eq!(roots, [0, 1, 2, 1, 1, 0]);
        }
    }
}
