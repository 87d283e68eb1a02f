//! `soak run` records a rosbag2-compatible MCAP that independent readers decode:
//! the `mcap` crate here, and Python's `mcap-ros2-support` (installed by the test
//! itself when missing). Interrupted and damaged recordings: recordings_survive_faults.rs.

mod common;

use std::path::Path;
use std::process::Command;

fn record(path: &Path, until: &str) -> std::process::Output {
    common::soak(&[
        "run",
        "dam_break",
        "--until",
        until,
        "--set",
        "solver.particle_spacing_m=0.05",
        "--record",
        path.to_str().unwrap(),
        "--no-ros",
    ])
}

#[test]
fn recording_has_the_ros2_layout() {
    let dir = common::temp_dir("record-layout");
    let path = dir.join("run.mcap");
    let out = record(&path, "0.1");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a finished file has a summary");
    let mut topics: Vec<(String, String, String, String)> = summary
        .channels
        .values()
        .map(|c| {
            let s = c.schema.as_ref().unwrap();
            (c.topic.clone(), c.message_encoding.clone(), s.name.clone(), s.encoding.clone())
        })
        .collect();
    topics.sort();
    assert_eq!(
        topics,
        vec![
            ("/clock".into(), "cdr".into(), "rosgraph_msgs/msg/Clock".into(), "ros2msg".into()),
            ("/soak/control_particles".into(), "cdr".into(), "sensor_msgs/msg/PointCloud2".into(), "ros2msg".into()),
            (
                "/soak/parameter_updates".into(),
                "cdr".into(),
                "rcl_interfaces/msg/ParameterEvent".into(),
                "ros2msg".into()
            ),
            ("/soak/particles".into(), "cdr".into(), "sensor_msgs/msg/PointCloud2".into(), "ros2msg".into()),
            ("/soak/stats".into(), "cdr".into(), "diagnostic_msgs/msg/DiagnosticArray".into(), "ros2msg".into()),
            ("/soak/wetness".into(), "cdr".into(), "sensor_msgs/msg/PointCloud2".into(), "ros2msg".into()),
        ]
    );
    let schema = summary.channels.values().find(|c| c.topic == "/soak/particles").unwrap().schema.clone().unwrap();
    let text = String::from_utf8_lossy(&schema.data);
    assert!(text.contains("MSG: std_msgs/Header") && text.contains("MSG: sensor_msgs/PointField"), "{text}");
    let stats = summary.stats.expect("statistics");
    // Frames at t = 0, 0.02, …, 0.08 and the end, four topics each.
    assert_eq!(stats.message_count, 4 * 6);
    assert!(summary.chunk_indexes.iter().all(|c| c.compression == "zstd"));
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let m = message.unwrap();
        assert_eq!(&m.data[..4], &[0, 1, 0, 0], "CDR little-endian encapsulation");
    }
}

#[test]
fn python_mcap_ros2_support_decodes_the_recording() {
    let dir = common::temp_dir("record-python");
    let path = dir.join("run.mcap");
    assert!(record(&path, "0.06").status.success());
    common::ensure_python_package("mcap_ros2", "mcap-ros2-support");
    let script = r#"
import sys, struct
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
with open(sys.argv[1], "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    assert reader.get_header().profile == "ros2"
    names = {a.name for a in reader.iter_attachments()}
    assert "scene.toml" in names, names
    n = 0
    for schema, channel, message, msg in reader.iter_decoded_messages(topics=["/soak/particles"]):
        fields = [f.name for f in msg.fields]
        for name in ["x", "y", "z", "vx", "density", "pressure", "mass", "radius", "saturation", "wetness", "phase", "id", "colors", "radii", "rgb"]:
            assert name in fields, (name, fields)
        assert msg.width * msg.point_step == len(msg.data)
        x, y, z = struct.unpack_from("<fff", msg.data, 0)
        assert -0.1 < x < 2.1 and -0.1 < y < 1.6, (x, y)
        assert msg.header.frame_id == "world"
        n += 1
    print("decoded", n, "clouds of", msg.width, "points")
"#;
    let out = Command::new("python3").arg("-c").arg(script).arg(&path).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("decoded 4 clouds of 2000 points"), "{stdout}");
}

#[test]
fn rerun_importer_turns_the_cloud_into_coloured_sized_points() {
    let dir = common::temp_dir("record-rerun");
    let (mcap_path, rrd_path) = (dir.join("run.mcap"), dir.join("run.rrd"));
    assert!(record(&mcap_path, "0.04").status.success());
    common::rerun_cli(&["mcap", "convert", mcap_path.to_str().unwrap(), "-o", rrd_path.to_str().unwrap()]);
    // `convert` exits 0 even when it cannot parse a schema: check what it produced.
    let printed = common::rerun_cli(&["rrd", "print", "-v", rrd_path.to_str().unwrap()]);
    for column in
        ["/soak/particles@Points3D:positions", "/soak/particles@Points3D:colors", "/soak/particles@Points3D:radii"]
    {
        assert!(printed.contains(column), "{column} missing from the importer's output");
    }
}
