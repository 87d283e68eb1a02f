//! The step's pipeline types: the [`Stage`]s in order, what a behaviour sees
//! during one ([`StepContext`]), the [`Behaviour`] trait every method
//! implements, and the clock that books wall time to stages.

use crate::geometry::boundary::BoundaryParticles;
use crate::geometry::colliders::Collider;
use crate::materials::Material;
use crate::neighbours::PairLists;
use crate::particles::Particles;
use crate::sources::control::ControlParticles;
use crate::{Real, Vec3};
use std::any::Any;
use std::time::Instant;

/// Declares [`Stage`], its count, its order and its names from one list.
macro_rules! stages {
    ($($(#[$doc:meta])* $stage:ident => $name:literal,)*) => {
        /// The stages of one step, in order (DESIGN.md).
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum Stage {
            $($(#[$doc])* $stage,)*
        }

        impl Stage {
            pub const ALL: [Stage; [$(Stage::$stage),*].len()] = [$(Stage::$stage),*];
            pub const COUNT: usize = Stage::ALL.len();

            /// The name `/soak/stats` and the profiles use (`stage_s.<name>`).
            pub fn name(self) -> &'static str {
                match self {
                    $(Stage::$stage => $name,)*
                }
            }
        }
    };
}

stages! {
    /// Evaluate the timeline: keyframes, emitters, behaviour weights.
    Timeline => "timeline",
    /// One neighbour search shared by every behaviour.
    Neighbours => "neighbours",
    /// Density (Eq 3.5), capillary potential, pore pressure.
    Density => "density",
    /// Pressure, viscosity, surface tension, boundary forces, displacement gradients.
    PairForces => "pair_forces",
    /// Elastic and frictional forces from the gradients of the pair pass.
    Stress => "stress",
    /// Implicit pressure solvers: the step's Δt is chosen, then the pressure
    /// that keeps the density at rest under every other force (DFSPH).
    PressureSolve => "pressure_solve",
    /// Rigid bodies and rigid sand clusters (Eq 4.7–4.10).
    Clusters => "clusters",
    /// Porous diffusion, absorption, emission (ch. 6).
    MassExchange => "mass_exchange",
    /// Integrate, collide, choose the next time step (Eq 3.15).
    Integrate => "integrate",
}

impl Stage {
    /// Position in [`Stage::ALL`].
    pub fn index(self) -> usize {
        self as usize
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
    pub colliders: &'a [Collider],
    /// This step's Δt once it is chosen (before the pressure solve with an
    /// implicit solver, at integration otherwise).
    pub dt_s: Option<Real>,
    /// `particles.version()` for which `neighbours` were found: a behaviour in
    /// the last hook may use them only while the particles still have it.
    pub particles_version_at_lists: u64,
    /// This rank's share of a split simulation: what an implicit solver
    /// refreshes its ghosts' unknowns with and sums its errors over.
    pub decomposition: Option<&'a mut crate::decomposition::Decomposition>,
}

/// What a model asks of the other ranks when the simulation is split
/// ([`crate::decomposition`]); without a split, each answers for this rank.
impl StepContext<'_> {
    /// Whether `local` holds on any rank.
    pub fn on_any_rank(&mut self, local: bool) -> bool {
        self.decomposition.as_deref_mut().map_or(local, |d| d.any(local))
    }

    /// The largest `local` over the ranks.
    pub fn max_over_ranks(&mut self, local: Real) -> Real {
        match self.decomposition.as_deref_mut() {
            Some(d) => d.reduce(crate::real_to_f64(local), crate::decomposition::Reduce::Max) as Real,
            None => local,
        }
    }

    /// The ghosts' entries of a model's own per-particle arrays as their
    /// owners have them (`Decomposition::refresh_fields`; the particles'
    /// columns are refreshed through `decomposition` directly).
    pub fn refresh_ghosts(
        &mut self,
        vectors: &mut [&mut [Vec3]],
        values: &mut [&mut [Real]],
        flags: &mut [&mut [bool]],
    ) {
        if let Some(d) = self.decomposition.as_deref_mut() {
            d.refresh_fields(vectors, values, flags);
        }
    }

    /// Removes the `doomed` particles, and split, their ghosts on every rank
    /// (every rank must doom the same ones).
    pub fn remove_particles(&mut self, doomed: &[bool], scratch: &mut crate::particles::PermuteScratch) {
        match self.decomposition.as_deref_mut() {
            Some(d) => d.remove(self.particles, doomed, scratch),
            None => self.particles.remove(doomed, scratch),
        }
    }
}

/// One physical model that joins some stages of the step.
pub trait Behaviour: Send + Sync + AsAny {
    /// Method name, as in the scene file.
    fn name(&self) -> &'static str;
    /// Stages this behaviour runs in.
    fn stages(&self) -> &'static [Stage];
    /// Runs the behaviour's part of `stage`: adds to accelerations, or updates fields.
    fn run(&mut self, stage: Stage, ctx: &mut StepContext);
    /// Whether the method runs right on a rank of a split simulation
    /// ([`crate::decomposition`]): it reads only particle fields, within
    /// [`crate::decomposition::Decomposition::HALO_SUPPORTS`] supports, writes only
    /// its own particles', and keeps no state beyond the particles' columns.
    fn decomposes(&self) -> bool {
        false
    }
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
    /// are this step's and must not be used after it has). In a split run the
    /// ghosts hold what their owners integrated; a behaviour that decomposes
    /// leaves them as their owners' particles again ([`crate::decomposition`]).
    fn change_particles(&mut self, _dt: Real, _ctx: &mut StepContext) {}
    /// A material parameter changed: take the new values from `materials`,
    /// keeping the state gathered so far (reference shapes, bodies, schedules).
    fn update_parameters(&mut self, materials: &[Material]);
    /// Per-particle fields the method publishes with the particles (name, one value per particle).
    fn published<'p>(&self, _p: &'p Particles) -> Vec<(&'static str, &'p [Real])> {
        Vec::new()
    }
}

/// Wall time per stage.
pub struct StageClock {
    last: Instant,
    pub seconds: [f64; Stage::COUNT],
}

impl StageClock {
    pub fn start() -> Self {
        Self { last: Instant::now(), seconds: [0.0; Stage::COUNT] }
    }

    /// Books the time since the last lap to `stage`.
    pub fn lap(&mut self, stage: Stage) {
        let now = Instant::now();
        self.seconds[stage.index()] += (now - self.last).as_secs_f64();
        self.last = now;
    }
}

/// `as_any` for every behaviour (a blanket impl: nothing to write per method).
pub trait AsAny {
    fn as_any(&self) -> &dyn Any;
    fn as_any_mut(&mut self) -> &mut dyn Any;
}

impl<T: Any> AsAny for T {
    fn as_any(&self) -> &dyn Any {
        self
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}
