//! `kernels` case: property errors of every kernel (normalisation Eq 2.3,
//! symmetry, gradient sum, derivatives) at the default support h = 1.55 · 0.025 m.

use super::{CaseReport, Check};
use soak_core::kernels::properties::kernel_errors;
use soak_core::kernels::{CubicSpline, Kernel, Poly6, Spiky, ViscosityKernel};
use soak_core::Real;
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

/// The case's negative controls: it has no scene to break, so the broken
/// kernels are written here and must fail the case's own checks.
#[cfg(test)]
mod controls {
    use super::*;

    /// Poly6 off by 1 % in W alone (a wrong normalisation constant).
    #[derive(Clone, Copy)]
    struct Misscaled(Poly6);
    /// Poly6 with its derivative of another kernel (Spiky's).
    #[derive(Clone, Copy)]
    struct WrongDerivative(Poly6, Spiky);

    impl Kernel for Misscaled {
        const NAME: &'static str = "misscaled";
        fn new(h: Real) -> Self {
            Self(Poly6::new(h))
        }
        fn support(&self) -> Real {
            self.0.support()
        }
        fn w(&self, r: Real) -> Real {
            1.01 * self.0.w(r)
        }
        fn dw_dr(&self, r: Real) -> Real {
            self.0.dw_dr(r)
        }
        fn laplacian(&self, r: Real) -> Real {
            self.0.laplacian(r)
        }
    }

    impl Kernel for WrongDerivative {
        const NAME: &'static str = "wrong_derivative";
        fn new(h: Real) -> Self {
            Self(Poly6::new(h), Spiky::new(h))
        }
        fn support(&self) -> Real {
            self.0.support()
        }
        fn w(&self, r: Real) -> Real {
            self.0.w(r)
        }
        fn dw_dr(&self, r: Real) -> Real {
            self.1.dw_dr(r)
        }
        fn laplacian(&self, r: Real) -> Real {
            self.0.laplacian(r)
        }
    }

    fn failed(checks: &[Check], what: &str) -> bool {
        checks.iter().any(|c| c.name.ends_with(what) && c.max.is_some_and(|m| c.value.is_nan() || c.value > m))
    }

    #[test]
    fn the_real_kernels_pass_and_broken_ones_fail() {
        assert!(run().passed);
        let h = 1.55 * 0.025;
        let mut checks = Vec::new();
        push::<Misscaled>(&mut checks, h, 2e-3);
        assert!(failed(&checks, "normalisation"), "a 1 % normalisation error must fail");
        let mut checks = Vec::new();
        push::<WrongDerivative>(&mut checks, h, 2e-3);
        assert!(failed(&checks, "derivative"), "a derivative of another kernel must fail");
    }
}
