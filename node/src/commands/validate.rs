//! `soak validate`: validation cases against their references ([`crate::report`]).

use anyhow::Result;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args, Debug)]
pub struct ValidateArgs {
    /// Cases to run (all when none is named).
    #[arg(value_parser = clap::builder::PossibleValuesParser::new(soak_validation::case_names()))]
    cases: Vec<String>,
    /// Write the results as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Also run each case's negative controls (broken variants of its
    /// model); fails when a broken variant passes the case's checks.
    #[arg(long)]
    controls: bool,
}

pub fn run(args: ValidateArgs) -> Result<ExitCode> {
    super::stop_quietly_when_stdout_closes();
    crate::report::validate(&args.cases, args.json.as_deref(), args.controls)
}
