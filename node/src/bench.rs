//! placeholder
use anyhow::Result;
use clap::Args;
use std::process::ExitCode;
#[derive(Args, Debug)]
pub struct BenchArgs {}
pub fn bench(_a: BenchArgs) -> Result<ExitCode> { Ok(ExitCode::SUCCESS) }
