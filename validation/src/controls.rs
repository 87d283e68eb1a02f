//! Negative controls: broken variants of a validation case, which its checks
//! must fail. A check that also passes for a frozen column, for water that
//! never soaks in or for sand that flows like water proves nothing; each
//! case declares such variants beside it ([`super::CASES`]) and
//! `soak validate --controls` runs them.
//!
//! A control breaks the model through the scenes its case builds: every
//! scene a case parses goes through [`parse_scene`] or [`parse_scene_with`],
//! which apply the running control's [`Edit`]s to the scene's TOML before
//! the case's own overrides. So a control is declared once, as data, and the
//! case's code stays the code that is validated.

use soak_core::scene::{Scene, SceneError};
use std::cell::Cell;

/// One change to a scene's TOML. A dotted path's `*` stands for every key of
/// a table or every element of an array at that level.
#[derive(Clone, Copy, Debug)]
pub enum Edit {
    /// `path=value`, as `soak run --set` takes it: named tables on the path are
    /// created where missing; a `*` must match something.
    Set(&'static str),
    /// Removes the table or value at the path (at least one must exist).
    Remove(&'static str),
    /// Builds the method (its parameters and fields stay, so a reference
    /// computed from them is unchanged) but never runs it.
    Skip(&'static str),
}

/// A broken variant of a case.
#[derive(Debug)]
pub struct Control {
    pub name: &'static str,
    /// What is broken, in words.
    pub what: &'static str,
    pub edits: &'static [Edit],
}

/// What one control scored: `passed` is the case's verdict on the broken
/// model (a control that passes is a check that cannot fail).
#[derive(Clone, Debug)]
pub struct ControlReport {
    pub name: String,
    pub what: String,
    pub passed: bool,
    pub metrics: Vec<(String, soak_core::Real)>,
    /// Why the broken variant did not run, if it did not: its edits did not
    /// apply, it broke no scene, or the case panicked. Such a variant proves nothing.
    pub error: Option<String>,
    /// The case's own refusal of the broken model (it stopped with an error,
    /// such as "too few samples to fit"): a failure, so the control caught it.
    pub refused: Option<String>,
}

impl ControlReport {
    /// Whether the control did its job: the broken variant ran and failed its checks.
    pub fn caught(&self) -> bool {
        self.error.is_none() && !self.passed
    }
}

thread_local! {
    /// The control whose case is running on this thread.
    static ACTIVE: Cell<Option<&'static Control>> = const { Cell::new(None) };
    /// How many scenes the running control has broken.
    static BROKEN_SCENES: Cell<usize> = const { Cell::new(0) };
    /// Whether one of its edits failed to apply.
    static EDIT_FAILED: Cell<bool> = const { Cell::new(false) };
}

/// Runs `case` with `control`'s edits applied to every scene it parses.
pub fn run_under(control: &'static Control, case: fn() -> Result<super::CaseReport, String>) -> ControlReport {
    struct Restore(Option<&'static Control>);
    impl Drop for Restore {
        fn drop(&mut self) {
            ACTIVE.with(|a| a.set(self.0));
        }
    }
    let _restore = Restore(ACTIVE.with(|a| a.replace(Some(control))));
    BROKEN_SCENES.with(|n| n.set(0));
    EDIT_FAILED.with(|f| f.set(false));
    // A broken model may break the case's own code: a panic is reported, not propagated.
    let outcome = std::panic::catch_unwind(case).map_err(|panic| {
        let message =
            panic.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| panic.downcast_ref::<String>().cloned());
        format!("the case panicked: {}", message.unwrap_or_default())
    });
    let broke_nothing = BROKEN_SCENES.with(Cell::get) == 0;
    let edit_failed = EDIT_FAILED.with(Cell::get);
    let mut report = ControlReport {
        name: control.name.into(),
        what: control.what.into(),
        passed: false,
        metrics: Vec::new(),
        error: None,
        refused: None,
    };
    match outcome {
        Err(panicked) => report.error = Some(panicked),
        Ok(Err(e)) if edit_failed => report.error = Some(e),
        // A case that built its scene some other way ran the unbroken model.
        Ok(_) if broke_nothing => {
            report.error = Some("the case built no scene through validation::parse_scene".to_string())
        }
        Ok(Err(refusal)) => report.refused = Some(refusal),
        Ok(Ok(case)) => (report.passed, report.metrics) = (case.passed, case.metrics),
    }
    report
}

/// [`Scene::parse`] with the running control's edits.
pub(crate) fn parse_scene(text: &str, file: &str) -> Result<Scene, SceneError> {
    parse_scene_with(text, file, &[])
}

/// [`Scene::parse_with_overrides`] with the running control's edits applied first.
pub(crate) fn parse_scene_with(text: &str, file: &str, overrides: &[String]) -> Result<Scene, SceneError> {
    match ACTIVE.with(Cell::get) {
        None => Scene::parse_with_overrides(text, file, overrides),
        Some(control) => {
            let broken = apply(control, text).map_err(|m| {
                EDIT_FAILED.with(|f| f.set(true));
                SceneError::unlocated(file, m)
            })?;
            BROKEN_SCENES.with(|n| n.set(n.get() + 1));
            let mut scene =
                Scene::parse_with_overrides(&broken, &format!("{file} (control {})", control.name), overrides)?;
            for edit in control.edits {
                if let Edit::Skip(method) = edit {
                    scene.leave_out_method(method);
                }
            }
            Ok(scene)
        }
    }
}

/// The scene text with the control's edits.
fn apply(control: &Control, text: &str) -> Result<String, String> {
    let mut table: toml::Table = toml::from_str(text).map_err(|e| e.message().to_string())?;
    for edit in control.edits {
        let (path, done) = match *edit {
            Edit::Set(assignment) => {
                let (path, value) =
                    assignment.split_once('=').ok_or_else(|| format!("{assignment}: expected path=value"))?;
                let value: toml::Value = toml::from_str::<toml::Table>(&format!("v = {}", value.trim()))
                    .map_err(|e| format!("{assignment}: {}", e.message()))?
                    .remove("v")
                    .ok_or_else(|| format!("{assignment}: missing value"))?;
                let set = &mut |parent: &mut toml::Value, key: &str| parent_set(parent, key, &value);
                (path.trim(), edit_at(&mut table, path.trim(), Creating::Tables, set))
            }
            Edit::Remove(path) => (path, edit_at(&mut table, path, Creating::Nothing, &mut parent_remove)),
            // Applied to the parsed scene; the method must be one the registry knows.
            Edit::Skip(method) => (method, soak_core::registry::material_method(method).is_some() as usize),
        };
        if done == 0 {
            return Err(format!("control {}: the scene has nothing at {path}", control.name));
        }
    }
    toml::to_string(&table).map_err(|e| e.to_string())
}

/// Whether a path's named tables that are missing are created (a `Set`, like
/// `--set`: a key the scene does not know fails when it is parsed) or not.
#[derive(Clone, Copy, PartialEq)]
enum Creating {
    Tables,
    Nothing,
}

/// Calls `f(parent, last key)` for every match of `path`; returns how many changed something.
fn edit_at(
    table: &mut toml::Table,
    path: &str,
    creating: Creating,
    f: &mut dyn FnMut(&mut toml::Value, &str) -> bool,
) -> usize {
    let keys: Vec<&str> = path.split('.').collect();
    let Some((last, parents)) = keys.split_last() else { return 0 };
    let mut root = toml::Value::Table(std::mem::take(table));
    let mut count = 0;
    walk(&mut root, parents, creating, &mut |parent| count += f(parent, last) as usize);
    if let toml::Value::Table(t) = root {
        *table = t;
    }
    count
}

fn walk(at: &mut toml::Value, keys: &[&str], creating: Creating, f: &mut dyn FnMut(&mut toml::Value)) {
    let Some((key, rest)) = keys.split_first() else {
        f(at);
        return;
    };
    match (at, *key) {
        (toml::Value::Table(t), "*") => t.iter_mut().for_each(|(_, v)| walk(v, rest, creating, f)),
        (toml::Value::Array(a), "*") => a.iter_mut().for_each(|v| walk(v, rest, creating, f)),
        (toml::Value::Table(t), key) => {
            if creating == Creating::Tables && !t.contains_key(key) {
                t.insert(key.to_string(), toml::Value::Table(Default::default()));
            }
            if let Some(v) = t.get_mut(key) {
                walk(v, rest, creating, f)
            }
        }
        _ => {}
    }
}

/// Sets `key` of a table (a key the scene does not know fails when it is parsed).
fn parent_set(parent: &mut toml::Value, key: &str, value: &toml::Value) -> bool {
    parent.as_table_mut().map(|t| t.insert(key.to_string(), value.clone())).is_some()
}

fn parent_remove(parent: &mut toml::Value, key: &str) -> bool {
    parent.as_table_mut().is_some_and(|t| t.remove(key).is_some())
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: &str = "[materials.water]\nkind = \"fluid\"\n[materials.water.viscosity_monaghan1992]\nalpha = 0.1\n\
                         [materials.sand]\nkind = \"granular\"\n[[bodies]]\nmaterial = \"water\"\n[[bodies]]\nmaterial = \"sand\"\n";

    fn control(edits: &'static [Edit]) -> Control {
        Control { name: "test", what: "", edits }
    }

    /// A stand-in case: passes while the built-in `hydrostatic` it parses still has its viscosity.
    fn viscous_case() -> Result<super::super::CaseReport, String> {
        let text = soak_core::scene::builtin_text("hydrostatic").ok_or("no hydrostatic")?;
        let scene = parse_scene(text, "hydrostatic").map_err(|e| e.to_string())?;
        let viscous = scene.source_text().contains("viscosity_monaghan1992") as u8 as soak_core::Real;
        Ok(super::super::CaseReport::from_checks(
            "viscous",
            0,
            0,
            0.0,
            String::new(),
            vec![super::super::Check::at_least("viscous", viscous, 1.0)],
        ))
    }

    /// Refuses a scene without viscosity, as a case refuses a model it cannot fit.
    fn refusing_case() -> Result<super::super::CaseReport, String> {
        let report = viscous_case()?;
        if report.passed {
            Ok(report)
        } else {
            Err("no viscosity to measure".into())
        }
    }

    fn unbreakable_case() -> Result<super::super::CaseReport, String> {
        Ok(super::super::CaseReport::from_checks("unbreakable", 0, 0, 0.0, String::new(), vec![]))
    }

    static INVISCID: Control = Control {
        name: "inviscid",
        what: "viscosity removed",
        edits: &[Edit::Remove("materials.*.viscosity_monaghan1992")],
    };

    #[test]
    fn a_control_breaks_the_scenes_its_case_parses_and_only_while_it_runs() {
        assert!(viscous_case().unwrap().passed);
        let report = run_under(&INVISCID, viscous_case);
        assert!(report.caught(), "{report:?}");
        assert!(viscous_case().unwrap().passed, "the control outlived its run");
        // A case that refuses the broken model has failed it.
        let report = run_under(&INVISCID, refusing_case);
        assert!(report.caught() && report.refused.is_some(), "{report:?}");
        // A case that parses no scene through the helpers ran the real model: not evidence.
        let report = run_under(&INVISCID, unbreakable_case);
        assert!(!report.caught() && report.error.is_some(), "{report:?}");
    }

    #[test]
    fn edits_reach_every_match_and_refuse_a_path_that_is_not_there() {
        let removed = apply(&control(&[Edit::Remove("materials.*.viscosity_monaghan1992")]), SCENE).unwrap();
        assert!(!removed.contains("viscosity_monaghan1992"));
        let set = apply(&control(&[Edit::Set("bodies.*.material=\"sand\"")]), SCENE).unwrap();
        let table: toml::Table = toml::from_str(&set).unwrap();
        let bodies = table["bodies"].as_array().unwrap();
        assert!(bodies.iter().all(|b| b["material"].as_str() == Some("sand")));
        for missing in [Edit::Remove("materials.*.porous_lenaerts2009"), Edit::Set("walls.*.friction=1")] {
            let error = apply(&control(std::slice::from_ref(Box::leak(Box::new(missing)))), SCENE).unwrap_err();
            assert!(error.contains("nothing at"), "{error}");
        }
    }
}
