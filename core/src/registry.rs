//! The one registry of methods (thesis ch. 7's plug-in architecture): every
//! pressure solver ([`crate::solvers`]'s list) and every per-material method
//! ([`crate::behaviours`]'s list), one line each where the method's module is
//! declared. A method's file declares everything else about itself
//! ([`crate::behaviours::Method`], [`crate::solvers::PressureMethod`]); the
//! scene reader, the builder, the live parameters and the docs read the lists
//! through here. Adding a method is its file plus its line.

pub(crate) use crate::behaviours::next_method_table;
use crate::behaviours::BuildContext;
pub use crate::behaviours::{RegisteredMethod, MATERIAL_METHODS};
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
}
