//! Command-line interface (DESIGN.md, "Node contract").

use crate::mcap::{recover, replay};
use crate::{bench, docs, fuzz, play, report, run, scene_arg};
use anyhow::Result;
use clap::{Parser, Subcommand};
use std::path::PathBuf;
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
    Run(run::RunArgs),
    /// List the built-in scenes, or print one as TOML.
    Scenes {
        /// Print this scene's TOML.
        #[arg(long)]
        show: Option<String>,
    },
    /// Run validation cases against their references (all by default).
    Validate {
        /// Cases to run (all when none is named).
        #[arg(value_parser = clap::builder::PossibleValuesParser::new(soak_core::validation::case_names()))]
        cases: Vec<String>,
        /// Write the results as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Also run each case's negative controls (broken variants of its
        /// model); fails when a broken variant passes the case's checks.
        #[arg(long)]
        controls: bool,
    },
    /// Benchmark speed against error (dam break at several resolutions, with a peer).
    Bench(bench::BenchArgs),
    /// Re-simulate a recording from its scene and compare it with the recorded frames.
    Replay {
        /// The MCAP recording.
        file: std::path::PathBuf,
    },
    /// Write the generated reference pages of docs/ (CLI, topics, parameters,
    /// scenes, validation cases) from the code, or check that they match it.
    Docs {
        /// The docs directory.
        #[arg(long, default_value = "docs")]
        out: PathBuf,
        /// Only compare; exit 1 when a page differs from the code.
        #[arg(long)]
        check: bool,
    },
    /// Feed every decoder of outside input (PointCloud2, CDR parameters, scene
    /// files, MCAP) mutated inputs, and report any panic.
    Fuzz(fuzz::FuzzArgs),
    /// Rewrite a damaged recording (a killed run, a full disk) as a complete
    /// file with a summary, keeping every record before the damage.
    Recover {
        /// The damaged MCAP file.
        file: std::path::PathBuf,
        /// Where the repaired file goes (default: FILE.recovered.mcap).
        #[arg(long, short)]
        out: Option<std::path::PathBuf>,
    },
    /// Republish a recording's frames to ROS 2 and/or Rerun at real time (or scaled).
    Play {
        /// The MCAP recording.
        file: std::path::PathBuf,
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
        rerun: crate::rerun_view::RerunTargets,
    },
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
        Command::Run(args) => run::run(args).map(|_| ExitCode::SUCCESS),
        Command::Scenes { show } => {
            stop_quietly_when_stdout_closes();
            match show {
                Some(name) => print!("{}", scene_arg::builtin_text(&name)?),
                None => {
                    let width = soak_core::scene::BUILTIN_SCENES.iter().map(|(n, _)| n.len()).max().unwrap_or(0);
                    for (name, text) in soak_core::scene::BUILTIN_SCENES {
                        let description =
                            soak_core::Scene::parse(text, name).map(|s| s.description).unwrap_or_default();
                        println!("{name:<width$}  {description}");
                    }
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Validate { cases, json, controls } => {
            stop_quietly_when_stdout_closes();
            report::validate(&cases, json.as_deref(), controls)
        }
        Command::Bench(args) => bench::bench(args),
        Command::Play { file, speed, repeat, no_ros, rerun } => {
            let targets = play::PlayTargets { ros: !no_ros, rerun };
            let frames = play::play(&file, speed, repeat, targets)?;
            eprintln!("soak: played {frames} frames");
            Ok(ExitCode::SUCCESS)
        }
        Command::Docs { out, check } => {
            stop_quietly_when_stdout_closes();
            let stale = docs::write_or_check(&out, check)?;
            match (stale.is_empty(), check) {
                (true, _) => println!("{}: every generated page matches the code", out.display()),
                (false, true) => println!("{}: out of date, run `soak docs`: {}", out.display(), stale.join(", ")),
                (false, false) => println!("{}: rewrote {}", out.display(), stale.join(", ")),
            }
            Ok(if check && !stale.is_empty() { ExitCode::from(1) } else { ExitCode::SUCCESS })
        }
        Command::Fuzz(args) => {
            stop_quietly_when_stdout_closes();
            let mut crashed = false;
            for r in fuzz::fuzz(&args)? {
                println!(
                    "fuzz {:?}: {} inputs in {:.1} s ({:.0} per s), {} accepted, {} crashes",
                    r.target,
                    r.inputs,
                    r.seconds,
                    r.inputs as f64 / r.seconds,
                    r.accepted,
                    r.crashes
                );
                crashed |= r.crashes > 0;
            }
            if crashed {
                println!("crashing inputs are in {}", args.crashes.display());
            }
            Ok(if crashed { ExitCode::from(1) } else { ExitCode::SUCCESS })
        }
        Command::Recover { file, out } => {
            stop_quietly_when_stdout_closes();
            let out = out.unwrap_or_else(|| file.with_extension("recovered.mcap"));
            let r = recover::recover(&file, &out)?;
            println!(
                "recovered {} messages on {} channels, {} attachments, {} metadata records from the {} bytes of {} into {}",
                r.messages,
                r.channels,
                r.attachments,
                r.metadata,
                r.input_bytes,
                file.display(),
                out.display()
            );
            match &r.damage {
                Some(damage) => println!("stopped at the damage: {damage}"),
                None if r.finished => println!("the input had no damage"),
                None => println!("the input had no damaged record, but its run never closed it (no summary)"),
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Replay { file } => {
            stop_quietly_when_stdout_closes();
            let r = replay::replay(&file)?;
            println!(
                "replay of {} (scene {}): {}/{} frames compared, {} particles, largest position difference {:e} m (tolerance 0: bitwise)",
                file.display(),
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
