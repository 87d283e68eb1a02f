//! Per-step diagnostics and the non-finite guard.

use crate::pipeline::Stage;
use crate::Real;

/// What one step measured (DESIGN.md, "Diagnostics every step").
#[derive(Clone, Debug, Default)]
pub struct StepDiagnostics {
    pub step: u64,
    pub time_s: Real,
    pub dt_s: Real,
    pub particles: usize,
    /// Particle count per material, indexed like the scene's materials.
    pub particles_per_material: Vec<usize>,
    pub boundary_particles: usize,
    /// Free fluid mass (the mass of the fluid particles).
    pub fluid_mass_kg: Real,
    /// Fluid mass held in porous particles (ch. 6).
    pub absorbed_mass_kg: Real,
    pub kinetic_energy_j: Real,
    /// Gravitational potential energy −Σ m g·x (J).
    pub potential_energy_j: Real,
    /// Mean and largest compression max(0, ρ/ρ0 − 1) over fluid particles.
    pub mean_density_error: Real,
    pub max_density_error: Real,
    pub max_speed_m_s: Real,
    /// Wall time spent in each stage of this step (s), in [`Stage::ALL`] order.
    pub stage_seconds: [f64; Stage::COUNT],
    /// Whether this step rebuilt the neighbour lists.
    pub neighbours_rebuilt: bool,
    /// Candidate pairs in the neighbour lists.
    pub neighbour_pairs: usize,
    /// Particles the analytic colliders had to correct this step.
    pub collider_corrections: usize,
    /// Iterations and errors of an implicit pressure solver.
    pub solver: Option<SolverReport>,
}

impl StepDiagnostics {
    pub fn stage_time(&self, stage: Stage) -> f64 {
        self.stage_seconds[stage.index()]
    }
}

/// Why a step could not complete.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepError {
    #[error("non-finite {field} of particle id {id} after stage {stage} at step {step} (t = {time_s} s)")]
    NonFinite { field: &'static str, id: u32, stage: &'static str, step: u64, time_s: Real },
    #[error("time step collapsed to {dt_s:e} s at step {step} (t = {time_s} s); the simulation is unstable")]
    TimeStepCollapsed { dt_s: Real, step: u64, time_s: Real },
    #[error("rank {rank} received a damaged particle at step {step}: {reason}")]
    Decomposition { rank: usize, step: u64, reason: String },
}

/// Iterations and errors of an implicit solver's last step (diagnostics, `/soak/stats`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolverReport {
    /// The constant-density solve: errors are relative compressions.
    pub density: SolveReport,
    /// The divergence-free solve: errors are relative compression rates times Δt.
    pub divergence: SolveReport,
}

/// One implicit solve of a step, when it stopped.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolveReport {
    pub iterations: u32,
    /// Mean predicted compression left; the solve stops on it plus `over_pressure`.
    pub error: Real,
    /// Mean predicted expansion beyond the source where a pressure acts (over-pressure).
    pub over_pressure: Real,
    /// The largest per-particle residual: compression anywhere, expansion where a pressure acts.
    pub largest_residual: Real,
}
