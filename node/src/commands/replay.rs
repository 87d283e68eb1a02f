//! `soak replay`: a recording re-simulated and compared frame by frame ([`crate::mcap::replay`]).

use anyhow::Result;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args, Debug)]
pub struct ReplayArgs {
    /// The MCAP recording.
    file: PathBuf,
}

pub fn run(args: ReplayArgs) -> Result<ExitCode> {
    super::stop_quietly_when_stdout_closes();
    let r = crate::mcap::replay::replay(&args.file)?;
    println!(
        "replay of {} (scene {}): {}/{} frames compared, {} particles, largest position difference {:e} m (tolerance 0: bitwise)",
        args.file.display(),
        r.scene,
        r.frames_compared,
        r.frames_recorded,
        r.particles,
        r.max_position_difference_m
    );
    if let Some(note) = &r.truncated {
        println!("note: {note}");
    }
    Ok(if r.max_position_difference_m == 0.0 { ExitCode::SUCCESS } else { ExitCode::from(1) })
}
