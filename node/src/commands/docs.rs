//! `soak docs`: the generated reference pages ([`crate::docs`]), written or checked.

use anyhow::Result;
use clap::{Args, CommandFactory};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args, Debug)]
pub struct DocsArgs {
    /// The docs directory.
    #[arg(long, default_value = "docs")]
    out: PathBuf,
    /// Only compare; exit 1 when a page differs from the code.
    #[arg(long)]
    check: bool,
}

pub fn run(args: DocsArgs) -> Result<ExitCode> {
    super::stop_quietly_when_stdout_closes();
    let stale = crate::docs::write_or_check(&args.out, args.check, super::Cli::command())?;
    let out = args.out.display();
    match (stale.is_empty(), args.check) {
        (true, _) => println!("{out}: every generated page matches the code"),
        (false, true) => println!("{out}: out of date, run `soak docs`: {}", stale.join(", ")),
        (false, false) => println!("{out}: rewrote {}", stale.join(", ")),
    }
    Ok(if args.check && !stale.is_empty() { ExitCode::from(1) } else { ExitCode::SUCCESS })
}
