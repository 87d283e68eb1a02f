//! Pressure solvers, swappable per scene (`solver.pressure`): WCSPH with Tait's
//! equation ([`wcsph_becker2007`], the thesis' solver) and the implicit,
//! divergence-free DFSPH ([`dfsph_bender2017`]). A solver owns the density pass
//! and the pressure forces.

pub mod dfsph_bender2017;
pub mod wcsph_becker2007;

use crate::behaviours::StepContext;
use crate::materials::Material;
use crate::parameters::ParameterSpec;
use crate::timestep::FlowLimits;
use crate::Real;

pub trait PressureSolver: Send + Sync {
    fn name(&self) -> &'static str;
    /// Stage 3: densities and pressures of every particle.
    fn density(&mut self, ctx: &mut StepContext);
    /// Stage 4: adds the pressure accelerations of an explicit solver (fluid pairs and walls).
    fn pressure_accelerations(&mut self, _ctx: &mut StepContext) {}
    /// Whether the solver needs the step's Δt before the pressure-solve stage
    /// (implicit solvers); explicit solvers have Δt chosen at integration, from
    /// accelerations that include their pressure.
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
    fn set_parameter(&mut self, _name: &str, _value: Real) -> Option<Result<(), String>> {
        None
    }
    /// What the last step's solve did, for implicit solvers.
    fn report(&self) -> Option<SolverReport> {
        None
    }
}

/// Iterations and errors of an implicit solver's last step (diagnostics, `/soak/stats`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolverReport {
    /// Iterations of the constant-density solve.
    pub density_iterations: u32,
    /// Iterations of the divergence-free solve.
    pub divergence_iterations: u32,
    /// Mean predicted compression max(0, ρ/ρ0 − 1) when the density solve stopped.
    pub density_error: Real,
    /// Mean predicted compression rate max(0, Dρ/Dt)/ρ0 times Δt when the divergence solve stopped.
    pub divergence_error: Real,
}
