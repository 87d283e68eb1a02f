//! The simulation split over ranks ([`crate::decomposition`]): what splits it,
//! what a rank asks of the others, and the whole set gathered for outputs.

use super::Simulation;
use crate::decomposition::{Decomposition, Exchange, Reduce, Slabs};
use crate::diagnostics::StepError;
use crate::particles::{Particles, WireError};
use crate::Real;

impl Simulation {
    /// Splits the simulation over the ranks of `exchange`. Every rank must have
    /// built the same scene; each keeps its slab's particles. Refused, with
    /// the reason, for what is not decomposed yet (module docs of
    /// [`crate::decomposition`]).
    pub fn decompose(mut self, exchange: Box<dyn Exchange>) -> Result<Self, String> {
        if !self.solver.decomposes() {
            return Err(format!("the pressure solver {} does not run split over ranks yet", self.solver.name()));
        }
        if !self.emitters.is_empty() {
            return Err("scenes with emitters (jets) do not run split over ranks yet".into());
        }
        let local: Vec<&str> = self.behaviours.iter().filter(|b| !b.decomposes()).map(|b| b.name()).collect();
        if !local.is_empty() {
            return Err(format!("the methods {} do not run split over ranks yet", local.join(", ")));
        }
        let max_h = self.particles.max_h().max(self.boundary.h.iter().copied().fold(0.0, Real::max));
        let cell = max_h * (1.0 + self.settings.neighbour_skin_ratio);
        let extent = self.domain.max - self.domain.min;
        let axis = extent.iamax();
        let slabs = Slabs::balanced(&self.particles.x, exchange.ranks(), axis, cell);
        let mut decomposition = Decomposition::new(exchange, slabs, cell);
        decomposition.keep_own(&mut self.particles, &mut self.neighbours.scratch);
        self.neighbours.valid = false;
        self.decomposition = Some(decomposition);
        self.update_diagnostics([0.0; crate::pipeline::Stage::COUNT], 0);
        Ok(self)
    }

    /// This rank's share, if the simulation is split.
    pub fn decomposition(&self) -> Option<&Decomposition> {
        self.decomposition.as_ref()
    }

    /// This rank's share, if the simulation is split (its exchange carries the node's own messages too).
    pub fn decomposition_mut(&mut self) -> Option<&mut Decomposition> {
        self.decomposition.as_mut()
    }

    /// Rank 0 of a split simulation: every rank's particles, in id order
    /// (`None` on the other ranks and when the simulation is not split).
    /// Every rank must call it at the same step.
    pub fn gather_particles(&mut self) -> Result<Option<Particles>, String> {
        let Some(d) = &mut self.decomposition else { return Ok(None) };
        d.gather(&self.particles, &mut self.neighbours.scratch).map_err(|e| format!("gathering the particles: {e}"))
    }

    /// `op` of `value` over the ranks (the value itself when the simulation is not split).
    pub(super) fn reduced(&mut self, value: Real, op: Reduce) -> Real {
        match &mut self.decomposition {
            Some(d) => d.reduce(crate::real_to_f64(value), op) as Real,
            None => value,
        }
    }
}

/// The step's error for a particle that came damaged from another rank.
pub(super) fn damaged(rank: usize, step: u64, e: WireError) -> StepError {
    StepError::Decomposition { rank, step, reason: e.to_string() }
}
