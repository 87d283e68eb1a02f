//! The free-surface height of a resting fluid, for checks that a column
//! stands (the validation cases and the solvers' own tests).

use super::Simulation;
use crate::particles::Phase;
use crate::{Real, Vec3};
use std::collections::BTreeMap;

impl Simulation {
    /// Free-surface height: the top fluid particle of each lattice column,
    /// averaged, plus half a spacing (the particle's own extent).
    pub fn surface_height(&self) -> Real {
        self.surface_height_where(|_| true)
    }

    /// [`Simulation::surface_height`] over the columns whose fluid particles pass `keep`.
    pub fn surface_height_where(&self, keep: impl Fn(&Vec3) -> bool) -> Real {
        let dx = self.settings.particle_spacing_m;
        let mut top: BTreeMap<(i64, i64), Real> = BTreeMap::new();
        for (x, phase) in self.particles.x.iter().zip(&self.particles.phase) {
            if *phase != Phase::Fluid || !keep(x) {
                continue;
            }
            let key = ((x.x / dx).floor() as i64, (x.z / dx).floor() as i64);
            let y = top.entry(key).or_insert(Real::MIN);
            *y = y.max(x.y);
        }
        top.values().sum::<Real>() / top.len().max(1) as Real + 0.5 * dx
    }
}
