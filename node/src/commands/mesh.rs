//! `soak mesh`: a recording's surfaces as PLY files ([`crate::surface::offline`]).

use anyhow::Result;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args, Debug)]
pub struct MeshArgs {
    /// The MCAP recording (it carries its scene).
    file: PathBuf,
    /// Directory for the PLY files, <material>_<frame, 6 digits>.ply.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Override a value of the recorded scene, e.g. --set output.surface.cube_size=0.4 (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
}

pub fn run(args: MeshArgs) -> Result<ExitCode> {
    let done = crate::surface::offline::mesh_recording(&args.file, &args.out, &args.set)?;
    eprintln!(
        "soak: meshed {} frames into {} files in {} ({:.0} ms a frame)",
        done.frames,
        done.files,
        args.out.display(),
        done.mean_ms
    );
    Ok(ExitCode::SUCCESS)
}
