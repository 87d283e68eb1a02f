//! What recording and publishing cost the simulation at ≈100k particles.

use super::*;
use crate::outputs::{send_frame, FrameSinks, OutputOptions, Outputs};
use crate::record::Recorder;
use crate::ros::{CloudListener, RosEnvironment, RosOutputs};
use crate::stats::NodeCounters;

struct NodeOverhead {
    particles: usize,
    plain_s: f64,
    /// As `soak run` does it: frames (recorded, published) at the scene's output
    /// interval of simulated time, live clouds published at 30 Hz of wall time between them.
    as_run_s: f64,
    frames: usize,
    live_frames: u64,
    /// Clouds a subscriber of its own (another ROS 2 node) received.
    received: u64,
    /// The harder case: every 30 Hz frame also recorded.
    recording_every_live_frame_s: f64,
}

/// `steps` steps of a ≈100k-particle dam break: plain; as `soak run` does it
/// (recording to OUT/node_overhead.mcap, a ROS 2 node on a private loopback
/// domain, live clouds at 30 Hz); and with every 30 Hz frame also recorded.
fn node_overhead(steps: u64, out: &std::path::Path) -> Result<NodeOverhead> {
    let spacing = 0.0135; // 37 × 74 × 37 ≈ 101k particles
    let path = out.join("node_overhead.mcap");
    let scene = dam_break::scene(spacing, &[]).map_err(|e| anyhow!("{e}"))?;
    let ros = RosEnvironment { domain_id: 231, localhost_only: true };
    let fresh = || -> Result<Simulation> {
        let mut sim = scene.instantiate().map_err(|e| anyhow!("{e}"))?;
        sim.step().map_err(|e| anyhow!("{e}"))?;
        Ok(sim)
    };
    let plain = || -> Result<(f64, usize)> {
        let mut sim = fresh()?;
        let start = Instant::now();
        for _ in 0..steps {
            sim.step().map_err(|e| anyhow!("{e}"))?;
        }
        Ok((start.elapsed().as_secs_f64(), sim.particles.len()))
    };
    let as_run = || -> Result<(f64, usize, u64, u64)> {
        let mut sim = fresh()?;
        // Someone watching: live clouds are only built for a subscriber.
        let listener = CloudListener::start(&ros, ("/soak/particles", "live"))?;
        let options = OutputOptions {
            export_dir: None,
            record: Some(path.clone()),
            on_record_error: Default::default(),
            ros: Some(ros.clone()),
            rerun: Default::default(),
            frame_interval_s: soak_core::real_to_f64(scene.output.interval_s.get()),
            live_hz: 30.0,
        };
        let mut outputs = Outputs::open(options, &scene, &sim)?;
        // Discovery: the node must see the listener before the timing starts.
        let deadline = Instant::now() + std::time::Duration::from_secs(10);
        while !outputs.has_live_listeners() && Instant::now() < deadline {
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        let start = Instant::now();
        for _ in 0..steps {
            outputs.tick(&sim)?;
            sim.step().map_err(|e| anyhow!("{e}"))?;
        }
        let live = outputs.live_frames();
        let frames = outputs.frames_sent();
        let wall = start.elapsed().as_secs_f64();
        outputs.close()?;
        std::thread::sleep(std::time::Duration::from_millis(300));
        Ok((wall, frames, live, listener.received()))
    };
    let every_frame_recorded = || -> Result<f64> {
        let mut sim = fresh()?;
        let mut recorder = Recorder::create(&path, "dam_break", "bench", "", "soak bench")?;
        let mut node = RosOutputs::start(&ros, &sim.parameters()).ok();
        let mut counters = NodeCounters::default();
        let period = std::time::Duration::from_secs_f64(1.0 / 30.0);
        let start = Instant::now();
        let mut next = start;
        for _ in 0..steps {
            if Instant::now() >= next {
                let sinks = FrameSinks {
                    recorder: Some(&mut recorder),
                    ros: node.as_mut(),
                    rerun: None,
                    counters: &mut counters,
                };
                send_frame(&sim, sinks)?;
                next += period;
            }
            sim.step().map_err(|e| anyhow!("{e}"))?;
        }
        recorder.finish()?;
        Ok(start.elapsed().as_secs_f64())
    };
    let (plain_s, particles) = plain()?;
    let (as_run_s, frames, live_frames, received) = as_run()?;
    let recording_every_live_frame_s = every_frame_recorded()?;
    let _ = std::fs::remove_file(&path);
    Ok(NodeOverhead { particles, plain_s, as_run_s, frames, live_frames, received, recording_every_live_frame_s })
}

/// The `node_overhead` case of `soak bench`.
pub(super) fn case(steps: u64, out: &std::path::Path) -> Result<CaseJson> {
    eprintln!("soak bench: node overhead (≈100k particles, live clouds at 30 Hz of wall time, recording) …");
    let o = node_overhead(steps, out)?;
    let overhead = o.as_run_s / o.plain_s - 1.0;
    let every_frame = o.recording_every_live_frame_s / o.plain_s - 1.0;
    eprintln!(
        "  {} particles, {} steps: {:.2} s plain, {:.2} s as soak run ({} recorded frames, {} live clouds): {:+.1} %; \
         recording every 30 Hz cloud too: {:.2} s, {:+.1} %",
        o.particles,
        steps,
        o.plain_s,
        o.as_run_s,
        o.frames,
        o.live_frames,
        100.0 * overhead,
        o.recording_every_live_frame_s,
        100.0 * every_frame
    );
    let mut metrics = BTreeMap::new();
    metrics.insert("plain_wall_s".into(), o.plain_s);
    metrics.insert("as_run_wall_s".into(), o.as_run_s);
    metrics.insert("recorded_frames".into(), o.frames as f64);
    metrics.insert("live_frames".into(), o.live_frames as f64);
    metrics.insert("live_hz".into(), o.live_frames as f64 / o.as_run_s);
    metrics.insert("clouds_received_by_subscriber".into(), o.received as f64);
    metrics.insert("overhead_rel".into(), overhead);
    metrics.insert("recording_every_live_frame_wall_s".into(), o.recording_every_live_frame_s);
    metrics.insert("recording_every_live_frame_overhead_rel".into(), every_frame);
    Ok(CaseJson {
        name: "node_overhead".into(),
        particles: o.particles,
        steps,
        wall_s: o.plain_s + o.as_run_s + o.recording_every_live_frame_s,
        metrics,
        reference: "publishing /soak/particles, /soak/stats, /clock at 30 Hz plus recording the output frames: ≤ 10 % of step time"
            .into(),
        passed: overhead <= 0.10,
    })
}
