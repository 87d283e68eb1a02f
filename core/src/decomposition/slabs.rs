//! Slabs along one axis: rank r owns the particles with cuts[r−1] ≤ x < cuts[r]
//! along `axis` (the first and last slab are open towards the outside).

use crate::{Real, Vec3};

#[derive(Clone, Debug, PartialEq)]
pub struct Slabs {
    pub axis: usize,
    /// The ranks − 1 inner boundaries, increasing, on multiples of the grid cell.
    pub cuts: Vec<Real>,
}

impl Slabs {
    /// Cuts along `axis` on multiples of `cell` that give each of `ranks` about
    /// the same number of the points `x` (every rank computes the same cuts
    /// from the same scene).
    pub fn balanced(x: &[Vec3], ranks: usize, axis: usize, cell: Real) -> Self {
        let mut along: Vec<Real> = x.iter().map(|p| p[axis]).collect();
        along.sort_unstable_by(Real::total_cmp);
        let mut cuts: Vec<Real> = Vec::with_capacity(ranks.saturating_sub(1));
        for r in 1..ranks {
            let quantile = along.get(r * along.len() / ranks).copied().unwrap_or(0.0);
            let snapped = (quantile / cell).round() * cell;
            // Strictly increasing, so that no slab is inverted (an empty one may be).
            let floor = cuts.last().map_or(Real::NEG_INFINITY, |&c| c + cell);
            cuts.push(snapped.max(floor));
        }
        Self { axis, cuts }
    }

    pub fn ranks(&self) -> usize {
        self.cuts.len() + 1
    }

    /// The rank whose slab holds `x`.
    pub fn owner(&self, x: &Vec3) -> usize {
        self.cuts.partition_point(|&c| c <= x[self.axis])
    }

    /// Lower and upper boundary of rank `r`'s slab.
    pub fn range(&self, r: usize) -> (Real, Real) {
        let lower = if r == 0 { Real::NEG_INFINITY } else { self.cuts[r - 1] };
        let upper = self.cuts.get(r).copied().unwrap_or(Real::INFINITY);
        (lower, upper)
    }

    /// The ranks other than `me` whose slab lies within `halo` of `x`.
    pub fn near(&self, x: &Vec3, halo: Real, me: usize) -> impl Iterator<Item = usize> + '_ {
        let along = x[self.axis];
        (0..self.ranks()).filter(move |&r| {
            let (lower, upper) = self.range(r);
            r != me && along >= lower - halo && along < upper + halo
        })
    }

    /// The thinnest inner slab's width (infinite with fewer than three ranks).
    pub fn thinnest(&self) -> Real {
        self.cuts.windows(2).map(|w| w[1] - w[0]).fold(Real::INFINITY, Real::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slabs_split_evenly_on_cells_and_cover_everything() {
        let x: Vec<Vec3> = (0..1000).map(|k| Vec3::new(k as Real * 0.001, 0.0, 0.0)).collect();
        let slabs = Slabs::balanced(&x, 4, 0, 0.05);
        assert_eq!(slabs.cuts, vec![0.25, 0.5, 0.75]);
        let counts = (0..4).map(|r| x.iter().filter(|p| slabs.owner(p) == r).count()).collect::<Vec<_>>();
        assert_eq!(counts, vec![250, 250, 250, 250]);
        assert_eq!(slabs.owner(&Vec3::new(-5.0, 0.0, 0.0)), 0);
        assert_eq!(slabs.owner(&Vec3::new(5.0, 0.0, 0.0)), 3);
        let near: Vec<usize> = slabs.near(&Vec3::new(0.49, 0.0, 0.0), 0.02, 1).collect();
        assert_eq!(near, vec![2], "0.49 is within 0.02 of slab 2 only");
        assert_eq!(Slabs::balanced(&x, 1, 0, 0.05).cuts, Vec::<Real>::new());
    }

    #[test]
    fn crowded_points_still_give_increasing_cuts() {
        let x = vec![Vec3::zeros(); 100];
        let slabs = Slabs::balanced(&x, 3, 1, 0.1);
        assert!(slabs.cuts[1] > slabs.cuts[0], "{:?}", slabs.cuts);
    }
}
