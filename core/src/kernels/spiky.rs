//! Spiky kernel, Eq 3.16 (Desbrun & Cani 1996): W = 15/(π h⁶) (h − r)³ for r < h.
//! Its gradient does not vanish at the origin, so close pairs repel.

use super::{Kernel, PI};
use crate::Real;

#[derive(Clone, Copy, Debug, Default)]
pub struct Spiky;

impl Kernel for Spiky {
    const NAME: &'static str = "spiky";

    #[inline]
    fn w(r: Real, h: Real) -> Real {
        if r >= h {
            return 0.0;
        }
        let d = h - r;
        15.0 / (PI * h.powi(6)) * d * d * d
    }

    #[inline]
    fn dw_dr(r: Real, h: Real) -> Real {
        if r >= h {
            return 0.0;
        }
        let d = h - r;
        -45.0 / (PI * h.powi(6)) * d * d
    }

    #[inline]
    fn laplacian(r: Real, h: Real) -> Real {
        if r >= h || r <= 0.0 {
            return 0.0;
        }
        // ∇²W = W'' + 2W'/r
        let d = h - r;
        90.0 / (PI * h.powi(6)) * d * (1.0 - d / r)
    }
}
