//! `soak mesh REC.mcap --out DIR`: meshes every frame of a recording from its
//! `/soak/particles` clouds and its recorded scene, at any `[output.surface]`
//! setting (`--set output.surface.cube_size=0.4`), into the same
//! `<material>_<frame:06>.ply` files `soak run --export-mesh` writes: frame k
//! is the recording's k-th frame, the k-th of the run's `--export`.

use crate::mcap::replay;
use anyhow::{anyhow, Context, Result};
use soak_core::Scene;
use soak_surface::SurfaceParticles;
use std::path::Path;
use std::time::Instant;

/// What meshing a recording did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeshedRecording {
    pub frames: usize,
    pub files: usize,
    /// Mean wall time per frame (ms).
    pub mean_ms: f64,
}

/// Meshes every frame of the recording at `path` into `out`.
pub fn mesh_recording(path: &Path, out: &Path, overrides: &[String]) -> Result<MeshedRecording> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let (text, file) = replay::recorded_scene(&bytes)
        .ok_or_else(|| anyhow!("{} carries no scene, so its materials are unknown", path.display()))?;
    let scene = Scene::parse_with_overrides(&text, &file, overrides).map_err(|e| anyhow!("the recorded scene: {e}"))?;
    let sim = scene.instantiate().map_err(|e| anyhow!("the recorded scene: {e}"))?;
    let mut mesher = super::mesher(&scene.output.surface, &sim).ok_or_else(|| {
        anyhow!(
            "nothing to mesh: the scene has no fluid, granular or porous material, or [output.surface] enabled = false"
        )
    })?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let frames = crate::play::recorded_clouds(&bytes).with_context(|| format!("reading {}", path.display()))?;
    let started = Instant::now();
    let mut done = MeshedRecording::default();
    for (index, cloud) in frames.iter().enumerate() {
        let particles = SurfaceParticles::of_cloud(cloud).with_context(|| format!("frame {index}"))?;
        for mesh in mesher.mesh(&particles).with_context(|| format!("frame {index}"))? {
            crate::ply::write_mesh(out, index, &mesh)?;
            done.files += 1;
        }
        done.frames += 1;
    }
    done.mean_ms = started.elapsed().as_secs_f64() * 1e3 / done.frames.max(1) as f64;
    Ok(done)
}
