//! Behaviours (thesis ch. 7, "forces"): each physical model is one behaviour in
//! its own file, named after its method, with its own parameter struct.
//!
//! A behaviour declares the [`Stage`]s of the step it joins. The scene decides per
//! material which behaviours are active (a material's table in the scene file
//! names them, `[materials.water.viscosity_monaghan1992]`); [`build`] creates only
//! behaviours some material uses, so an unused model costs nothing: it is not in
//! the pipeline at all.

pub mod cloth_lenaerts2009;
pub mod control_thuerey2006;
pub mod elastic_becker2009;
pub mod holds;
pub mod merging_winchenbach2017;
pub mod porous_lenaerts2009;
pub mod rigid_bodies_baraff1997;
pub mod surface_tension_becker2007;
pub mod thin_boundary_lenaerts2009;
pub mod viscosity_monaghan1992;

use crate::boundary::BoundaryParticles;
use crate::control::ControlParticles;
use crate::materials::Material;
use crate::neighbours::{GridSearch, NeighbourLists, NeighbourSearch, PairLists, PointSet};
use crate::particles::Particles;
use crate::{Real, Vec3};

/// The stages of one step, in order (DESIGN.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stage {
    /// Evaluate the timeline: keyframes, emitters, behaviour weights.
    Timeline,
    /// One neighbour search shared by every behaviour.
    Neighbours,
    /// Density (Eq 3.5), capillary potential, pore pressure.
    Density,
    /// Pressure, viscosity, surface tension, boundary forces, displacement gradients.
    PairForces,
    /// Elastic and frictional forces from the gradients of the pair pass.
    Stress,
    /// Implicit pressure solvers: the step's Δt is chosen, then the pressure
    /// that keeps the density at rest under every other force (DFSPH).
    PressureSolve,
    /// Rigid bodies and rigid sand clusters (Eq 4.7–4.10).
    Clusters,
    /// Porous diffusion, absorption, emission (ch. 6).
    MassExchange,
    /// Integrate, collide, choose the next time step (Eq 3.15).
    Integrate,
}

impl Stage {
    pub const COUNT: usize = 9;
    pub const ALL: [Stage; Stage::COUNT] = [
        Stage::Timeline,
        Stage::Neighbours,
        Stage::Density,
        Stage::PairForces,
        Stage::Stress,
        Stage::PressureSolve,
        Stage::Clusters,
        Stage::MassExchange,
        Stage::Integrate,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Stage::Timeline => "timeline",
            Stage::Neighbours => "neighbours",
            Stage::Density => "density",
            Stage::PairForces => "pair_forces",
            Stage::Stress => "stress",
            Stage::PressureSolve => "pressure_solve",
            Stage::Clusters => "clusters",
            Stage::MassExchange => "mass_exchange",
            Stage::Integrate => "integrate",
        }
    }
}

/// What a behaviour sees of the simulation during a stage.
pub struct StepContext<'a> {
    pub particles: &'a mut Particles,
    /// Particle–particle pairs (|xij| < max(hi, hj)) with their distances.
    pub neighbours: &'a PairLists,
    pub boundary: &'a BoundaryParticles,
    /// Particle–boundary pairs, indices into `boundary`.
    pub boundary_neighbours: &'a PairLists,
    pub materials: &'a [Material],
    /// This step's control particles (thesis 7.2.3).
    pub control: &'a ControlParticles,
    pub time_s: Real,
    pub step: u64,
    pub gravity_m_s2: Vec3,
    /// The scene's analytic colliders.
    pub colliders: &'a [crate::colliders::Collider],
    /// This step's Δt once it is chosen (before the pressure solve with an
    /// implicit solver, at integration otherwise).
    pub dt_s: Option<Real>,
    /// `particles.version()` for which `neighbours` were found: a behaviour in
    /// the last hook may use them only while the particles still have it.
    pub particles_version_at_lists: u64,
}

/// One physical model that joins some stages of the step.
pub trait Behaviour: Send + Sync {
    /// Method name, as in the scene file.
    fn name(&self) -> &'static str;
    /// Stages this behaviour runs in.
    fn stages(&self) -> &'static [Stage];
    /// Runs the behaviour's part of `stage`: adds to accelerations, or updates fields.
    fn run(&mut self, stage: Stage, ctx: &mut StepContext);
    /// Bound on the time step this behaviour needs (s), if any.
    fn max_dt_s(&self, _ctx: &StepContext) -> Option<Real> {
        None
    }
    /// Runs after the particles were integrated by `dt` (bodies that place
    /// their particles themselves, collision handling). The neighbour lists are
    /// this step's, from before the move.
    fn after_integrate(&mut self, _dt: Real, _ctx: &mut StepContext) {}
    /// Runs last in the step, after every `after_integrate`: the one place a
    /// behaviour may remove or create particles (the neighbour lists in `ctx`
    /// are this step's and must not be used after it has).
    fn change_particles(&mut self, _dt: Real, _ctx: &mut StepContext) {}
}

/// Creates every behaviour some material uses, in a fixed order (`spacing_m`:
/// the scene's particle spacing dx).
pub fn build(materials: &[Material], spacing_m: Real) -> Vec<Box<dyn Behaviour>> {
    let mut out: Vec<Box<dyn Behaviour>> = Vec::new();
    if let Some(b) = viscosity_monaghan1992::ViscosityMonaghan1992::for_materials(materials) {
        out.push(Box::new(b));
    }
    if let Some(b) = surface_tension_becker2007::SurfaceTensionBecker2007::for_materials(materials) {
        out.push(Box::new(b));
    }
    if let Some(b) = control_thuerey2006::ControlThuerey2006::for_materials(materials) {
        out.push(Box::new(b));
    }
    if let Some(b) = porous_lenaerts2009::PorousLenaerts2009::for_materials(materials, spacing_m) {
        out.push(Box::new(b));
    }
    if let Some(b) = thin_boundary_lenaerts2009::ThinBoundaryLenaerts2009::for_materials(materials, spacing_m) {
        out.push(Box::new(b));
    }
    // Last: it merges on the steps the others left the particles as they were.
    if let Some(b) = merging_winchenbach2017::MergingWinchenbach2017::for_materials(materials) {
        out.push(Box::new(b));
    }
    out
}

/// The rest neighbourhood of every member particle (elastic bodies, cloth): the
/// other members of the same body within its h, as the particles are now, with
/// the offset x_j − x_i and the distance. One grid search over the members.
pub(crate) fn rest_neighbourhoods(p: &Particles, members: &[usize], body: &[u32]) -> Vec<Vec<(usize, Vec3, Real)>> {
    let x: Vec<Vec3> = members.iter().map(|&i| p.x[i]).collect();
    let h: Vec<Real> = members.iter().map(|&i| p.h[i]).collect();
    let set = PointSet { x: &x, h: &h };
    let mut lists = NeighbourLists::default();
    GridSearch::default().search(set, set, true, 0.0, &mut lists);
    members
        .iter()
        .enumerate()
        .map(|(k, &i)| {
            lists
                .of(k)
                .iter()
                .map(|&c| members[c as usize])
                .filter_map(|j| {
                    let r = p.x[j] - p.x[i];
                    let dist = r.norm();
                    (body[j] == body[i] && dist < p.h[i]).then_some((j, r, dist))
                })
                .collect()
        })
        .collect()
}

/// Per-material parameters of one behaviour, indexed by material; `None` where inactive.
pub(crate) fn per_material<P: Clone>(
    materials: &[Material],
    pick: impl Fn(&Material) -> Option<P>,
) -> Option<Vec<Option<P>>> {
    let table: Vec<Option<P>> = materials.iter().map(pick).collect();
    table.iter().any(Option::is_some).then_some(table)
}
