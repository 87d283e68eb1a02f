//! Where a spreading crowd of particles ends: the front of a dam break's
//! surge and of a sand deposit, taken so that one particle thrown ahead does
//! not move it.

use soak_core::Real;

/// The largest of `positions` with at least `crowd` others within `gap`
/// behind it; NaN when no position has.
pub fn crowd_edge(positions: impl Iterator<Item = Real>, crowd: usize, gap: Real) -> Real {
    let mut xs: Vec<Real> = positions.collect();
    xs.sort_by(Real::total_cmp);
    (crowd..xs.len()).rev().find(|&k| xs[k] - xs[k - crowd] <= gap).map_or(Real::NAN, |k| xs[k])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_particle_thrown_ahead_is_not_the_front() {
        let crowd: Vec<Real> = (0..20).map(|k| k as Real / 100.0).collect();
        let front = crowd_edge(crowd.iter().copied().chain([1.0]), 5, 0.055);
        assert_eq!(front, 0.19);
        assert!(crowd_edge([0.0, 1.0, 2.0].into_iter(), 5, 0.055).is_nan());
    }
}
