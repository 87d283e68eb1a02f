//! Rerun streaming (DESIGN.md "Rerun"): `--rerun [URL]` live over gRPC,
//! `--rrd FILE` to a file, both at once through two sinks. The stream sits
//! behind the default-on `rerun` cargo feature; a build without it refuses
//! `--rerun` and `--rrd` with a clear error.

use std::path::PathBuf;

#[cfg(feature = "rerun")]
mod stream;
#[cfg(feature = "rerun")]
pub use stream::{control_positions, RerunSurfaces, RerunView};

/// Where `--rerun` connects when given without a URL.
pub const DEFAULT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

/// Where a run's Rerun stream goes, and how it colours the particles
/// (the options of `soak run` and `soak play`).
#[derive(Clone, Debug, Default, clap::Args)]
pub struct RerunTargets {
    /// Stream to a Rerun viewer (`rerun` starts one; default URL rerun+http://127.0.0.1:9876/proxy).
    #[arg(long = "rerun", value_name = "URL", num_args = 0..=1, default_missing_value = DEFAULT_URL)]
    pub url: Option<String>,
    /// Save the Rerun stream to this file (together with --rerun, both get it).
    #[arg(long, value_name = "FILE.rrd")]
    pub rrd: Option<PathBuf>,
    /// Colour the particles by this float field of /soak/particles (temperature,
    /// pressure, saturation, …) from blue at the frame's lowest value to red at
    /// its highest, instead of their material's colour.
    #[arg(long, value_name = "FIELD")]
    pub colour_by: Option<String>,
}

impl RerunTargets {
    pub fn any(&self) -> bool {
        self.url.is_some() || self.rrd.is_some()
    }
}

#[cfg(not(feature = "rerun"))]
mod stub {
    use super::RerunTargets;
    use anyhow::{anyhow, Result};
    use soak_core::Simulation;
    use soak_msgs::diagnostic_msgs::DiagnosticArray;
    use soak_msgs::sensor_msgs::PointCloud2;

    /// Stands in for the stream in a build without the `rerun` feature: it cannot be opened.
    pub enum RerunView {}

    impl RerunView {
        pub fn open(_: &RerunTargets, _: u32, _: &str, _: &[String], _: &[String]) -> Result<Self> {
            Err(anyhow!("this soak was built without the `rerun` feature: --rerun and --rrd are not available"))
        }
        pub fn log_scene(&self, _: &Simulation) -> Result<()> {
            match *self {}
        }
        pub fn log_frame(&self, _: &PointCloud2, _: &DiagnosticArray) -> Result<()> {
            match *self {}
        }
        pub fn log_control(&self, _: &[[f32; 3]], _: f32) -> Result<()> {
            match *self {}
        }
        pub fn surfaces(&self) -> RerunSurfaces {
            match *self {}
        }
        pub fn finish(self) {
            match self {}
        }
    }

    /// Stands in for the surfaces' stream: never made.
    pub enum RerunSurfaces {}

    impl RerunSurfaces {
        pub fn log(&self, _: &[soak_surface::SurfaceMesh], _: f64, _: Option<i64>) -> Result<()> {
            match *self {}
        }
    }

    pub fn control_positions(_: &Simulation) -> Vec<[f32; 3]> {
        Vec::new()
    }
}
#[cfg(not(feature = "rerun"))]
pub use stub::{control_positions, RerunSurfaces, RerunView};
