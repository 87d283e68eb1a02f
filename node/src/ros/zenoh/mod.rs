//! The node over Zenoh, as rmw_zenoh (ROS 2 Kilted's tier-1 middleware) runs
//! one: a session in peer mode that connects to a Zenoh router (default
//! `tcp/localhost:7447`, rmw_zenoh's) with multicast scouting off, so that
//! discovery goes through the router and crosses routed networks; the data
//! under rmw_zenoh's key expressions, in CDR with the encapsulation header,
//! each sample with rmw_zenoh's attachment ([`attachment`]); a liveliness
//! token for the node and for each of its publishers and subscriptions
//! ([`names`]), so that `ros2 node list` and `ros2 topic list` on rmw_zenoh
//! show them.
//!
//! Not served over Zenoh: the parameter services (rmw_zenoh's services are
//! queryables; parameters still arrive on `/soak/parameter_updates`) and
//! `/parameter_events`.

pub mod attachment;
pub mod names;

use super::wire::{ControlCloud, Inlet, Message, Started, Wire};
use crate::cdr;
use crate::topics::{self, Topic};
use anyhow::{anyhow, Context as _, Result};
use attachment::Attachment;
use names::EntityKind;
use soak_msgs::rcl_interfaces::ParameterEvent;
use zenoh::handlers::{RingChannel, RingChannelHandler};
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::sample::Sample;
use zenoh::{Session, Wait};

/// Samples an input topic keeps until the simulation takes them; older ones are dropped.
const INPUT_QUEUE: usize = 64;

/// Opens the session and declares the node, its publishers and its subscriptions.
pub fn start(domain: u16, router: &str) -> Result<Started> {
    let session =
        zenoh::open(session_config(router)?).wait().map_err(|e| anyhow!("opening a Zenoh session to {router}: {e}"))?;
    let zid = session.zid().to_string();
    let node_id = 0;
    let mut entity_ids = 1..;
    let mut tokens =
        vec![declare_token(&session, &names::liveliness_token(domain, &zid, node_id, 0, EntityKind::Node, None)?)?];
    let mut publishers = Vec::new();
    for topic in topics::ALL.iter().filter(|t| !t.inbound) {
        let token = names::liveliness_token(
            domain,
            &zid,
            node_id,
            entity_ids.next().unwrap_or(0),
            EntityKind::Publisher,
            Some(topic),
        )?;
        let key = names::data_key(domain, topic)?;
        let publisher = session
            .declare_publisher(key.clone())
            // Never waits for a slow reader, as over DDS.
            .congestion_control(CongestionControl::Drop)
            .wait()
            .map_err(|e| anyhow!("declaring a Zenoh publisher on {key}: {e}"))?;
        publishers.push(ZenohPublisher { topic, publisher, gid: names::gid(&token), sequence_number: 0 });
        tokens.push(declare_token(&session, &token)?);
    }
    let mut subscribe = |topic: &'static Topic| -> Result<Subscriber<RingChannelHandler<Sample>>> {
        let token = names::liveliness_token(
            domain,
            &zid,
            node_id,
            entity_ids.next().unwrap_or(0),
            EntityKind::Subscription,
            Some(topic),
        )?;
        tokens.push(declare_token(&session, &token)?);
        let key = names::data_key(domain, topic)?;
        session
            .declare_subscriber(key.clone())
            .with(RingChannel::new(INPUT_QUEUE))
            .wait()
            .map_err(|e| anyhow!("declaring a Zenoh subscriber on {key}: {e}"))
    };
    let inlet =
        ZenohInlet { control: subscribe(&topics::CONTROL)?, parameter_updates: subscribe(&topics::PARAMETER_UPDATES)? };
    if session.info().routers_zid().wait().next().is_none() {
        eprintln!("soak: no Zenoh router at {router} yet (start one, e.g. `ros2 run rmw_zenoh_cpp rmw_zenohd`); connecting in the background");
    }
    let wire = ZenohWire { publishers, _tokens: tokens, _session: session };
    // No parameter services over Zenoh: nothing ever arrives on this channel.
    let (_, parameter_changes) = std::sync::mpsc::channel();
    Ok(Started { wire: Box::new(wire), inlet: Box::new(inlet), parameter_changes })
}

/// rmw_zenoh's session configuration: a peer that connects to the router,
/// discovers the others through it (gossip), and listens on loopback only.
fn session_config(router: &str) -> Result<zenoh::Config> {
    let mut config = zenoh::Config::default();
    let entries = [
        ("mode", "\"peer\"".to_string()),
        ("connect/endpoints", format!("[{}]", serde_json::to_string(router)?)),
        ("listen/endpoints", "[\"tcp/localhost:0\"]".to_string()),
        ("scouting/multicast/enabled", "false".to_string()),
        ("scouting/gossip/enabled", "true".to_string()),
    ];
    for (key, value) in entries {
        config.insert_json5(key, &value).map_err(|e| anyhow!("Zenoh configuration {key} = {value}: {e}"))?;
    }
    Ok(config)
}

fn declare_token(session: &Session, token: &str) -> Result<LivelinessToken> {
    session
        .liveliness()
        .declare_token(token.to_string())
        .wait()
        .map_err(|e| anyhow!("declaring the liveliness token {token}: {e}"))
}

struct ZenohPublisher {
    topic: &'static Topic,
    publisher: Publisher<'static>,
    gid: [u8; 16],
    sequence_number: i64,
}

struct ZenohWire {
    publishers: Vec<ZenohPublisher>,
    /// Held for as long as the node lives: dropping one tells the graph the entity is gone.
    _tokens: Vec<LivelinessToken>,
    _session: Session,
}

impl ZenohWire {
    fn publisher(&self, topic: &Topic) -> Option<&ZenohPublisher> {
        self.publishers.iter().find(|p| p.topic.name == topic.name)
    }
}

impl Wire for ZenohWire {
    fn publish(&mut self, topic: &'static Topic, message: Message) -> Result<()> {
        let payload = match message {
            Message::Cloud(cloud) => cdr::encode_point_cloud(&cloud),
            Message::Stats(m) => cdr::encode(&m)?,
            Message::Clock(m) => cdr::encode(&m)?,
            Message::Markers(m) => cdr::encode(&m)?,
        };
        let p = self.publishers.iter_mut().find(|p| p.topic.name == topic.name).context("no such publisher")?;
        p.sequence_number += 1;
        let attachment = Attachment {
            sequence_number: p.sequence_number,
            source_timestamp: attachment::now_ns(),
            source_gid: p.gid,
        };
        p.publisher
            .put(payload)
            .attachment(attachment.to_bytes())
            .wait()
            .map_err(|e| anyhow!("publishing {} over Zenoh: {e}", topic.name))
    }

    fn has_subscribers(&self, topic: &'static Topic) -> bool {
        self.publisher(topic).is_some_and(|p| p.publisher.matching_status().wait().is_ok_and(|s| s.matching()))
    }
}

struct ZenohInlet {
    control: Subscriber<RingChannelHandler<Sample>>,
    parameter_updates: Subscriber<RingChannelHandler<Sample>>,
}

/// The next sample of `subscriber`, decoded from CDR.
fn take<T: serde::de::DeserializeOwned>(
    subscriber: &Subscriber<RingChannelHandler<Sample>>,
) -> Option<Result<T, String>> {
    match subscriber.handler().try_recv() {
        Ok(Some(sample)) => Some(cdr::decode(&sample.payload().to_bytes()).map_err(|e| format!("{e:#}"))),
        Ok(None) => None,
        Err(e) => Some(Err(format!("the Zenoh subscriber closed: {e}"))),
    }
}

impl Inlet for ZenohInlet {
    fn take_control(&self) -> Option<Result<ControlCloud, String>> {
        take(&self.control)
    }

    fn take_parameter_update(&self) -> Option<Result<ParameterEvent, String>> {
        take(&self.parameter_updates)
    }
}
