//! The ROS 2 side of `soak run` (ros2-client on RustDDS, no ROS install): node
//! `/soak` publishing `/soak/particles`, `/soak/stats` and `/clock`.
//!
//! Publishing never stalls the simulation: the simulation hands each output
//! frame to a publisher thread through a channel of one slot and drops the frame
//! when the slot is still full (clouds are best effort, keep last 1, anyway).
//! The node honours `ROS_DOMAIN_ID` and `ROS_LOCALHOST_ONLY=1` /
//! `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST` (loopback only).
//! It subscribes `/soak/control_particles` and `/soak/parameter_updates`
//! (reliable) and serves the six standard parameter services (ros2-client, which
//! also publishes `/parameter_events`): every simulation parameter is declared
//! with its range; a bad value is refused with the reason; an accepted one goes
//! to the simulation thread, which applies it at the next step boundary.

use anyhow::{anyhow, Context as _, Result};
use ros2_client::dds::rustdds::DomainParticipantBuilder;
use ros2_client::{
    qos::{History, Reliability},
    Context, MessageTypeName, Name, Node, NodeName, NodeOptions, ParameterValue as RosValue, Publisher, QosProfile,
    Subscription,
};
use soak_core::parameters::{check_parameter, ParameterSpec, ParameterValue};
use soak_msgs::diagnostic_msgs::DiagnosticArray;
use soak_msgs::rcl_interfaces::ParameterEvent;
use soak_msgs::rosgraph_msgs::Clock;
use soak_msgs::sensor_msgs::PointCloud2;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{channel, sync_channel, Receiver, RecvTimeoutError, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

/// One output frame for the publisher thread.
pub struct Frame {
    pub particles: PointCloud2,
    /// Same stamp as `particles`.
    pub wetness: PointCloud2,
    pub stats: DiagnosticArray,
    pub clock: Clock,
}

/// Where the node connects, from the ROS environment variables.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RosEnvironment {
    pub domain_id: u16,
    pub localhost_only: bool,
}

impl RosEnvironment {
    pub fn from_env() -> Result<Self> {
        Self::parse(|k| std::env::var(k).ok())
    }

    pub fn parse(get: impl Fn(&str) -> Option<String>) -> Result<Self> {
        let domain_id = match get("ROS_DOMAIN_ID").filter(|v| !v.trim().is_empty()) {
            None => 0,
            Some(v) => match v.trim().parse::<u16>() {
                Ok(d) if d <= 232 => d,
                _ => return Err(anyhow!("ROS_DOMAIN_ID={v}: expected an integer in 0..=232")),
            },
        };
        let localhost_only = get("ROS_LOCALHOST_ONLY").is_some_and(|v| v.trim() == "1")
            || get("ROS_AUTOMATIC_DISCOVERY_RANGE").is_some_and(|v| v.trim().eq_ignore_ascii_case("LOCALHOST"));
        Ok(Self { domain_id, localhost_only })
    }
}

/// The running node: frames go in through [`RosOutputs::offer`].
pub struct RosOutputs {
    sender: Option<SyncSender<Frame>>,
    thread: Option<JoinHandle<()>>,
    control: Subscription<PointCloud2>,
    parameter_updates: Subscription<ParameterEvent>,
    /// Parameter changes accepted by the parameter services.
    parameter_changes: Receiver<(String, ParameterValue)>,
    /// Set while the publisher thread holds a frame it has not sent yet.
    busy: Arc<AtomicBool>,
    /// Whether any reader is matched on /soak/particles or /soak/wetness.
    listeners: Arc<AtomicBool>,
    /// Frames dropped because the publisher was still busy with the previous one.
    pub dropped: u64,
}

struct Publishers {
    particles: Publisher<PointCloud2>,
    wetness: Publisher<PointCloud2>,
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
        options = options.parameter_validator(Box::new(move |name, value| {
            if name == Self::PAUSED {
                return match value {
                    RosValue::Boolean(_) => Ok(()),
                    other => Err(format!("{name} takes a bool, got {other:?}")),
                };
            }
            check_parameter(&specs, name, to_core(value)?)
        }));
        let changes = Mutex::new(changes);
        options = options.parameter_set_action(Box::new(move |name, value| {
            let sender = changes.lock().map_err(|_| "parameter channel poisoned".to_string())?;
            sender.send((name.to_string(), to_core(value)?)).map_err(|_| "the simulation has stopped".to_string())
        }));
        let mut node = context
            .new_node(NodeName::new("/", "soak").map_err(|e| anyhow!("{e:?}"))?, options)
            .map_err(|e| anyhow!("creating node /soak: {e:?}"))?;
        let best_effort = QosProfile::subscription_default()
            .reliability(Reliability::BestEffort)
            .history(History::KeepLast { depth: 1 });
        let reliable = QosProfile::publisher_default().history(History::KeepLast { depth: 10 });
        let publishers = Publishers {
            particles: publisher(&mut node, "/soak", "particles", ("sensor_msgs", "PointCloud2"), &best_effort)?,
            wetness: publisher(&mut node, "/soak", "wetness", ("sensor_msgs", "PointCloud2"), &best_effort)?,
            stats: publisher(&mut node, "/soak", "stats", ("diagnostic_msgs", "DiagnosticArray"), &reliable)?,
            clock: publisher(&mut node, "/", "clock", ("rosgraph_msgs", "Clock"), &best_effort)?,
        };
        let control = subscription(&mut node, "control_particles", ("sensor_msgs", "PointCloud2"), &reliable)?;
        let parameter_updates =
            subscription(&mut node, "parameter_updates", ("rcl_interfaces", "ParameterEvent"), &reliable)?;
        let spinner = node.spinner().map_err(|e| anyhow!("node spinner: {e:?}"))?;
        let (sender, receiver) = sync_channel::<Frame>(1);
        let busy = Arc::new(AtomicBool::new(false));
        let publishing = busy.clone();
        let listeners = Arc::new(AtomicBool::new(false));
        let listened = listeners.clone();
        let thread = std::thread::Builder::new()
            .name("soak-ros".into())
            .spawn(move || {
                // The spinner runs the node's background work (discovery, graph).
                std::thread::spawn(move || {
                    let _ = futures::executor::block_on(spinner.spin());
                });
                let _keep = context;
                loop {
                    match receiver.recv_timeout(Duration::from_millis(200)) {
                        Ok(frame) => {
                            // Best effort by design: a failed publish is not the simulation's problem.
                            let _ = publishers.clock.publish(frame.clock);
                            let _ = publishers.particles.publish(frame.particles);
                            let _ = publishers.wetness.publish(frame.wetness);
                            let _ = publishers.stats.publish(frame.stats);
                            publishing.store(false, Ordering::Release);
                        }
                        Err(RecvTimeoutError::Timeout) => {}
                        Err(RecvTimeoutError::Disconnected) => break,
                    }
                    let clouds = [&publishers.particles, &publishers.wetness];
                    let watched = clouds.iter().any(|p| p.get_subscription_count(&node) > 0);
                    listened.store(watched, Ordering::Release);
                }
            })
            .context("starting the ROS publisher thread")?;
        Ok(Self {
            sender: Some(sender),
            thread: Some(thread),
            control,
            parameter_updates,
            parameter_changes,
            busy,
            listeners,
            dropped: 0,
        })
    }

    /// Hands a frame to the publisher without waiting; drops it if the publisher is busy.
    pub fn offer(&mut self, frame: Frame) {
        if let Some(sender) = &self.sender {
            self.busy.store(true, Ordering::Release);
            match sender.try_send(frame) {
                Ok(()) => {}
                Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => self.dropped += 1,
            }
        }
    }

    /// Whether the publisher has sent everything it was given (a live frame
    /// built now would go out at once rather than be dropped).
    pub fn idle(&self) -> bool {
        !self.busy.load(Ordering::Acquire)
    }

    /// Whether another node subscribes to the particle or wetness cloud (a live
    /// cloud nobody reads is not built).
    pub fn has_listeners(&self) -> bool {
        self.listeners.load(Ordering::Acquire)
    }
}

impl RosOutputs {
    /// Every control cloud that arrived since the last call; a message that
    /// does not even decode comes back as its error.
    pub fn take_control(&self) -> Vec<Result<PointCloud2, String>> {
        let mut out = Vec::new();
        loop {
            match self.control.take() {
                Ok(Some((cloud, _info))) => out.push(Ok(cloud)),
                Ok(None) => return out,
                Err(e) => {
                    out.push(Err(format!("undecodable message: {e:?}")));
                    return out;
                }
            }
        }
    }
}

impl RosOutputs {
    /// Parameter changes since the last call: accepted by the services, or
    /// asked for on `/soak/parameter_updates` (to be checked by the simulation).
    pub fn take_parameter_changes(&self) -> Vec<Result<(String, ParameterValue), String>> {
        let mut out: Vec<Result<(String, ParameterValue), String>> =
            self.parameter_changes.try_iter().map(Ok).collect();
        loop {
            match self.parameter_updates.take() {
                Ok(Some((event, _))) => {
                    for p in event.new_parameters.iter().chain(&event.changed_parameters) {
                        out.push(
                            from_message(&p.value).map(|v| (p.name.clone(), v)).map_err(|e| format!("{}: {e}", p.name)),
                        );
                    }
                }
                Ok(None) => return out,
                Err(e) => {
                    out.push(Err(format!("undecodable /soak/parameter_updates message: {e:?}")));
                    return out;
                }
            }
        }
    }
}

/// A ROS parameter value as the simulation takes it (integers count as doubles).
fn to_core(value: &RosValue) -> Result<ParameterValue, String> {
    match value {
        RosValue::Double(v) => Ok(ParameterValue::Double(*v as soak_core::Real)),
        RosValue::Integer(v) => Ok(ParameterValue::Double(*v as soak_core::Real)),
        RosValue::Boolean(b) => Ok(ParameterValue::Bool(*b)),
        other => Err(format!("expected a double, got {other:?}")),
    }
}

/// A parameter value of an rcl_interfaces message.
pub fn from_message(value: &soak_msgs::rcl_interfaces::ParameterValue) -> Result<ParameterValue, String> {
    use soak_msgs::rcl_interfaces::parameter_type as t;
    match value.kind {
        t::DOUBLE => Ok(ParameterValue::Double(value.double_value as soak_core::Real)),
        t::INTEGER => Ok(ParameterValue::Double(value.integer_value as soak_core::Real)),
        t::BOOL => Ok(ParameterValue::Bool(value.bool_value)),
        other => Err(format!("parameter type {other} is not a double or bool")),
    }
}

impl Drop for RosOutputs {
    fn drop(&mut self) {
        self.sender = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// A DDS participant on the environment's domain and networks.
fn ros_context(env: &RosEnvironment) -> Result<Context> {
    let mut builder = DomainParticipantBuilder::new(env.domain_id);
    if env.localhost_only {
        builder = builder.with_only_networks([std::net::Ipv4Addr::LOCALHOST]);
    }
    let participant = builder.build().map_err(|e| anyhow!("starting DDS on domain {}: {e:?}", env.domain_id))?;
    Context::from_domain_participant(participant).map_err(|e| anyhow!("ROS 2 context: {e:?}"))
}

/// A node of its own (`/soak_listener`) that subscribes to `/soak/particles` and
/// counts the clouds that arrive: the benchmark's stand-in for a viewer.
pub struct CloudListener {
    received: Arc<AtomicU64>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl CloudListener {
    pub fn start(env: &RosEnvironment) -> Result<Self> {
        let context = ros_context(env)?;
        let mut node = context
            .new_node(
                NodeName::new("/", "soak_listener").map_err(|e| anyhow!("{e:?}"))?,
                NodeOptions::new().enable_rosout(false),
            )
            .map_err(|e| anyhow!("creating node /soak_listener: {e:?}"))?;
        let qos = QosProfile::subscription_default()
            .reliability(Reliability::BestEffort)
            .history(History::KeepLast { depth: 1 });
        let clouds = subscription::<PointCloud2>(&mut node, "particles", ("sensor_msgs", "PointCloud2"), &qos)?;
        let spinner = node.spinner().map_err(|e| anyhow!("node spinner: {e:?}"))?;
        std::thread::spawn(move || {
            let _ = futures::executor::block_on(spinner.spin());
        });
        let (received, stop) = (Arc::new(AtomicU64::new(0)), Arc::new(AtomicBool::new(false)));
        let (count, stopped) = (received.clone(), stop.clone());
        let thread = std::thread::Builder::new()
            .name("soak-listener".into())
            .spawn(move || {
                let _keep = (context, node);
                while !stopped.load(Ordering::Acquire) {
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
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn subscription<M: serde::de::DeserializeOwned + 'static>(
    node: &mut Node,
    name: &str,
    (package, type_name): (&str, &str),
    qos: &QosProfile,
) -> Result<Subscription<M>> {
    let topic = node
        .create_topic(
            &Name::new("/soak", name).map_err(|e| anyhow!("topic name /soak/{name}: {e:?}"))?,
            MessageTypeName::new(package, type_name),
            qos,
        )
        .map_err(|e| anyhow!("creating topic {name}: {e:?}"))?;
    node.create_subscription::<M>(&topic, None).map_err(|e| anyhow!("subscribing /soak/{name}: {e:?}"))
}

fn publisher<M: serde::Serialize>(
    node: &mut Node,
    namespace: &str,
    name: &str,
    (package, type_name): (&str, &str),
    qos: &QosProfile,
) -> Result<Publisher<M>> {
    let topic = node
        .create_topic(
            &Name::new(namespace, name).map_err(|e| anyhow!("topic name {namespace}/{name}: {e:?}"))?,
            MessageTypeName::new(package, type_name),
            qos,
        )
        .map_err(|e| anyhow!("creating topic {name}: {e:?}"))?;
    node.create_publisher::<M>(&topic, None).map_err(|e| anyhow!("creating publisher {name}: {e:?}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn environment_is_read_and_checked() {
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            RosEnvironment::parse(|k| pairs.iter().find(|(n, _)| *n == k).map(|(_, v)| v.to_string()))
        };
        assert_eq!(env(&[]).unwrap(), RosEnvironment { domain_id: 0, localhost_only: false });
        assert_eq!(env(&[("ROS_DOMAIN_ID", "42"), ("ROS_LOCALHOST_ONLY", "1")]).unwrap().domain_id, 42);
        assert!(env(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "localhost")]).unwrap().localhost_only);
        let e = env(&[("ROS_DOMAIN_ID", "banana")]).unwrap_err().to_string();
        assert!(e.contains("0..=232"), "{e}");
        assert!(env(&[("ROS_DOMAIN_ID", "300")]).is_err());
    }
}
