//! Materials resolved from a scene: the constants every behaviour reads, and
//! the parameter tables of the methods the material uses (by method name, each
//! typed by its method's Params; see [`crate::registry`]).

use crate::live::{LiveParams, ParameterSpec};
use crate::particles::Phase;
use crate::Real;
use serde::{Deserialize, Serialize};

/// Tait exponent γ of Eq 3.6.
pub const TAIT_GAMMA: i32 = 7;

/// `kind` of a scene material.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MaterialKind {
    Fluid,
    /// Rigid bodies (thesis 4.3); ρ0 is the body's density.
    Rigid,
    /// Elastic bodies (thesis 4.2) with `[materials.NAME.elastic_becker2009]`.
    Elastic,
    /// Cloth (thesis 4.4.2), sampled as one layer (`sheet` shapes).
    Cloth,
}

impl MaterialKind {
    pub const ALL: &'static [MaterialKind] =
        &[MaterialKind::Fluid, MaterialKind::Rigid, MaterialKind::Elastic, MaterialKind::Cloth];

    pub fn phase(self) -> Phase {
        match self {
            MaterialKind::Fluid => Phase::Fluid,
            MaterialKind::Rigid => Phase::Rigid,
            MaterialKind::Elastic => Phase::Elastic,
            MaterialKind::Cloth => Phase::Shell,
        }
    }

    /// Display colour when the scene gives none.
    pub fn default_colour(self) -> [u8; 3] {
        match self {
            MaterialKind::Fluid => [40, 110, 230],
            MaterialKind::Rigid => [190, 130, 60],
            MaterialKind::Elastic => [220, 80, 140],
            MaterialKind::Cloth => [240, 240, 230],
        }
    }

    /// The name scene files use.
    pub fn name(self) -> &'static str {
        match self {
            MaterialKind::Fluid => "fluid",
            MaterialKind::Rigid => "rigid",
            MaterialKind::Elastic => "elastic",
            MaterialKind::Cloth => "cloth",
        }
    }
}

/// One method's table on a material: `[materials.NAME.<method>]`.
#[derive(Clone, Debug)]
pub struct MethodTable {
    pub method: &'static str,
    pub params: Box<dyn LiveParams>,
}

impl MethodTable {
    pub fn new<P: LiveParams>(method: &'static str, params: P) -> Self {
        Self { method, params: Box::new(params) }
    }
}

/// One material of a scene, with the parameters of the methods it uses.
#[derive(Clone, Debug)]
pub struct Material {
    pub name: String,
    pub kind: MaterialKind,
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
    /// The tables of the methods this material uses, in registry order.
    pub methods: Vec<MethodTable>,
}

impl Material {
    /// B = ρ0 cs² / γ (Eq 3.7).
    pub fn tait_stiffness_pa(&self) -> Real {
        self.rest_density_kg_m3 * self.speed_of_sound_m_s.powi(2) / TAIT_GAMMA as Real
    }

    /// The table of the method whose Params are `P`, if the material uses it.
    pub fn params<P: 'static>(&self) -> Option<&P> {
        self.methods.iter().find_map(|t| (*t.params).as_any().downcast_ref::<P>())
    }

    /// Whether the material uses the method named `method`.
    pub fn uses(&self, method: &str) -> bool {
        self.methods.iter().any(|t| t.method == method)
    }

    /// The material's live parameters: `materials.NAME.speed_of_sound_m_s` and
    /// `materials.NAME.<method>.<field>` for every ranged field of its tables.
    pub fn parameters(&self) -> Vec<ParameterSpec> {
        let mut out = vec![ParameterSpec::double(
            format!("materials.{}.speed_of_sound_m_s", self.name),
            self.speed_of_sound_m_s,
            crate::ranges::ParameterBound::Positive,
        )];
        for t in &self.methods {
            out.extend(t.params.specs(&format!("materials.{}.{}.", self.name, t.method)));
        }
        out
    }

    /// Sets `parameter` (the name below `materials.NAME.`); `Ok(false)`: no such parameter.
    pub fn set_parameter(&mut self, parameter: &str, v: Real) -> Result<bool, String> {
        let full = format!("materials.{}.{parameter}", self.name);
        if parameter == "speed_of_sound_m_s" {
            let spec = ParameterSpec::double(full, v, crate::ranges::ParameterBound::Positive);
            crate::live::checked(&spec, v)?;
            self.speed_of_sound_m_s = v;
            return Ok(true);
        }
        let Some((method, field)) = parameter.split_once('.') else { return Ok(false) };
        let Some(table) = self.methods.iter_mut().find(|t| t.method == method) else { return Ok(false) };
        match table.params.with_value(field, v).map_err(|e| format!("materials.{}.{method}.{e}", self.name))? {
            Some(changed) => {
                table.params = changed;
                Ok(true)
            }
            None => Ok(false),
        }
    }
}
