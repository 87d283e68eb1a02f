//! Cubic B-spline kernel (Monaghan 1992) written with support radius h
//! (q = r/h): W = 8/(π h³)·(6q³ − 6q² + 1) for q ≤ ½, 8/(π h³)·2(1 − q)³ for q < 1.

use super::{Kernel, PI};
use crate::Real;

#[derive(Clone, Copy, Debug, Default)]
pub struct CubicSpline;

impl Kernel for CubicSpline {
    const NAME: &'static str = "cubic_spline";

    #[inline]
    fn w(r: Real, h: Real) -> Real {
        let q = r / h;
        let k = 8.0 / (PI * h.powi(3));
        if q <= 0.5 {
            k * (6.0 * q * q * q - 6.0 * q * q + 1.0)
        } else if q < 1.0 {
            let d = 1.0 - q;
            k * 2.0 * d * d * d
        } else {
            0.0
        }
    }

    #[inline]
    fn dw_dr(r: Real, h: Real) -> Real {
        let q = r / h;
        let k = 8.0 / (PI * h.powi(4));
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
    fn laplacian(r: Real, h: Real) -> Real {
        let q = r / h;
        let k = 8.0 / (PI * h.powi(5));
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
