use super::properties::{gradient_sum_error, kernel_errors, normalisation_error};
use super::*;
use proptest::prelude::*;

fn check_all<K: Kernel>(h: Real, normalisation_tol: Real) {
    let e = kernel_errors::<K>(h, 60);
    assert!(e.normalisation < normalisation_tol, "{} integrates to 1 ± {}", K::NAME, e.normalisation);
    assert!(e.gradient_sum < 1e-12, "{} gradient sum {}", K::NAME, e.gradient_sum);
    assert!(e.symmetry < 1e-12, "{} symmetry {}", K::NAME, e.symmetry);
    assert!(e.derivative < 1e-5, "{} dW/dr vs differences {}", K::NAME, e.derivative);
    assert!(e.laplacian < 1e-4, "{} Laplacian vs differences {}", K::NAME, e.laplacian);
    assert!(e.min_value >= 0.0, "{} goes negative: {}", K::NAME, e.min_value);
}

#[test]
fn poly6_properties() {
    check_all::<Poly6>(0.04, 2e-3);
}

#[test]
fn spiky_properties() {
    check_all::<Spiky>(0.04, 2e-3);
}

#[test]
fn cubic_spline_properties() {
    check_all::<CubicSpline>(0.04, 2e-3);
}

#[test]
fn wendland_c2_properties() {
    check_all::<WendlandC2>(0.04, 2e-3);
}

#[test]
fn solver_kernels_are_named_after_their_kernels() {
    for &k in SolverKernel::ALL {
        assert_eq!(SolverKernel::from_name(k.name()), Ok(k));
    }
    assert_eq!(SolverKernel::CubicSpline.name(), CubicSpline::NAME);
    let e = SolverKernel::from_name("gauss").unwrap_err();
    assert!(e.contains("poly6, cubic_spline, wendland_c2"), "{e}");
}

#[test]
fn viscosity_kernel_properties() {
    // The 1/r singularity at the origin makes the midpoint rule converge slowly.
    check_all::<ViscosityKernel>(0.04, 2e-2);
    assert!(ViscosityKernel::new(1.0).laplacian(0.5) > 0.0);
}

#[test]
fn kernels_vanish_outside_support() {
    for r in [1.0, 1.0001, 2.0] {
        assert_eq!(Poly6::new(1.0).w(r), 0.0);
        assert_eq!(Spiky::new(1.0).w(r), 0.0);
        assert_eq!(CubicSpline::new(1.0).w(r), 0.0);
        assert_eq!(WendlandC2::new(1.0).w(r), 0.0);
        assert_eq!(ViscosityKernel::new(1.0).w(r), 0.0);
        assert_eq!(Spiky::new(1.0).dw_dr(r), 0.0);
    }
}

#[test]
fn averaged_kernel_is_symmetric_in_the_pair() {
    let (hi, hj, r) = (0.03, 0.05, 0.02);
    assert_eq!(averaged_w(&Poly6::new(hi), hj, r), averaged_w(&Poly6::new(hj), hi, r));
    let x = Vec3::new(0.01, 0.012, -0.005);
    let gij = averaged_gradient(&Spiky::new(hi), hj, &x, x.norm());
    let gji = averaged_gradient(&Spiky::new(hj), hi, &-x, x.norm());
    assert_eq!(gij, -gji);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn normalisation_holds_for_any_support(h in 0.001f64..10.0) {
        let h = h as Real;
        prop_assert!(normalisation_error::<Poly6>(h, 40) < 5e-3);
        prop_assert!(normalisation_error::<Spiky>(h, 40) < 5e-3);
        prop_assert!(normalisation_error::<CubicSpline>(h, 40) < 5e-3);
        prop_assert!(normalisation_error::<WendlandC2>(h, 40) < 5e-3);
    }

    #[test]
    fn gradient_is_antisymmetric(x in -1.0f64..1.0, y in -1.0f64..1.0, z in -1.0f64..1.0, h in 0.5f64..3.0) {
        let d = Vec3::new(x as Real, y as Real, z as Real);
        let r = d.norm();
        let (s, p) = (Spiky::new(h as Real), Poly6::new(h as Real));
        prop_assert_eq!(s.gradient(&d, r), -s.gradient(&-d, r));
        prop_assert_eq!(p.gradient(&d, r), -p.gradient(&-d, r));
    }

    #[test]
    fn gradient_sums_to_zero_on_full_neighbourhood(h in 0.01f64..2.0) {
        prop_assert!(gradient_sum_error::<Spiky>(h as Real) < 1e-12);
        prop_assert!(gradient_sum_error::<CubicSpline>(h as Real) < 1e-12);
        prop_assert!(gradient_sum_error::<WendlandC2>(h as Real) < 1e-12);
    }
}
