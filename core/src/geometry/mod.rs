//! Geometry: the shapes bodies are filled from, the sampling lattice and its
//! kernel sums, the simulation domain, the analytic colliders and the boundary
//! particles that sample the scene's walls.

pub mod boundary;
pub mod colliders;
pub mod domain;
pub mod lattice;
pub mod shapes;
