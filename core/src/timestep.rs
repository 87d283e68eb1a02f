//! Adaptive time step, Eq 3.15 (Monaghan 1992):
//! Δt = λ · min(0.25 min_i √(h_i/|a_i|), 0.4 h/(c_s (1 + 0.6 α))),
//! with λ the scene's `cfl_factor` (1 reproduces the thesis). The thesis prints
//! the force term as h/|f|; the square root is Monaghan's, and the only form
//! with units of time. The acoustic term comes from the pressure solver.
//!
//! With particles of several sizes (thesis 3.4) a particle interacts over the
//! support max(h_i, h_j) of each pair (Eq 3.20 gathers and shoots over it), so
//! the step criteria take h_i* = min_j max(h_i, h_j), the smallest support of
//! its pairs: a small particle among full ones does not shorten every step,
//! two small ones side by side still do. With one size h_i* = h_i.

use crate::neighbours::PairLists;
use crate::particles::Particles;
use crate::Real;
use rayon::prelude::*;

/// What the time-step criteria read of the particles, gathered in one pass.
#[derive(Clone, Copy, Debug)]
pub struct FlowLimits {
    /// 0.25 min_i √(h_i/|a_i|) (∞ without accelerations).
    pub force_dt_s: Real,
    /// |g| (m/s²): the weight an implicit solver's pressure carries.
    pub gravity_m_s2: Real,
    pub min_h_m: Real,
    pub max_speed_m_s: Real,
    /// min_i h_i/|v_i| (∞ when nothing moves): the velocity CFL of implicit solvers.
    pub min_h_over_speed_s: Real,
}

impl FlowLimits {
    /// The limits of `particles` with this step's `pairs` under gravity `g`.
    pub fn of(particles: &Particles, pairs: &PairLists, g: crate::Vec3) -> Self {
        Self::of_owned(particles, pairs, g, None)
    }

    /// [`FlowLimits::of`] over the particles `owned` marks (all without it):
    /// a rank's own particles, not its ghosts, whose accelerations are partial.
    pub fn of_owned(particles: &Particles, pairs: &PairLists, g: crate::Vec3, owned: Option<&[bool]>) -> Self {
        let hs = &particles.h;
        // With one h everywhere every pair's is the particle's own: no pairs to walk.
        let uniform = hs.first().is_some_and(|&first| hs.par_iter().all(|&h| h == first));
        let (a2h, min_h, max_v2, max_v2_h2) = (0..particles.len())
            .into_par_iter()
            .filter(|&i| owned.is_none_or(|o| o[i]))
            .map(|i| {
                let h = if uniform {
                    hs[i]
                } else {
                    let (js, _) = pairs.of(i);
                    js.iter().map(|&j| hs[i].max(hs[j as usize])).fold(Real::INFINITY, Real::min)
                };
                let h = if h.is_finite() { h } else { hs[i] };
                let v2 = particles.v[i].norm_squared();
                // max |a|/h and |v|²/h², so that the square roots are taken once.
                (particles.a[i].norm() / h, h, v2, v2 / (h * h))
            })
            .reduce(
                || (0.0, Real::INFINITY, 0.0, 0.0),
                |p, q| (p.0.max(q.0), p.1.min(q.1), p.2.max(q.2), p.3.max(q.3)),
            );
        let force_dt_s = if a2h > 0.0 { 0.25 / a2h.sqrt() } else { Real::INFINITY };
        let min_h_over_speed_s = if max_v2_h2 > 0.0 { 1.0 / max_v2_h2.sqrt() } else { Real::INFINITY };
        Self { force_dt_s, gravity_m_s2: g.norm(), min_h_m: min_h, max_speed_m_s: max_v2.sqrt(), min_h_over_speed_s }
    }
}
