//! Smoothing kernels W(r, h) with compact support h (the thesis' h is the
//! support radius: W = 0 for r ≥ h).
//!
//! - [`Poly6`] (Eq 2.4, Müller et al. 2003): density.
//! - [`Spiky`] (Eq 3.16, Desbrun & Cani 1996): pressure gradient.
//! - [`ViscosityKernel`] (Eq 3.17, Müller et al. 2003): its Laplacian smooths velocity.
//! - [`CubicSpline`] (Monaghan 1992, scaled to support h): general purpose.
//!
//! Multi-resolution pairs use shooting–gathering averaging (Eq 3.20), see
//! [`averaged_w`] and [`averaged_dw_dr`].

mod cubic_spline;
mod poly6;
pub mod properties;
mod spiky;
mod viscosity;

pub use cubic_spline::CubicSpline;
pub use poly6::Poly6;
pub use spiky::Spiky;
pub use viscosity::ViscosityKernel;

use crate::{Real, Vec3};

/// A radially symmetric kernel with compact support `h`.
pub trait Kernel: Copy + Send + Sync + 'static {
    /// Short name used in reports.
    const NAME: &'static str;
    /// W(r, h) for r = |x| ≥ 0.
    fn w(r: Real, h: Real) -> Real;
    /// dW/dr at r; the gradient is `dw_dr · x / r`.
    fn dw_dr(r: Real, h: Real) -> Real;
    /// ∇²W(r, h).
    fn laplacian(r: Real, h: Real) -> Real;

    /// ∇W at offset `x` with |x| = `r` (0 at r = 0, where the kernel is flat or undefined).
    #[inline]
    fn gradient(x: &Vec3, r: Real, h: Real) -> Vec3 {
        if r <= Real::EPSILON * h {
            return Vec3::zeros();
        }
        x * (Self::dw_dr(r, h) / r)
    }
}

/// W(r, hij) = (W(r, hi) + W(r, hj)) / 2 (Eq 3.20); exact single evaluation when hi = hj.
#[inline]
pub fn averaged_w<K: Kernel>(r: Real, hi: Real, hj: Real) -> Real {
    if hi == hj {
        K::w(r, hi)
    } else {
        0.5 * (K::w(r, hi) + K::w(r, hj))
    }
}

/// dW/dr averaged like Eq 3.20.
#[inline]
pub fn averaged_dw_dr<K: Kernel>(r: Real, hi: Real, hj: Real) -> Real {
    if hi == hj {
        K::dw_dr(r, hi)
    } else {
        0.5 * (K::dw_dr(r, hi) + K::dw_dr(r, hj))
    }
}

/// Averaged gradient ∇W(x, hij) (Eq 3.20); antisymmetric in x for any hi, hj.
#[inline]
pub fn averaged_gradient<K: Kernel>(x: &Vec3, r: Real, hi: Real, hj: Real) -> Vec3 {
    if r <= Real::EPSILON * hi.min(hj) {
        return Vec3::zeros();
    }
    x * (averaged_dw_dr::<K>(r, hi, hj) / r)
}

/// Averaged Laplacian ∇²W(r, hij) (Eq 3.20).
#[inline]
pub fn averaged_laplacian<K: Kernel>(r: Real, hi: Real, hj: Real) -> Real {
    if hi == hj {
        K::laplacian(r, hi)
    } else {
        0.5 * (K::laplacian(r, hi) + K::laplacian(r, hj))
    }
}

const PI: Real = std::f64::consts::PI as Real;

#[cfg(test)]
mod tests;
