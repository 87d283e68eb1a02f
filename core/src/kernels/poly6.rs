//! Poly6 kernel, Eq 2.4: W = 315/(64 π h⁹) (h² − r²)³ for r < h.

use super::{Kernel, PI};
use crate::Real;

#[derive(Clone, Copy, Debug, Default)]
pub struct Poly6;

impl Kernel for Poly6 {
    const NAME: &'static str = "poly6";

    #[inline]
    fn w(r: Real, h: Real) -> Real {
        if r >= h {
            return 0.0;
        }
        let d = h * h - r * r;
        315.0 / (64.0 * PI * h.powi(9)) * d * d * d
    }

    #[inline]
    fn dw_dr(r: Real, h: Real) -> Real {
        if r >= h {
            return 0.0;
        }
        let d = h * h - r * r;
        -945.0 / (32.0 * PI * h.powi(9)) * r * d * d
    }

    #[inline]
    fn laplacian(r: Real, h: Real) -> Real {
        if r >= h {
            return 0.0;
        }
        let (h2, r2) = (h * h, r * r);
        -945.0 / (32.0 * PI * h.powi(9)) * (h2 - r2) * (3.0 * h2 - 7.0 * r2)
    }
}
