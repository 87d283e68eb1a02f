//! The SCENE argument: a built-in name or a TOML file.

use anyhow::{anyhow, Context, Result};
use soak_core::Scene;
use std::path::Path;

/// Name of the scene `soak run` runs without a SCENE argument.
pub const DEFAULT_SCENE: &str = "dam_break";

/// Loads a built-in scene by name or a scene file by path, with `--set` overrides.
pub fn load(arg: &str, overrides: &[String]) -> Result<Scene> {
    let (text, file) = if let Ok(text) = builtin_text(arg) {
        (text.to_string(), format!("builtin:{arg}"))
    } else {
        let path = Path::new(arg);
        if !path.exists() {
            let names: Vec<&str> = soak_core::scene::builtin_names().collect();
            return Err(anyhow!(
                "no scene file {arg} and no built-in scene of that name (built-in: {})",
                names.join(", ")
            ));
        }
        let text = std::fs::read_to_string(path).with_context(|| format!("reading scene file {arg}"))?;
        (text, arg.to_string())
    };
    Scene::parse_with_overrides(&text, &file, overrides).map_err(|e| anyhow!("invalid scene: {e}"))
}

pub fn builtin_text(name: &str) -> Result<&'static str> {
    soak_core::scene::builtin_text(name).ok_or_else(|| anyhow!("no built-in scene {name}"))
}
