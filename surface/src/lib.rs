//! soak's surfaces (thesis 2.4.1, 6.7, Fig 6.5): a frame's particles become
//! one closed, smoothed mesh per fluid, granular and porous material, carrying
//! the wet look to its vertices (Eq 6.13 on the particles, Eq 6.14 to the
//! vertices). Marching cubes, cleanup, smoothing and interpolation are
//! splashsurf's (`splashsurf_lib`); this crate chooses what each surface wraps
//! and in which colours. It does no I/O: the node runs it off the simulation's
//! thread and writes its meshes to Rerun, ROS 2 and PLY files.

pub mod mesh;
pub mod mesher;
pub mod particles;
pub mod topology;

pub use mesh::SurfaceMesh;
pub use mesher::Mesher;
pub use particles::{surface_materials, Covers, SurfaceMaterial, SurfaceParticles};
pub use topology::Topology;
