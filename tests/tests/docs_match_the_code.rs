//! The generated pages of docs/ (CLI, topics and fields, parameters, scenes,
//! validation cases) say what the code does: `soak docs --check` compares them.

mod common;

#[test]
fn generated_docs_match_the_code() {
    let docs = common::in_package("../docs");
    let docs = docs.to_str().expect("a UTF-8 path");
    let out = common::soak(&["docs", "--check", "--out", docs]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("every generated page matches the code"), "{stdout}");
}
