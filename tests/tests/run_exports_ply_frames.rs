//! `soak run --export DIR` writes binary little-endian PLY frames that other
//! tools can read: header comment with the simulated time, the DESIGN.md
//! properties, and exactly one record per particle.

mod common;

#[test]
fn run_exports_readable_ply_frames() {
    let dir = common::temp_dir("ply");
    let out = common::soak(&[
        "run",
        "dam_break",
        "--until",
        "0.05",
        "--set",
        "solver.particle_spacing_m=0.05",
        "--set",
        "output.interval_s=0.02",
        "--export",
        dir.to_str().unwrap(),
        "--no-record",
        "--no-ros",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mut frames: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    frames.sort();
    assert_eq!(frames.len(), 4, "frames at t = 0, 0.02, 0.04 and the end: {frames:?}");
    assert!(frames[0].ends_with("frame_000000.ply"));

    let bytes = std::fs::read(frames.last().unwrap()).unwrap();
    let end = bytes.windows(11).position(|w| w == b"end_header\n").expect("header end") + 11;
    let header = String::from_utf8_lossy(&bytes[..end]);
    assert!(header.starts_with("ply\nformat binary_little_endian 1.0\n"));
    let time: f64 = header
        .lines()
        .find_map(|l| l.strip_prefix("comment sim_time_s "))
        .expect("sim_time_s comment")
        .parse()
        .unwrap();
    assert!((0.05..0.06).contains(&time), "{time}");
    let count: usize = header.lines().find_map(|l| l.strip_prefix("element vertex ")).unwrap().parse().unwrap();
    assert_eq!(count, 10 * 20 * 10);
    for name in ["x", "y", "z", "vx", "vy", "vz", "density", "pressure", "mass", "radius", "phase", "id"] {
        assert!(header.lines().any(|l| l.starts_with("property") && l.ends_with(&format!(" {name}"))), "{name}");
    }
    // 10 float32 + uint8 + uint32 per vertex.
    assert_eq!(bytes.len() - end, count * (10 * 4 + 1 + 4));
    // Every particle sits in the tank, and its phase is fluid.
    let record = 45;
    for k in 0..count {
        let r = &bytes[end + k * record..end + (k + 1) * record];
        let f = |o: usize| f32::from_le_bytes(r[o..o + 4].try_into().unwrap());
        assert!((-0.05..2.05).contains(&f(0)) && (-0.05..1.5).contains(&f(4)), "particle {k} outside");
        assert_eq!(r[40], 0);
    }
}
