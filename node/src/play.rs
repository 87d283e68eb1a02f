//! `soak play FILE.mcap`: republish a recording's frames at real time (or
//! scaled) to ROS 2 as the node would have published them live, and/or to
//! Rerun (`--rerun [URL]`, `--rrd FILE`) with the same entities as `soak run`.
//! The surfaces are meshed again from the recorded clouds with the recorded
//! scene's `[output.surface]`, by the same mesher thread as a run's, so a run
//! and its replay show the same surface (into an `.rrd` file every frame is
//! meshed; live, the mesher skips frames while busy, as in a run).

use crate::frame::Frame;
use crate::mcap::replay;
use crate::mcap::write::{CLOCK_TOPIC, CONTROL_TOPIC, PARTICLES_TOPIC, STATS_TOPIC, WETNESS_TOPIC};
use crate::rerun_view::{RerunTargets, RerunView};
use crate::ros::{RosEnvironment, RosOutputs};
use crate::surface::worker::{SurfaceJob, SurfaceSinks, SurfaceWorker};
use crate::{cdr, control_input};
use anyhow::{anyhow, Context, Result};
use soak_core::Scene;
use soak_msgs::diagnostic_msgs::DiagnosticArray;
use soak_msgs::rosgraph_msgs::Clock;
use soak_msgs::sensor_msgs::PointCloud2;
use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};

/// Where `soak play` sends the frames.
pub struct PlayTargets {
    /// Where to publish; `None`: not to ROS 2.
    pub ros: Option<RosEnvironment>,
    pub rerun: RerunTargets,
    /// Grains per granular particle, for Rerun and `/soak/grains`, 0: none.
    pub grains: u32,
    /// Make no surfaces (`--no-surface`).
    pub no_surface: bool,
}

/// The messages of one recorded frame (same log time).
#[derive(Default)]
struct Recorded {
    particles: Option<std::sync::Arc<PointCloud2>>,
    wetness: Option<std::sync::Arc<PointCloud2>>,
    stats: Option<DiagnosticArray>,
    clock: Option<Clock>,
    /// Control particles applied at this time (positions), if any arrived.
    control: Option<Vec<[f32; 3]>>,
}

/// Publishes every frame of `path`; `speed` scales time (2 = twice as fast).
/// Returns the number of frames played.
pub fn play(path: &Path, speed: f64, repeat: bool, targets: PlayTargets) -> Result<usize> {
    if !(speed.is_finite() && speed > 0.0) {
        return Err(anyhow!("--speed {speed}: must be a positive number"));
    }
    if targets.ros.is_none() && !targets.rerun.any() {
        return Err(anyhow!("nothing to play to: --no-ros without --rerun or --rrd"));
    }
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let frames = read_frames(&bytes).with_context(|| format!("reading {}", path.display()))?;
    let first =
        *frames.keys().next().ok_or_else(|| anyhow!("{} holds no /soak/particles frame to play", path.display()))?;
    let mut node = match &targets.ros {
        Some(env) => {
            eprintln!("soak: playing {} frames of {} to ROS 2 {}", frames.len(), path.display(), env.describe());
            Some(RosOutputs::start(env, &[])?)
        }
        None => None,
    };
    let scene = replay::recorded_scene(&bytes).and_then(|(text, file)| Scene::parse(&text, &file).ok());
    let sim = scene.as_ref().and_then(|s| s.instantiate().ok());
    let mesher = match (&scene, &sim) {
        (Some(scene), Some(sim)) if !targets.no_surface => crate::surface::mesher(&scene.output.surface, sim),
        _ => None,
    };
    let wrapped = mesher.as_ref().map(crate::surface::wrapped_materials).unwrap_or_default();
    let view = if targets.rerun.any() {
        Some(open_view(scene.as_ref(), sim.as_ref(), &targets.rerun, targets.grains, &wrapped)?)
    } else {
        None
    };
    let surface = match mesher {
        Some(mesher) if view.is_some() || node.is_some() => {
            let sinks = SurfaceSinks {
                rerun: view.as_ref().map(RerunView::surfaces),
                ros: node.as_ref().and_then(RosOutputs::surface_outlet),
                // A file keeps every frame, so every frame is meshed for it.
                export_dir: None,
                record: false,
            };
            let lossless = targets.rerun.rrd.is_some() && targets.rerun.url.is_none();
            Some(SurfaceWorker::start_with(mesher, sinks, 1, lossless, crate::surface::DEFAULT_MESH_SHARE)?)
        }
        _ => None,
    };
    let mut played = 0;
    loop {
        let start = Instant::now();
        for (time_ns, f) in &frames {
            let due = Duration::from_secs_f64((time_ns - first) as f64 * 1e-9 / speed);
            if let Some(wait) = due.checked_sub(start.elapsed()) {
                std::thread::sleep(wait);
            }
            let Some(particles) = &f.particles else { continue };
            let stats = f.stats.clone().unwrap_or_default();
            if let Some(worker) = surface.as_ref().filter(|w| w.wanted()) {
                let step = crate::stats::value(&stats, "step").map(|s| s as i64);
                worker.offer(SurfaceJob { particles: particles.clone(), frame: played, step });
            }
            if let Some(view) = &view {
                view.log_frame(particles, &stats)?;
                if let Some(control) = &f.control {
                    view.log_control(control, 0.02)?;
                }
            }
            if let Some(node) = &mut node {
                let wetness = f.wetness.clone().unwrap_or_else(|| {
                    std::sync::Arc::new(PointCloud2 { header: particles.header.clone(), ..Default::default() })
                });
                let clock = f.clock.unwrap_or(Clock { clock: particles.header.stamp });
                let grains = match targets.grains {
                    n if n > 0 && node.has_grain_listeners() => Some(crate::grains::grains_cloud(particles, n)?),
                    _ => None,
                };
                node.offer_frame(Frame { particles: particles.clone(), wetness, grains, stats, clock });
            }
            played += 1;
        }
        if !repeat || view.is_some() && node.is_none() {
            // A Rerun file or viewer has the whole recording after one pass.
            if let Some(worker) = surface {
                worker.finish();
            }
            if let Some(view) = view {
                view.finish();
            }
            return Ok(played);
        }
    }
}

/// The particle clouds of a recording's frames, in time order.
pub fn recorded_clouds(bytes: &[u8]) -> Result<Vec<std::sync::Arc<PointCloud2>>> {
    Ok(read_frames(bytes)?.into_values().filter_map(|f| f.particles).collect())
}

/// The recorded frames by log time; a truncated file plays as far as it goes.
fn read_frames(bytes: &[u8]) -> Result<BTreeMap<u64, Recorded>> {
    let mut frames: BTreeMap<u64, Recorded> = BTreeMap::new();
    for message in crate::mcap::read::messages(bytes) {
        let Ok(m) = message else { break };
        let frame = frames.entry(m.log_time).or_default();
        match m.topic.as_str() {
            PARTICLES_TOPIC => frame.particles = Some(std::sync::Arc::new(cdr::decode(&m.data)?)),
            WETNESS_TOPIC => frame.wetness = Some(std::sync::Arc::new(cdr::decode(&m.data)?)),
            STATS_TOPIC => frame.stats = Some(cdr::decode(&m.data)?),
            CLOCK_TOPIC => frame.clock = Some(cdr::decode(&m.data)?),
            CONTROL_TOPIC => {
                let cloud: PointCloud2 = cdr::decode(&m.data)?;
                if let Ok(c) = control_input::parse(&cloud, control_input::DEFAULT_MAX_CONTROL_PARTICLES, None) {
                    frame.control = Some(c.x.iter().map(|x| [x.x as f32, x.y as f32, x.z as f32]).collect());
                }
            }
            _ => {}
        }
    }
    // Inputs recorded between frames show with the next frame.
    let mut pending = None;
    for f in frames.values_mut() {
        if f.control.is_some() {
            pending = f.control.take();
        }
        if f.particles.is_some() {
            f.control = pending.take();
        }
    }
    frames.retain(|_, f| f.particles.is_some());
    Ok(frames)
}

/// The Rerun view, with the recorded scene's materials and colliders when the
/// recording carries its scene (any recording by `soak run` does).
fn open_view(
    scene: Option<&Scene>,
    sim: Option<&soak_core::Simulation>,
    targets: &RerunTargets,
    grains: u32,
    wrapped: &[String],
) -> Result<RerunView> {
    let (name, materials) = match scene {
        Some(s) => (s.name.clone(), s.materials.keys().cloned().collect()),
        None => ("recording".to_string(), vec!["particles".to_string()]),
    };
    let view = RerunView::open(targets, grains, &name, &materials, wrapped)?;
    if let Some(sim) = sim {
        view.log_scene(sim)?;
    }
    Ok(view)
}
