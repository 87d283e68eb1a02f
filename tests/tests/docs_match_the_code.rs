//! The generated pages of docs/ (CLI, topics and fields, parameters, scenes,
//! validation cases) say what the code does: `soak docs --check` compares them.

mod common;

#[test]
fn generated_docs_match_the_code() {
    let docs = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs");
    let out = common::soak(&["docs", "--check", "--out", docs]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("every generated page matches the code"), "{stdout}");
}
