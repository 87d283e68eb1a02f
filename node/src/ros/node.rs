//! The node `/soak`: publishes `/soak/particles`, `/soak/wetness`,
//! `/soak/stats` and `/clock` at output frames (and `/soak/grains` with
//! `--grains N`), and the light `/soak/particles/live` between them.
//!
//! Publishing never stalls the simulation: the simulation hands each message
//! set to a publisher thread through a channel of two slots and drops it (and
//! counts it) when the publisher is still busy, so a slow or vanished
//! subscriber never holds the simulation up (clouds are best effort, keep
//! last 1, anyway). Frame clouds are shared (`Arc`) with the recording and Rerun:
//! built once, serialised by each consumer.
//! It subscribes `/soak/control_particles` and `/soak/parameter_updates`
//! (reliable) and serves the six standard parameter services (ros2-client, which
//! also publishes `/parameter_events`): every simulation parameter is declared
//! with its range; a bad value is refused with the reason; an accepted one goes
//! to the simulation thread, which applies it at the next step boundary.

use super::inputs::to_core;
use super::{publisher, ros_context, subscription, RosEnvironment};
use crate::control_input::DEFAULT_MAX_CONTROL_PARTICLES as MAX_CONTROL_POINTS;
use crate::frame::Frame;
use crate::refusal::{self, Refusal};
use crate::topics::{self};
use anyhow::{anyhow, Context as _, Result};
use ros2_client::{NodeName, NodeOptions, ParameterValue as RosValue, Publisher, Subscription};
use soak_core::params::{ParameterSpec, ParameterValue};
use soak_msgs::diagnostic_msgs::DiagnosticArray;
use soak_msgs::rcl_interfaces::ParameterEvent;
use soak_msgs::rosgraph_msgs::Clock;
use soak_msgs::sensor_msgs::PointCloud2;
use soak_msgs::visualization_msgs::MarkerArray;
use soak_msgs::BoundedCloud;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{channel, sync_channel, Receiver, RecvTimeoutError, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

/// What the publisher thread sends.
enum Outgoing {
    Frame(Frame),
    /// A light cloud for `/soak/particles/live`.
    Live(PointCloud2),
    /// The meshes of `/soak/surface`, from the mesher's thread.
    Surface(MarkerArray),
}

/// A cloud shared with the other consumers of a frame, serialised as the cloud itself.
struct SharedCloud(Arc<PointCloud2>);

impl serde::Serialize for SharedCloud {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(serializer)
    }
}

/// Counts the publisher thread's failed publishes; the first is said on stderr.
struct FailedPublishes(Arc<AtomicU64>);

impl FailedPublishes {
    fn note<T, E>(&self, topic: &str, result: Result<T, E>) {
        if result.is_err() && self.0.fetch_add(1, Ordering::AcqRel) == 0 {
            eprintln!("soak: publishing {topic} failed (further failures are counted in ros.failed_publishes)");
        }
    }
}

/// Message sets the publisher had no time for, by kind (reported in `/soak/stats`).
#[derive(Clone, Copy, Debug, Default)]
pub struct Dropped {
    pub frames: u64,
    pub live: u64,
}

/// The running node: frames go in through [`RosOutputs::offer_frame`] and
/// [`RosOutputs::offer_live`].
pub struct RosOutputs {
    sender: Option<SyncSender<Outgoing>>,
    thread: Option<JoinHandle<()>>,
    pub(super) control: Subscription<BoundedCloud<MAX_CONTROL_POINTS>>,
    pub(super) parameter_updates: Subscription<ParameterEvent>,
    /// Parameter changes the parameter services accepted, and the ones they refused.
    pub(super) parameter_changes: Receiver<Result<(String, ParameterValue), Refusal>>,
    /// Message sets handed to the publisher thread and not sent yet.
    queued: Arc<AtomicU64>,
    /// Whether any reader is matched on /soak/particles or /soak/wetness.
    listeners: Arc<AtomicBool>,
    /// Whether any reader is matched on /soak/particles/live.
    live_listeners: Arc<AtomicBool>,
    /// Whether any reader is matched on /soak/grains.
    grain_listeners: Arc<AtomicBool>,
    /// Whether any reader is matched on /soak/surface.
    surface_listeners: Arc<AtomicBool>,
    dropped: Dropped,
    /// Messages whose publish failed (reported in `/soak/stats`).
    failed_publishes: Arc<AtomicU64>,
}

struct Publishers {
    particles: Publisher<SharedCloud>,
    wetness: Publisher<SharedCloud>,
    live: Publisher<PointCloud2>,
    grains: Publisher<PointCloud2>,
    surface: Publisher<MarkerArray>,
    stats: Publisher<DiagnosticArray>,
    clock: Publisher<Clock>,
}

impl RosOutputs {
    /// Parameter of the node itself (not of the simulation): stop stepping while true.
    pub const PAUSED: &'static str = "solver.paused";

    pub fn start(env: &RosEnvironment, parameters: &[ParameterSpec]) -> Result<Self> {
        let context = ros_context(env)?;
        let (changes, parameter_changes) = channel();
        let mut options = NodeOptions::new().enable_rosout(false).start_parameter_services(true);
        options = options.declare_parameter(Self::PAUSED, RosValue::Boolean(false));
        for p in parameters {
            if let ParameterValue::Double(v) = p.value {
                options = options.declare_parameter(&p.name, RosValue::Double(soak_core::real_to_f64(v)));
            }
        }
        let specs = parameters.to_vec();
        let refusals = Mutex::new(changes.clone());
        options = options.parameter_validator(Box::new(move |name, value| {
            if name == Self::PAUSED {
                return match value {
                    RosValue::Boolean(_) => Ok(()),
                    other => Err(format!("{name} takes a bool, got {other:?}")),
                };
            }
            let checked = to_core(value).and_then(|v| refusal::check_parameter_change(&specs, name, v));
            checked.map_err(|refused| {
                let reason = refused.to_string();
                // Counted by the simulation thread, like refusals from /soak/parameter_updates.
                // A send fails only once the run is over and nobody counts any more.
                if let Ok(sender) = refusals.lock() {
                    let _ = sender.send(Err(refused));
                }
                reason
            })
        }));
        let changes = Mutex::new(changes);
        options = options.parameter_set_action(Box::new(move |name, value| {
            let sender = changes.lock().map_err(|_| "parameter channel poisoned".to_string())?;
            let value = to_core(value).map_err(|e| e.to_string())?;
            sender.send(Ok((name.to_string(), value))).map_err(|_| "the simulation has stopped".to_string())
        }));
        let mut node = context
            .new_node(NodeName::new("/", "soak").map_err(|e| anyhow!("{e:?}"))?, options)
            .map_err(|e| anyhow!("creating node /soak: {e:?}"))?;
        let publishers = Publishers {
            particles: publisher(&mut node, &topics::PARTICLES)?,
            wetness: publisher(&mut node, &topics::WETNESS)?,
            live: publisher(&mut node, &topics::LIVE)?,
            grains: publisher(&mut node, &topics::GRAINS)?,
            surface: publisher(&mut node, &topics::SURFACE)?,
            stats: publisher(&mut node, &topics::STATS)?,
            clock: publisher(&mut node, &topics::CLOCK)?,
        };
        let control = subscription(&mut node, &topics::CONTROL, None)?;
        let parameter_updates = subscription(&mut node, &topics::PARAMETER_UPDATES, None)?;
        let spinner = node.spinner().map_err(|e| anyhow!("node spinner: {e:?}"))?;
        let (sender, receiver) = sync_channel::<Outgoing>(2);
        let queued = Arc::new(AtomicU64::new(0));
        let publishing = queued.clone();
        let (listeners, live_listeners) = (Arc::new(AtomicBool::new(false)), Arc::new(AtomicBool::new(false)));
        let (grain_listeners, surface_listeners) = (Arc::new(AtomicBool::new(false)), Arc::new(AtomicBool::new(false)));
        let (listened, live_listened, grains_listened, surface_listened) =
            (listeners.clone(), live_listeners.clone(), grain_listeners.clone(), surface_listeners.clone());
        let failed_publishes = Arc::new(AtomicU64::new(0));
        let failures = FailedPublishes(failed_publishes.clone());
        let thread = std::thread::Builder::new()
            .name("soak-ros".into())
            .spawn(move || {
                // The spinner runs the node's background work (discovery, graph).
                std::thread::spawn(move || {
                    if let Err(e) = futures::executor::block_on(spinner.spin()) {
                        eprintln!("soak: the ROS 2 node's spinner stopped: {e:?}");
                    }
                });
                let _keep = context;
                loop {
                    match receiver.recv_timeout(Duration::from_millis(200)) {
                        // Best effort by design: a failed publish does not stop the
                        // simulation, but it is counted and the first one is said.
                        Ok(Outgoing::Frame(frame)) => {
                            failures.note(topics::CLOCK.name, publishers.clock.publish(frame.clock));
                            let particles = publishers.particles.publish(SharedCloud(frame.particles));
                            failures.note(topics::PARTICLES.name, particles);
                            let wetness = publishers.wetness.publish(SharedCloud(frame.wetness));
                            failures.note(topics::WETNESS.name, wetness);
                            if let Some(grains) = frame.grains {
                                failures.note(topics::GRAINS.name, publishers.grains.publish(grains));
                            }
                            failures.note(topics::STATS.name, publishers.stats.publish(frame.stats));
                            publishing.fetch_sub(1, Ordering::AcqRel);
                        }
                        Ok(Outgoing::Live(cloud)) => {
                            failures.note(topics::LIVE.name, publishers.live.publish(cloud));
                            publishing.fetch_sub(1, Ordering::AcqRel);
                        }
                        Ok(Outgoing::Surface(markers)) => {
                            failures.note(topics::SURFACE.name, publishers.surface.publish(markers));
                        }
                        Err(RecvTimeoutError::Timeout) => {}
                        Err(RecvTimeoutError::Disconnected) => break,
                    }
                    let watched = publishers.particles.get_subscription_count(&node) > 0
                        || publishers.wetness.get_subscription_count(&node) > 0;
                    listened.store(watched, Ordering::Release);
                    live_listened.store(publishers.live.get_subscription_count(&node) > 0, Ordering::Release);
                    grains_listened.store(publishers.grains.get_subscription_count(&node) > 0, Ordering::Release);
                    surface_listened.store(publishers.surface.get_subscription_count(&node) > 0, Ordering::Release);
                }
            })
            .context("starting the ROS publisher thread")?;
        Ok(Self {
            sender: Some(sender),
            thread: Some(thread),
            control,
            parameter_updates,
            parameter_changes,
            queued,
            listeners,
            live_listeners,
            grain_listeners,
            surface_listeners,
            dropped: Dropped::default(),
            failed_publishes,
        })
    }

    /// Hands a frame to the publisher without waiting; drops it (and counts it)
    /// if the publisher is still busy.
    pub fn offer_frame(&mut self, frame: Frame) {
        if !self.send(Outgoing::Frame(frame)) {
            self.dropped.frames += 1;
        }
    }

    /// Hands a live cloud to the publisher, as [`RosOutputs::offer_frame`].
    pub fn offer_live(&mut self, cloud: PointCloud2) {
        if !self.send(Outgoing::Live(cloud)) {
            self.dropped.live += 1;
        }
    }

    /// Counts a live cloud that was due but not built, the publisher being busy.
    pub fn skip_live(&mut self) {
        self.dropped.live += 1;
    }

    fn send(&mut self, message: Outgoing) -> bool {
        let Some(sender) = &self.sender else { return false };
        self.queued.fetch_add(1, Ordering::AcqRel);
        match sender.try_send(message) {
            Ok(()) => true,
            Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => {
                self.queued.fetch_sub(1, Ordering::AcqRel);
                false
            }
        }
    }

    /// Whether the publisher has sent everything it was given (a live cloud
    /// built now would go out at once rather than wait or be dropped).
    pub fn idle(&self) -> bool {
        self.queued.load(Ordering::Acquire) == 0
    }

    /// Whether another node subscribes to the particle or wetness cloud.
    pub fn has_listeners(&self) -> bool {
        self.listeners.load(Ordering::Acquire)
    }

    /// Whether another node subscribes to `/soak/particles/live` (a live cloud
    /// nobody reads is not built).
    pub fn has_live_listeners(&self) -> bool {
        self.live_listeners.load(Ordering::Acquire)
    }

    /// Whether another node subscribes to `/soak/grains` (no grains are made to go unread).
    pub fn has_grain_listeners(&self) -> bool {
        self.grain_listeners.load(Ordering::Acquire)
    }

    /// Where the mesher's thread hands its `/soak/surface` messages.
    pub fn surface_outlet(&self) -> Option<SurfaceOutlet> {
        let sender = self.sender.clone()?;
        Some(SurfaceOutlet { sender, listeners: self.surface_listeners.clone() })
    }

    /// Message sets dropped so far because the publisher was busy.
    pub fn dropped(&self) -> Dropped {
        self.dropped
    }

    /// Messages whose publish failed so far.
    pub fn failed_publishes(&self) -> u64 {
        self.failed_publishes.load(Ordering::Acquire)
    }
}

/// The mesher's way to `/soak/surface`: through the publisher thread, never waiting.
pub struct SurfaceOutlet {
    sender: SyncSender<Outgoing>,
    listeners: Arc<AtomicBool>,
}

impl SurfaceOutlet {
    /// Whether another node subscribes to `/soak/surface` (no marker is built to go unread).
    pub fn has_listeners(&self) -> bool {
        self.listeners.load(Ordering::Acquire)
    }

    /// The flag behind [`Self::has_listeners`], for another thread to read.
    pub fn listener_flag(&self) -> Arc<AtomicBool> {
        self.listeners.clone()
    }

    /// Hands the markers to the publisher; false (dropped) when it is busy.
    pub fn offer(&self, markers: MarkerArray) -> bool {
        self.sender.try_send(Outgoing::Surface(markers)).is_ok()
    }
}

impl Drop for RosOutputs {
    fn drop(&mut self) {
        self.sender = None;
        if self.thread.take().is_some_and(|t| t.join().is_err()) {
            eprintln!("soak: the ROS publisher thread panicked");
        }
    }
}
