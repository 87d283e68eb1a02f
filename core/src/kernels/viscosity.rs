//! Viscosity kernel, Eq 3.17 (Müller et al. 2003):
//! W = 15/(2π h³) (−r³/(2h³) + r²/h² + h/(2r) − 1) for 0 < r < h.
//! Its Laplacian 45/(π h⁶)(h − r) is positive everywhere, which keeps a
//! viscosity force from accelerating particles apart.

use super::{Kernel, PI};
use crate::Real;

#[derive(Clone, Copy, Debug, Default)]
pub struct ViscosityKernel;

impl Kernel for ViscosityKernel {
    const NAME: &'static str = "viscosity";

    #[inline]
    fn w(r: Real, h: Real) -> Real {
        if r >= h {
            return 0.0;
        }
        // W is singular at r = 0 (the h/2r term); clamp r to a tiny fraction of h.
        let r = r.max(1e-6 * h);
        let q = r / h;
        15.0 / (2.0 * PI * h.powi(3)) * (-0.5 * q * q * q + q * q + 0.5 / q - 1.0)
    }

    #[inline]
    fn dw_dr(r: Real, h: Real) -> Real {
        if r >= h {
            return 0.0;
        }
        let r = r.max(1e-6 * h);
        let q = r / h;
        15.0 / (2.0 * PI * h.powi(4)) * (-1.5 * q * q + 2.0 * q - 0.5 / (q * q))
    }

    #[inline]
    fn laplacian(r: Real, h: Real) -> Real {
        if r >= h {
            return 0.0;
        }
        45.0 / (PI * h.powi(6)) * (h - r)
    }
}
