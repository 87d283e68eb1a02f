//! `soak scenes`: the built-in scenes, or one of them as TOML.

use crate::scene_arg;
use anyhow::Result;
use clap::Args;
use std::process::ExitCode;

#[derive(Args, Debug)]
pub struct ScenesArgs {
    /// Print this scene's TOML.
    #[arg(long)]
    show: Option<String>,
}

pub fn run(args: ScenesArgs) -> Result<ExitCode> {
    super::stop_quietly_when_stdout_closes();
    match args.show {
        Some(name) => print!("{}", scene_arg::builtin_text(&name)?),
        None => {
            let width = soak_core::scene::BUILTIN_SCENES.iter().map(|(n, _)| n.len()).max().unwrap_or(0);
            for (name, text) in soak_core::scene::BUILTIN_SCENES {
                let description = soak_core::Scene::parse(text, name).map(|s| s.description).unwrap_or_default();
                println!("{name:<width$}  {description}");
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
