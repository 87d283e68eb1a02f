//! The names rmw_zenoh gives things, so that a ROS 2 node on rmw_zenoh sees
//! `/soak` like any other node (read from rmw_zenoh's `liveliness_utils.cpp`
//! and `qos.cpp`):
//!
//! - data: `<domain>/<topic without its outer slashes>/<pkg>::msg::dds_::<Type>_/<RIHS01 hash>`;
//! - liveliness tokens: `@ros2_lv/<domain>/<session id>/<node id>/<entity id>/<NN|MP|MS>/<enclave>/<namespace>/<node>`,
//!   and for a publisher or subscription `/<topic>/<type>/<hash>/<qos>`, each
//!   name with its slashes as `%`;
//! - the QoS part: `reliability:durability:history,depth:deadline s,ns:lifespan s,ns:liveliness,lease s,ns`,
//!   each left empty where it is rmw_zenoh's default (reliable, volatile, keep last 42, infinite, automatic);
//! - an entity's GID: the 128-bit XXH3 of its token, low half first.

use crate::topics::{Qos, Topic};
use anyhow::{anyhow, Result};

/// What a liveliness token announces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EntityKind {
    Node,
    Publisher,
    Subscription,
}

impl EntityKind {
    fn code(self) -> &'static str {
        match self {
            EntityKind::Node => "NN",
            EntityKind::Publisher => "MP",
            EntityKind::Subscription => "MS",
        }
    }
}

/// The node's namespace and name, and the enclave rcl gives a node by default.
pub const NODE_NAMESPACE: &str = "/";
pub const NODE_NAME: &str = "soak";
const ENCLAVE: &str = "/";

/// The DDS-style type name rmw_zenoh puts in keys: `sensor_msgs::msg::dds_::PointCloud2_`.
pub fn type_name(topic: &Topic) -> String {
    let (package, message) = topic.message;
    format!("{package}::msg::dds_::{message}_")
}

/// `RIHS01_…` of the topic's message type, from the definitions soak carries.
pub fn type_hash(topic: &Topic) -> Result<String> {
    let (package, message) = topic.message;
    let name = format!("{package}/msg/{message}");
    let schema = soak_msgs::schema::named(&name).ok_or_else(|| anyhow!("no message definition for {name}"))?;
    soak_msgs::type_hash::rihs01(schema).map_err(|e| anyhow!("type hash of {name}: {e}"))
}

/// The key expression of the topic's data on `domain`.
pub fn data_key(domain: u16, topic: &Topic) -> Result<String> {
    Ok(format!("{domain}/{}/{}/{}", topic.name.trim_matches('/'), type_name(topic), type_hash(topic)?))
}

/// The liveliness token of the node (`topic: None`) or of one of its publishers or subscriptions.
pub fn liveliness_token(
    domain: u16,
    session: &str,
    node_id: u32,
    entity_id: u32,
    kind: EntityKind,
    topic: Option<&Topic>,
) -> Result<String> {
    let mut token = format!(
        "@ros2_lv/{domain}/{session}/{node_id}/{entity_id}/{}/{}/{}/{}",
        kind.code(),
        mangle(ENCLAVE),
        mangle(NODE_NAMESPACE),
        mangle(NODE_NAME)
    );
    if let Some(topic) = topic {
        token += &format!("/{}/{}/{}/{}", mangle(topic.name), type_name(topic), type_hash(topic)?, qos(topic.qos));
    }
    Ok(token)
}

fn mangle(name: &str) -> String {
    name.replace('/', "%")
}

/// rmw_qos_profile_t enum values (rmw/types.h).
const RELIABLE: u8 = 1;
const BEST_EFFORT: u8 = 2;

/// The QoS part of a token: what differs from rmw_zenoh's defaults.
pub fn qos(qos: Qos) -> String {
    let (reliability, depth) = match qos {
        Qos::Clouds => (RELIABLE, 1),
        Qos::Reliable => (RELIABLE, 10),
        Qos::BestEffort => (BEST_EFFORT, 1),
    };
    let reliability = if reliability == RELIABLE { String::new() } else { reliability.to_string() };
    // Durability volatile, history keep last, deadline, lifespan and liveliness: all defaults.
    format!("{reliability}::,{depth}:,:,:,,")
}

/// The GID rmw_zenoh derives from an entity's token (what `rmw_get_gid_for_publisher` returns).
pub fn gid(token: &str) -> [u8; 16] {
    let hash = xxhash_rust::xxh3::xxh3_128(token.as_bytes());
    let mut out = [0u8; 16];
    out[..8].copy_from_slice(&(hash as u64).to_le_bytes());
    out[8..].copy_from_slice(&((hash >> 64) as u64).to_le_bytes());
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::topics;

    #[test]
    fn keys_follow_rmw_zenoh() {
        // The PointCloud2 hash is the one rosbags gives for ROS 2 Jazzy (see soak_msgs::type_hash).
        let key = data_key(0, &topics::LIVE).unwrap();
        assert!(key.starts_with("0/soak/particles/live/sensor_msgs::msg::dds_::PointCloud2_/RIHS01_9198cabf"), "{key}");
        assert_eq!(key.split('/').count(), 6, "{key}");
        assert!(data_key(7, &topics::CLOCK).unwrap().starts_with("7/clock/rosgraph_msgs::msg::dds_::Clock_/RIHS01_"));
    }

    #[test]
    fn tokens_follow_rmw_zenoh() {
        let node = liveliness_token(3, "a1b2", 0, 0, EntityKind::Node, None).unwrap();
        assert_eq!(node, "@ros2_lv/3/a1b2/0/0/NN/%/%/soak");
        let publisher = liveliness_token(3, "a1b2", 0, 4, EntityKind::Publisher, Some(&topics::CLOCK)).unwrap();
        let parts: Vec<&str> = publisher.split('/').collect();
        // Admin space, domain, session, node, entity, kind, enclave, namespace, node, topic, type, hash, QoS.
        assert_eq!(parts.len(), 13, "{publisher}");
        assert_eq!(&parts[..10], ["@ros2_lv", "3", "a1b2", "0", "4", "MP", "%", "%", "soak", "%clock"]);
        assert_eq!(parts[10], "rosgraph_msgs::msg::dds_::Clock_");
        assert!(parts[11].starts_with("RIHS01_692f7a66"), "{publisher}");
        assert_eq!(parts[12], "2::,1:,:,:,,");
        assert!(parts.iter().all(|p| !p.is_empty()), "rmw_zenoh refuses a token with an empty part");
    }

    #[test]
    fn qos_leaves_out_the_defaults() {
        assert_eq!(qos(Qos::Clouds), "::,1:,:,:,,");
        assert_eq!(qos(Qos::Reliable), "::,10:,:,:,,");
        assert_eq!(qos(Qos::BestEffort), "2::,1:,:,:,,");
    }

    #[test]
    fn gids_are_xxh3_of_the_token() {
        // XXH3-128 of the empty input is 99aa06d3014798d86001c324468d497f (xxHash's own test vector).
        let empty = gid("");
        assert_eq!(u64::from_le_bytes(empty[..8].try_into().unwrap()), 0x6001c324468d497f);
        assert_eq!(u64::from_le_bytes(empty[8..].try_into().unwrap()), 0x99aa06d3014798d8);
        assert_ne!(gid("@ros2_lv/0/a/0/1/MP"), gid("@ros2_lv/0/a/0/2/MP"));
    }
}
