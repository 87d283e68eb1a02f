//! Validation cases: each runs a reference problem and reports its errors
//! against the reference (VALIDATION.md). `soak validate` prints and exports
//! them; `soak bench` reuses the runners at several resolutions.

pub mod absorption_sqrt_t;
pub mod accuracy;
pub mod angle_of_repose;
pub mod candle;
pub mod cloth_stretch;
pub mod cloth_wringing;
pub mod cohesion_ordering;
pub mod compression;
pub mod control_tracking;
pub mod controls;
pub mod dam_break;
pub mod floating;
pub mod fluid_transitions;
pub mod fronts;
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
pub mod porous_1d;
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
pub mod surfaces;

pub(crate) use controls::{parse_scene, parse_scene_with};
use controls::{Control, ControlReport, Edit};
use soak_core::Real;

/// Outcome of one validation case (the `--json` record of DESIGN.md).
#[derive(Clone, Debug)]
pub struct CaseReport {
    pub name: String,
    pub particles: usize,
    pub steps: u64,
    pub wall_s: f64,
    /// Simulated time the case ran (s), where it ran one simulation to a time.
    pub simulated_s: Option<Real>,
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
            simulated_s: None,
            metrics: checks.into_iter().map(|c| (c.name, c.value)).collect(),
            reference,
            passed,
        }
    }

    /// The report with the simulated time of its run.
    pub(crate) fn simulated(self, seconds: Real) -> Self {
        Self { simulated_s: Some(seconds), ..self }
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
    /// Surface meshes and the wet look (2.4.1, 6.7).
    Surfaces,
}

/// One validation case: its name, its group, how it runs and its broken
/// variants ([`controls`]).
pub struct Case {
    pub name: &'static str,
    pub group: Group,
    run: fn() -> Result<CaseReport, String>,
    pub controls: &'static [Control],
    /// Broken variants that no scene edit can make (a kernel's formula, a
    /// step past the bounds), run as unit tests instead: which, in words.
    pub controls_in_tests: Option<&'static str>,
}

const fn case(name: &'static str, group: Group, run: fn() -> Result<CaseReport, String>) -> Case {
    Case { name, group, run, controls: &[], controls_in_tests: None }
}

impl Case {
    /// The case with its negative controls.
    const fn with(self, controls: &'static [Control]) -> Case {
        Case { controls, ..self }
    }

    /// The case with broken variants that its unit tests run.
    const fn with_tests(self, what: &'static str) -> Case {
        Case { controls_in_tests: Some(what), ..self }
    }

    pub fn run(&self) -> Result<CaseReport, String> {
        (self.run)()
    }

    /// Runs the case with one of its controls' breaks.
    pub fn run_control(&self, control: &'static Control) -> ControlReport {
        controls::run_under(control, self.run)
    }
}

/// The scene override that sets the particle spacing to `dx` (m).
pub(crate) fn spacing_override(dx: Real) -> String {
    format!("solver.particle_spacing_m={dx}")
}

/// Looks up the case `name`.
pub fn find_case(name: &str) -> Result<&'static Case, String> {
    CASES.iter().find(|c| c.name == name).ok_or_else(|| {
        format!("unknown validation case \"{name}\"; the cases are: {}", case_names().collect::<Vec<_>>().join(", "))
    })
}

/// Gravity off: nothing loads the fluid or moves it.
const GRAVITY_OFF: Control = Control {
    name: "gravity_off",
    what: "gravity removed: the water is never loaded and never falls",
    edits: &[Edit::Set("solver.gravity_m_s2=[0.0, 0.0, 0.0]")],
};
/// [`GRAVITY_OFF`] for a scene whose water starts in its hydrostatic state (which needs gravity).
const GRAVITY_OFF_FROM_REST: Control = Control {
    edits: &[Edit::Set("solver.gravity_m_s2=[0.0, 0.0, 0.0]"), Edit::Remove("bodies.*.initial_state")],
    ..GRAVITY_OFF
};
/// The implicit solve stopped after its minimum iterations (2 density, 1
/// divergence): a solver that does not converge. (Gravity off is no control
/// for a column: its reference pressure is then 0 too.)
const UNCONVERGED_SOLVE: Control = Control {
    name: "unconverged_solve",
    what: "DFSPH's tolerances at 100 %: each solve stops after its minimum iterations",
    edits: &[Edit::Set("solver.dfsph.max_density_error=100.0"), Edit::Set("solver.dfsph.max_divergence_error=100.0")],
};
/// WCSPH with a tenth of its speed of sound: the column compresses by half.
const SOFT_WATER: Control = Control {
    name: "speed_of_sound_0.1x",
    what: "a tenth of the speed of sound: the weakly compressible water is soft",
    edits: &[Edit::Set("materials.water.speed_of_sound_m_s=4.43")],
};
/// Porous flow set up (porous bodies, their fields) but never run: water never soaks in.
const NO_ABSORPTION: Control = Control {
    name: "no_absorption",
    what: "porous_lenaerts2009 built but never run: water never soaks in or comes out",
    edits: &[Edit::Skip("porous_lenaerts2009")],
};
/// Sand without friction flows like water.
const FRICTIONLESS_SAND: Control = Control {
    name: "frictionless",
    what: "friction angle 0: sand flows like water",
    edits: &[Edit::Set("materials.*.sand_zhu2005.friction_angle_deg=0.0")],
};
/// Heat conduction set up but never run: the reference's α is the scene's.
const CONDUCTION_SKIPPED: Control = Control {
    name: "conduction_skipped",
    what: "heat_diffusion_cleary1999 built but never run: no conduction, no sources",
    edits: &[Edit::Skip("heat_diffusion_cleary1999")],
};
/// No conduction between particles; the sources still heat what is in them.
const NO_CONDUCTION: Control = Control {
    name: "no_conduction",
    what: "conductivity 1e-9 W/(m·K) in every heat_diffusion_cleary1999 table: heat does not spread",
    edits: &[Edit::Set("materials.*.heat_diffusion_cleary1999.conductivity_w_m_k=1e-9")],
};
/// The candle's flame never goes out: its heat keeps melting wax past what
/// the wax held at 1.5 s could melt.
const FLAME_STAYS_LIT: Control = Control {
    name: "flame_stays_lit",
    what: "every heat source burns to 100 s instead of stopping: wax keeps melting after 1.5 s",
    edits: &[Edit::Set("materials.*.heat_diffusion_cleary1999.sources.*.end_s=100.0")],
};
const STIFF_PLATE: Control = Control {
    name: "stiffness_x4",
    what: "Young's modulus 4× the reference's: the period halves",
    edits: &[Edit::Set("materials.plate.elastic_becker2009.youngs_modulus_pa=8e6")],
};

/// The rigid body's method left out: its particles fly apart as free particles,
/// which conserve both momenta just as well.
const RIGIDITY_SKIPPED: Control = Control {
    name: "rigidity_skipped",
    what: "rigid_bodies_baraff1997 built but never run: the block's particles fly free",
    edits: &[Edit::Skip("rigid_bodies_baraff1997")],
};
/// A cloth a hundred times softer than the scene's: it sags far past 10 %.
const SOFT_CLOTH: Control = Control {
    name: "stiffness_0.01x",
    what: "the cloth's stretch stiffness at 20 N/m, 1 % of the scene's: it stretches like rubber",
    edits: &[Edit::Set("materials.linen.cloth_lenaerts2009.stretch_stiffness_n_m=20.0")],
};
const THIN_BOUNDARY_SKIPPED: Control = Control {
    name: "thin_boundary_skipped",
    what: "thin_boundary_lenaerts2009 (Eq 4.11–4.14) built but never run: sheets rely on SPH pressure alone",
    edits: &[Edit::Skip("thin_boundary_lenaerts2009")],
};
const VELOCITY_MATCHING_ONLY: Control = Control {
    name: "velocity_matching_only",
    what: "the control particles' pull removed, velocity matching kept",
    edits: &[Edit::Set("materials.water.control_thuerey2006.strength_m_s2=0.0")],
};
const NO_CONTROL: Control = Control {
    name: "no_control",
    what: "control forces removed (no control_thuerey2006 table)",
    edits: &[Edit::Remove("materials.water.control_thuerey2006")],
};

/// Gravity on where the case has none: an external force changes the total momentum.
const GRAVITY_ON: Control = Control {
    name: "gravity_on",
    what: "gravity 9.81 m/s² on the free blob: an external force, which no pair force balances",
    edits: &[Edit::Set("solver.gravity_m_s2=[0.0, -9.81, 0.0]")],
};
/// The water's viscosity at α = 0 wherever it is declared: its weights have nothing to weigh.
const NO_VISCOSITY: Control = Control {
    name: "no_viscosity",
    what: "the water's viscosity α = 0 in every scene: a weight on it changes nothing",
    edits: &[Edit::Set("materials.water.viscosity_monaghan1992.alpha=0.0")],
};
const ELASTICITY_SKIPPED: Control = Control {
    name: "elasticity_skipped",
    what: "elastic_becker2009 built but never run: the sphere stays fluid and slumps",
    edits: &[Edit::Skip("elastic_becker2009")],
};
const RIGIDITY_TRANSITION_SKIPPED: Control = Control {
    name: "rigid_transition_skipped",
    what: "rigid_transition_lenaerts2009 built but never run: the sphere stays fluid and slumps",
    edits: &[Edit::Skip("rigid_transition_lenaerts2009")],
};
const NO_COHESION: Control = Control {
    name: "no_cohesion",
    what: "cohesion 0 Pa in every sand: the two piles are the same sand",
    edits: &[Edit::Set("materials.*.sand_zhu2005.cohesion_pa=0.0")],
};
const NO_WET_COHESION: Control = Control {
    name: "no_wet_cohesion",
    what: "wet cohesion 0 Pa (Eq 6.12): the water between the grains holds nothing together",
    edits: &[Edit::Set("materials.sand.sand_zhu2005.wet_cohesion_pa=0.0")],
};
/// The scenes' walls taken out: nothing holds the water or the sand.
const NO_WALLS: Control = Control {
    name: "no_walls",
    what: "every wall removed: the water and the sand fall out of their containers",
    edits: &[Edit::Remove("walls")],
};

/// The surface drawn where the colour field is 95 % of ρ0: deep inside the water.
const ISO_TOO_HIGH: Control = Control {
    name: "iso_0.95",
    what: "iso threshold 0.95 of ρ0: the surface is drawn deep inside the water",
    edits: &[Edit::Set("output.surface.iso_threshold=0.95")],
};
/// The surface drawn where the colour field is 5 % of ρ0: far outside the particles.
const ISO_TOO_LOW: Control = Control {
    name: "iso_0.05",
    what: "iso threshold 0.05 of ρ0: the surface floats far outside the particles",
    edits: &[Edit::Set("output.surface.iso_threshold=0.05")],
};
/// The thesis' WCSPH with a tenth of its speed of sound: the column sloshes and never rests.
const SLOSHING_WATER: Control = Control {
    name: "soft_wcsph",
    what: "WCSPH at a tenth of the speed of sound: the column keeps oscillating, and so does its surface",
    edits: &[Edit::Set("solver.pressure=\"wcsph_becker2007\""), Edit::Set("materials.water.speed_of_sound_m_s=4.43")],
};
/// Eq 6.14 without Shepard's normalisation: every vertex darkened by its missing neighbours.
const NO_SHEPARD: Control = Control {
    name: "no_shepard",
    what: "Eq 6.14 as written (Σ V_j c_j W, no division by Σ V_j W): the surface is darker than its particles",
    edits: &[Edit::Set("output.surface.shepard=false")],
};

/// All validation cases, in the order `soak validate` runs them.
pub const CASES: &[Case] = &[
    case("kernels", Group::Fluid, || Ok(kernels::run())).with_tests(
        "unit tests `validation::kernels::controls`: Poly6 with W 1 % high fails `normalisation`, \
         Poly6 with Spiky's derivative fails `derivative`",
    ),
    case("momentum", Group::Fluid, momentum::run).with(&[GRAVITY_ON]),
    case("hydrostatic", Group::Fluid, hydrostatic::run).with(&[UNCONVERGED_SOLVE]),
    case("hydrostatic_41", Group::Fluid, hydrostatic::run_41).with(&[UNCONVERGED_SOLVE]),
    case("hydrostatic_wcsph", Group::Fluid, hydrostatic::run_wcsph).with(&[SOFT_WATER]),
    case("dam_break", Group::Fluid, dam_break::run_case).with(&[GRAVITY_OFF]),
    case("obstacle_dam_break", Group::Fluid, obstacle_dam_break::run).with(&[GRAVITY_OFF]),
    case("rigid_free_flight", Group::Solids, rigid_free_flight::run).with(&[RIGIDITY_SKIPPED]),
    case("floating", Group::Solids, floating::run).with(&[GRAVITY_OFF_FROM_REST]),
    case("sinking_box", Group::Solids, sinking_box::run).with(&[GRAVITY_OFF_FROM_REST]),
    case("plate", Group::Solids, plate::run).with(&[STIFF_PLATE]),
    case("stiff_elastic", Group::Solids, stiff_elastic::run)
        .with_tests("unit test `validation::stiff_elastic::tests`: a step 10× the elastic bound 0.4 h/c_p must fail"),
    case("cloth_stretch", Group::Solids, cloth_stretch::run).with(&[SOFT_CLOTH]),
    case("leaks", Group::Solids, leaks::run).with(&[THIN_BOUNDARY_SKIPPED]),
    case("porous_mass", Group::Porous, porous_mass::run).with(&[NO_ABSORPTION]),
    case("absorption_sqrt_t", Group::Porous, absorption_sqrt_t::run).with(&[NO_ABSORPTION]),
    case("heterogeneous_tank", Group::Porous, heterogeneous_tank::run).with(&[NO_ABSORPTION]),
    case("porous_squeeze", Group::Porous, porous_squeeze::run).with(&[NO_ABSORPTION]),
    case("porous_sinking", Group::Porous, porous_sinking::run).with(&[NO_ABSORPTION]),
    case("sponge_ordering", Group::Porous, sponge_ordering::run).with(&[NO_ABSORPTION]),
    case("cloth_wringing", Group::Porous, cloth_wringing::run).with(&[NO_ABSORPTION]),
    case("funnel_sag", Group::Porous, funnel_sag::run).with(&[NO_ABSORPTION]),
    case("porous_cost", Group::Porous, porous_cost::run).with(&[NO_ABSORPTION]),
    case("heat_diffusion", Group::Behaviours, heat_diffusion::run).with(&[CONDUCTION_SKIPPED]),
    case("rayleigh_taylor", Group::Behaviours, rayleigh_taylor::run).with(&[GRAVITY_OFF]),
    case("keyframe_weights", Group::Behaviours, keyframe_weights::run).with(&[NO_VISCOSITY]),
    case("fluid_elastic_transition", Group::Behaviours, fluid_transitions::run).with(&[ELASTICITY_SKIPPED]),
    case("fluid_rigid_transition", Group::Behaviours, fluid_transitions::run_rigid)
        .with(&[RIGIDITY_TRANSITION_SKIPPED]),
    case("control_tracking", Group::Behaviours, control_tracking::run).with(&[VELOCITY_MATCHING_ONLY, NO_CONTROL]),
    case("candle", Group::Behaviours, candle::run).with(&[NO_CONDUCTION, FLAME_STAYS_LIT]),
    case("granular_collapse", Group::Granular, granular_collapse::run).with(&[FRICTIONLESS_SAND]),
    case("angle_of_repose", Group::Granular, angle_of_repose::run).with(&[FRICTIONLESS_SAND]),
    case("cohesion_ordering", Group::Granular, cohesion_ordering::run).with(&[NO_COHESION]),
    case("moist_column", Group::Granular, moist_column::run).with(&[NO_WET_COHESION]),
    case("sand_mass", Group::Granular, sand_mass::run).with(&[NO_ABSORPTION]),
    case("granular_stability", Group::Granular, granular_stability::run).with(&[NO_WALLS]),
    case("hard_cases", Group::Hard, hard_cases::run).with(&[NO_WALLS]),
    case("surface_manifold", Group::Surfaces, surfaces::run_manifold).with_tests(
        "unit tests `soak_surface::topology::tests`: a cube missing a triangle has 3 boundary edges, \
         two cubes touching at a corner have a non-manifold vertex",
    ),
    case("surface_volume", Group::Surfaces, surfaces::run_volume).with(&[ISO_TOO_HIGH]),
    case("surface_placement", Group::Surfaces, surfaces::run_placement).with(&[ISO_TOO_LOW]),
    case("surface_colour", Group::Surfaces, surfaces::run_colour).with(&[NO_SHEPARD]),
    case("surface_steadiness", Group::Surfaces, surfaces::run_steadiness).with(&[SLOSHING_WATER]),
];

/// The names of all cases, in [`CASES`] order.
pub fn case_names() -> impl Iterator<Item = &'static str> {
    CASES.iter().map(|c| c.name)
}

/// Runs the case `name`.
pub fn run_case(name: &str) -> Result<CaseReport, String> {
    find_case(name)?.run()
}

impl Check {
    pub(crate) fn bounded(name: impl Into<String>, value: Real, max: Real) -> Self {
        Self { name: name.into(), value, max: Some(max), min: None }
    }

    pub(crate) fn at_least(name: impl Into<String>, value: Real, min: Real) -> Self {
        Self { name: name.into(), value, max: None, min: Some(min) }
    }

    pub(crate) fn within(name: impl Into<String>, value: Real, min: Real, max: Real) -> Self {
        Self { name: name.into(), value, max: Some(max), min: Some(min) }
    }

    pub(crate) fn reported(name: impl Into<String>, value: Real) -> Self {
        Self { name: name.into(), value, max: None, min: None }
    }
}
