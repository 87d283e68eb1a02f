//! Cubic B-spline kernel (Monaghan 1992) written with support radius h
//! (q = r/h): W = 8/(π h³)·(6q³ − 6q² + 1) for q ≤ ½, 8/(π h³)·2(1 − q)³ for q < 1.

use super::{Kernel, PI};
use crate::Real;

#[derive(Clone, Copy, Debug)]
pub struct CubicSpline {
    h: Real,
    inv_h: Real,
    /// 8/(π h³)
    c: Real,
}

impl Kernel for CubicSpline {
    const NAME: &'static str = "cubic_spline";

    fn new(h: Real) -> Self {
        Self { h, inv_h: 1.0 / h, c: 8.0 / (PI * h.powi(3)) }
    }

    #[inline]
    fn support(&self) -> Real {
        self.h
    }

    #[inline]
    fn w(&self, r: Real) -> Real {
        let q = r * self.inv_h;
        if q <= 0.5 {
            self.c * (6.0 * q * q * q - 6.0 * q * q + 1.0)
        } else if q < 1.0 {
            let d = 1.0 - q;
            self.c * 2.0 * d * d * d
        } else {
            0.0
        }
    }

    #[inline]
    fn dw_dr(&self, r: Real) -> Real {
        let q = r * self.inv_h;
        let k = self.c * self.inv_h;
        if q <= 0.5 {
            k * (18.0 * q * q - 12.0 * q)
        } else if q < 1.0 {
            let d = 1.0 - q;
            -k * 6.0 * d * d
        } else {
            0.0
        }
    }

    #[inline]
    fn laplacian(&self, r: Real) -> Real {
        let q = r * self.inv_h;
        let k = self.c * self.inv_h * self.inv_h;
        // W'' + 2W'/r, with W' and W'' in terms of q.
        if q <= 0.5 {
            k * (36.0 * q - 12.0) + 2.0 * k * (18.0 * q - 12.0)
        } else if q < 1.0 {
            let d = 1.0 - q;
            k * 12.0 * d - 2.0 * k * 6.0 * d * d / q
        } else {
            0.0
        }
    }
}
