//! Every kind of malformed input, sent from an independent Cyclone DDS node, is
//! refused and counted by kind in `/soak/stats` (`rejected_inputs.<input>.<kind>`):
//! control clouds with missing fields, bad layouts, NaN, points 1e30 m away, too
//! many points (also a header that claims 10 M), undecodable messages; parameter
//! changes with unknown or empty names, NaN, Inf, a string for a double, an unset
//! type, out of range. No parameter changes, the node keeps running and publishing,
//! and nothing panics.

mod common;

use soak_msgs::diagnostic_msgs::DiagnosticArray;
use std::collections::BTreeMap;
use std::process::Command;

#[test]
fn every_malformed_input_from_another_node_is_refused_and_counted_by_kind() {
    common::ensure_python_package("cyclonedds", "cyclonedds");
    let dir = common::temp_dir("hostile");
    let recording = dir.join("hostile.mcap");
    let domain = common::private_domain(151);
    let soak = common::spawn_node(
        &["run", "control_drag", "--until", "1000", "--set", "solver.particle_spacing_m=0.08"]
            .into_iter()
            .chain(["--record", recording.to_str().unwrap()])
            .collect::<Vec<_>>(),
        &domain,
    );
    let peer = Command::new("python3")
        .arg(common::in_package("peers/cyclone_hostile_inputs.py"))
        .arg(&domain)
        .output()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_secs(1));
    let soak = common::stop(soak);
    let stderr = String::from_utf8_lossy(&soak.stderr);
    let sent = String::from_utf8_lossy(&peer.stdout);
    assert!(peer.status.success(), "peer: {sent}{}", String::from_utf8_lossy(&peer.stderr));
    assert!(soak.status.success() && !stderr.contains("panicked"), "{stderr}");

    // The last /soak/stats of the recording (its final frame, after every input).
    let bytes = std::fs::read(&recording).unwrap();
    let mut last: Option<DiagnosticArray> = None;
    let mut parameter_changes = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        match m.channel.topic.as_str() {
            "/soak/stats" => last = Some(soak_node::cdr::decode(&m.data).unwrap()),
            "/soak/parameter_updates" => parameter_changes += 1,
            _ => {}
        }
    }
    let stats: BTreeMap<String, String> =
        last.unwrap().status[0].values.iter().map(|kv| (kv.key.clone(), kv.value.clone())).collect();
    let count = |key: &str| stats.get(key).unwrap_or_else(|| panic!("no {key} in /soak/stats")).parse::<u64>().unwrap();
    let mut expected_total = 0;
    for word in sent.split_whitespace() {
        let (key, n) = word.split_once('=').unwrap();
        let n: u64 = n.parse().unwrap();
        expected_total += n;
        assert_eq!(count(&format!("rejected_inputs.{key}")), n, "{key}: sent {n}\n{stderr}");
    }
    assert!(expected_total >= 20, "{sent}");
    assert_eq!(count("rejected_inputs"), expected_total, "nothing else was refused\n{stderr}");
    assert_eq!(parameter_changes, 0, "no malformed change was applied");
    // Every refusal says what was wrong; the far point names the domain it is outside.
    assert!(stderr.contains("outside the scene's domain, allowed ["), "{stderr}");
    assert!(stderr.contains("its data was not read"), "{stderr}");
}
