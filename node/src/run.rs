//! `soak run`: headless simulation with a progress bar and optional PLY export.

use crate::record::{Recorder, CLOCK_TOPIC, CONTROL_TOPIC, PARTICLES_TOPIC, STATS_TOPIC};
use crate::ros::{Frame, RosEnvironment, RosOutputs};
use crate::stats::NodeCounters;
use crate::{cdr, cloud, control_input, ply, scene_arg, stats};
use anyhow::{anyhow, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use soak_core::Simulation;
use soak_msgs::rosgraph_msgs::Clock;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Once;
use std::time::Instant;

#[derive(Args, Debug, Clone)]
pub struct RunArgs {
    /// Built-in scene name or scene TOML file (default: dam_break).
    pub scene: Option<String>,
    /// Simulated seconds to run (default: the scene's solver.end_time_s).
    #[arg(long, allow_hyphen_values = true)]
    pub until: Option<f64>,
    /// Write one PLY file per output frame into this directory.
    #[arg(long)]
    pub export: Option<PathBuf>,
    /// Override a scene value, e.g. --set solver.cfl_factor=0.5 (TOML syntax, repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Record to this MCAP file (default: soak-SCENE-UNIXTIME.mcap here).
    #[arg(long, value_name = "FILE.mcap", conflicts_with = "no_record")]
    pub record: Option<PathBuf>,
    /// Do not record.
    #[arg(long)]
    pub no_record: bool,
    /// Do not start the ROS 2 node.
    #[arg(long)]
    pub no_ros: bool,
    /// Print a diagnostics line every this many simulated seconds.
    #[arg(long, value_name = "SECONDS")]
    pub log_interval: Option<f64>,
}

/// What a run did, for the summary line and tests.
#[derive(Debug, Clone)]
pub struct RunSummary {
    pub steps: u64,
    pub particles: usize,
    pub simulated_s: f64,
    pub wall_s: f64,
    pub frames_written: usize,
    /// The recording, if one was made.
    pub recording: Option<PathBuf>,
    /// Whether Ctrl-C or SIGTERM ended the run early.
    pub interrupted: bool,
}

static INTERRUPTED: AtomicBool = AtomicBool::new(false);
static HANDLER: Once = Once::new();

/// Ctrl-C and SIGTERM end the run at the next step and close the recording.
fn watch_for_interrupts() {
    HANDLER.call_once(|| {
        if let Err(e) = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst)) {
            eprintln!("soak: cannot watch for Ctrl-C ({e}); an interrupted recording will lack its summary");
        }
    });
}

pub fn run(args: RunArgs) -> Result<RunSummary> {
    let name = args.scene.as_deref().unwrap_or(scene_arg::DEFAULT_SCENE);
    let scene = scene_arg::load(name, &args.set)?;
    let until = match args.until {
        Some(t) if t.is_finite() && t > 0.0 => t,
        Some(t) => return Err(anyhow!("--until {t}: must be a positive number of seconds")),
        None => scene.solver.end_time_s.get(),
    };
    let interval = scene.output.interval_s.get();
    let mut sim = scene.instantiate().map_err(|e| anyhow!("invalid scene: {e}"))?;
    let mut recorder = if args.no_record {
        None
    } else {
        let path = args.record.clone().unwrap_or_else(|| default_recording_name(&scene.name));
        let command_line = std::env::args().collect::<Vec<_>>().join(" ");
        let r = Recorder::create(&path, &scene.name, scene.source_file(), scene.source_text(), &command_line)?;
        eprintln!("soak: recording to {}", path.display());
        Some(r)
    };
    let mut counters = NodeCounters::default();
    let mut ros = if args.no_ros { None } else { start_ros() };
    watch_for_interrupts();
    if let Some(dir) = &args.export {
        std::fs::create_dir_all(dir).with_context(|| format!("creating export directory {}", dir.display()))?;
    }
    eprintln!(
        "soak: scene {} ({} particles, {} wall particles), pipeline: {}",
        scene.name,
        sim.particles.len(),
        sim.boundary.len(),
        sim.pipeline().join(" → ")
    );

    let bar = ProgressBar::new((until * 1000.0).round() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} ms simulated, {elapsed_precise} elapsed, ETA {eta} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let start = Instant::now();
    let mut frames = 0usize;
    let mut next_frame = 0.0;
    let mut next_log = 0.0;
    let mut stage_totals = [0.0f64; 8];
    let output = |sim: &Simulation,
                  frames: &mut usize,
                  recorder: &mut Option<Recorder>,
                  ros: &mut Option<RosOutputs>,
                  counters: &mut NodeCounters|
     -> Result<()> {
        if let Some(dir) = &args.export {
            ply::write_frame(dir, *frames, sim)?;
        }
        if recorder.is_some() || ros.is_some() {
            output_frame(sim, recorder.as_mut(), ros.as_mut(), counters)?;
        }
        *frames += 1;
        Ok(())
    };
    let mut interrupted = false;
    while sim.time_s() < until {
        if INTERRUPTED.load(Ordering::SeqCst) {
            interrupted = true;
            eprintln!("soak: interrupted at t = {:.4} s", sim.time_s());
            break;
        }
        if let Some(node) = &ros {
            apply_control_inputs(node, &mut sim, &mut recorder, &mut counters)?;
        }
        if sim.time_s() >= next_frame {
            output(&sim, &mut frames, &mut recorder, &mut ros, &mut counters)?;
            next_frame += interval;
        }
        let d = match sim.step() {
            Ok(d) => d,
            Err(e) => {
                if let Some(r) = recorder {
                    let path = r.finish()?;
                    eprintln!("soak: recording closed: {}", path.display());
                }
                return Err(anyhow!("simulation stopped: {e}"));
            }
        };
        for (total, s) in stage_totals.iter_mut().zip(d.stage_seconds) {
            *total += s;
        }
        if let Some(every) = args.log_interval {
            if d.time_s >= next_log {
                let line = format!(
                    "t {:.4} s step {} dt {:.3e} s: {} particles, max speed {:.3} m/s, compression mean {:.4} % max {:.4} %, KE {:.4e} J, PE {:.4e} J",
                    d.time_s, d.step, d.dt_s, d.particles, d.max_speed_m_s, 100.0 * d.mean_density_error,
                    100.0 * d.max_density_error, d.kinetic_energy_j, d.potential_energy_j
                );
                if bar.is_hidden() {
                    eprintln!("{line}");
                } else {
                    bar.println(line);
                }
                next_log += every;
            }
        }
        if d.step % 20 == 0 {
            bar.set_position((d.time_s * 1000.0) as u64);
            bar.set_message(format!("step {} dt {:.2e} s, {} particles", d.step, d.dt_s, d.particles));
        }
    }
    output(&sim, &mut frames, &mut recorder, &mut ros, &mut counters)?;
    bar.finish_and_clear();
    if let Some(node) = ros.take() {
        if node.dropped > 0 {
            eprintln!("soak: {} frames were not published because the publisher was busy", node.dropped);
        }
    }
    let recording = match recorder {
        Some(r) => {
            let messages = r.messages();
            let path = r.finish()?;
            eprintln!("soak: recorded {messages} messages to {}", path.display());
            Some(path)
        }
        None => None,
    };
    let wall_s = start.elapsed().as_secs_f64();
    let d = sim.diagnostics();
    let summary = RunSummary {
        steps: sim.step_count(),
        particles: sim.particles.len(),
        simulated_s: sim.time_s(),
        wall_s,
        frames_written: if args.export.is_some() { frames } else { 0 },
        recording,
        interrupted,
    };
    eprintln!(
        "soak: {:.3} s simulated in {} steps, {:.1} s wall ({:.2} M particle-steps/s); max speed {:.2} m/s, mean compression {:.3} %",
        summary.simulated_s,
        summary.steps,
        wall_s,
        summary.particles as f64 * summary.steps as f64 / wall_s / 1e6,
        d.max_speed_m_s,
        100.0 * d.mean_density_error
    );
    let stages: Vec<String> = soak_core::behaviours::Stage::ALL
        .iter()
        .zip(stage_totals)
        .filter(|(_, t)| *t > 0.0005 * wall_s)
        .map(|(s, t)| format!("{} {:.0} %", s.name(), 100.0 * t / wall_s))
        .collect();
    eprintln!(
        "soak: time per stage: {}; neighbour lists rebuilt {} times",
        stages.join(", "),
        sim.neighbour_rebuilds()
    );
    if let Some(dir) = &args.export {
        eprintln!("soak: {} PLY frames in {}", summary.frames_written, dir.display());
    }
    Ok(summary)
}

/// One output frame, all messages with the same stamp: recorded, then handed to
/// the ROS publisher (the cloud is built once for both).
pub fn output_frame(
    sim: &Simulation,
    recorder: Option<&mut Recorder>,
    ros: Option<&mut RosOutputs>,
    counters: &mut NodeCounters,
) -> Result<()> {
    let particles = cloud::particle_cloud(sim);
    let clock = Clock { clock: particles.header.stamp };
    if let Some(r) = recorder {
        let time_ns = clock.clock.as_nanos();
        r.write(CLOCK_TOPIC, time_ns, &clock)?;
        r.write_encoded(PARTICLES_TOPIC, time_ns, &cdr::encode_point_cloud(&particles))?;
        counters.recorded_messages = r.messages() + 1;
        r.write(STATS_TOPIC, time_ns, &stats::diagnostics(sim, counters))?;
    }
    if let Some(node) = ros {
        node.offer(Frame { particles, stats: stats::diagnostics(sim, counters), clock });
    }
    Ok(())
}

fn default_recording_name(scene: &str) -> PathBuf {
    let seconds = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
    PathBuf::from(format!("soak-{scene}-{seconds}.mcap"))
}

/// Starts the ROS 2 node; without a usable network the run goes on without it.
fn start_ros() -> Option<RosOutputs> {
    let started = RosEnvironment::from_env().and_then(|env| {
        let node = RosOutputs::start(&env)?;
        eprintln!(
            "soak: ROS 2 node /soak on domain {}{}",
            env.domain_id,
            if env.localhost_only { " (localhost only)" } else { "" }
        );
        Ok(node)
    });
    match started {
        Ok(node) => Some(node),
        Err(e) => {
            eprintln!("soak: running without ROS 2: {e:#}");
            None
        }
    }
}

/// Applies the control clouds that arrived, at this step boundary, and records
/// each accepted one at this boundary's time so that a replay applies it here too.
fn apply_control_inputs(
    node: &RosOutputs,
    sim: &mut Simulation,
    recorder: &mut Option<Recorder>,
    counters: &mut NodeCounters,
) -> Result<()> {
    for input in node.take_control() {
        match input.and_then(|cloud| {
            control_input::parse(&cloud, control_input::DEFAULT_MAX_CONTROL_PARTICLES).map(|c| (cloud, c))
        }) {
            Ok((cloud, control)) => {
                sim.set_external_control(control);
                if let Some(r) = recorder {
                    let time_ns = cloud::header(sim).stamp.as_nanos();
                    r.write_encoded(CONTROL_TOPIC, time_ns, &cdr::encode_point_cloud(&cloud))?;
                }
            }
            Err(reason) => {
                counters.rejected_inputs += 1;
                eprintln!("soak: refused a /soak/control_particles message: {reason}");
            }
        }
    }
    Ok(())
}
