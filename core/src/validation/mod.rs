//! Validation cases: each runs a reference problem and reports its errors
//! against the reference (VALIDATION.md). `soak validate` prints and exports
//! them; `soak bench` reuses the runners at several resolutions.

pub mod absorption_sqrt_t;
pub mod angle_of_repose;
pub mod candle;
pub mod cloth_stretch;
pub mod cloth_wringing;
pub mod cohesion_ordering;
pub mod compression;
pub mod control_tracking;
pub mod dam_break;
pub mod floating;
pub mod fluid_transitions;
pub mod funnel_sag;
pub mod granular_collapse;
pub mod granular_stability;
pub mod hard_cases;
pub mod heat_diffusion;
pub mod heterogeneous_tank;
pub mod hydrostatic;
pub mod kernels;
pub mod keyframe_weights;
pub mod leaks;
pub mod moist_column;
pub mod momentum;
pub mod obstacle_dam_break;
pub mod plate;
pub mod porous_cost;
pub mod porous_mass;
pub mod porous_sinking;
pub mod porous_squeeze;
pub mod rayleigh_taylor;
pub mod rigid_free_flight;
pub mod sand_mass;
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
pub struct Check {
    pub name: String,
    pub value: Real,
    /// Largest accepted value; `None` for metrics that are only reported.
    pub max: Option<Real>,
    /// Smallest accepted value, for metrics bounded from below.
    pub min: Option<Real>,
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
        let passed = checks.iter().all(|c| {
            c.max.is_none_or(|m| c.value.is_finite() && c.value <= m)
                && c.min.is_none_or(|m| c.value.is_finite() && c.value >= m)
        });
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

/// What a validation case checks: the fluid core, the solids (issue 4),
/// porous flow (issue 5) or stability on hard cases (issue 13). `soak bench`
/// also times the solid and porous ones.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Group {
    Fluid,
    Solids,
    Porous,
    /// Behaviours (ch. 7): heat, weights, transitions.
    Behaviours,
    /// Granular matter (ch. 5, 6.6.2).
    Granular,
    Hard,
}

/// One validation case: its name, its group and how it runs.
pub struct Case {
    pub name: &'static str,
    pub group: Group,
    run: fn() -> Result<CaseReport, String>,
}

const fn case(name: &'static str, group: Group, run: fn() -> Result<CaseReport, String>) -> Case {
    Case { name, group, run }
}

/// All validation cases, in the order `soak validate` runs them.
pub const CASES: &[Case] = &[
    case("kernels", Group::Fluid, || Ok(kernels::run())),
    case("momentum", Group::Fluid, momentum::run),
    case("hydrostatic", Group::Fluid, hydrostatic::run),
    case("hydrostatic_41", Group::Fluid, hydrostatic::run_41),
    case("hydrostatic_wcsph", Group::Fluid, hydrostatic::run_wcsph),
    case("dam_break", Group::Fluid, dam_break::run_case),
    case("obstacle_dam_break", Group::Fluid, obstacle_dam_break::run),
    case("rigid_free_flight", Group::Solids, rigid_free_flight::run),
    case("floating", Group::Solids, floating::run),
    case("sinking_box", Group::Solids, sinking_box::run),
    case("plate", Group::Solids, plate::run),
    case("stiff_elastic", Group::Solids, stiff_elastic::run),
    case("cloth_stretch", Group::Solids, cloth_stretch::run),
    case("leaks", Group::Solids, leaks::run),
    case("porous_mass", Group::Porous, porous_mass::run),
    case("absorption_sqrt_t", Group::Porous, absorption_sqrt_t::run),
    case("heterogeneous_tank", Group::Porous, heterogeneous_tank::run),
    case("porous_squeeze", Group::Porous, porous_squeeze::run),
    case("porous_sinking", Group::Porous, porous_sinking::run),
    case("sponge_ordering", Group::Porous, sponge_ordering::run),
    case("cloth_wringing", Group::Porous, cloth_wringing::run),
    case("funnel_sag", Group::Porous, funnel_sag::run),
    case("porous_cost", Group::Porous, porous_cost::run),
    case("heat_diffusion", Group::Behaviours, heat_diffusion::run),
    case("rayleigh_taylor", Group::Behaviours, rayleigh_taylor::run),
    case("keyframe_weights", Group::Behaviours, keyframe_weights::run),
    case("fluid_elastic_transition", Group::Behaviours, fluid_transitions::run),
    case("fluid_rigid_transition", Group::Behaviours, fluid_transitions::run_rigid),
    case("control_tracking", Group::Behaviours, control_tracking::run),
    case("candle", Group::Behaviours, candle::run),
    case("granular_collapse", Group::Granular, granular_collapse::run),
    case("angle_of_repose", Group::Granular, angle_of_repose::run),
    case("cohesion_ordering", Group::Granular, cohesion_ordering::run),
    case("moist_column", Group::Granular, moist_column::run),
    case("sand_mass", Group::Granular, sand_mass::run),
    case("granular_stability", Group::Granular, granular_stability::run),
    case("hard_cases", Group::Hard, hard_cases::run),
];

/// The names of all cases, in [`CASES`] order.
pub fn case_names() -> impl Iterator<Item = &'static str> {
    CASES.iter().map(|c| c.name)
}

/// Runs the case `name`.
pub fn run_case(name: &str) -> Result<CaseReport, String> {
    match CASES.iter().find(|c| c.name == name) {
        Some(c) => (c.run)(),
        None => Err(format!(
            "unknown validation case \"{name}\"; the cases are: {}",
            case_names().collect::<Vec<_>>().join(", ")
        )),
    }
}

impl Check {
    pub(crate) fn bounded(name: impl Into<String>, value: Real, max: Real) -> Self {
        Self { name: name.into(), value, max: Some(max), min: None }
    }

    pub(crate) fn at_least(name: impl Into<String>, value: Real, min: Real) -> Self {
        Self { name: name.into(), value, max: None, min: Some(min) }
    }

    pub(crate) fn reported(name: impl Into<String>, value: Real) -> Self {
        Self { name: name.into(), value, max: None, min: None }
    }
}
