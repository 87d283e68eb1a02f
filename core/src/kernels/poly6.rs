//! Poly6 kernel, Eq 2.4: W = 315/(64 π h⁹) (h² − r²)³ for r < h.

use super::{Kernel, PI};
use crate::Real;

#[derive(Clone, Copy, Debug)]
pub struct Poly6 {
    h: Real,
    h2: Real,
    /// 315/(64 π h⁹)
    c: Real,
}

impl Kernel for Poly6 {
    const NAME: &'static str = "poly6";

    fn new(h: Real) -> Self {
        Self { h, h2: h * h, c: 315.0 / (64.0 * PI * h.powi(9)) }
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
        let d = self.h2 - r * r;
        self.c * d * d * d
    }

    #[inline]
    fn dw_dr(&self, r: Real) -> Real {
        if r >= self.h {
            return 0.0;
        }
        let d = self.h2 - r * r;
        -6.0 * self.c * r * d * d
    }

    #[inline]
    fn laplacian(&self, r: Real) -> Real {
        if r >= self.h {
            return 0.0;
        }
        let r2 = r * r;
        -6.0 * self.c * (self.h2 - r2) * (3.0 * self.h2 - 7.0 * r2)
    }
}
