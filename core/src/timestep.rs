//! Adaptive time step, Eq 3.15 (Monaghan 1992):
//! Δt = λ · min(0.25 min_i √(h_i/|a_i|), 0.4 h/(c_s (1 + 0.6 α))),
//! with λ the scene's `cfl_factor` (1 reproduces the thesis). The thesis prints
//! the force term as h/|f|; the square root is Monaghan's, and the only form
//! with units of time. The acoustic term comes from the pressure solver.

use crate::particles::Particles;
use crate::Real;
use rayon::prelude::*;

/// The force criterion 0.25 min_i √(h_i/|a_i|) (∞ without accelerations).
pub fn force_limited_dt_s(particles: &Particles) -> Real {
    particles
        .a
        .par_iter()
        .zip(particles.h.par_iter())
        .map(|(a, &h)| {
            let a = a.norm();
            if a > 0.0 {
                0.25 * (h / a).sqrt()
            } else {
                Real::INFINITY
            }
        })
        .reduce(|| Real::INFINITY, Real::min)
}
