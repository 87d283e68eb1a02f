//! ROS 2 over Zenoh (`soak run … --transport zenoh`) with an independent peer:
//! Python eclipse-zenoh running a router in process, naming keys as rmw_zenoh
//! does with rosbags' type hashes (tests/peers/zenoh_peer.py). It receives
//! `/soak/particles/live` and `/soak/stats` with rmw_zenoh's attachments, sees
//! soak's liveliness tokens, and drives a control particle; once on loopback,
//! once across a routed hop between two network namespaces, where DDS's
//! multicast discovery does not reach (the DDS control of the same set-up).

mod common;

use std::process::{Command, Output, Stdio};

/// The node's arguments: the water of `control_drag`, driven by the peer's control particle only.
const NODE: [&str; 8] =
    ["run", "control_drag", "--until", "1000", "--no-record", "--set", "solver.particle_spacing_m=0.08", "--transport"];

fn zenoh_node(netns: Option<&str>, endpoint: &str) -> std::process::Child {
    let mut command = in_namespace(netns, common::soak_bin().to_str().unwrap());
    command
        .args(NODE)
        .args(["zenoh", "--zenoh-endpoint", endpoint, "--set", "control_particles=[]"])
        .env("ROS_DOMAIN_ID", "0")
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting soak")
}

fn in_namespace(netns: Option<&str>, program: &str) -> Command {
    match netns {
        Some(ns) => {
            let mut c = Command::new("ip");
            c.args(["netns", "exec", ns, program]);
            c
        }
        None => Command::new(program),
    }
}

/// Runs the peer for `seconds` as a router on `listen` (in `netns`), beside a node that
/// connects to `endpoint`; returns the peer's counts and the node's output.
fn peer_beside_node(
    netns: (Option<&str>, Option<&str>),
    listen: &str,
    endpoint: &str,
    seconds: &str,
) -> (String, Output) {
    common::ensure_python_package("zenoh", "eclipse-zenoh==1.10.2");
    common::ensure_python_package("rosbags", "rosbags");
    let peer = in_namespace(netns.1, "python3")
        .arg(common::in_package("peers/zenoh_peer.py"))
        .args([listen, "0", seconds, "0.2", "0.8", "0.15", "0.2"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let node = zenoh_node(netns.0, endpoint);
    let peer = peer.wait_with_output().unwrap();
    let node = common::stop(node);
    let stdout = String::from_utf8_lossy(&peer.stdout).into_owned();
    let report = format!(
        "peer: {stdout}{}\nsoak: {}",
        String::from_utf8_lossy(&peer.stderr),
        String::from_utf8_lossy(&node.stderr)
    );
    assert!(peer.status.success() && node.status.success(), "{report}");
    (stdout, node)
}

fn count(stdout: &str, key: &str) -> i64 {
    stdout
        .split_whitespace()
        .find_map(|w| w.strip_prefix(key).and_then(|v| v.strip_prefix('=')))
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no {key} in {stdout:?}"))
}

/// What a peer that got everything reports; `seconds` of exchange.
fn assert_received_everything(stdout: &str, node: &Output) {
    let stderr = String::from_utf8_lossy(&node.stderr);
    assert!(count(stdout, "live") >= 5, "too few live clouds: {stdout}\n{stderr}");
    assert!(count(stdout, "live_points") > 100, "{stdout}");
    assert!(count(stdout, "stats") >= 2, "too few statistics: {stdout}");
    assert_eq!(count(stdout, "bad_attachments"), 0, "{stdout}");
    assert_eq!(count(stdout, "publisher_gids"), 2, "one GID per publisher: {stdout}");
    assert_eq!(count(stdout, "node_token"), 1, "{stdout}");
    assert_eq!(count(stdout, "live_token"), 1, "{stdout}");
    assert_eq!(count(stdout, "control_token"), 1, "{stdout}");
    assert!(count(stdout, "control_sent") >= 10, "{stdout}");
    assert_eq!(count(stdout, "controls"), 1, "the control particle did not arrive: {stdout}\n{stderr}");
    assert!(count(stdout, "rejected") >= 2, "the malformed clouds were not refused: {stdout}");
    assert!(count(stdout, "undecodable") >= 1, "a payload that is not CDR was not refused as undecodable: {stdout}");
    assert!(stderr.contains("refused a /soak/control_particles message: required field z is missing"), "{stderr}");
}

#[test]
fn a_zenoh_peer_receives_the_clouds_and_drives_a_control_particle() {
    let port = 20_000 + std::process::id() % 20_000;
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let (stdout, node) = peer_beside_node((None, None), &endpoint, &endpoint, "6");
    eprintln!("loopback: {stdout}");
    assert_received_everything(&stdout, &node);
}

/// Three namespaces: the node's (`a`), a router's (`r`, IP forwarding on) and the
/// peer's (`b`), on two subnets; removed when the test ends, however it ends.
struct RoutedHop {
    names: [String; 3],
}

impl RoutedHop {
    const NODE_SIDE: &'static str = "10.203.1.2";
    const PEER_SIDE: &'static str = "10.203.2.2";

    fn make() -> Result<Self, String> {
        let id = std::process::id();
        let hop = Self { names: ["a", "r", "b"].map(|n| format!("soak-{n}-{id}")) };
        let [a, r, b] = &hop.names;
        let (va, vb) = (format!("sa{id}"), format!("sb{id}"));
        let steps: Vec<Vec<String>> = vec![
            vec!["netns add".into(), a.clone()],
            vec!["netns add".into(), r.clone()],
            vec!["netns add".into(), b.clone()],
            vec![format!("link add {va}0 netns {a} type veth peer name {va}1 netns {r}")],
            vec![format!("link add {vb}0 netns {b} type veth peer name {vb}1 netns {r}")],
            vec![format!("-n {a} addr add {}/24 dev {va}0", Self::NODE_SIDE)],
            vec![format!("-n {r} addr add 10.203.1.1/24 dev {va}1")],
            vec![format!("-n {r} addr add 10.203.2.1/24 dev {vb}1")],
            vec![format!("-n {b} addr add {}/24 dev {vb}0", Self::PEER_SIDE)],
        ];
        let links = [(a, format!("{va}0")), (r, format!("{va}1")), (r, format!("{vb}1")), (b, format!("{vb}0"))];
        let mut all: Vec<String> = steps.into_iter().map(|s| s.join(" ")).collect();
        all.extend(hop.names.iter().map(|ns| format!("-n {ns} link set lo up")));
        all.extend(links.iter().map(|(ns, dev)| format!("-n {ns} link set {dev} up")));
        all.push(format!("-n {a} route add default via 10.203.1.1"));
        all.push(format!("-n {b} route add default via 10.203.2.1"));
        for step in all {
            let out = Command::new("ip").args(step.split_whitespace()).output().map_err(|e| format!("ip: {e}"))?;
            if !out.status.success() {
                return Err(format!("ip {step}: {}", String::from_utf8_lossy(&out.stderr).trim()));
            }
        }
        let forward = Command::new("ip").args(["netns", "exec", r, "sysctl", "-qw", "net.ipv4.ip_forward=1"]).status();
        if !forward.is_ok_and(|s| s.success()) {
            return Err("cannot turn on IP forwarding in the router's namespace".into());
        }
        Ok(hop)
    }
}

impl Drop for RoutedHop {
    fn drop(&mut self) {
        for ns in &self.names {
            let _ = Command::new("ip").args(["netns", "del", ns]).status();
        }
    }
}

#[test]
fn zenoh_crosses_a_routed_hop_between_network_namespaces_where_dds_does_not() {
    let hop = match RoutedHop::make() {
        Ok(hop) => hop,
        Err(why) => {
            eprintln!("SKIPPED: no network namespaces here ({why}); this test needs root and iproute2");
            return;
        }
    };
    let [a, _, b] = &hop.names;
    let endpoint = format!("tcp/{}:7447", RoutedHop::PEER_SIDE);
    let (stdout, node) = peer_beside_node((Some(a), Some(b)), &endpoint, &endpoint, "8");
    eprintln!("across the hop: {stdout}");
    assert_received_everything(&stdout, &node);

    // The control: the same node over DDS, with a Cyclone DDS reader beside it
    // (which must receive) and one across the hop (which must not).
    common::ensure_python_package("cyclonedds", "cyclonedds");
    let dds_node = in_namespace(Some(a), common::soak_bin().to_str().unwrap())
        .args(&NODE[..NODE.len() - 1])
        .env("ROS_DOMAIN_ID", "0")
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let reader = |ns: &str| {
        in_namespace(Some(ns), "python3")
            .arg(common::in_package("peers/cyclone_cloud_counter.py"))
            .args(["0", "/soak/particles", "6", "reliable"])
            .stdout(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (beside, across) = (reader(a), reader(b));
    let (beside, across) = (beside.wait_with_output().unwrap(), across.wait_with_output().unwrap());
    let dds_node = common::stop(dds_node);
    let (beside, across) = (String::from_utf8_lossy(&beside.stdout), String::from_utf8_lossy(&across.stdout));
    eprintln!("DDS beside the node: {beside}DDS across the hop: {across}");
    assert!(dds_node.status.success(), "{}", String::from_utf8_lossy(&dds_node.stderr));
    assert!(
        !beside.contains("received 0 clouds") && beside.contains("received"),
        "DDS did not work even beside the node: {beside}"
    );
    assert!(across.contains("received 0 clouds"), "DDS discovery crossed the routed hop after all: {across}");
}
