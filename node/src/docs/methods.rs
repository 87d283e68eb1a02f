//! `docs/methods.md`: every method of the registry, read from the registry —
//! its summary, the materials it applies to, its scene table's keys (default,
//! live range and the field's own doc comment) and the keys it adds to bodies.

use super::{LiveParameters, GENERATED};
use soak_core::params::live::KeyDoc;
use soak_core::registry::{MATERIAL_METHODS, PRESSURE_SOLVERS};
use std::fmt::Write as _;

pub(super) fn methods_page(live: &LiveParameters) -> String {
    let mut out = format!("{GENERATED}# Methods\n\n");
    out.push_str(
        "Every method of the registry (`core/src/registry.rs`), from its own declaration: what it does, which \
         materials use it, and the keys of its table with their defaults, their ranges as live parameters and \
         their descriptions. `docs/models.md` says what each one chose and measured.\n\n## Pressure solvers \
         (`[solver] pressure`)\n\n",
    );
    for solver in PRESSURE_SOLVERS {
        let _ = writeln!(out, "### `{}` ({})\n\n{}\n", solver.name(), solver.label(), solver.summary());
        if let Some(table) = solver.table() {
            let _ = writeln!(out, "`[solver.{table}]`:\n");
            out.push_str(&keys_table(&solver.table_keys(), &format!("solver.{table}"), live));
        }
    }
    out.push_str("## Material methods (`[materials.NAME.<method>]`), in pipeline order\n\n");
    for method in MATERIAL_METHODS {
        let usage = method.usage();
        let _ = writeln!(out, "### `{}`\n\n{}\n", method.name(), method.summary());
        let kinds = |ks: &[soak_core::scene::MaterialKind]| ks.iter().map(|k| k.name()).collect::<Vec<_>>().join(", ");
        let _ = write!(out, "- Materials: {}", kinds(usage.kinds));
        if !usage.implied_for.is_empty() {
            let _ = write!(out, "; implied for {}", kinds(usage.implied_for));
        }
        if !usage.required_for.is_empty() {
            let _ = write!(out, "; required for {}", kinds(usage.required_for));
        }
        out.push_str(".\n");
        for dimension in method.evolves() {
            let _ = writeln!(out, "- Evolves `{dimension:?}`: weights may be keyed on it.");
        }
        match usage.has_table {
            false => out.push_str("- No table: every material of those kinds has it.\n\n"),
            true => {
                let keys = method.table_keys();
                if keys.is_empty() {
                    out.push_str("- Its table has no keys.\n\n");
                } else {
                    let _ = writeln!(out, "\n`[materials.NAME.{}]`:\n", method.name());
                    out.push_str(&keys_table(&keys, method.name(), live));
                }
            }
        }
        if let Some(body_keys) = method.body_keys() {
            out.push_str("Keys it adds to its materials' `[[bodies]]`:\n\n");
            out.push_str(&keys_table(&body_keys.docs(), "", live));
        }
    }
    out
}

/// The keys of a table; a live range the table's defaults cannot give is
/// taken from a built-in scene's parameter `….<table>.<key>`.
fn keys_table(keys: &[KeyDoc], table: &str, live: &LiveParameters) -> String {
    let mut out = String::from("| key | default | live range | description |\n|---|---|---|---|\n");
    for k in keys {
        let suffix = format!("{table}.{}", k.key);
        let in_scenes = || live.iter().find(|(name, _)| !table.is_empty() && name.ends_with(&suffix)).map(|(_, v)| v.0);
        let default = k.default.as_deref().map_or_else(|| "required".to_string(), |d| format!("`{d}`"));
        let _ = writeln!(
            out,
            "| `{}` | {} | {} | {} |",
            k.key,
            default.replace('|', "\\|"),
            k.live_range.or_else(in_scenes).unwrap_or("—"),
            k.description.replace('|', "\\|")
        );
    }
    out.push('\n');
    out
}
