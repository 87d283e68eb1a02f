//! Everything a run sends out at its frames — PLY files, the MCAP recording, the
//! ROS 2 topics, the Rerun stream — and the inputs it takes from ROS at its step
//! boundaries.

use crate::record::{
    Recorder, CLOCK_TOPIC, CONTROL_TOPIC, PARAMETERS_TOPIC, PARTICLES_TOPIC, STATS_TOPIC, WETNESS_TOPIC,
};
use crate::rerun_view::{self, RerunTargets, RerunView};
use crate::ros::{Frame, RosEnvironment, RosOutputs};
use crate::stats::NodeCounters;
use crate::{cdr, cloud, control_input, ply, stats};
use anyhow::{Context, Result};
use soak_core::parameters::{ParameterSpec, ParameterValue};
use soak_core::{Scene, Simulation};
use soak_msgs::rcl_interfaces::{Parameter, ParameterEvent, ParameterValue as MsgValue};
use soak_msgs::rosgraph_msgs::Clock;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Where a run's frames go, and how often.
pub struct OutputOptions<'a> {
    pub export_dir: Option<&'a Path>,
    /// `None`: no recording.
    pub record: Option<PathBuf>,
    /// `None`: no ROS 2 node.
    pub ros: Option<RosEnvironment>,
    pub rerun: RerunTargets,
    /// Simulated time between frames (PLY, recording, Rerun, ROS), the scene's `output.interval_s`.
    pub frame_interval_s: f64,
    /// Between frames, `/soak/particles` and its companions are also published
    /// live at up to this rate of wall time (0: frames only).
    pub live_hz: f64,
}

pub struct Outputs {
    export_dir: Option<PathBuf>,
    recorder: Option<Recorder>,
    ros: Option<RosOutputs>,
    rerun: Option<RerunView>,
    counters: NodeCounters,
    frames: usize,
    paused: bool,
    frame_interval_s: f64,
    next_frame_s: f64,
    live_period: Option<Duration>,
    next_live: Instant,
    live_frames: u64,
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
        let rerun = if options.rerun.any() {
            let materials: Vec<String> = sim.materials.iter().map(|m| m.name.clone()).collect();
            let view = RerunView::open(&options.rerun, &scene.name, &materials)?;
            view.log_scene(sim)?;
            Some(view)
        } else {
            None
        };
        let ros = options.ros.and_then(|env| start_ros(&env, &sim.parameters()));
        let live_period = (options.live_hz > 0.0).then(|| Duration::from_secs_f64(1.0 / options.live_hz));
        Ok(Self {
            export_dir: options.export_dir.map(Path::to_path_buf),
            recorder,
            ros,
            rerun,
            counters: NodeCounters::default(),
            frames: 0,
            paused: false,
            frame_interval_s: options.frame_interval_s,
            next_frame_s: soak_core::real_to_f64(sim.time_s()),
            live_period,
            next_live: Instant::now(),
            live_frames: 0,
        })
    }

    /// Whether `solver.paused` is set (the run then stops stepping but keeps serving).
    pub fn paused(&self) -> bool {
        self.paused
    }

    /// Applies the inputs that arrived — control clouds and parameter changes —
    /// at this step boundary, and records each accepted one at this boundary's
    /// time so that a replay applies it here too.
    pub fn apply_inputs(&mut self, sim: &mut Simulation) -> Result<()> {
        let Some(node) = &self.ros else { return Ok(()) };
        for change in node.take_parameter_changes() {
            let applied = change.and_then(|(name, value)| {
                let unchanged = sim.parameters().iter().any(|p| p.name == name && p.value == value);
                if name == RosOutputs::PAUSED {
                    self.paused = matches!(value, ParameterValue::Bool(true));
                    Ok(None)
                } else if unchanged {
                    // ros2-client re-sets declared values at start-up: nothing to apply or record.
                    Ok(None)
                } else {
                    sim.set_parameter(&name, value).map(|()| Some((name, value)))
                }
            });
            match applied {
                Ok(Some((name, ParameterValue::Double(v)))) => {
                    eprintln!("soak: {name} = {v} from the next step on");
                    if let Some(r) = &mut self.recorder {
                        let event = ParameterEvent {
                            stamp: cloud::header(sim).stamp,
                            node: "/soak".into(),
                            changed_parameters: vec![Parameter {
                                name,
                                value: MsgValue::double(soak_core::real_to_f64(v)),
                            }],
                            ..Default::default()
                        };
                        r.write(PARAMETERS_TOPIC, event.stamp.as_nanos(), &event)?;
                    }
                }
                Ok(_) => {}
                Err(reason) => {
                    self.counters.rejected_parameters += 1;
                    eprintln!("soak: refused a parameter change: {reason}");
                }
            }
        }
        for input in node.take_control() {
            let parsed = input.and_then(|cloud| {
                control_input::parse(&cloud, control_input::DEFAULT_MAX_CONTROL_PARTICLES).map(|c| (cloud, c))
            });
            match parsed {
                Ok((cloud, control)) => {
                    sim.set_external_control(control);
                    if let Some(r) = &mut self.recorder {
                        let time_ns = cloud::header(sim).stamp.as_nanos();
                        r.write_encoded(CONTROL_TOPIC, time_ns, cdr::encode_point_cloud(&cloud))?;
                    }
                }
                Err(reason) => {
                    self.counters.rejected_control += 1;
                    eprintln!("soak: refused a /soak/control_particles message: {reason}");
                }
            }
        }
        Ok(())
    }

    /// At a step boundary: a frame when the output interval of simulated time
    /// has passed; otherwise a live ROS frame when the live period of wall time
    /// has passed, the publisher is free and some node subscribes (no cloud is
    /// built to be dropped or to go unread).
    pub fn tick(&mut self, sim: &Simulation) -> Result<()> {
        if soak_core::real_to_f64(sim.time_s()) >= self.next_frame_s {
            self.next_frame_s += self.frame_interval_s;
            return self.frame(sim);
        }
        let (Some(period), Some(node)) = (self.live_period, self.ros.as_mut()) else { return Ok(()) };
        if Instant::now() >= self.next_live && node.idle() && node.has_listeners() {
            self.next_live = Instant::now() + period;
            node.offer(build_frame(sim, &self.counters));
            self.live_frames += 1;
        }
        Ok(())
    }

    /// Whether a ROS node subscribes to the clouds.
    pub fn has_listeners(&self) -> bool {
        self.ros.as_ref().is_some_and(RosOutputs::has_listeners)
    }

    /// Frames sent so far (to every output).
    pub fn frames_sent(&self) -> usize {
        self.frames
    }

    /// Live frames published between frames so far.
    pub fn live_frames(&self) -> u64 {
        self.live_frames
    }

    /// One output frame everywhere.
    pub fn frame(&mut self, sim: &Simulation) -> Result<()> {
        if let Some(period) = self.live_period {
            self.next_live = Instant::now() + period;
        }
        if let Some(dir) = &self.export_dir {
            ply::write_frame(dir, self.frames, sim)?;
        }
        if self.recorder.is_some() || self.ros.is_some() || self.rerun.is_some() {
            let sinks = FrameSinks {
                recorder: self.recorder.as_mut(),
                ros: self.ros.as_mut(),
                rerun: self.rerun.as_ref(),
                counters: &mut self.counters,
            };
            send_frame(sim, sinks)?;
        }
        self.frames += 1;
        Ok(())
    }

    /// PLY frames written so far.
    pub fn exported_frames(&self) -> usize {
        if self.export_dir.is_some() {
            self.frames
        } else {
            0
        }
    }

    /// Finishes the recording (also after a failed step) and stops the node.
    pub fn close(mut self) -> Result<Option<PathBuf>> {
        if let Some(view) = self.rerun.take() {
            view.finish();
        }
        if let Some(node) = self.ros.take() {
            if node.dropped > 0 {
                eprintln!("soak: {} frames were not published because the publisher was busy", node.dropped);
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

/// Where one frame goes; each part is optional.
pub struct FrameSinks<'a> {
    pub recorder: Option<&'a mut Recorder>,
    pub ros: Option<&'a mut RosOutputs>,
    pub rerun: Option<&'a RerunView>,
    pub counters: &'a mut NodeCounters,
}

/// One output frame, all messages with the same stamp: recorded, logged to
/// Rerun, then handed to the ROS publisher (the cloud is built once for all).
pub fn send_frame(sim: &Simulation, sinks: FrameSinks) -> Result<()> {
    let FrameSinks { recorder, ros, rerun, counters } = sinks;
    if let Some(r) = &recorder {
        // The stats report the messages recorded, themselves included.
        counters.recorded_messages = r.messages() + 4;
    }
    let frame = build_frame(sim, counters);
    if let Some(r) = recorder {
        let time_ns = frame.clock.clock.as_nanos();
        r.write(CLOCK_TOPIC, time_ns, &frame.clock)?;
        r.write_encoded(PARTICLES_TOPIC, time_ns, cdr::encode_point_cloud(&frame.particles))?;
        r.write_encoded(WETNESS_TOPIC, time_ns, cdr::encode_point_cloud(&frame.wetness))?;
        r.write(STATS_TOPIC, time_ns, &frame.stats)?;
    }
    if let Some(view) = rerun {
        view.log_frame(&frame.particles, &frame.stats)?;
        let spacing = soak_core::real_to_f64(sim.settings.particle_spacing_m) as f32;
        view.log_control(&rerun_view::control_positions(sim), spacing)?;
    }
    if let Some(node) = ros {
        node.offer(frame);
    }
    Ok(())
}

/// The messages of one step, all with its stamp.
fn build_frame(sim: &Simulation, counters: &NodeCounters) -> Frame {
    let particles = cloud::particle_cloud(sim);
    let wetness = cloud::wetness_cloud(sim);
    let clock = Clock { clock: particles.header.stamp };
    Frame { stats: stats::diagnostics(sim, counters), particles, wetness, clock }
}

/// Starts the ROS 2 node; without a usable network the run goes on without it.
fn start_ros(env: &RosEnvironment, parameters: &[ParameterSpec]) -> Option<RosOutputs> {
    match RosOutputs::start(env, parameters) {
        Ok(node) => {
            eprintln!(
                "soak: ROS 2 node /soak on domain {}{}",
                env.domain_id,
                if env.localhost_only { " (localhost only)" } else { "" }
            );
            Some(node)
        }
        Err(e) => {
            eprintln!("soak: running without ROS 2: {e:#}");
            None
        }
    }
}
