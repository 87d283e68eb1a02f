//! `soak play`: a recording's frames republished to ROS 2 and Rerun ([`crate::play`]).

use anyhow::Result;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args, Debug)]
pub struct PlayArgs {
    /// The MCAP recording.
    file: PathBuf,
    /// Time scale: 2 plays twice as fast.
    #[arg(long, default_value_t = 1.0)]
    speed: f64,
    /// Start again from the beginning at the end (ROS only).
    #[arg(long = "loop")]
    repeat: bool,
    /// Do not publish to ROS 2.
    #[arg(long)]
    no_ros: bool,
    #[command(flatten)]
    transport: crate::ros::TransportArgs,
    #[command(flatten)]
    rerun: crate::rerun_view::RerunTargets,
    #[command(flatten)]
    grains: crate::grains::GrainArgs,
    /// Make no surfaces from the recorded clouds.
    #[arg(long)]
    no_surface: bool,
}

pub fn run(args: PlayArgs) -> Result<ExitCode> {
    let targets = crate::play::PlayTargets {
        ros: (!args.no_ros).then(|| crate::ros::RosEnvironment::from_env_and(&args.transport)).transpose()?,
        rerun: args.rerun,
        grains: args.grains.grains,
        no_surface: args.no_surface,
    };
    let frames = crate::play::play(&args.file, args.speed, args.repeat, targets)?;
    eprintln!("soak: played {frames} frames");
    Ok(ExitCode::SUCCESS)
}
