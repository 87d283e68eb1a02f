//! `soak recover`: a damaged recording rewritten whole ([`crate::mcap::recover`]).

use anyhow::Result;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args, Debug)]
pub struct RecoverArgs {
    /// The damaged MCAP file.
    file: PathBuf,
    /// Where the repaired file goes (default: FILE.recovered.mcap).
    #[arg(long, short)]
    out: Option<PathBuf>,
}

pub fn run(args: RecoverArgs) -> Result<ExitCode> {
    super::stop_quietly_when_stdout_closes();
    let out = args.out.unwrap_or_else(|| args.file.with_extension("recovered.mcap"));
    let r = crate::mcap::recover::recover(&args.file, &out)?;
    println!(
        "recovered {} messages on {} channels, {} attachments, {} metadata records from the {} bytes of {} into {}",
        r.messages,
        r.channels,
        r.attachments,
        r.metadata,
        r.input_bytes,
        args.file.display(),
        out.display()
    );
    match &r.damage {
        Some(damage) => println!("stopped at the damage: {damage}"),
        None if r.finished => println!("the input had no damage"),
        None => println!("the input had no damaged record, but its run never closed it (no summary)"),
    }
    Ok(ExitCode::SUCCESS)
}
