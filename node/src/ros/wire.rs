//! What the node needs of a middleware, whichever it is: publish a message on
//! one of its topics, tell whether anyone subscribes, and hand over what came
//! in on its two input topics. [`super::dds`] and [`super::zenoh`] are the two.

use crate::control_input::DEFAULT_MAX_CONTROL_PARTICLES as MAX_CONTROL_POINTS;
use crate::topics::Topic;
use anyhow::Result;
use soak_core::params::ParameterValue;
use soak_msgs::diagnostic_msgs::DiagnosticArray;
use soak_msgs::rcl_interfaces::ParameterEvent;
use soak_msgs::rosgraph_msgs::Clock;
use soak_msgs::sensor_msgs::PointCloud2;
use soak_msgs::visualization_msgs::MarkerArray;
use soak_msgs::BoundedCloud;
use std::sync::mpsc::Receiver;
use std::sync::Arc;

use crate::refusal::Refusal;

/// One message for one of the node's outbound topics.
pub enum Message {
    /// A cloud, shared with the other consumers of its frame.
    Cloud(Arc<PointCloud2>),
    Stats(DiagnosticArray),
    Clock(Clock),
    Markers(MarkerArray),
}

/// The publishing side, owned by the node's publisher thread.
pub trait Wire: Send {
    /// Sends `message` on `topic` (one of [`crate::topics::ALL`] the node publishes).
    fn publish(&mut self, topic: &'static Topic, message: Message) -> Result<()>;
    /// Whether another node subscribes to `topic` now.
    fn has_subscribers(&self, topic: &'static Topic) -> bool;
}

/// A control cloud as it arrived: kept, or too large to read.
pub type ControlCloud = BoundedCloud<MAX_CONTROL_POINTS>;

/// The receiving side, read by the simulation thread at step boundaries. Each
/// `take_*` returns the next waiting message, `None` when there is none, or why
/// one did not decode.
pub trait Inlet {
    fn take_control(&self) -> Option<Result<ControlCloud, String>>;
    fn take_parameter_update(&self) -> Option<Result<ParameterEvent, String>>;
}

/// A started node: its publishing side, its inputs, and the parameter changes
/// its parameter services accepted or refused (DDS only: over Zenoh the node
/// serves no parameter services, and nothing ever arrives here).
pub struct Started {
    pub wire: Box<dyn Wire>,
    pub inlet: Box<dyn Inlet>,
    pub parameter_changes: Receiver<Result<(String, ParameterValue), Refusal>>,
}
