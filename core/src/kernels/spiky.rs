//! Spiky kernel, Eq 3.16 (Desbrun & Cani 1996): W = 15/(π h⁶) (h − r)³ for r < h.
//! Its gradient does not vanish at the origin, so close pairs repel.

use super::{Kernel, PI};
use crate::Real;

#[derive(Clone, Copy, Debug)]
pub struct Spiky {
    h: Real,
    /// 15/(π h⁶)
    c: Real,
}

impl Kernel for Spiky {
    const NAME: &'static str = "spiky";

    fn new(h: Real) -> Self {
        Self { h, c: 15.0 / (PI * h.powi(6)) }
    }

    #[inline]
    fn support(&self) -> Real {
        self.h
    }

    #[inline]
    fn w(&self, r: Real) -> Real {
        if r >= self.h {
            return 0.0;
        }
        let d = self.h - r;
        self.c * d * d * d
    }

    #[inline]
    fn dw_dr(&self, r: Real) -> Real {
        if r >= self.h {
            return 0.0;
        }
        let d = self.h - r;
        -3.0 * self.c * d * d
    }

    #[inline]
    fn laplacian(&self, r: Real) -> Real {
        if r >= self.h || r <= 0.0 {
            return 0.0;
        }
        // ∇²W = W'' + 2W'/r
        let d = self.h - r;
        6.0 * self.c * d * (1.0 - d / r)
    }
}
