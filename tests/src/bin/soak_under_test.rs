//! `soak` as the end-to-end tests run it (see Cargo.toml).

fn main() -> std::process::ExitCode {
    soak_node::commands::main()
}
