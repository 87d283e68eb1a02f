//! The one registry of methods (thesis ch. 7's plug-in architecture): every
//! pressure solver ([`crate::solvers`]'s list) and every per-material method
//! ([`crate::behaviours`]'s list), one line each where the method's module is
//! declared. A method's file declares everything else about itself
//! ([`crate::behaviours::Method`], [`crate::solvers::PressureMethod`]); the
//! scene reader, the builder, the live parameters and the docs read the lists
//! through here. Adding a method is its file plus its line.

use crate::behaviours::body_keys::BodyKeys;
pub(crate) use crate::behaviours::next_method_table;
use crate::behaviours::BuildContext;
pub use crate::behaviours::{RegisteredMethod, MATERIAL_METHODS};
use crate::materials::Material;
use crate::pipeline::Behaviour;
pub use crate::solvers::{RegisteredSolver, PRESSURE_SOLVERS};

/// The pressure solver named `name`.
pub fn pressure_solver(name: &str) -> Option<&'static dyn RegisteredSolver> {
    PRESSURE_SOLVERS.iter().copied().find(|s| s.name() == name)
}

/// The material method named `name`.
pub fn material_method(name: &str) -> Option<&'static dyn RegisteredMethod> {
    MATERIAL_METHODS.iter().copied().find(|m| m.name() == name)
}

/// Whether `method` applies to `material`: the material has its table (given
/// or implied), or the method has no table and applies to the material's kind.
pub fn applies(method: &dyn RegisteredMethod, material: &Material) -> bool {
    let usage = method.usage();
    material.uses(method.name()) || (!usage.has_table && usage.kinds.contains(&material.kind))
}

/// The structs of body keys the methods declare, each once, with the methods
/// that read it ([`crate::behaviours::Method::BODY_KEYS`]).
pub fn body_keys() -> Vec<(BodyKeys, Vec<&'static str>)> {
    let mut groups: Vec<(BodyKeys, Vec<&'static str>)> = Vec::new();
    for method in MATERIAL_METHODS {
        let Some(keys) = method.body_keys() else { continue };
        match groups.iter_mut().find(|(k, _)| k.same_as(&keys)) {
            Some((_, readers)) => readers.push(method.name()),
            None => groups.push((keys, vec![method.name()])),
        }
    }
    groups
}

/// Builds every method some material uses, in registry order.
pub fn build_methods(ctx: &mut BuildContext) -> Vec<Box<dyn Behaviour>> {
    MATERIAL_METHODS.iter().filter_map(|m| m.build(ctx)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique() {
        let mut names: Vec<&str> = PRESSURE_SOLVERS.iter().map(|s| s.name()).collect();
        names.extend(MATERIAL_METHODS.iter().map(|m| m.name()));
        let count = names.len();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), count, "{names:?}");
    }

    /// A body key belongs to one struct and is not one of every body's keys.
    #[test]
    fn body_keys_are_unique_and_apart_from_the_base_keys() {
        let mut keys: Vec<&str> = crate::params::live::serde_fields::<crate::scene::BodyBase>().to_vec();
        assert!(keys.contains(&"material") && keys.contains(&"shape"), "{keys:?}");
        for (group, readers) in body_keys() {
            assert!(!group.fields().is_empty(), "{readers:?} declare a struct without keys");
            keys.extend(group.fields());
        }
        let count = keys.len();
        keys.sort_unstable();
        keys.dedup();
        assert_eq!(keys.len(), count, "{keys:?}");
    }
}
