//! `[output.surface]`: how a frame's particles become surface meshes (thesis
//! 2.4.1, 6.7). The meshing itself is soak-surface's (splashsurf); the scene
//! only says how, in multiples of the particle spacing so that one table
//! suits every resolution. The defaults are chosen by measurement
//! (docs/models.md, "Surfaces").

use crate::params::ranges::{Fraction, OpenUnit, Positive, Ranged, SmallCount, SmoothingRatio};
use serde::{Deserialize, Serialize};

/// `[output.surface]`
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize, crate::params::live::Described)]
#[serde(deny_unknown_fields)]
pub struct SurfaceSpec {
    /// Whether surfaces are made at all (only when an output asks for them:
    /// Rerun, a `/soak/surface` subscriber, `--export-mesh`). Default true.
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Edge of the marching-cubes cells, in particle spacings (> 0). Default 0.5.
    #[serde(default = "default_cube_size")]
    pub cube_size: Ranged<Positive>,
    /// Support radius of the colour-field kernel (Eq 2.8), in particle
    /// spacings, in [1, 4]. Default 2.
    #[serde(default = "default_kernel_radius")]
    pub kernel_radius: Ranged<SmoothingRatio>,
    /// The iso value: the share of the rest density at which the surface
    /// lies, in (0, 1). Default 0.55.
    #[serde(default = "default_iso_threshold")]
    pub iso_threshold: Ranged<OpenUnit>,
    /// Weighted Laplacian smoothing passes over the mesh (splashsurf's feature
    /// weights keep thin parts), whole numbers in [0, 1000]. Default 5.
    #[serde(default = "default_smoothing_iterations")]
    pub smoothing_iterations: Ranged<SmallCount>,
    /// Laplacian smoothing passes over the vertex normals, in [0, 1000]. Default 10.
    #[serde(default = "default_normal_smoothing_iterations")]
    pub normal_smoothing_iterations: Ranged<SmallCount>,
    /// Granular particles wetter than this saturation are meshed (wet and
    /// moist sand); drier ones are drawn as grains (Fig 6.5). In [0, 1]. Default 0.05.
    #[serde(default = "default_wet_sand_saturation")]
    pub wet_sand_saturation: Ranged<Fraction>,
    /// Vertex colours by Eq 6.14 divided by the kernel sum at the vertex
    /// (Shepard), so a surface of one colour keeps it. false: Eq 6.14 as
    /// written, which darkens every vertex by its missing neighbours. Default true.
    #[serde(default = "yes")]
    pub shepard: bool,
}

impl Default for SurfaceSpec {
    fn default() -> Self {
        Self {
            enabled: true,
            cube_size: default_cube_size(),
            kernel_radius: default_kernel_radius(),
            iso_threshold: default_iso_threshold(),
            smoothing_iterations: default_smoothing_iterations(),
            normal_smoothing_iterations: default_normal_smoothing_iterations(),
            wet_sand_saturation: default_wet_sand_saturation(),
            shepard: true,
        }
    }
}

fn yes() -> bool {
    true
}
fn default_cube_size() -> Ranged<Positive> {
    Ranged::new(0.5)
}
fn default_kernel_radius() -> Ranged<SmoothingRatio> {
    Ranged::new(2.0)
}
fn default_iso_threshold() -> Ranged<OpenUnit> {
    Ranged::new(0.55)
}
fn default_smoothing_iterations() -> Ranged<SmallCount> {
    Ranged::new(5.0)
}
fn default_normal_smoothing_iterations() -> Ranged<SmallCount> {
    Ranged::new(10.0)
}
fn default_wet_sand_saturation() -> Ranged<Fraction> {
    Ranged::new(0.05)
}
