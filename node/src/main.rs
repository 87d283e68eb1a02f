//! `soak`: the command-line entry point.

fn main() -> std::process::ExitCode {
    soak_node::commands::main()
}
