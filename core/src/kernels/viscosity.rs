//! Viscosity kernel, Eq 3.17 (Müller et al. 2003):
//! W = 15/(2π h³) (−r³/(2h³) + r²/h² + h/(2r) − 1) for 0 < r < h.
//! Its Laplacian 45/(π h⁶)(h − r) is positive everywhere, which keeps a
//! viscosity force from accelerating particles apart.

use super::{Kernel, PI};
use crate::Real;

#[derive(Clone, Copy, Debug)]
pub struct ViscosityKernel {
    h: Real,
    /// 15/(2π h³)
    c: Real,
}

impl Kernel for ViscosityKernel {
    const NAME: &'static str = "viscosity";

    fn new(h: Real) -> Self {
        Self { h, c: 15.0 / (2.0 * PI * h.powi(3)) }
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
        // W is singular at r = 0 (the h/2r term); clamp r to a tiny fraction of h.
        let q = r.max(1e-6 * self.h) / self.h;
        self.c * (-0.5 * q * q * q + q * q + 0.5 / q - 1.0)
    }

    #[inline]
    fn dw_dr(&self, r: Real) -> Real {
        if r >= self.h {
            return 0.0;
        }
        let q = r.max(1e-6 * self.h) / self.h;
        self.c / self.h * (-1.5 * q * q + 2.0 * q - 0.5 / (q * q))
    }

    #[inline]
    fn laplacian(&self, r: Real) -> Real {
        if r >= self.h {
            return 0.0;
        }
        6.0 * self.c / self.h.powi(3) * (self.h - r)
    }
}
