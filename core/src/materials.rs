//! Materials resolved from a scene: the constants every behaviour reads.

use crate::behaviours::control_thuerey2006::ControlParams;
use crate::behaviours::surface_tension_becker2007::SurfaceTensionParams;
use crate::behaviours::viscosity_monaghan1992::ViscosityParams;
use crate::particles::Phase;
use crate::Real;

/// Tait exponent γ of Eq 3.6.
pub const TAIT_GAMMA: i32 = 7;

/// One material of a scene, with the parameters of the behaviours it uses.
#[derive(Clone, Debug)]
pub struct Material {
    pub name: String,
    pub phase: Phase,
    pub rest_density_kg_m3: Real,
    pub speed_of_sound_m_s: Real,
    /// Mass of one particle as sampled (kg): what an absorbed fluid particle
    /// grows back to; 0 until the scene sets it.
    pub particle_mass_kg: Real,
    /// Support radius h of a particle of that mass (m, Eq 3.19).
    pub smoothing_length_m: Real,
    /// Display colour (sRGB) before any wetness darkening.
    pub colour_rgb: [u8; 3],
    pub viscosity: Option<ViscosityParams>,
    pub surface_tension: Option<SurfaceTensionParams>,
    pub control: Option<ControlParams>,
    pub elastic: Option<crate::behaviours::elastic_becker2009::ElasticParams>,
    pub cloth: Option<crate::behaviours::cloth_lenaerts2009::ClothParams>,
    /// Thin boundary against fluid (Eq 4.11–4.14): always for cloth, optional for elastic shells.
    pub thin_boundary: Option<crate::behaviours::thin_boundary_lenaerts2009::ThinBoundaryParams>,
    /// Porous flow (ch. 6), for solid materials.
    pub porous: Option<crate::behaviours::porous_lenaerts2009::PorousParams>,
}

impl Material {
    /// B = ρ0 cs² / γ (Eq 3.7).
    pub fn tait_stiffness_pa(&self) -> Real {
        self.rest_density_kg_m3 * self.speed_of_sound_m_s.powi(2) / TAIT_GAMMA as Real
    }
}
