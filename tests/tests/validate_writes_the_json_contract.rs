//! `soak validate --json` writes the DESIGN.md record for each case and exits
//! 0 when every case passes.

mod common;

#[test]
fn validate_writes_the_json_contract() {
    let dir = common::temp_dir("validate");
    let json = dir.join("v.json");
    let out = common::soak(&["validate", "kernels", "momentum", "--json", json.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("momentum_drift_rel"));
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let cases = doc["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    for c in cases {
        for key in ["name", "particles", "steps", "wall_s", "metrics", "reference", "passed"] {
            assert!(c.get(key).is_some(), "{key} missing in {c}");
        }
        assert_eq!(c["passed"], true);
    }
    let drift = cases[1]["metrics"]["momentum_drift_rel"].as_f64().unwrap();
    assert!(drift <= 1e-10, "{drift}");
}

#[test]
fn unknown_case_is_an_error() {
    let out = common::soak(&["validate", "no_such_case"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("hydrostatic"));
}
