//! `soak run`: the simulation loop, with a progress bar; its frames go out
//! through [`crate::outputs`] (PLY, MCAP, ROS 2, Rerun).

use crate::grains::GrainArgs;
use crate::outputs::{OnRecordError, OutputOptions, Outputs};
use crate::rerun_view::RerunTargets;
use crate::ros::{RosEnvironment, TransportArgs};
use crate::scene_arg;
use crate::surface::SurfaceArgs;
use anyhow::{anyhow, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use soak_core::pipeline::Stage;
use soak_core::{Scene, Simulation, StepDiagnostics};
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
    /// When the recording fails (disk full, file size limit): stop the run, or go on without it.
    #[arg(long, value_enum, default_value_t = OnRecordError::Stop)]
    pub on_record_error: OnRecordError,
    /// Do not start the ROS 2 node.
    #[arg(long)]
    pub no_ros: bool,
    #[command(flatten)]
    pub transport: TransportArgs,
    /// Publish the light cloud /soak/particles/live at up to this many clouds
    /// per second of wall time, while some node subscribes to it (0: never).
    #[arg(long, value_name = "HZ", default_value_t = 30.0)]
    pub publish_hz: f64,
    #[command(flatten)]
    pub rerun: RerunTargets,
    #[command(flatten)]
    pub grains: GrainArgs,
    #[command(flatten)]
    pub surface: SurfaceArgs,
    /// Print a diagnostics line every this many simulated seconds.
    #[arg(long, value_name = "SECONDS")]
    pub log_interval: Option<f64>,
    /// Split the run over the ranks of `mpirun -n N soak run … --mpi` (a soak built
    /// with the cargo feature `mpi`); rank 0 is the node and the recorder.
    #[arg(long)]
    pub mpi: bool,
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

/// Whether Ctrl-C or SIGTERM asked the run to end.
pub(crate) fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// Ctrl-C and SIGTERM end the run at the next step and close the recording.
pub(crate) fn watch_for_interrupts() {
    HANDLER.call_once(|| {
        if let Err(e) = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst)) {
            eprintln!("soak: cannot watch for Ctrl-C ({e}); an interrupted recording will lack its summary");
        }
    });
}

pub fn run(args: RunArgs) -> Result<RunSummary> {
    if args.mpi {
        #[cfg(feature = "mpi")]
        return crate::ranks::run_split(args);
        #[cfg(not(feature = "mpi"))]
        return Err(anyhow!(
            "--mpi: this soak was built without MPI; install MPI (scripts/install-mpi.sh) and build it with \
             `cargo build --release -p soak-node --features mpi`"
        ));
    }
    let name = args.scene.as_deref().unwrap_or(scene_arg::DEFAULT_SCENE);
    let scene = scene_arg::load(name, &args.set)?;
    let until = end_time(&args, &scene)?;
    let mut sim = scene.instantiate().map_err(|e| anyhow!("invalid scene: {e}"))?;
    let mut outputs = open_outputs(&args, &scene, &sim)?;
    watch_for_interrupts();
    eprintln!(
        "soak: scene {} ({} particles, {} boundary particles), pipeline: {}",
        scene.name,
        sim.particles.len(),
        sim.boundary.len(),
        sim.pipeline().join(" → ")
    );
    let start = Instant::now();
    // The outputs close once, whether the loop ended or failed.
    let simulated = simulate(&mut sim, &mut outputs, until, args.log_interval)
        .and_then(|progress| outputs.frame(&sim).map(|()| progress));
    let frames_written = outputs.exported_frames();
    let recording = outputs.close()?;
    let progress = simulated?;
    let summary = RunSummary {
        steps: sim.step_count(),
        particles: sim.particles.len(),
        simulated_s: soak_core::real_to_f64(sim.time_s()),
        wall_s: start.elapsed().as_secs_f64(),
        frames_written,
        recording,
        interrupted: progress.interrupted,
    };
    print_summary(&summary, &sim, &progress.stage_seconds);
    if let Some(dir) = &args.export {
        eprintln!("soak: {} PLY frames in {}", summary.frames_written, dir.display());
    }
    Ok(summary)
}

/// `--until`, or the scene's end time; and `--publish-hz` checked.
pub(crate) fn end_time(args: &RunArgs, scene: &Scene) -> Result<f64> {
    if !(args.publish_hz.is_finite() && args.publish_hz >= 0.0) {
        return Err(anyhow!("--publish-hz {}: must be a number ≥ 0", args.publish_hz));
    }
    match args.until {
        Some(t) if t.is_finite() && t > 0.0 => Ok(t),
        Some(t) => Err(anyhow!("--until {t}: must be a positive number of seconds")),
        None => Ok(soak_core::real_to_f64(scene.solver.base.end_time_s.get())),
    }
}

/// The PLY export, the recording, the ROS 2 node and Rerun, as the arguments ask.
pub(crate) fn open_outputs(args: &RunArgs, scene: &Scene, sim: &Simulation) -> Result<Outputs> {
    let record = (!args.no_record).then(|| args.record.clone().unwrap_or_else(|| default_recording_name(&scene.name)));
    let ros = if args.no_ros {
        None
    } else {
        // A middleware asked for and not to be had is an error; a bad environment is said and run without.
        let transport = args.transport.transport()?;
        RosEnvironment::from_env()
            .map(|env| RosEnvironment { transport, ..env })
            .map_err(|e| eprintln!("soak: running without ROS 2: {e:#}"))
            .ok()
    };
    let options = OutputOptions {
        export_dir: args.export.as_deref(),
        record,
        on_record_error: args.on_record_error,
        ros,
        rerun: args.rerun.clone(),
        grains: args.grains.grains,
        surface: args.surface.clone(),
        frame_interval_s: soak_core::real_to_f64(scene.output.interval_s.get()),
        live_hz: args.publish_hz,
    };
    Outputs::open(options, scene, sim)
}

/// What the loop leaves for the summary.
struct Progress {
    /// Wall time per stage over the run (s), in [`Stage::ALL`] order.
    stage_seconds: [f64; Stage::COUNT],
    interrupted: bool,
}

/// Steps until `until` (or an interrupt): inputs applied, outputs ticked,
/// a diagnostics line every `log_interval` simulated seconds.
fn simulate(sim: &mut Simulation, outputs: &mut Outputs, until: f64, log_interval: Option<f64>) -> Result<Progress> {
    let bar = progress_bar(until);
    let mut progress = Progress { stage_seconds: [0.0; Stage::COUNT], interrupted: false };
    let mut next_log = 0.0;
    while soak_core::real_to_f64(sim.time_s()) < until {
        if interrupted() {
            progress.interrupted = true;
            eprintln!("soak: interrupted at t = {:.4} s", sim.time_s());
            break;
        }
        outputs.apply_inputs(sim)?;
        if outputs.paused() {
            std::thread::sleep(std::time::Duration::from_millis(10));
            continue;
        }
        outputs.tick(sim)?;
        let d = sim.step().map_err(|e| anyhow!("simulation stopped: {e}"))?;
        for (total, s) in progress.stage_seconds.iter_mut().zip(d.stage_seconds) {
            *total += s;
        }
        if let Some(every) = log_interval.filter(|_| soak_core::real_to_f64(d.time_s) >= next_log) {
            let line = diagnostics_line(d);
            if bar.is_hidden() {
                eprintln!("{line}");
            } else {
                bar.println(line);
            }
            next_log += every;
        }
        if d.step % 20 == 0 {
            bar.set_position((d.time_s * 1000.0) as u64);
            bar.set_message(format!("step {} dt {:.2e} s, {} particles", d.step, d.dt_s, d.particles));
        }
    }
    bar.finish_and_clear();
    Ok(progress)
}

fn progress_bar(until: f64) -> ProgressBar {
    let bar = ProgressBar::new((until * 1000.0).round() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} ms simulated, {elapsed_precise} elapsed, ETA {eta} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}

/// One `--log-interval` line.
fn diagnostics_line(d: &StepDiagnostics) -> String {
    format!(
        "t {:.4} s step {} dt {:.3e} s: {} particles, max speed {:.3} m/s, compression mean {:.4} % max {:.4} %, KE {:.4e} J, PE {:.4e} J",
        d.time_s,
        d.step,
        d.dt_s,
        d.particles,
        d.max_speed_m_s,
        100.0 * d.mean_density_error,
        100.0 * d.max_density_error,
        d.kinetic_energy_j,
        d.potential_energy_j
    )
}

/// The closing lines: speed in simulated seconds per wall second and
/// particle-steps, and the stages that took the time.
pub(crate) fn print_summary(summary: &RunSummary, sim: &Simulation, stage_seconds: &[f64; Stage::COUNT]) {
    let wall_s = summary.wall_s;
    let d = sim.diagnostics();
    eprintln!(
        "soak: {:.3} s simulated in {} steps, {:.1} s wall ({:.2} s per simulated s, {:.2} M particle-steps/s); max speed {:.2} m/s, mean compression {:.3} %",
        summary.simulated_s,
        summary.steps,
        wall_s,
        wall_s / summary.simulated_s.max(f64::MIN_POSITIVE),
        summary.particles as f64 * summary.steps as f64 / wall_s / 1e6,
        d.max_speed_m_s,
        100.0 * d.mean_density_error
    );
    let stages: Vec<String> = Stage::ALL
        .iter()
        .zip(stage_seconds)
        .filter(|(_, t)| **t > 0.0005 * wall_s)
        .map(|(s, t)| format!("{} {:.0} %", s.name(), 100.0 * t / wall_s))
        .collect();
    eprintln!(
        "soak: time per stage: {}; neighbour lists rebuilt {} times",
        stages.join(", "),
        sim.neighbour_rebuilds()
    );
}

fn default_recording_name(scene: &str) -> PathBuf {
    let seconds = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
    PathBuf::from(format!("soak-{scene}-{seconds}.mcap"))
}
