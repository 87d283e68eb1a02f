//! Smoothing kernels W(r, h) with compact support h (the thesis' h is the
//! support radius: W = 0 for r ≥ h).
//!
//! - [`Poly6`] (Eq 2.4, Müller et al. 2003): density.
//! - [`Spiky`] (Eq 3.16, Desbrun & Cani 1996): pressure gradient.
//! - [`ViscosityKernel`] (Eq 3.17, Müller et al. 2003): its Laplacian smooths velocity.
//! - [`CubicSpline`] (Monaghan 1992, scaled to support h): general purpose,
//!   DFSPH's default at h = 2 dx (as SPlisHSPlasH).
//! - [`WendlandC2`] (Wendland 1995): wide supports without pairing.
//!
//! A scene's pressure solver sums densities and gradients with one of the
//! [`SolverKernel`]s (`solver.kernel`); the lattice calibrations (masses, wall
//! volumes) follow it.
//!
//! Multi-resolution pairs use shooting–gathering averaging (Eq 3.20), see
//! [`averaged_w`] and [`averaged_dw_dr`].

mod cubic_spline;
mod poly6;
pub mod properties;
mod spiky;
mod viscosity;
mod wendland_c2;

pub use cubic_spline::CubicSpline;
pub use poly6::Poly6;
pub use spiky::Spiky;
pub use viscosity::ViscosityKernel;
pub use wendland_c2::WendlandC2;

use crate::{Real, Vec3};

/// A radially symmetric kernel with compact support `h`. A value holds the
/// constants for one `h`, so hot loops pay no division or power per pair.
pub trait Kernel: Copy + Send + Sync + 'static {
    /// Short name used in reports.
    const NAME: &'static str;
    /// The kernel of support `h` (> 0).
    fn new(h: Real) -> Self;
    fn support(&self) -> Real;
    /// W(r) for r = |x| ≥ 0.
    fn w(&self, r: Real) -> Real;
    /// dW/dr at r; the gradient is `dw_dr · x / r`.
    fn dw_dr(&self, r: Real) -> Real;
    /// ∇²W(r).
    fn laplacian(&self, r: Real) -> Real;

    /// ∇W at offset `x` with |x| = `r` (0 at r = 0, where the kernel is flat or undefined).
    #[inline]
    fn gradient(&self, x: &Vec3, r: Real) -> Vec3 {
        if r <= Real::EPSILON * self.support() {
            return Vec3::zeros();
        }
        x * (self.dw_dr(r) / r)
    }
}

/// W(r, hij) = (W(r, hi) + W(r, hj)) / 2 (Eq 3.20) for the kernel `ki` of
/// particle i; a single evaluation when hi = hj.
#[inline]
pub fn averaged_w<K: Kernel>(ki: &K, hj: Real, r: Real) -> Real {
    if hj == ki.support() {
        ki.w(r)
    } else {
        0.5 * (ki.w(r) + K::new(hj).w(r))
    }
}

/// dW/dr averaged like Eq 3.20.
#[inline]
pub fn averaged_dw_dr<K: Kernel>(ki: &K, hj: Real, r: Real) -> Real {
    if hj == ki.support() {
        ki.dw_dr(r)
    } else {
        0.5 * (ki.dw_dr(r) + K::new(hj).dw_dr(r))
    }
}

/// Averaged gradient ∇W(x, hij) (Eq 3.20); antisymmetric in x for any hi, hj.
#[inline]
pub fn averaged_gradient<K: Kernel>(ki: &K, hj: Real, x: &Vec3, r: Real) -> Vec3 {
    if r <= Real::EPSILON * ki.support().min(hj) {
        return Vec3::zeros();
    }
    x * (averaged_dw_dr(ki, hj, r) / r)
}

/// The averaged gradient ∇W(x, hij) as a factor of x: dW/dr / r (Eq 3.20), 0
/// at r = 0. Kept per pair, it gives the gradient as `x * factor` for any x.
#[inline]
pub fn averaged_gradient_factor<K: Kernel>(ki: &K, hj: Real, r: Real) -> Real {
    if r <= Real::EPSILON * ki.support().min(hj) {
        return 0.0;
    }
    averaged_dw_dr(ki, hj, r) / r
}

/// Averaged Laplacian ∇²W(r, hij) (Eq 3.20).
#[inline]
pub fn averaged_laplacian<K: Kernel>(ki: &K, hj: Real, r: Real) -> Real {
    if hj == ki.support() {
        ki.laplacian(r)
    } else {
        0.5 * (ki.laplacian(r) + K::new(hj).laplacian(r))
    }
}

/// Declares [`SolverKernel`] from its kernels, one line each: the variant, the
/// kernel type and its default ε = h/dx.
macro_rules! solver_kernels {
    ($($variant:ident => $kernel:ident, $ratio:expr;)*) => {
        /// The kernel a pressure solver sums densities and pressure gradients
        /// with (`[solver] kernel = "<name>"`, the kernel's [`Kernel::NAME`]).
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum SolverKernel {
            $($variant,)*
        }

        impl SolverKernel {
            pub const ALL: &'static [SolverKernel] = &[$(SolverKernel::$variant,)*];

            pub fn name(self) -> &'static str {
                match self {
                    $(SolverKernel::$variant => $kernel::NAME,)*
                }
            }

            /// ε = h/dx of a scene that does not give `smoothing_ratio`.
            pub fn default_smoothing_ratio(self) -> Real {
                match self {
                    $(SolverKernel::$variant => $ratio,)*
                }
            }

            /// Calls `f` with the kernel type monomorphised.
            pub fn dispatch<F: KernelFn>(self, f: F) -> F::Output {
                match self {
                    $(SolverKernel::$variant => f.call::<$kernel>(),)*
                }
            }
        }
    };
}

solver_kernels! {
    Poly6 => Poly6, 1.55;
    CubicSpline => CubicSpline, 2.0;
    WendlandC2 => WendlandC2, 2.0;
}

/// A computation generic over the kernel, run by [`SolverKernel::dispatch`].
pub trait KernelFn {
    type Output;
    fn call<K: Kernel>(self) -> Self::Output;
}

impl SolverKernel {
    /// The kernel of this name, or a message listing the known ones.
    pub fn from_name(name: &str) -> Result<Self, String> {
        Self::ALL.iter().copied().find(|k| k.name() == name).ok_or_else(|| {
            let known: Vec<&str> = Self::ALL.iter().map(|k| k.name()).collect();
            format!("unknown kernel \"{name}\", expected one of {}", known.join(", "))
        })
    }
}

impl<'de> serde::Deserialize<'de> for SolverKernel {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        Self::from_name(&name).map_err(serde::de::Error::custom)
    }
}

impl serde::Serialize for SolverKernel {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

const PI: Real = std::f64::consts::PI as Real;

#[cfg(test)]
mod tests;
