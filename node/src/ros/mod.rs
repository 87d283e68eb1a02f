//! The ROS 2 side of `soak run` (ros2-client on RustDDS, no ROS install):
//! the node and its publisher thread ([`node`]), what it takes in ([`inputs`]:
//! control particles and parameter changes), and a listener the benchmark
//! uses as a viewer ([`listener`]). Here: where the node connects
//! ([`RosEnvironment`]) and the topic helpers the three share.
//!
//! The node honours `ROS_DOMAIN_ID` and `ROS_LOCALHOST_ONLY=1` /
//! `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST` (loopback only).

mod inputs;
mod listener;
mod node;

pub use inputs::from_message;
pub use listener::CloudListener;
pub use node::{Dropped, RosOutputs, SurfaceOutlet};

use crate::topics::{Qos, Topic};
use anyhow::{anyhow, Result};
use ros2_client::dds::rustdds::DomainParticipantBuilder;
use ros2_client::{Context, MessageTypeName, Name, Node, Publisher, Subscription};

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

pub(super) fn publisher<M: serde::Serialize>(node: &mut Node, topic: &Topic) -> Result<Publisher<M>> {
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
