//! `soak fuzz`: mutated inputs for every decoder of outside input ([`crate::fuzz`]).

use crate::fuzz::FuzzArgs;
use anyhow::Result;
use std::process::ExitCode;

pub fn run(args: FuzzArgs) -> Result<ExitCode> {
    super::stop_quietly_when_stdout_closes();
    let mut crashed = false;
    for r in crate::fuzz::fuzz(&args)? {
        println!(
            "fuzz {:?}: {} inputs in {:.1} s ({:.0} per s), {} accepted, {} crashes",
            r.target,
            r.inputs,
            r.seconds,
            r.inputs as f64 / r.seconds,
            r.accepted,
            r.crashes
        );
        crashed |= r.crashes > 0;
    }
    if crashed {
        println!("crashing inputs are in {}", args.crashes.display());
    }
    Ok(if crashed { ExitCode::from(1) } else { ExitCode::SUCCESS })
}
