//! `soak replay FILE.mcap`: re-simulate a recording from the scene it carries
//! and compare every recorded `/soak/particles` frame with the new run.
//!
//! Every pass of a step gathers per particle and every reduction is a min or a
//! max, so a run is bit-for-bit reproducible, whatever the thread count (tested
//! in `tests/`): the expected difference is exactly 0 m. Positions are compared
//! as recorded, in float32. Recorded inputs (control particles from other
//! nodes, parameter changes) are applied at the step boundary they were recorded at.

use crate::{cdr, control_input};
use anyhow::{anyhow, Context, Result};
use soak_core::{real_to_f64, Scene};
use soak_msgs::builtin_interfaces::Time;
use soak_msgs::rcl_interfaces::ParameterEvent;
use soak_msgs::sensor_msgs::PointCloud2;
use soak_msgs::CloudReader;
use std::collections::HashMap;
use std::path::Path;

/// Clouds larger than this are refused as not ours.
const MAX_POINTS: usize = 50_000_000;

/// What a replay found.
#[derive(Debug, Clone)]
pub struct ReplayReport {
    pub scene: String,
    pub frames_recorded: usize,
    pub frames_compared: usize,
    pub particles: usize,
    /// Largest |x_recorded − x_replayed| over every compared particle and frame (m).
    pub max_position_difference_m: f64,
    /// Set when the file ends early (a killed run): what was readable was compared.
    pub truncated: Option<String>,
}

impl ReplayReport {
    pub fn matches(&self) -> bool {
        self.frames_compared == self.frames_recorded && self.max_position_difference_m == 0.0
    }
}

/// A recorded frame: stamp and positions by particle id.
struct Frame {
    stamp_ns: u64,
    positions: HashMap<u32, [f32; 3]>,
}

pub fn replay(path: &Path) -> Result<ReplayReport> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    if !bytes.starts_with(super::MAGIC) {
        return Err(anyhow!("{} is not an MCAP file (it does not start with the MCAP magic bytes)", path.display()));
    }
    let (scene_text, scene_file) = recorded_scene(&bytes).ok_or_else(|| {
        anyhow!("{} was not recorded by soak: it has no `soak` metadata with the scene", path.display())
    })?;
    let Recorded { frames, inputs, truncated } = recorded_messages(&bytes)?;
    if frames.is_empty() {
        return Err(anyhow!("{} holds no readable /soak/particles frame", path.display()));
    }
    let scene = Scene::parse(&scene_text, &scene_file).map_err(|e| anyhow!("the recorded scene is invalid: {e}"))?;
    let mut sim = scene.instantiate().map_err(|e| anyhow!("the recorded scene is invalid: {e}"))?;

    let mut max_diff: f64 = 0.0;
    let mut compared = 0;
    let now_ns = |t: soak_core::Real| Time::from_secs_f64(real_to_f64(t)).as_nanos();
    let mut next_input = 0;
    for frame in &frames {
        loop {
            // Inputs first, as `soak run` applies them before the step at their boundary.
            while next_input < inputs.len() && inputs[next_input].0 <= now_ns(sim.time_s()) {
                match &inputs[next_input].1 {
                    Input::Control(cloud) => {
                        let control = control_input::parse(cloud, usize::MAX, None)
                            .map_err(|e| anyhow!("a recorded control input is invalid: {e}"))?;
                        sim.set_external_control(control);
                    }
                    Input::Parameter(name, value) => sim
                        .set_parameter(name, *value)
                        .map_err(|e| anyhow!("a recorded parameter change is refused: {e}"))?,
                }
                next_input += 1;
            }
            if now_ns(sim.time_s()) >= frame.stamp_ns {
                break;
            }
            sim.step().map_err(|e| anyhow!("replay stopped: {e}"))?;
        }
        if now_ns(sim.time_s()) != frame.stamp_ns {
            return Err(anyhow!(
                "replay diverged: no step lands on the recorded stamp {} ns (the replay is at {} ns)",
                frame.stamp_ns,
                now_ns(sim.time_s())
            ));
        }
        let p = &sim.particles;
        if p.len() != frame.positions.len() {
            return Err(anyhow!(
                "replay diverged at {} ns: {} particles recorded, {} replayed",
                frame.stamp_ns,
                frame.positions.len(),
                p.len()
            ));
        }
        for (id, x) in p.id.iter().zip(&p.x) {
            let recorded =
                frame.positions.get(id).ok_or_else(|| anyhow!("particle id {id} is not in the recording"))?;
            for axis in 0..3 {
                let replayed = real_to_f64(x[axis]) as f32;
                max_diff = max_diff.max((replayed as f64 - recorded[axis] as f64).abs());
            }
        }
        compared += 1;
    }
    Ok(ReplayReport {
        scene: scene.name.clone(),
        frames_recorded: frames.len(),
        frames_compared: compared,
        particles: sim.particles.len(),
        max_position_difference_m: max_diff,
        truncated,
    })
}

/// The scene text and file name of the `soak` metadata record.
pub(crate) fn recorded_scene(bytes: &[u8]) -> Option<(String, String)> {
    for record in super::read::Records::new(bytes) {
        let mcap::records::Record::Metadata(m) = record.ok()? else { continue };
        if m.name == "soak" {
            let text = m.metadata.get("scene_toml")?.clone();
            let file = m.metadata.get("scene_file").cloned().unwrap_or_else(|| "recording".into());
            return Some((text, file));
        }
    }
    None
}

/// What a recording holds: frames, inputs with their boundary times, and a
/// note when the file ends early.
pub(crate) struct Recorded {
    frames: Vec<Frame>,
    inputs: Vec<(u64, Input)>,
    truncated: Option<String>,
}

impl Recorded {
    /// Frames and inputs read (for the fuzz harness).
    pub(crate) fn counts(&self) -> (usize, usize) {
        (self.frames.len(), self.inputs.len())
    }
}

/// A recorded input, with the boundary time it was applied at.
enum Input {
    Control(PointCloud2),
    Parameter(String, soak_core::params::ParameterValue),
}

/// Every readable particle frame and input, and a note when the file ends early.
pub(crate) fn recorded_messages(bytes: &[u8]) -> Result<Recorded> {
    let mut frames = Vec::new();
    let mut inputs: Vec<(u64, Input)> = Vec::new();
    let mut truncated = None;
    for message in super::read::messages(bytes) {
        let message = match message {
            Ok(m) => m,
            Err(e) => {
                truncated =
                    Some(format!("the file ends early ({e}); compared the {} frames before that", frames.len()));
                break;
            }
        };
        if message.topic == super::write::CONTROL_TOPIC {
            let cloud: PointCloud2 = cdr::decode(&message.data).context("decoding a recorded control input")?;
            inputs.push((message.log_time, Input::Control(cloud)));
            continue;
        }
        if message.topic == super::write::PARAMETERS_TOPIC {
            let event: ParameterEvent = cdr::decode(&message.data).context("decoding a recorded parameter change")?;
            for p in event.changed_parameters {
                let value =
                    crate::ros::from_message(&p.value).map_err(|e| anyhow!("recorded parameter {}: {e}", p.name))?;
                inputs.push((message.log_time, Input::Parameter(p.name, value)));
            }
            continue;
        }
        if message.topic != super::write::PARTICLES_TOPIC {
            continue;
        }
        let cloud: PointCloud2 = cdr::decode(&message.data).context("decoding a recorded /soak/particles message")?;
        let reader = CloudReader::new(&cloud, MAX_POINTS).context("a recorded /soak/particles cloud")?;
        let (x, y, z) = (reader.required_f32("x")?, reader.required_f32("y")?, reader.required_f32("z")?);
        let ids = reader.u32_column("id")?.ok_or_else(|| anyhow!("recorded clouds lack the id field"))?;
        let positions = ids.into_iter().enumerate().map(|(k, id)| (id, [x[k], y[k], z[k]])).collect();
        frames.push(Frame { stamp_ns: cloud.header.stamp.as_nanos(), positions });
    }
    Ok(Recorded { frames, inputs, truncated })
}
