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
use soak_surface::{Covers, Mesher};
use std::path::PathBuf;

/// The surface options of `soak run` and `soak play`.
#[derive(Args, Clone, Debug)]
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
    /// The share of the wall time the mesher may be busy, in (0, 1], when it
    /// may skip frames (live outputs): it rests between frames to keep to it.
    #[arg(long, value_name = "SHARE", default_value_t = DEFAULT_MESH_SHARE, value_parser = mesh_share)]
    pub mesh_share: f64,
    /// Make no surfaces, whatever the scene's [output.surface] says.
    #[arg(long)]
    pub no_surface: bool,
}

/// The mesher's default share of the wall time (`--mesh-share`), chosen by
/// `soak bench --only surfaces`: docs/models.md.
pub const DEFAULT_MESH_SHARE: f64 = 0.15;

fn mesh_share(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v > 0.0 && v <= 1.0 => Ok(v),
        _ => Err(format!("{text}: the mesher's share of the wall time is a number in (0, 1]")),
    }
}

impl Default for SurfaceArgs {
    fn default() -> Self {
        Self {
            export_mesh: None,
            record_surface: false,
            mesh_threads: 1,
            mesh_share: DEFAULT_MESH_SHARE,
            no_surface: false,
        }
    }
}

/// The mesher for a simulation's surface materials, or `None` when the scene
/// turns surfaces off or has nothing to wrap.
pub fn mesher(spec: &SurfaceSpec, sim: &Simulation) -> Option<Mesher> {
    let mesher = Mesher::of_simulation(spec, sim);
    (spec.enabled && !mesher.materials().is_empty()).then_some(mesher)
}

/// The materials whose particles their surface wraps whole (hidden behind it
/// in Rerun's surface tab); sand keeps its particles, its mesh covers the wet part only.
pub fn wrapped_materials(mesher: &Mesher) -> Vec<String> {
    mesher.materials().iter().filter(|m| m.covers == Covers::All).map(|m| m.name.clone()).collect()
}
