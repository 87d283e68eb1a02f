//! What porous particles carry (thesis 6.3), a method block of the particles
//! ([`crate::particles::Particles::block`]): present once a scene has a porous
//! material, absent otherwise.

use crate::particles::{columns, Particles};
use crate::Real;

columns! {
    /// The porous fields. Particles of non-porous materials have zero porosity
    /// and hold nothing.
    pub struct PorousFields for (id, new) {
        /// Porosity φ (void volume fraction), in [0, 1).
        pub porosity: Vec<Real> = 0.0,
        /// Permeability K (m²), isotropic.
        pub permeability_m2: Vec<Real> = 0.0,
        /// Absorbed fluid mass m_p (kg), in [0, ρ_fluid φ V].
        pub absorbed_mass_kg: Vec<Real> = 0.0,
        /// Volume V the particle stands for (m³): its solid mass over its material's rest density.
        pub volume_m3: Vec<Real> = 0.0,
        /// The particle's own (dry) mass; `Particles::mass` is the bulk mass, this
        /// plus the absorbed mass (thesis 6.6: "the solid mass and absorbed fluid
        /// mass should be used in all computations").
        pub solid_mass_kg: Vec<Real> = new.mass,
        /// SPH density of the solid matrix at rest ρ^s_0 (Eq 6.4), of deformable
        /// porous particles; 0 until the porous model has measured it.
        pub rest_solid_density: Vec<Real> = 0.0,
        /// Water owed to empty space by emission, not yet made into a particle (kg;
        /// a count, the water is still in `absorbed_mass_kg`).
        pub emission_due_kg: Vec<Real> = 0.0,
    }
}

impl PorousFields {
    /// Pore volume φ V (m³) of particle `i`.
    pub fn pore_volume_m3(&self, i: usize) -> Real {
        self.porosity[i] * self.volume_m3[i]
    }
}

/// Every particle's own mass: a porous particle's dry (solid) mass, the mass otherwise (kg).
pub fn own_masses(p: &Particles) -> &[Real] {
    p.block::<PorousFields>().map_or(&p.mass, |q| &q.solid_mass_kg)
}

/// Fluid mass held in porous particles (kg).
pub fn absorbed_mass_kg(p: &Particles) -> Real {
    p.block::<PorousFields>().map_or(0.0, |q| q.absorbed_mass_kg.iter().sum())
}
