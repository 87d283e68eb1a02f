//! Every malformed scene file gets a clear error naming file, line and column;
//! `soak run` exits non-zero without a panic and runs nothing.

mod common;

const GOOD: &str = r#"name = "t"
[solver]
particle_spacing_m = 0.05
[materials.water]
kind = "fluid"
[[bodies]]
material = "water"
shape = { box = { min = [0.0, 0.0, 0.0], max = [0.2, 0.2, 0.2] } }
"#;

#[test]
fn malformed_scene_files_are_refused() {
    let dir = common::temp_dir("malformed");
    let cases: Vec<(&str, String, &str)> = vec![
        ("unclosed_table", "name = \"t\"\n[solver\n".into(), ":2:"),
        ("negative_spacing", GOOD.replace("0.05", "-0.05"), ":3:"),
        ("string_spacing", GOOD.replace("0.05", "\"fine\""), ":3:"),
        (
            "cfl_out_of_range",
            GOOD.replace("particle_spacing_m = 0.05", "particle_spacing_m = 0.05\ncfl_factor = 7"),
            ":4:",
        ),
        ("unknown_kind", GOOD.replace("\"fluid\"", "\"plasma\""), ":5:"),
        (
            "unknown_behaviour",
            GOOD.replace("kind = \"fluid\"", "kind = \"fluid\"\n[materials.water.viscosity_magic]\nx = 1"),
            ":6:",
        ),
        ("unknown_material", GOOD.replace("material = \"water\"", "material = \"mud\""), ":6:"),
        ("inverted_box", GOOD.replace("max = [0.2, 0.2, 0.2]", "max = [0.2, -0.2, 0.2]"), ":6:"),
        ("short_vector", GOOD.replace("min = [0.0, 0.0, 0.0]", "min = [0.0, 0.0]"), ":8:"),
        ("nan_in_vector", GOOD.replace("min = [0.0, 0.0, 0.0]", "min = [nan, 0.0, 0.0]"), ":8:"),
        ("too_many_particles", GOOD.replace("0.05", "0.00001"), ":1:"),
        ("not_toml_at_all", "\u{0}\u{1}binary garbage ]]]".into(), ":1:"),
        ("empty_file", String::new(), ":1:"),
    ];
    assert!(cases.len() >= 10);
    let mut wrong = Vec::new();
    for (name, text, position) in &cases {
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, text).unwrap();
        let out = common::soak(&["run", path.to_str().unwrap(), "--until", "0.01"]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        let located = stderr.contains(&format!("{name}.toml{position}"));
        if out.status.success() || stderr.contains("panicked") || !located {
            wrong.push(format!("{name}: status {}, stderr: {stderr}", out.status));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn bad_command_line_values_are_refused() {
    let out = common::soak(&["run", "dam_break", "--until", "-1"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--until"));
    let out = common::soak(&["run", "no_such_scene"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("built-in"));
    let out = common::soak(&["run", "dam_break", "--set", "solver.cfl_factor=3"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("(0, 1]"));
}
