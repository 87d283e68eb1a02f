//! A method is its file and its registry line: no other file of soak-core
//! names a registered method in a string (a scene key, a parameter name, a
//! check on a material's methods). Code elsewhere reaches a method through
//! the registry's traits or its types, so renaming or removing a method
//! touches its own file and its line. Comments and test modules may name
//! methods; the method's own file or folder may too.

use soak_core::registry::{MATERIAL_METHODS, PRESSURE_SOLVERS};
use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") && path.file_name().is_some_and(|n| n != "tests.rs") {
            out.push(path);
        }
    }
}

/// The file's code without comments and without its test module.
fn code_of(text: &str) -> String {
    let text = text.split("#[cfg(test)]\nmod tests").next().unwrap_or(text);
    text.lines().map(|l| l.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n")
}

/// The string literals of `code` (one line each; raw strings are not used for names).
fn string_literals(code: &str) -> Vec<&str> {
    code.lines().flat_map(|line| line.split('"').skip(1).step_by(2)).collect()
}

#[test]
fn no_method_is_named_in_a_string_outside_its_own_file() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let names: Vec<&str> =
        MATERIAL_METHODS.iter().map(|m| m.name()).chain(PRESSURE_SOLVERS.iter().map(|s| s.name())).collect();
    assert!(names.len() >= 14, "{names:?}");
    let mut found = Vec::new();
    for path in &files {
        let relative = path.strip_prefix(&src).unwrap().to_string_lossy().replace('\\', "/");
        let code = code_of(&std::fs::read_to_string(path).unwrap());
        for literal in string_literals(&code) {
            for name in names.iter().filter(|n| literal.contains(**n)) {
                let own = relative.contains(&format!("/{name}.rs")) || relative.contains(&format!("/{name}/"));
                if !own {
                    found.push(format!("{relative}: \"{literal}\""));
                }
            }
        }
    }
    assert!(found.is_empty(), "method names in strings outside their files:\n{}", found.join("\n"));
}
