//! soak-core: the simulation core of soak, a unified SPH framework after
//! Lenaerts' thesis (2009). Particles, kernels, neighbour search, behaviours,
//! the staged step pipeline, scenes and validation cases live here.
//!
//! The crate does no I/O and knows nothing of ROS, MCAP or Rerun, so it builds
//! and tests in seconds. SI units throughout; `Real` is `f64` unless the `f32`
//! feature is enabled.

// The derive macros name the crate by its name, inside it as outside.
extern crate self as soak_core;

pub mod behaviours;
pub mod decomposition;
pub mod diagnostics;
pub mod geometry;
pub mod kernels;
pub mod materials;
pub mod neighbours;
pub mod params;
pub mod particles;
pub mod pipeline;
pub mod registry;
pub mod scene;
pub mod simulation;
pub mod solvers;
pub mod sources;
pub mod timestep;
pub mod union_find;

/// Floating-point type of every simulated quantity.
#[cfg(not(feature = "f32"))]
pub type Real = f64;
/// Floating-point type of every simulated quantity.
#[cfg(feature = "f32")]
pub type Real = f32;

/// A 3-vector of `Real`.
pub type Vec3 = nalgebra::Vector3<Real>;

pub use diagnostics::{StepDiagnostics, StepError};
pub use particles::{Particles, Phase};
pub use scene::{Scene, SceneError};
pub use simulation::Simulation;

/// `Real` as `f64` for reports (a no-op unless the `f32` feature is on).
#[inline]
#[allow(clippy::unnecessary_cast)]
pub fn real_to_f64(v: Real) -> f64 {
    v as f64
}
