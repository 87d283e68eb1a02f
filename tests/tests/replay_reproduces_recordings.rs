//! `soak replay` re-simulates the checked-in recordings bit for bit, reads a
//! truncated recording as far as it goes, and refuses foreign files clearly.

mod common;

use std::path::PathBuf;

fn recordings() -> Vec<PathBuf> {
    let dir = common::in_package("../recordings");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
        .collect();
    files.sort();
    files
}

#[test]
fn checked_in_recordings_replay_bit_for_bit() {
    let files = recordings();
    assert!(files.len() >= 2, "recordings/ should hold the test recordings: {files:?}");
    for file in files {
        let size = std::fs::metadata(&file).unwrap().len();
        assert!(size < 1 << 20, "{} is {} bytes: keep fixtures small", file.display(), size);
        let out = common::soak(&["replay", file.to_str().unwrap()]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{}: {stdout}{}", file.display(), String::from_utf8_lossy(&out.stderr));
        assert!(stdout.contains("largest position difference 0e0 m"), "{stdout}");
    }
}

#[test]
fn truncated_recording_replays_as_far_as_it_goes() {
    let dir = common::temp_dir("replay-truncated");
    let full = std::fs::read(&recordings()[0]).unwrap();
    let path = dir.join("cut.mcap");
    std::fs::write(&path, &full[..full.len() / 2]).unwrap();
    let out = common::soak(&["replay", path.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("ends early") && stdout.contains("difference 0e0 m"), "{stdout}");
}

#[test]
fn foreign_files_are_refused_with_a_reason() {
    let dir = common::temp_dir("replay-foreign");
    let not_mcap = dir.join("scene.mcap");
    std::fs::write(&not_mcap, b"name = \"not a recording\"\n").unwrap();
    let out = common::soak(&["replay", not_mcap.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("not an MCAP file"));

    // A valid MCAP that soak did not write.
    let foreign = dir.join("foreign.mcap");
    let mut w = mcap::Writer::new(std::io::BufWriter::new(std::fs::File::create(&foreign).unwrap())).unwrap();
    let channel = w.add_channel(0, "/chatter", "json", &Default::default()).unwrap();
    let header = mcap::records::MessageHeader { channel_id: channel, sequence: 1, log_time: 1, publish_time: 1 };
    w.write_to_known_channel(&header, b"{}").unwrap();
    w.finish().unwrap();
    drop(w);
    let out = common::soak(&["replay", foreign.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("not recorded by soak"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let missing = common::soak(&["replay", dir.join("nothing.mcap").to_str().unwrap()]);
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("reading"));
}
