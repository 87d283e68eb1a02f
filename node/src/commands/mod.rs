//! Command-line interface (DESIGN.md, "Node contract"): the `soak` command,
//! one file per subcommand with its arguments and its `run`. `soak run` and
//! `soak bench` keep theirs beside their implementations ([`crate::run`],
//! [`crate::bench`]).

mod docs;
mod fuzz;
mod mesh;
mod play;
mod recover;
mod replay;
mod scenes;
mod validate;

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "soak",
    version,
    about = "Particle simulator for things that get wet (unified SPH after Lenaerts 2009)"
)]
pub struct Cli {
    /// Worker threads (default: all cores).
    #[arg(long, global = true)]
    pub threads: Option<usize>,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run a scene headless (default: the built-in dam_break).
    Run(crate::run::RunArgs),
    /// List the built-in scenes, or print one as TOML.
    Scenes(scenes::ScenesArgs),
    /// Run validation cases against their references (all by default).
    Validate(validate::ValidateArgs),
    /// Benchmark speed against error (dam break at several resolutions, with a peer).
    Bench(crate::bench::BenchArgs),
    /// Re-simulate a recording from its scene and compare it with the recorded frames.
    Replay(replay::ReplayArgs),
    /// Write the generated reference pages of docs/ (CLI, topics, parameters,
    /// scenes, validation cases) from the code, or check that they match it.
    Docs(docs::DocsArgs),
    /// Feed every decoder of outside input (PointCloud2, CDR parameters, scene
    /// files, MCAP) mutated inputs, and report any panic.
    Fuzz(crate::fuzz::FuzzArgs),
    /// Rewrite a damaged recording (a killed run, a full disk) as a complete
    /// file with a summary, keeping every record before the damage.
    Recover(recover::RecoverArgs),
    /// Republish a recording's frames to ROS 2 and/or Rerun at real time (or scaled).
    Play(play::PlayArgs),
    /// Mesh a recording's frames into PLY surfaces, at any [output.surface] setting.
    Mesh(mesh::MeshArgs),
}

/// The whole program: parse the command line, run, report an error once.
pub fn main() -> ExitCode {
    match execute(Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

pub fn execute(cli: Cli) -> Result<ExitCode> {
    // A file that may not grow (RLIMIT_FSIZE) makes the write fail with EFBIG,
    // which the recorder reports, instead of killing the process with SIGXFSZ.
    #[cfg(unix)]
    // SAFETY: sets the disposition of one signal to "ignore"; no handler is involved.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
    if let Some(n) = cli.threads {
        rayon::ThreadPoolBuilder::new().num_threads(n).build_global()?;
    }
    match cli.command {
        Command::Run(args) => crate::run::run(args).map(|_| ExitCode::SUCCESS),
        Command::Scenes(args) => scenes::run(args),
        Command::Validate(args) => validate::run(args),
        Command::Bench(args) => crate::bench::bench(args),
        Command::Replay(args) => replay::run(args),
        Command::Docs(args) => docs::run(args),
        Command::Fuzz(args) => fuzz::run(args),
        Command::Recover(args) => recover::run(args),
        Command::Play(args) => play::run(args),
        Command::Mesh(args) => mesh::run(args),
    }
}

/// Like other Unix tools, the printing commands stop quietly when the reader of
/// their output goes away (`soak scenes | head`): Rust ignores SIGPIPE, so a
/// print would panic instead. Only for commands without network sockets, where
/// a peer closing a connection must stay an error, not a signal.
fn stop_quietly_when_stdout_closes() {
    #[cfg(unix)]
    // SAFETY: restores the default action of one signal; no handler is involved.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}
