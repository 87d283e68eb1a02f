//! `kernels` case: property errors of every kernel (normalisation Eq 2.3,
//! symmetry, gradient sum, derivatives) at the default support h = 1.55 · 0.025 m.

use super::{CaseReport, Check};
use crate::kernels::properties::kernel_errors;
use crate::kernels::{CubicSpline, Kernel, Poly6, Spiky, ViscosityKernel};
use crate::Real;
use std::time::Instant;

pub fn run() -> CaseReport {
    let start = Instant::now();
    let h = 1.55 * 0.025;
    let mut checks = Vec::new();
    push::<Poly6>(&mut checks, h, 2e-3);
    push::<Spiky>(&mut checks, h, 2e-3);
    push::<CubicSpline>(&mut checks, h, 2e-3);
    // The viscosity kernel's 1/r singularity slows the quadrature's convergence.
    push::<ViscosityKernel>(&mut checks, h, 2e-2);
    CaseReport::from_checks(
        "kernels",
        0,
        0,
        start.elapsed().as_secs_f64(),
        "∫W dV = 1 (midpoint rule, h/40), Σ∇W = 0 on a full neighbourhood, W even, ∇W odd, W' and ∇²W = differences"
            .into(),
        checks,
    )
}

fn push<K: Kernel>(checks: &mut Vec<Check>, h: Real, normalisation_tol: Real) {
    let e = kernel_errors::<K>(h, 80);
    let name = |what: &str| format!("{}_{what}", K::NAME);
    checks.push(Check::bounded(name("normalisation"), e.normalisation, normalisation_tol));
    checks.push(Check::bounded(name("gradient_sum"), e.gradient_sum, 1e-12));
    checks.push(Check::bounded(name("symmetry"), e.symmetry, 1e-12));
    checks.push(Check::bounded(name("derivative"), e.derivative, 1e-5));
    checks.push(Check::bounded(name("laplacian"), e.laplacian, 1e-4));
    checks.push(Check::bounded(name("negative_part"), (-e.min_value).max(0.0), 0.0));
}
