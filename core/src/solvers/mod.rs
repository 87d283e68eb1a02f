//! Pressure solvers, swappable per scene (`solver.pressure`): WCSPH with Tait's
//! equation ([`wcsph_becker2007`], the thesis' solver) and the implicit,
//! divergence-free DFSPH ([`dfsph_bender2017`]). A solver owns the density pass
//! and the pressure forces.

pub use crate::diagnostics::SolverReport;
use crate::geometry::boundary::WallVolumes;
use crate::geometry::lattice::LatticeCalibration;
use crate::kernels::SolverKernel;
use crate::materials::{Material, MethodTable};
use crate::params::live::ParameterSpec;
use crate::pipeline::StepContext;
use crate::timestep::FlowLimits;
use crate::Real;
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::marker::PhantomData;

/// Declares each solver's module and lists it in the registry, one line each;
/// the first is the default.
macro_rules! pressure_solvers {
    ($($module:ident::$solver:ident),* $(,)?) => {
        $(pub mod $module;)*

        /// The pressure solvers (`[solver] pressure = "<name>"`); the first is the default.
        pub static PRESSURE_SOLVERS: &[&dyn RegisteredSolver] = &[$(&SolverEntry::<$module::$solver>(PhantomData)),*];

        /// Reads the solver table `key` of `[solver]` with its solver's Params,
        /// keeping the file positions of its errors; `None`: no solver has that table.
        pub(crate) fn next_solver_table<'de, A: serde::de::MapAccess<'de>>(
            key: &str,
            map: &mut A,
        ) -> Option<Result<MethodTable, A::Error>> {
            $(
                if <$module::$solver as PressureMethod>::TABLE == Some(key) {
                    let table = map.next_value::<<$module::$solver as PressureMethod>::Params>();
                    return Some(table.map(|p| MethodTable::new(<$module::$solver as PressureMethod>::NAME, p)));
                }
            )*
            None
        }
    };
}

pressure_solvers! {
    wcsph_becker2007::WcsphBecker2007,
    dfsph_bender2017::DfsphBender2017Method,
}

/// A registered pressure solver, with its type erased.
pub trait RegisteredSolver: Sync {
    fn name(&self) -> &'static str;
    /// [`PressureMethod::LABEL`].
    fn label(&self) -> &'static str;
    /// [`PressureMethod::SUMMARY`].
    fn summary(&self) -> &'static str;
    /// The keys of its table, with their defaults, ranges and descriptions.
    fn table_keys(&self) -> Vec<crate::params::live::KeyDoc>;
    /// [`PressureMethod::TABLE`].
    fn table(&self) -> Option<&'static str>;
    /// [`PressureMethod::DEFAULT_SKIN_RATIO`].
    fn default_skin_ratio(&self) -> Real;
    /// [`PressureMethod::COMPRESSIBLE`].
    fn compressible(&self) -> bool;
    /// [`PressureMethod::DEFAULT_KERNEL`].
    fn default_kernel(&self) -> SolverKernel;
    /// [`PressureMethod::WALL_VOLUMES`].
    fn wall_volumes(&self) -> WallVolumes;
    fn build(&self, ctx: &SolverBuild) -> Box<dyn PressureSolver>;
}

struct SolverEntry<S>(PhantomData<fn() -> S>);

impl<S: PressureMethod> RegisteredSolver for SolverEntry<S> {
    fn name(&self) -> &'static str {
        S::NAME
    }

    fn label(&self) -> &'static str {
        S::LABEL
    }

    fn summary(&self) -> &'static str {
        S::SUMMARY
    }

    fn table_keys(&self) -> Vec<crate::params::live::KeyDoc> {
        crate::params::live::key_docs::<S::Params>()
    }

    fn table(&self) -> Option<&'static str> {
        S::TABLE
    }

    fn default_skin_ratio(&self) -> Real {
        S::DEFAULT_SKIN_RATIO
    }

    fn compressible(&self) -> bool {
        S::COMPRESSIBLE
    }

    fn default_kernel(&self) -> SolverKernel {
        S::DEFAULT_KERNEL
    }

    fn wall_volumes(&self) -> WallVolumes {
        S::WALL_VOLUMES
    }

    fn build(&self, ctx: &SolverBuild) -> Box<dyn PressureSolver> {
        S::build(ctx)
    }
}

/// What a pressure solver declares about itself (its registry entry, [`crate::registry`]).
pub trait PressureMethod: 'static {
    /// `[solver] pressure = "<NAME>"`.
    const NAME: &'static str;
    /// A short name for tables and plots ("WCSPH").
    const LABEL: &'static str;
    /// What it does, in a sentence, with the equations it follows (the methods page).
    const SUMMARY: &'static str;
    /// Its table in `[solver]` (`[solver.<TABLE>]`), if it has one.
    const TABLE: Option<&'static str> = None;
    /// What its table holds ([`crate::behaviours::NoTable`] for a solver without one);
    /// the defaults when the scene gives no table.
    type Params: Serialize
        + DeserializeOwned
        + crate::params::live::Described
        + Clone
        + Default
        + std::fmt::Debug
        + Send
        + Sync
        + 'static;
    /// Verlet skin of the neighbour lists as a fraction of h when the scene gives none.
    const DEFAULT_SKIN_RATIO: Real;
    /// Whether the fluid compresses under its own weight (a resting column then
    /// starts compressed, `initial_state = "hydrostatic"`); an incompressible
    /// solver holds it at rest density.
    const COMPRESSIBLE: bool;
    /// The kernel of a scene that names none (`solver.kernel`).
    const DEFAULT_KERNEL: SolverKernel;
    /// How a container's boundary particles get their volumes.
    const WALL_VOLUMES: WallVolumes;
    fn build(ctx: &SolverBuild) -> Box<dyn PressureSolver>;
}

/// What a pressure solver is built from.
pub struct SolverBuild<'a> {
    /// The scene's lattice with the solver's kernel.
    pub lattice: LatticeCalibration,
    /// The solvers' tables the scene gives.
    pub tables: &'a [MethodTable],
}

impl SolverBuild<'_> {
    /// The solver's table, or its defaults when the scene gives none.
    pub fn params<P: Default + Clone + 'static>(&self) -> P {
        self.tables.iter().find_map(|t| (*t.params).as_any().downcast_ref::<P>()).cloned().unwrap_or_default()
    }
}

pub trait PressureSolver: Send + Sync {
    fn name(&self) -> &'static str;
    /// Stage 3: densities and pressures of every particle.
    fn density(&mut self, ctx: &mut StepContext);
    /// Stage 4: adds the pressure accelerations of an explicit solver (fluid pairs and walls).
    fn pressure_accelerations(&mut self, _ctx: &mut StepContext) {}
    /// Whether the solver needs the step's Δt before the pressure-solve stage
    /// (implicit solvers); explicit solvers have Δt chosen at integration, from
    /// accelerations that include their pressure.
    /// Whether the solver runs right on a rank of a split simulation
    /// ([`crate::decomposition`]): an explicit one reads only fields within the
    /// halo; an implicit one must exchange its unknowns between iterations.
    fn decomposes(&self) -> bool {
        !self.is_implicit()
    }

    fn is_implicit(&self) -> bool {
        false
    }
    /// The pressure-solve stage of an implicit solver: every other force is in
    /// `ctx.particles.a`; adds the pressure accelerations for a step of `dt_s`.
    fn solve(&mut self, _ctx: &mut StepContext, _dt_s: Real) {}
    /// Bound on the time step the solver needs (s).
    fn max_dt_s(&self, materials: &[Material], limits: &FlowLimits) -> Real;
    /// The solver's live parameters (`solver.NAME.*`).
    fn parameters(&self) -> Vec<ParameterSpec> {
        Vec::new()
    }
    /// Sets one of [`PressureSolver::parameters`]: `None` when the name is not
    /// the solver's, `Some(Err(reason))` when the value is refused.
    fn set_parameter(&mut self, _name: &str, _value: Real) -> Option<Result<(), crate::params::live::ParameterError>> {
        None
    }
    /// What the last step's solve did, for implicit solvers.
    fn report(&self) -> Option<SolverReport> {
        None
    }
}
