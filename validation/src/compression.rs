//! Compression checks the fluid cases carry: the largest density of a water
//! particle against its rest density, and the share of water particles
//! denser than 1.1 ρ0. An implicit solver that piles particles up (a
//! particle squeezed between others at several times ρ0, which the mean
//! compression hides) fails the share; WCSPH, whose pressure grows as
//! (ρ/ρ0)⁷, keeps it at 0.

use super::Check;
use soak_core::particles::Phase;
use soak_core::{Real, Simulation};

/// ρ/ρ0 above which a particle counts as piled up.
pub const PILED_DENSITY_RATIO: Real = 1.1;
/// Largest accepted share of piled-up water particles.
pub const MAX_PILED_SHARE: Real = 1e-3;

/// The largest ρ/ρ0 of the water and the share above [`PILED_DENSITY_RATIO`].
pub fn extremes(sim: &Simulation) -> (Real, Real) {
    let p = &sim.particles;
    let (mut largest, mut piled, mut count) = (0.0 as Real, 0usize, 0usize);
    for i in (0..p.len()).filter(|&i| p.phase[i] == Phase::Fluid) {
        let ratio = p.density[i] / sim.materials[p.material[i] as usize].rest_density_kg_m3;
        largest = largest.max(ratio);
        piled += (ratio > PILED_DENSITY_RATIO) as usize;
        count += 1;
    }
    (largest, piled as Real / count.max(1) as Real)
}

/// `max_density_ratio` (reported) and `piled_share` (bounded) of `sim` now.
pub fn checks(sim: &Simulation) -> Vec<Check> {
    let (largest, share) = extremes(sim);
    vec![Check::reported("max_density_ratio", largest), Check::bounded("piled_share", share, MAX_PILED_SHARE)]
}

/// The worst of [`extremes`] over a run, sampled by [`Worst::sample`].
#[derive(Clone, Copy, Debug, Default)]
pub struct Worst {
    pub largest: Real,
    pub share: Real,
}

impl Worst {
    pub fn sample(&mut self, sim: &Simulation) {
        let (largest, share) = extremes(sim);
        self.largest = self.largest.max(largest);
        self.share = self.share.max(share);
    }

    /// `max_density_ratio` (reported) and `piled_share` (bounded), the worst seen.
    pub fn checks(&self) -> Vec<Check> {
        vec![
            Check::reported("max_density_ratio", self.largest),
            Check::bounded("piled_share", self.share, MAX_PILED_SHARE),
        ]
    }
}
