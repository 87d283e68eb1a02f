//! Pressure solvers, swappable per scene: WCSPH with Tait's equation
//! ([`wcsph_becker2007`], the thesis' solver) now; an implicit divergence-free
//! solver later. A solver owns the density pass and the pressure forces.

pub mod wcsph_becker2007;

use crate::behaviours::StepContext;
use crate::materials::Material;
use crate::timestep::FlowLimits;
use crate::Real;

pub trait PressureSolver: Send + Sync {
    fn name(&self) -> &'static str;
    /// Stage 3: densities and pressures of every particle.
    fn density(&mut self, ctx: &mut StepContext);
    /// Stage 4: adds the pressure accelerations (fluid pairs and walls).
    fn pressure_accelerations(&mut self, ctx: &mut StepContext);
    /// Bound on the time step the solver needs (s).
    fn max_dt_s(&self, materials: &[Material], limits: &FlowLimits) -> Real;
}
