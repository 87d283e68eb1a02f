//! Surfaces (thesis 2.4.1, 6.7): the node's side of soak-surface. A run (or a
//! replay of a recording) hands each output frame's particle cloud to the
//! mesher's thread ([`worker`]), which logs `world/surface/<material>` to
//! Rerun, publishes `/soak/surface` ([`markers`]) while some node subscribes,
//! writes `<material>_<frame:06>.ply` with `--export-mesh DIR`, and keeps the
//! markers for the recording with `--record-surface`. `soak mesh` meshes a
//! recording offline ([`offline`]).

pub mod markers;
pub mod offline;
pub mod worker;

use clap::Args;
use soak_core::scene::SurfaceSpec;
use soak_core::Simulation;
use soak_surface::{surface_materials, Covers, Mesher};
use std::path::PathBuf;

/// The surface options of `soak run` and `soak play`.
#[derive(Args, Clone, Debug, Default)]
pub struct SurfaceArgs {
    /// Write each output frame's surface of every fluid, granular and porous
    /// material as DIR/<material>_<frame, 6 digits>.ply (binary PLY, the
    /// frame numbers of --export); every frame is meshed.
    #[arg(long, value_name = "DIR")]
    pub export_mesh: Option<PathBuf>,
    /// Record /soak/surface (visualization_msgs/MarkerArray) in the recording;
    /// every frame is meshed. Off by default: the meshes follow from the clouds.
    #[arg(long)]
    pub record_surface: bool,
    /// Threads of the mesher's own pool (it runs on idle CPU time only).
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..=256))]
    pub mesh_threads: u16,
    /// Make no surfaces, whatever the scene's [output.surface] says.
    #[arg(long)]
    pub no_surface: bool,
}

/// The mesher for a simulation's surface materials, or `None` when the scene
/// turns surfaces off or has nothing to wrap.
pub fn mesher(spec: &SurfaceSpec, sim: &Simulation) -> Option<Mesher> {
    let materials = surface_materials(&sim.materials, spec);
    if !spec.enabled || materials.is_empty() {
        return None;
    }
    let spacing = soak_core::real_to_f64(sim.settings.particle_spacing_m);
    Some(Mesher::new(spec.clone(), spacing, materials))
}

/// The materials whose particles their surface wraps whole (hidden behind it
/// in Rerun's surface tab); sand keeps its particles, its mesh covers the wet part only.
pub fn wrapped_materials(mesher: &Mesher) -> Vec<String> {
    mesher.materials().iter().filter(|m| m.covers == Covers::All).map(|m| m.name.clone()).collect()
}
