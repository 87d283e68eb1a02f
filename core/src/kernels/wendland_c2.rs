//! Wendland's C2 kernel in 3D (Wendland 1995; Dehnen & Aly 2012 for SPH),
//! written with support radius h (q = r/h): W = 21/(2π h³)·(1 − q)⁴(1 + 4q)
//! for q < 1. Positive Fourier transform, so particles do not pair up at
//! large neighbour counts.

use super::{Kernel, PI};
use crate::Real;

#[derive(Clone, Copy, Debug)]
pub struct WendlandC2 {
    h: Real,
    inv_h: Real,
    /// 21/(2π h³)
    c: Real,
}

impl Kernel for WendlandC2 {
    const NAME: &'static str = "wendland_c2";

    fn new(h: Real) -> Self {
        Self { h, inv_h: 1.0 / h, c: 21.0 / (2.0 * PI * h.powi(3)) }
    }

    #[inline]
    fn support(&self) -> Real {
        self.h
    }

    #[inline]
    fn w(&self, r: Real) -> Real {
        let q = r * self.inv_h;
        if q < 1.0 {
            let d = 1.0 - q;
            let d2 = d * d;
            self.c * d2 * d2 * (1.0 + 4.0 * q)
        } else {
            0.0
        }
    }

    #[inline]
    fn dw_dr(&self, r: Real) -> Real {
        let q = r * self.inv_h;
        if q < 1.0 {
            let d = 1.0 - q;
            -20.0 * self.c * self.inv_h * q * d * d * d
        } else {
            0.0
        }
    }

    #[inline]
    fn laplacian(&self, r: Real) -> Real {
        let q = r * self.inv_h;
        if q < 1.0 {
            // W'' + 2W'/r = c/h² (1 − q)² (120 q − 60).
            let d = 1.0 - q;
            self.c * self.inv_h * self.inv_h * d * d * (120.0 * q - 60.0)
        } else {
            0.0
        }
    }
}
