//! Everything a run sends out at its frames — PLY files, the MCAP recording, the
//! ROS 2 topics, the Rerun stream — and the inputs it takes from ROS at its step
//! boundaries.

use crate::frame::Frame;
use crate::live_schedule::LiveSchedule;
use crate::mcap::write::{Recorder, CONTROL_TOPIC, FRAME_MESSAGES, PARAMETERS_TOPIC, SURFACE_TOPIC};
use crate::refusal::{check_parameter_change, Input};
use crate::rerun_view::{self, RerunTargets, RerunView};
use crate::ros::{RosEnvironment, RosOutputs};
use crate::stats::NodeCounters;
use crate::surface::worker::{SurfaceCounters, SurfaceJob, SurfaceSinks, SurfaceWorker};
use crate::surface::{self, SurfaceArgs};
use crate::{cdr, cloud, control_input, grains, ply, stats};
use anyhow::{Context, Result};
use soak_core::params::{ParameterSpec, ParameterValue};
use soak_core::{Scene, Simulation};
use soak_msgs::rcl_interfaces::{Parameter, ParameterEvent, ParameterValue as MsgValue};
use soak_msgs::rosgraph_msgs::Clock;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What a run does when its recording fails (a full disk, a file that may not grow).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum OnRecordError {
    /// Close everything and end the run with the error.
    #[default]
    Stop,
    /// Say why, and go on without recording.
    Continue,
}

/// The inputs [`Outputs::apply_inputs`] applied at one step boundary: what the
/// other ranks of a split run apply too.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Applied {
    pub parameters: Vec<(String, ParameterValue)>,
    /// The control cloud taken (CDR), the last of the boundary's.
    pub control: Option<Vec<u8>>,
}

/// Where a run's frames go, and how often.
pub struct OutputOptions<'a> {
    pub export_dir: Option<&'a Path>,
    /// `None`: no recording.
    pub record: Option<PathBuf>,
    pub on_record_error: OnRecordError,
    /// `None`: no ROS 2 node.
    pub ros: Option<RosEnvironment>,
    pub rerun: RerunTargets,
    /// Grains per granular particle, for Rerun and `/soak/grains` (`--grains`), 0: none.
    pub grains: u32,
    /// Surface meshes: where to, and whether at all.
    pub surface: SurfaceArgs,
    /// Simulated time between frames (PLY, recording, Rerun, ROS), the scene's `output.interval_s`.
    pub frame_interval_s: f64,
    /// `/soak/particles/live` is published at up to this rate of wall time while
    /// someone subscribes (0: never).
    pub live_hz: f64,
}

pub struct Outputs {
    export_dir: Option<PathBuf>,
    /// The mesher's thread, if surfaces are made (stopped before the ROS node:
    /// it holds a way to the node's publisher).
    surface: Option<SurfaceWorker>,
    recorder: Option<Recorder>,
    on_record_error: OnRecordError,
    ros: Option<RosOutputs>,
    rerun: Option<RerunView>,
    counters: NodeCounters,
    frames: usize,
    paused: bool,
    frame_interval_s: f64,
    next_frame_s: f64,
    live: Option<LiveSchedule>,
    /// Grains per granular particle on `/soak/grains` (`--grains`), 0: none.
    grains: u32,
    /// Control points beyond it are refused.
    domain: soak_core::geometry::domain::Domain,
}

impl Outputs {
    pub fn open(options: OutputOptions, scene: &Scene, sim: &Simulation) -> Result<Self> {
        if let Some(dir) = options.export_dir {
            std::fs::create_dir_all(dir).with_context(|| format!("creating export directory {}", dir.display()))?;
        }
        let recorder = match options.record {
            None => None,
            Some(path) => {
                let command_line = std::env::args().collect::<Vec<_>>().join(" ");
                let r = Recorder::create(&path, &scene.name, scene.source_file(), scene.source_text(), &command_line)?;
                eprintln!("soak: recording to {}", path.display());
                Some(r)
            }
        };
        let args = &options.surface;
        let could_show =
            options.rerun.any() || options.ros.is_some() || args.export_mesh.is_some() || args.record_surface;
        let mesher = (!args.no_surface && could_show).then(|| surface::mesher(&scene.output.surface, sim)).flatten();
        let wrapped = mesher.as_ref().map(surface::wrapped_materials).unwrap_or_default();
        let rerun = if options.rerun.any() {
            let materials: Vec<String> = sim.materials.iter().map(|m| m.name.clone()).collect();
            let view = RerunView::open(&options.rerun, options.grains, &scene.name, &materials, &wrapped)?;
            view.log_scene(sim)?;
            Some(view)
        } else {
            None
        };
        let ros = options.ros.and_then(|env| start_ros(&env, &sim.parameters()));
        if let Some(dir) = &args.export_mesh {
            std::fs::create_dir_all(dir).with_context(|| format!("creating mesh directory {}", dir.display()))?;
        }
        let surface = match mesher {
            Some(mesher) => {
                let sinks = SurfaceSinks {
                    rerun: rerun.as_ref().map(RerunView::surfaces),
                    ros: ros.as_ref().and_then(RosOutputs::surface_outlet),
                    export_dir: args.export_mesh.clone(),
                    record: args.record_surface && recorder.is_some(),
                };
                Some(SurfaceWorker::start(mesher, sinks, args.mesh_threads as usize, args.mesh_share)?)
            }
            None => {
                if args.export_mesh.is_some() || args.record_surface {
                    eprintln!("soak: no surface to make: the scene has no fluid, granular or porous material, or [output.surface] enabled = false");
                }
                None
            }
        };
        let grains = options.grains;
        let live = (options.live_hz > 0.0)
            .then(|| LiveSchedule::new(Duration::from_secs_f64(1.0 / options.live_hz), Instant::now()));
        Ok(Self {
            export_dir: options.export_dir.map(Path::to_path_buf),
            surface,
            recorder,
            on_record_error: options.on_record_error,
            ros,
            rerun,
            counters: NodeCounters::default(),
            frames: 0,
            paused: false,
            frame_interval_s: options.frame_interval_s,
            next_frame_s: soak_core::real_to_f64(sim.time_s()),
            live,
            grains,
            domain: sim.domain(),
        })
    }

    /// Whether `solver.paused` is set (the run then stops stepping but keeps serving).
    pub fn paused(&self) -> bool {
        self.paused
    }

    /// What the node has counted (refused inputs, dropped clouds, …).
    pub fn counters(&self) -> &NodeCounters {
        &self.counters
    }

    /// Applies the inputs that arrived — control clouds and parameter changes —
    /// at this step boundary, and records each accepted one at this boundary's
    /// time so that a replay applies it here too. Refused ones are counted by kind.
    pub fn apply_inputs(&mut self, sim: &mut Simulation) -> Result<Applied> {
        let mut applied_inputs = Applied::default();
        let Some(node) = &self.ros else { return Ok(applied_inputs) };
        let (changes, control) = (node.take_parameter_changes(), node.take_control());
        for change in changes {
            let applied = change.and_then(|(name, value)| {
                let unchanged = sim.parameters().iter().any(|p| p.name == name && p.value == value);
                if name == RosOutputs::PAUSED {
                    self.paused = matches!(value, ParameterValue::Bool(true));
                    Ok(None)
                } else if unchanged {
                    // ros2-client re-sets declared values at start-up: nothing to apply or record.
                    Ok(None)
                } else {
                    check_parameter_change(&sim.parameters(), &name, value)?;
                    sim.set_parameter(&name, value).map(|()| Some((name, value))).map_err(crate::refusal::Refusal::from)
                }
            });
            match applied {
                Ok(Some((name, ParameterValue::Double(v)))) => {
                    eprintln!("soak: {name} = {v} from the next step on");
                    applied_inputs.parameters.push((name.clone(), ParameterValue::Double(v)));
                    let event = ParameterEvent {
                        stamp: cloud::header(sim).stamp,
                        node: "/soak".into(),
                        changed_parameters: vec![Parameter {
                            name,
                            value: MsgValue::double(soak_core::real_to_f64(v)),
                        }],
                        ..Default::default()
                    };
                    self.record(|r| r.write(PARAMETERS_TOPIC, event.stamp.as_nanos(), &event))?;
                }
                Ok(_) => {}
                Err(refused) => {
                    self.counters.refused.count(Input::Parameters, refused.kind);
                    eprintln!("soak: refused a parameter change: {refused}");
                }
            }
        }
        for input in control {
            let parsed = input.and_then(|cloud| {
                control_input::parse(&cloud, control_input::DEFAULT_MAX_CONTROL_PARTICLES, Some(&self.domain))
                    .map(|c| (cloud, c))
            });
            match parsed {
                Ok((cloud, control)) => {
                    sim.set_external_control(control);
                    let time_ns = cloud::header(sim).stamp.as_nanos();
                    let encoded = cdr::encode_point_cloud(&cloud);
                    applied_inputs.control = Some(encoded.clone());
                    self.record(|r| r.write_encoded(CONTROL_TOPIC, time_ns, encoded))?;
                }
                Err(refused) => {
                    self.counters.refused.count(Input::ControlParticles, refused.kind);
                    eprintln!("soak: refused a /soak/control_particles message: {refused}");
                }
            }
        }
        Ok(applied_inputs)
    }

    /// At a step boundary: a frame when the output interval of simulated time
    /// has passed, and a live cloud when the live period of wall time has
    /// passed and some node subscribes to it (no cloud is built to go unread).
    pub fn tick(&mut self, sim: &Simulation) -> Result<()> {
        if soak_core::real_to_f64(sim.time_s()) >= self.next_frame_s {
            self.next_frame_s += self.frame_interval_s;
            self.frame(sim)?;
        }
        self.live(sim);
        Ok(())
    }

    /// A live cloud when one is due: built only when the publisher is free, or
    /// counted as dropped.
    fn live(&mut self, sim: &Simulation) {
        let (Some(schedule), Some(node)) = (self.live.as_mut(), self.ros.as_mut()) else { return };
        if !schedule.due(Instant::now()) || !node.has_live_listeners() {
            return;
        }
        if node.idle() {
            node.offer_live(cloud::live_cloud(sim));
            self.counters.live_clouds += 1;
        } else {
            node.skip_live();
        }
    }

    /// Whether a ROS node subscribes to the frame clouds.
    pub fn has_listeners(&self) -> bool {
        self.ros.as_ref().is_some_and(RosOutputs::has_listeners)
    }

    /// Whether a ROS node subscribes to `/soak/particles/live`.
    pub fn has_live_listeners(&self) -> bool {
        self.ros.as_ref().is_some_and(RosOutputs::has_live_listeners)
    }

    /// Frames sent so far (to every output).
    pub fn frames_sent(&self) -> usize {
        self.frames
    }

    /// Live clouds published so far.
    pub fn live_frames(&self) -> u64 {
        self.counters.live_clouds
    }

    /// One output frame everywhere: the cloud is built once and shared.
    pub fn frame(&mut self, sim: &Simulation) -> Result<()> {
        if let Some(dir) = &self.export_dir {
            ply::write_frame(dir, self.frames, sim)?;
        }
        let meshed = self.surface.as_ref().is_some_and(SurfaceWorker::wanted);
        if self.recorder.is_some() || self.ros.is_some() || self.rerun.is_some() || meshed {
            self.record_surfaces()?;
            if let Some(worker) = &self.surface {
                self.counters.surface = worker.counters();
            }
            if let Some(r) = &self.recorder {
                // The stats report the messages recorded, themselves included.
                self.counters.recorded_messages = r.messages() + FRAME_MESSAGES;
            }
            if let Some(node) = &self.ros {
                let dropped = node.dropped();
                (self.counters.dropped_frames, self.counters.dropped_live_clouds) = (dropped.frames, dropped.live);
                self.counters.failed_publishes = node.failed_publishes();
            }
            let mut frame = build_frame(sim, &self.counters);
            if let Some(worker) = self.surface.as_ref().filter(|_| meshed) {
                let step = Some(sim.step_count() as i64);
                worker.offer(SurfaceJob { particles: frame.particles.clone(), frame: self.frames, step });
            }
            if self.grains > 0 && self.ros.as_ref().is_some_and(RosOutputs::has_grain_listeners) {
                frame.grains = Some(grains::grains_cloud(&frame.particles, self.grains)?);
            }
            self.record(|r| r.write_frame(&frame))?;
            if let Some(view) = &self.rerun {
                log_to_rerun(view, sim, &frame)?;
            }
            if let Some(node) = &mut self.ros {
                node.offer_frame(frame);
            }
        }
        self.frames += 1;
        Ok(())
    }

    /// Writes the markers the mesher finished since the last frame into the
    /// recording, each at its own frame's time (`--record-surface`).
    fn record_surfaces(&mut self) -> Result<()> {
        let Some(worker) = &self.surface else { return Ok(()) };
        for (time_ns, markers) in worker.take_recorded() {
            self.record(|r| r.write(SURFACE_TOPIC, time_ns, &markers))?;
        }
        Ok(())
    }

    /// Runs `write` on the recorder, if there is one; a failed recording stops
    /// the run or is dropped with a message, as the user chose.
    fn record(&mut self, write: impl FnOnce(&mut Recorder) -> Result<()>) -> Result<()> {
        let Some(r) = &mut self.recorder else { return Ok(()) };
        let Err(e) = write(r) else { return Ok(()) };
        let path = r.path().display().to_string();
        self.recorder = None;
        match self.on_record_error {
            OnRecordError::Stop => {
                Err(e.context("the recording failed, so the run stops (--on-record-error continue goes on without it)"))
            }
            OnRecordError::Continue => {
                eprintln!("soak: {e:#}; the run goes on without recording to {path}");
                Ok(())
            }
        }
    }

    /// PLY frames written so far.
    /// Simulated time between frames (the scene's `output.interval_s`).
    pub fn frame_interval_s(&self) -> f64 {
        self.frame_interval_s
    }

    pub fn exported_frames(&self) -> usize {
        if self.export_dir.is_some() {
            self.frames
        } else {
            0
        }
    }

    /// Finishes the recording (also after a failed step) and stops the node.
    pub fn close(mut self) -> Result<Option<PathBuf>> {
        if let Some(worker) = self.surface.take() {
            let (counters, recorded) = worker.finish();
            for (time_ns, markers) in recorded {
                self.record(|r| r.write(SURFACE_TOPIC, time_ns, &markers))?;
            }
            if counters.meshed_frames + counters.dropped_frames + counters.failures > 0 {
                say_surfaces(&counters);
            }
        }
        if let Some(view) = self.rerun.take() {
            view.finish();
        }
        if let Some(node) = self.ros.take() {
            if self.counters.live_clouds > 0 {
                eprintln!("soak: published {} live clouds on /soak/particles/live", self.counters.live_clouds);
            }
            let dropped = node.dropped();
            if dropped.frames + dropped.live > 0 {
                eprintln!(
                    "soak: the ROS publisher was busy for {} frames and {} live clouds, which were dropped",
                    dropped.frames, dropped.live
                );
            }
        }
        match self.recorder.take() {
            Some(r) => {
                let messages = r.messages();
                let path = r.finish()?;
                eprintln!("soak: recorded {messages} messages to {}", path.display());
                Ok(Some(path))
            }
            None => Ok(None),
        }
    }
}

/// The messages of one step, all with its stamp; the clouds shared by every consumer.
fn build_frame(sim: &Simulation, counters: &NodeCounters) -> Frame {
    let particles = Arc::new(cloud::particle_cloud(sim));
    let wetness = Arc::new(cloud::wetness_cloud(sim));
    let clock = Clock { clock: particles.header.stamp };
    Frame { stats: stats::diagnostics(sim, counters), particles, wetness, grains: None, clock }
}

fn log_to_rerun(view: &RerunView, sim: &Simulation, frame: &Frame) -> Result<()> {
    view.log_frame(&frame.particles, &frame.stats)?;
    let spacing = soak_core::real_to_f64(sim.settings.particle_spacing_m) as f32;
    view.log_control(&rerun_view::control_positions(sim), spacing)
}

/// What the mesher did, in one line.
fn say_surfaces(c: &SurfaceCounters) {
    eprintln!(
        "soak: meshed {} frames ({} skipped while the mesher was busy{}), the last in {:.0} ms",
        c.meshed_frames,
        c.dropped_frames,
        if c.failures > 0 { format!(", {} failed", c.failures) } else { String::new() },
        c.last_ms
    );
}

/// Starts the ROS 2 node; without a usable network the run goes on without it.
fn start_ros(env: &RosEnvironment, parameters: &[ParameterSpec]) -> Option<RosOutputs> {
    match RosOutputs::start(env, parameters) {
        Ok(node) => {
            eprintln!("soak: ROS 2 node /soak {}", env.describe());
            Some(node)
        }
        Err(e) => {
            eprintln!("soak: running without ROS 2: {e:#}");
            None
        }
    }
}
