//! Sums that come out the same in any order: values in fixed point, units of
//! 2⁻⁸⁰ in an i128, added as integers. Whatever the thread count and however
//! the particles are split over ranks, the sum is the same integer, so a
//! split run stops its iterations and moves its bodies exactly as one rank.
//! A value below 2⁻⁸⁰ counts as 0; one beyond ±2⁴⁷ saturates (a force of
//! 10¹⁴ N, a relative compression of 10¹⁴: neither happens).

use crate::{Real, Vec3};

const ONE: f64 = (1u128 << 80) as f64;

#[inline]
pub fn fixed(v: Real) -> i128 {
    (crate::real_to_f64(v) * ONE) as i128
}

#[inline]
pub fn unfixed(v: i128) -> Real {
    (v as f64 / ONE) as Real
}

/// A vector's components in fixed point.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FixedVec3(pub [i128; 3]);

impl FixedVec3 {
    #[inline]
    pub fn add(&mut self, v: &Vec3) {
        for k in 0..3 {
            self.0[k] = self.0[k].saturating_add(fixed(v[k]));
        }
    }

    pub fn get(&self) -> Vec3 {
        Vec3::new(unfixed(self.0[0]), unfixed(self.0[1]), unfixed(self.0[2]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_do_not_depend_on_the_order() {
        let values: Vec<Real> = (0..1000).map(|k| ((k * 7919) % 1000) as Real * 1e-3 + 1e-9 * k as Real).collect();
        let forward = values.iter().fold(0i128, |s, &v| s + fixed(v));
        let backward = values.iter().rev().fold(0i128, |s, &v| s + fixed(v));
        assert_eq!(forward, backward);
        let plain: Real = values.iter().sum();
        assert!((unfixed(forward) - plain).abs() < 1e-9 * plain);
    }
}
