//! The step's guard against non-finite values: after a stage writes a
//! field, the first particle whose value is NaN or infinite is named with
//! the field, the stage, the step and the time, so a blow-up is reported
//! where it starts instead of as NaN positions some stages later.

use crate::diagnostics::StepError;
use crate::pipeline::Stage;
use crate::{Real, Vec3};
use rayon::prelude::*;

/// A value the guard can test.
pub(super) trait Finite: Sync {
    fn is_finite_value(&self) -> bool;
}

impl Finite for Real {
    fn is_finite_value(&self) -> bool {
        self.is_finite()
    }
}

impl Finite for Vec3 {
    fn is_finite_value(&self) -> bool {
        self.iter().all(|c| c.is_finite())
    }
}

/// Where and when a step is: what a [`StepError::NonFinite`] reports.
pub(super) struct FiniteGuard<'a> {
    pub ids: &'a [u32],
    pub step: u64,
    pub time_s: Real,
}

impl FiniteGuard<'_> {
    /// Fails on the first particle whose `values` entry is not finite.
    pub fn check<T: Finite>(&self, values: &[T], field: &'static str, stage: Stage) -> Result<(), StepError> {
        match values.par_iter().position_first(|v| !v.is_finite_value()) {
            None => Ok(()),
            Some(i) => Err(StepError::NonFinite {
                field,
                id: self.ids[i],
                stage: stage.name(),
                step: self.step,
                time_s: self.time_s,
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_non_finite_value_is_named_by_its_particle() {
        let guard = FiniteGuard { ids: &[7, 8, 9], step: 3, time_s: 0.5 };
        assert!(guard.check(&[1.0, 2.0, 3.0], "density", Stage::Density).is_ok());
        let Err(StepError::NonFinite { field, id, stage, step, .. }) =
            guard.check(&[Vec3::zeros(), Vec3::new(0.0, Real::NAN, 0.0), Vec3::zeros()], "velocity", Stage::Integrate)
        else {
            panic!("a NaN velocity must fail")
        };
        assert_eq!((field, id, stage, step), ("velocity", 8, "integrate", 3));
    }
}
