//! The node `/soak`: publishes `/soak/particles`, `/soak/wetness`,
//! `/soak/stats` and `/clock` at output frames (and `/soak/grains` with
//! `--grains N`), and the light `/soak/particles/live` between them, over
//! whichever middleware it was started on ([`super::wire`]).
//!
//! Publishing never stalls the simulation: the simulation hands each message
//! set to a publisher thread through a channel of two slots and drops it (and
//! counts it) when the publisher is still busy, so a slow or vanished
//! subscriber never holds the simulation up (clouds are best effort, keep
//! last 1, anyway). Frame clouds are shared (`Arc`) with the recording and Rerun:
//! built once, serialised by each consumer.
//! It takes `/soak/control_particles` and `/soak/parameter_updates`, and the
//! parameter changes of its parameter services ([`super::dds`]), at the
//! simulation's step boundaries ([`super::inputs`]).

use super::wire::{Inlet, Message, Started};
use super::{RosEnvironment, Transport};
use crate::frame::Frame;
use crate::refusal::Refusal;
use crate::topics::{self, Topic};
use anyhow::{Context as _, Result};
use soak_core::params::{ParameterSpec, ParameterValue};
use soak_msgs::sensor_msgs::PointCloud2;
use soak_msgs::visualization_msgs::MarkerArray;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, RecvTimeoutError, SyncSender, TrySendError};
use std::sync::Arc;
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
    pub(super) inlet: Box<dyn Inlet>,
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

impl Outgoing {
    /// The message set as topic and message pairs, in publishing order.
    fn messages(self) -> Vec<(&'static Topic, Message)> {
        match self {
            Outgoing::Frame(frame) => {
                let mut out = vec![
                    (&topics::CLOCK, Message::Clock(frame.clock)),
                    (&topics::PARTICLES, Message::Cloud(frame.particles)),
                    (&topics::WETNESS, Message::Cloud(frame.wetness)),
                ];
                out.extend(frame.grains.map(|g| (&topics::GRAINS, Message::Cloud(Arc::new(g)))));
                out.push((&topics::STATS, Message::Stats(frame.stats)));
                out
            }
            Outgoing::Live(cloud) => vec![(&topics::LIVE, Message::Cloud(Arc::new(cloud)))],
            Outgoing::Surface(markers) => vec![(&topics::SURFACE, Message::Markers(markers))],
        }
    }
}

impl RosOutputs {
    /// Parameter of the node itself (not of the simulation): stop stepping while true.
    pub const PAUSED: &'static str = super::dds::PAUSED;

    /// Starts the node on the environment's middleware.
    pub fn start(env: &RosEnvironment, parameters: &[ParameterSpec]) -> Result<Self> {
        let started = match &env.transport {
            Transport::Dds => super::dds::start(env, parameters)?,
            #[cfg(feature = "zenoh")]
            Transport::Zenoh { router } => super::zenoh::start(env.domain_id, router)?,
            #[cfg(not(feature = "zenoh"))]
            Transport::Zenoh { .. } => anyhow::bail!("this soak was built without the cargo feature zenoh"),
        };
        let Started { mut wire, inlet, parameter_changes } = started;
        let (sender, receiver) = sync_channel::<Outgoing>(2);
        let queued = Arc::new(AtomicU64::new(0));
        let publishing = queued.clone();
        let flag = || Arc::new(AtomicBool::new(false));
        let (listeners, live_listeners, grain_listeners, surface_listeners) = (flag(), flag(), flag(), flag());
        let watched: [(Arc<AtomicBool>, &[&'static Topic]); 4] = [
            (listeners.clone(), &[&topics::PARTICLES, &topics::WETNESS]),
            (live_listeners.clone(), &[&topics::LIVE]),
            (grain_listeners.clone(), &[&topics::GRAINS]),
            (surface_listeners.clone(), &[&topics::SURFACE]),
        ];
        let failed_publishes = Arc::new(AtomicU64::new(0));
        let failures = FailedPublishes(failed_publishes.clone());
        let thread = std::thread::Builder::new()
            .name("soak-ros".into())
            .spawn(move || loop {
                match receiver.recv_timeout(Duration::from_millis(200)) {
                    // Best effort by design: a failed publish does not stop the
                    // simulation, but it is counted and the first one is said.
                    Ok(outgoing) => {
                        let counted = !matches!(outgoing, Outgoing::Surface(_));
                        for (topic, message) in outgoing.messages() {
                            failures.note(topic.name, wire.publish(topic, message));
                        }
                        if counted {
                            publishing.fetch_sub(1, Ordering::AcqRel);
                        }
                    }
                    Err(RecvTimeoutError::Timeout) => {}
                    Err(RecvTimeoutError::Disconnected) => break,
                }
                for (flag, topics) in &watched {
                    flag.store(topics.iter().any(|t| wire.has_subscribers(t)), Ordering::Release);
                }
            })
            .context("starting the ROS publisher thread")?;
        Ok(Self {
            sender: Some(sender),
            thread: Some(thread),
            inlet,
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
