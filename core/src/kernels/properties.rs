//! Numerical property checks of a kernel, shared by the unit tests and the
//! `kernels` validation case: normalisation (Eq 2.3), symmetry, the gradient sum
//! over a full neighbourhood, and the analytic derivatives against finite differences.

use super::Kernel;
use crate::{Real, Vec3};

/// Errors of one kernel; each should be close to 0.
#[derive(Clone, Copy, Debug)]
pub struct KernelErrors {
    /// |∫W dV − 1|, by a midpoint rule on a lattice of spacing h/`resolution`.
    pub normalisation: Real,
    /// |Σ ∇W| / Σ|∇W| over a lattice neighbourhood shifted off-centre.
    pub gradient_sum: Real,
    /// max |W(x) − W(−x)| + |∇W(x) + ∇W(−x)|, relative to W(0)-scale.
    pub symmetry: Real,
    /// max |dW/dr − central difference| / max |dW/dr|.
    pub derivative: Real,
    /// max |∇²W − (W'' + 2W'/r) by differences| / max |∇²W| on (0.05h, 0.95h).
    pub laplacian: Real,
    /// Smallest W(r) on [0, h) (negative means the kernel goes negative).
    pub min_value: Real,
}

/// Evaluates all property errors of `K` at support `h`.
pub fn kernel_errors<K: Kernel>(h: Real, resolution: usize) -> KernelErrors {
    let k = K::new(h);
    KernelErrors {
        normalisation: normalisation_error::<K>(h, resolution),
        gradient_sum: gradient_sum_error::<K>(h),
        symmetry: symmetry_error::<K>(h),
        derivative: derivative_error::<K>(h),
        laplacian: laplacian_error::<K>(h),
        min_value: (0..1000).map(|i| k.w(h * (i as Real + 0.5) / 1000.0)).fold(Real::INFINITY, Real::min),
    }
}

/// |Σ W dV − 1| on a cell-centred lattice (avoids the origin, where the
/// viscosity kernel is singular).
pub fn normalisation_error<K: Kernel>(h: Real, resolution: usize) -> Real {
    let kernel = K::new(h);
    let dx = 2.0 * h / resolution as Real;
    let dv = dx * dx * dx;
    let mut sum = 0.0;
    for i in 0..resolution {
        let x = -h + (i as Real + 0.5) * dx;
        for j in 0..resolution {
            let y = -h + (j as Real + 0.5) * dx;
            for k in 0..resolution {
                let z = -h + (k as Real + 0.5) * dx;
                sum += kernel.w((x * x + y * y + z * z).sqrt()) * dv;
            }
        }
    }
    (sum - 1.0).abs()
}

/// Gradient sum of a particle on a lattice site over the full lattice
/// neighbourhood of spacing h/4 around it, relative to Σ|∇W|. A symmetric
/// neighbourhood sums to zero, so what remains is round-off.
pub fn gradient_sum_error<K: Kernel>(h: Real) -> Real {
    let kernel = K::new(h);
    let dx = h / 4.0;
    let n = 5i32;
    let xi = Vec3::zeros();
    let mut sum = Vec3::zeros();
    let mut norm = 0.0;
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let xj = Vec3::new(i as Real, j as Real, k as Real) * dx;
                let d = xi - xj;
                let r = d.norm();
                let g = kernel.gradient(&d, r);
                sum += g;
                norm += g.norm();
            }
        }
    }
    sum.norm() / norm.max(Real::MIN_POSITIVE)
}

fn symmetry_error<K: Kernel>(h: Real) -> Real {
    let k = K::new(h);
    let scale = k.w(0.1 * h).abs().max(Real::MIN_POSITIVE);
    let mut worst: Real = 0.0;
    for i in 1..200 {
        let t = i as Real * 0.37;
        let x = Vec3::new(t.sin(), (1.3 * t).cos(), (0.7 * t).sin()) * (h * i as Real / 200.0);
        let r = x.norm();
        let dw = (k.w(r) - k.w((-x).norm())).abs();
        let dg = (k.gradient(&x, r) + k.gradient(&-x, r)).norm() * h;
        worst = worst.max((dw + dg) / scale);
    }
    worst
}

fn derivative_error<K: Kernel>(h: Real) -> Real {
    let k = K::new(h);
    let eps = 1e-6 * h;
    let mut worst: Real = 0.0;
    let mut scale: Real = 0.0;
    for i in 1..100 {
        let r = h * (0.05 + 0.9 * i as Real / 100.0);
        let fd = (k.w(r + eps) - k.w(r - eps)) / (2.0 * eps);
        worst = worst.max((k.dw_dr(r) - fd).abs());
        scale = scale.max(k.dw_dr(r).abs());
    }
    worst / scale.max(Real::MIN_POSITIVE)
}

fn laplacian_error<K: Kernel>(h: Real) -> Real {
    let k = K::new(h);
    let eps = 1e-5 * h;
    let mut worst: Real = 0.0;
    let mut scale: Real = 0.0;
    for i in 1..100 {
        let r = h * (0.05 + 0.9 * i as Real / 100.0);
        // Avoid the cubic spline's kink at q = 1/2, where W'' jumps.
        if (r / h - 0.5).abs() < 2e-3 {
            continue;
        }
        let w2 = (k.dw_dr(r + eps) - k.dw_dr(r - eps)) / (2.0 * eps);
        let fd = w2 + 2.0 * k.dw_dr(r) / r;
        worst = worst.max((k.laplacian(r) - fd).abs());
        scale = scale.max(k.laplacian(r).abs());
    }
    worst / scale.max(Real::MIN_POSITIVE)
}
