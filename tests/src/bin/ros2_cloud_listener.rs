//! A ROS 2 node of its own (ros2-client on RustDDS), in a process of its own,
//! that subscribes to a PointCloud2 topic as a user's node would and reports
//! what arrived: `received N clouds of P points (B bytes each) in S s; U undecodable`.
//!
//! `ros2_cloud_listener DOMAIN TOPIC SECONDS best_effort|reliable [--stall-after S]`:
//! with `--stall-after`, it stops reading after S seconds but stays subscribed
//! (a slow reader); the node must not slow down for it.

use ros2_client::dds::rustdds::DomainParticipantBuilder;
use ros2_client::{
    qos::{History, Reliability, WhenFull},
    Context, MessageTypeName, Name, NodeName, NodeOptions, QosProfile,
};
use soak_msgs::sensor_msgs::PointCloud2;
use std::time::{Duration, Instant};

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: ros2_cloud_listener DOMAIN TOPIC SECONDS best_effort|reliable [--stall-after S]";
    let [_, domain, topic, seconds, reliability, rest @ ..] = args.as_slice() else { return Err(usage.into()) };
    let domain: u16 = domain.parse().map_err(|_| usage)?;
    let seconds: f64 = seconds.parse().map_err(|_| usage)?;
    let stall_after = match rest {
        [flag, s] if flag == "--stall-after" => Some(s.parse::<f64>().map_err(|_| usage)?),
        [] => None,
        _ => return Err(usage.into()),
    };
    let reliability = match reliability.as_str() {
        "best_effort" => Reliability::BestEffort,
        "reliable" => Reliability::Reliable { when_full: WhenFull::DEFAULT },
        _ => return Err(usage.into()),
    };
    let (namespace, name) = topic.rsplit_once('/').ok_or(usage)?;
    let participant = DomainParticipantBuilder::new(domain)
        .with_only_networks([std::net::Ipv4Addr::LOCALHOST])
        .build()
        .map_err(|e| format!("{e:?}"))?;
    let context = Context::from_domain_participant(participant).map_err(|e| format!("{e:?}"))?;
    let mut node = context
        .new_node(NodeName::new("/", "cloud_listener").map_err(|e| format!("{e:?}"))?, NodeOptions::new())
        .map_err(|e| format!("{e:?}"))?;
    let qos = QosProfile::subscription_default().reliability(reliability).history(History::KeepLast { depth: 1 });
    let topic = node
        .create_topic(
            &Name::new(namespace, name).map_err(|e| format!("{e:?}"))?,
            MessageTypeName::new("sensor_msgs", "PointCloud2"),
            &qos,
        )
        .map_err(|e| format!("{e:?}"))?;
    let clouds = node.create_subscription::<PointCloud2>(&topic, None).map_err(|e| format!("{e:?}"))?;
    let spinner = node.spinner().map_err(|e| format!("{e:?}"))?;
    std::thread::spawn(move || futures::executor::block_on(spinner.spin()));
    let start = Instant::now();
    let (mut received, mut points, mut bytes, mut undecodable) = (0u64, 0usize, 0usize, 0u64);
    let mut first: Option<Instant> = None;
    while start.elapsed().as_secs_f64() < seconds {
        if stall_after.is_some_and(|s| start.elapsed().as_secs_f64() > s) {
            std::thread::sleep(Duration::from_millis(50));
            continue;
        }
        match clouds.take() {
            Ok(Some((cloud, _))) => {
                first.get_or_insert_with(Instant::now);
                received += 1;
                (points, bytes) = ((cloud.width * cloud.height) as usize, cloud.data.len());
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(1)),
            Err(e) => {
                if undecodable == 0 {
                    eprintln!("first undecodable sample: {e:?}");
                }
                undecodable += 1;
            }
        }
    }
    let span = first.map_or(0.0, |t| t.elapsed().as_secs_f64());
    println!(
        "received {received} clouds of {points} points ({bytes} bytes each) in {span:.2} s; {undecodable} undecodable"
    );
    Ok(())
}
