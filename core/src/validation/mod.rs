//! Validation cases: each runs a reference problem and reports its errors
//! against the reference (VALIDATION.md). `soak validate` prints and exports
//! them; `soak bench` reuses the runners at several resolutions.

pub mod absorption_sqrt_t;
pub mod cloth_stretch;
pub mod cloth_wringing;
pub mod dam_break;
pub mod floating;
pub mod funnel_sag;
pub mod heterogeneous_tank;
pub mod hydrostatic;
pub mod kernels;
pub mod leaks;
pub mod momentum;
pub mod plate;
pub mod porous_cost;
pub mod porous_mass;
pub mod porous_sinking;
pub mod porous_squeeze;
pub mod rigid_free_flight;
pub mod sinking_box;
pub mod sponge_ordering;
pub mod stiff_elastic;

use crate::Real;

/// Outcome of one validation case (the `--json` record of DESIGN.md).
#[derive(Clone, Debug)]
pub struct CaseReport {
    pub name: String,
    pub particles: usize,
    pub steps: u64,
    pub wall_s: f64,
    /// (metric name, value) in a fixed order.
    pub metrics: Vec<(String, Real)>,
    /// What the metrics are compared with, in words.
    pub reference: String,
    pub passed: bool,
}

/// A metric with its acceptance bound.
pub(crate) struct Check {
    pub name: String,
    pub value: Real,
    /// Largest accepted value; `None` for metrics that are only reported.
    pub max: Option<Real>,
}

impl CaseReport {
    pub(crate) fn from_checks(
        name: &str,
        particles: usize,
        steps: u64,
        wall_s: f64,
        reference: String,
        checks: Vec<Check>,
    ) -> Self {
        let passed = checks.iter().all(|c| c.max.is_none_or(|m| c.value.is_finite() && c.value <= m));
        Self {
            name: name.to_string(),
            particles,
            steps,
            wall_s,
            metrics: checks.into_iter().map(|c| (c.name, c.value)).collect(),
            reference,
            passed,
        }
    }

    pub fn metric(&self, name: &str) -> Option<Real> {
        self.metrics.iter().find(|(n, _)| n == name).map(|(_, v)| *v)
    }
}

/// Names of all validation cases, in the order `soak validate` runs them.
pub const CASES: &[&str] = &[
    "kernels",
    "momentum",
    "hydrostatic",
    "hydrostatic_dfsph",
    "dam_break",
    "rigid_free_flight",
    "floating",
    "sinking_box",
    "plate",
    "stiff_elastic",
    "cloth_stretch",
    "leaks",
    "porous_mass",
    "absorption_sqrt_t",
    "heterogeneous_tank",
    "porous_squeeze",
    "porous_sinking",
    "sponge_ordering",
    "cloth_wringing",
    "funnel_sag",
    "porous_cost",
];

/// Runs the case `name`.
pub fn run_case(name: &str) -> Result<CaseReport, String> {
    match name {
        "kernels" => Ok(kernels::run()),
        "momentum" => momentum::run(),
        "hydrostatic" => hydrostatic::run(),
        "hydrostatic_dfsph" => hydrostatic::run_dfsph(),
        "dam_break" => dam_break::run_case(),
        "rigid_free_flight" => rigid_free_flight::run(),
        "floating" => floating::run(),
        "sinking_box" => sinking_box::run(),
        "plate" => plate::run(),
        "stiff_elastic" => stiff_elastic::run(),
        "cloth_stretch" => cloth_stretch::run(),
        "leaks" => leaks::run(),
        "porous_mass" => porous_mass::run(),
        "absorption_sqrt_t" => absorption_sqrt_t::run(),
        "heterogeneous_tank" => heterogeneous_tank::run(),
        "porous_squeeze" => porous_squeeze::run(),
        "porous_sinking" => porous_sinking::run(),
        "sponge_ordering" => sponge_ordering::run(),
        "cloth_wringing" => cloth_wringing::run(),
        "funnel_sag" => funnel_sag::run(),
        "porous_cost" => porous_cost::run(),
        other => Err(format!("unknown validation case \"{other}\"; the cases are: {}", CASES.join(", "))),
    }
}

impl Check {
    pub(crate) fn bounded(name: impl Into<String>, value: Real, max: Real) -> Self {
        Self { name: name.into(), value, max: Some(max) }
    }

    pub(crate) fn reported(name: impl Into<String>, value: Real) -> Self {
        Self { name: name.into(), value, max: None }
    }
}
