//! `soak play FILE.mcap`: republish a recording's frames to ROS 2 at real time
//! (or scaled), as the node would have published them live.

use crate::cdr;
use crate::record::{CLOCK_TOPIC, PARTICLES_TOPIC, STATS_TOPIC, WETNESS_TOPIC};
use crate::ros::{Frame, RosEnvironment, RosOutputs};
use anyhow::{anyhow, Context, Result};
use soak_msgs::diagnostic_msgs::DiagnosticArray;
use soak_msgs::rosgraph_msgs::Clock;
use soak_msgs::sensor_msgs::PointCloud2;
use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};

/// The messages of one recorded frame (same log time).
#[derive(Default)]
struct Recorded {
    particles: Option<PointCloud2>,
    wetness: Option<PointCloud2>,
    stats: Option<DiagnosticArray>,
    clock: Option<Clock>,
}

/// Publishes every frame of `path`; `speed` scales time (2 = twice as fast).
/// Returns the number of frames published.
pub fn play(path: &Path, speed: f64, repeat: bool) -> Result<usize> {
    if !(speed.is_finite() && speed > 0.0) {
        return Err(anyhow!("--speed {speed}: must be a positive number"));
    }
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let mut frames: BTreeMap<u64, Recorded> = BTreeMap::new();
    for message in
        mcap::MessageStream::new(&bytes).with_context(|| format!("{} is not an MCAP file", path.display()))?
    {
        let Ok(m) = message else { break }; // a truncated file plays as far as it goes
        let frame = frames.entry(m.log_time).or_default();
        match m.channel.topic.as_str() {
            PARTICLES_TOPIC => frame.particles = Some(cdr::decode(&m.data)?),
            WETNESS_TOPIC => frame.wetness = Some(cdr::decode(&m.data)?),
            STATS_TOPIC => frame.stats = Some(cdr::decode(&m.data)?),
            CLOCK_TOPIC => frame.clock = Some(cdr::decode(&m.data)?),
            _ => {}
        }
    }
    frames.retain(|_, f| f.particles.is_some());
    if frames.is_empty() {
        return Err(anyhow!("{} holds no /soak/particles frame to play", path.display()));
    }
    let env = RosEnvironment::from_env()?;
    let mut node = RosOutputs::start(&env, &[])?;
    eprintln!("soak: playing {} frames of {} on domain {}", frames.len(), path.display(), env.domain_id);
    let mut published = 0;
    loop {
        let start = Instant::now();
        let first = *frames.keys().next().unwrap_or(&0);
        for (time_ns, f) in &frames {
            let due = Duration::from_secs_f64((time_ns - first) as f64 * 1e-9 / speed);
            if let Some(wait) = due.checked_sub(start.elapsed()) {
                std::thread::sleep(wait);
            }
            let particles = f.particles.clone().unwrap_or_default();
            let wetness = f
                .wetness
                .clone()
                .unwrap_or_else(|| PointCloud2 { header: particles.header.clone(), ..Default::default() });
            let clock = f.clock.unwrap_or(Clock { clock: particles.header.stamp });
            node.offer(Frame { particles, wetness, stats: f.stats.clone().unwrap_or_default(), clock });
            published += 1;
        }
        if !repeat {
            return Ok(published);
        }
    }
}
