//! The node over DDS: ros2-client on RustDDS (no ROS install). It publishes
//! every outbound topic, subscribes the two inbound ones, and serves the six
//! standard parameter services (ros2-client, which also publishes
//! `/parameter_events`): every simulation parameter is declared with its
//! range; a bad value is refused with the reason; an accepted one goes to the
//! simulation thread, which applies it at the next step boundary.

use super::inputs::to_core;
use super::wire::{ControlCloud, Inlet, Message, Started, Wire};
use super::RosEnvironment;
use crate::refusal::{self};
use crate::topics::{self, Qos, Topic};
use anyhow::{anyhow, Result};
use ros2_client::dds::rustdds::DomainParticipantBuilder;
use ros2_client::{
    Context, MessageTypeName, Name, Node, NodeName, NodeOptions, ParameterValue as RosValue, Publisher, Subscription,
};
use soak_core::params::{ParameterSpec, ParameterValue};
use soak_msgs::diagnostic_msgs::DiagnosticArray;
use soak_msgs::rcl_interfaces::ParameterEvent;
use soak_msgs::rosgraph_msgs::Clock;
use soak_msgs::sensor_msgs::PointCloud2;
use soak_msgs::visualization_msgs::MarkerArray;
use std::sync::mpsc::channel;
use std::sync::{Arc, Mutex};

/// Parameter of the node itself (not of the simulation): stop stepping while true.
pub const PAUSED: &str = "solver.paused";

/// Starts the node `/soak` on the environment's DDS domain.
pub fn start(env: &RosEnvironment, parameters: &[ParameterSpec]) -> Result<Started> {
    let context = ros_context(env)?;
    let (changes, parameter_changes) = channel();
    let mut options = NodeOptions::new().enable_rosout(false).start_parameter_services(true);
    options = options.declare_parameter(PAUSED, RosValue::Boolean(false));
    for p in parameters {
        if let ParameterValue::Double(v) = p.value {
            options = options.declare_parameter(&p.name, RosValue::Double(soak_core::real_to_f64(v)));
        }
    }
    let specs = parameters.to_vec();
    let refusals = Mutex::new(changes.clone());
    options = options.parameter_validator(Box::new(move |name, value| {
        if name == PAUSED {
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
    let mut clouds = Vec::new();
    for topic in [&topics::PARTICLES, &topics::WETNESS, &topics::LIVE, &topics::GRAINS] {
        clouds.push((topic.name, publisher(&mut node, topic)?));
    }
    let surface = publisher(&mut node, &topics::SURFACE)?;
    let stats = publisher(&mut node, &topics::STATS)?;
    let clock = publisher(&mut node, &topics::CLOCK)?;
    let inlet = DdsInlet {
        control: subscription(&mut node, &topics::CONTROL, None)?,
        parameter_updates: subscription(&mut node, &topics::PARAMETER_UPDATES, None)?,
    };
    let spinner = node.spinner().map_err(|e| anyhow!("node spinner: {e:?}"))?;
    // The spinner runs the node's background work (discovery, graph, parameter services).
    std::thread::Builder::new().name("soak-ros-spin".into()).spawn(move || {
        if let Err(e) = futures::executor::block_on(spinner.spin()) {
            eprintln!("soak: the ROS 2 node's spinner stopped: {e:?}");
        }
    })?;
    let wire = DdsWire { clouds, surface, stats, clock, node, _context: context };
    Ok(Started { wire: Box::new(wire), inlet: Box::new(inlet), parameter_changes })
}

/// A cloud shared with the other consumers of a frame, serialised as the cloud itself.
struct SharedCloud(Arc<PointCloud2>);

impl std::fmt::Debug for SharedCloud {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "a cloud of {} points", self.0.width as u64 * self.0.height as u64)
    }
}

impl serde::Serialize for SharedCloud {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(serializer)
    }
}

struct DdsWire {
    /// The cloud topics' publishers, by topic name.
    clouds: Vec<(&'static str, Publisher<SharedCloud>)>,
    surface: Publisher<MarkerArray>,
    stats: Publisher<DiagnosticArray>,
    clock: Publisher<Clock>,
    node: Node,
    _context: Context,
}

impl DdsWire {
    fn cloud(&self, topic: &Topic) -> Option<&Publisher<SharedCloud>> {
        self.clouds.iter().find(|(name, _)| *name == topic.name).map(|(_, p)| p)
    }
}

impl Wire for DdsWire {
    fn publish(&mut self, topic: &'static Topic, message: Message) -> Result<()> {
        let sent = match message {
            Message::Cloud(cloud) => match self.cloud(topic) {
                Some(publisher) => publisher.publish(SharedCloud(cloud)).map_err(|e| format!("{e:?}")),
                None => Err("no cloud publisher".into()),
            },
            Message::Markers(m) if topic.name == topics::SURFACE.name => {
                self.surface.publish(m).map_err(|e| format!("{e:?}"))
            }
            Message::Stats(m) if topic.name == topics::STATS.name => {
                self.stats.publish(m).map_err(|e| format!("{e:?}"))
            }
            Message::Clock(m) if topic.name == topics::CLOCK.name => {
                self.clock.publish(m).map_err(|e| format!("{e:?}"))
            }
            _ => Err("not this topic's message type".into()),
        };
        sent.map_err(|e| anyhow!("publishing {}: {e}", topic.name))
    }

    fn has_subscribers(&self, topic: &'static Topic) -> bool {
        let count = match topic.name {
            n if n == topics::SURFACE.name => self.surface.get_subscription_count(&self.node),
            n if n == topics::STATS.name => self.stats.get_subscription_count(&self.node),
            n if n == topics::CLOCK.name => self.clock.get_subscription_count(&self.node),
            _ => self.cloud(topic).map_or(0, |p| p.get_subscription_count(&self.node)),
        };
        count > 0
    }
}

struct DdsInlet {
    control: Subscription<ControlCloud>,
    parameter_updates: Subscription<ParameterEvent>,
}

impl Inlet for DdsInlet {
    fn take_control(&self) -> Option<Result<ControlCloud, String>> {
        self.control.take().map_err(|e| format!("{e:?}")).transpose().map(|r| r.map(|(m, _info)| m))
    }

    fn take_parameter_update(&self) -> Option<Result<ParameterEvent, String>> {
        self.parameter_updates.take().map_err(|e| format!("{e:?}")).transpose().map(|r| r.map(|(m, _info)| m))
    }
}

/// A DDS participant on the environment's domain and networks.
pub(super) fn ros_context(env: &RosEnvironment) -> Result<Context> {
    let mut builder = DomainParticipantBuilder::new(env.domain_id);
    if env.localhost_only {
        builder = builder.with_only_networks([std::net::Ipv4Addr::LOCALHOST]);
    }
    let participant = builder.build().map_err(|e| anyhow!("starting DDS on domain {}: {e:?}", env.domain_id))?;
    Context::from_domain_participant(participant).map_err(|e| anyhow!("ROS 2 context: {e:?}"))
}

/// A subscription to `topic`, with its own QoS or `qos`.
pub(super) fn subscription<M: serde::de::DeserializeOwned + 'static>(
    node: &mut Node,
    topic: &Topic,
    qos: Option<Qos>,
) -> Result<Subscription<M>> {
    let dds_topic = create_topic(node, topic, qos.unwrap_or(topic.qos))?;
    node.create_subscription::<M>(&dds_topic, None).map_err(|e| anyhow!("subscribing {}: {e:?}", topic.name))
}

fn publisher<M: serde::Serialize>(node: &mut Node, topic: &Topic) -> Result<Publisher<M>> {
    let dds_topic = create_topic(node, topic, topic.qos)?;
    node.create_publisher::<M>(&dds_topic, None).map_err(|e| anyhow!("creating publisher {}: {e:?}", topic.name))
}

fn create_topic(node: &mut Node, topic: &Topic, qos: Qos) -> Result<ros2_client::dds::rustdds::Topic> {
    let (namespace, base) = topic.split();
    let (package, type_name) = topic.message;
    node.create_topic(
        &Name::new(namespace, base).map_err(|e| anyhow!("topic name {}: {e:?}", topic.name))?,
        MessageTypeName::new(package, type_name),
        &qos.profile(),
    )
    .map_err(|e| anyhow!("creating topic {}: {e:?}", topic.name))
}
