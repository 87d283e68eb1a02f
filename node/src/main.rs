//! `soak`: the command-line entry point.

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = soak_node::cli::Cli::parse();
    match soak_node::cli::execute(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
