//! A listener node for the benchmark.

use super::dds::{ros_context, subscription};
use super::RosEnvironment;
use crate::topics::{Qos, Topic};
use anyhow::{anyhow, Context as _, Result};
use ros2_client::{NodeName, NodeOptions};
use soak_msgs::sensor_msgs::PointCloud2;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

/// A node of its own (`/soak_listener`) that subscribes to a cloud topic
/// (`("/soak/particles", "live")` for `/soak/particles/live`) and counts the
/// clouds that arrive: the benchmark's stand-in for a viewer.
pub struct CloudListener {
    received: Arc<AtomicU64>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl CloudListener {
    /// `stall_after`: stop taking clouds after this long, staying subscribed (a slow reader).
    pub fn start(env: &RosEnvironment, topic: &Topic, stall_after: Option<Duration>) -> Result<Self> {
        let context = ros_context(env)?;
        let mut node = context
            .new_node(
                NodeName::new("/", "soak_listener").map_err(|e| anyhow!("{e:?}"))?,
                NodeOptions::new().enable_rosout(false),
            )
            .map_err(|e| anyhow!("creating node /soak_listener: {e:?}"))?;
        // A sensor-data reader, as a viewer would be.
        let clouds = subscription::<PointCloud2>(&mut node, topic, Some(Qos::BestEffort))?;
        let spinner = node.spinner().map_err(|e| anyhow!("node spinner: {e:?}"))?;
        std::thread::spawn(move || {
            if let Err(e) = futures::executor::block_on(spinner.spin()) {
                eprintln!("soak: the ROS 2 node's spinner stopped: {e:?}");
            }
        });
        let (received, stop) = (Arc::new(AtomicU64::new(0)), Arc::new(AtomicBool::new(false)));
        let (count, stopped) = (received.clone(), stop.clone());
        let thread = std::thread::Builder::new()
            .name("soak-listener".into())
            .spawn(move || {
                let _keep = (context, node);
                let start = std::time::Instant::now();
                while !stopped.load(Ordering::Acquire) {
                    if stall_after.is_some_and(|s| start.elapsed() > s) {
                        std::thread::sleep(Duration::from_millis(20));
                        continue;
                    }
                    match clouds.take() {
                        Ok(Some(_)) => {
                            count.fetch_add(1, Ordering::AcqRel);
                        }
                        _ => std::thread::sleep(Duration::from_millis(2)),
                    }
                }
            })
            .context("starting the listener thread")?;
        Ok(Self { received, stop, thread: Some(thread) })
    }

    /// Clouds received so far.
    pub fn received(&self) -> u64 {
        self.received.load(Ordering::Acquire)
    }
}

impl Drop for CloudListener {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Release);
        if self.thread.take().is_some_and(|t| t.join().is_err()) {
            eprintln!("soak: the listener thread panicked");
        }
    }
}
