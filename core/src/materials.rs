//! Materials resolved from a scene: the constants every behaviour reads, and
//! the parameter tables of the methods the material uses (by method name, each
//! typed by its method's Params; see [`crate::registry`]).

use crate::params::live::{LiveParams, ParameterError, ParameterSpec};
use crate::params::ranges::ParameterBound;
use crate::particles::Phase;
use crate::sources::timeline::Track;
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
    /// Granular matter (thesis ch. 5) with `[materials.NAME.sand_zhu2005]`:
    /// pressure from the scene's solver, Mohr–Coulomb friction and rigid clusters.
    Granular,
}

impl MaterialKind {
    pub const ALL: &'static [MaterialKind] =
        &[MaterialKind::Fluid, MaterialKind::Rigid, MaterialKind::Elastic, MaterialKind::Cloth, MaterialKind::Granular];

    pub fn phase(self) -> Phase {
        match self {
            MaterialKind::Fluid => Phase::Fluid,
            MaterialKind::Rigid => Phase::Rigid,
            MaterialKind::Elastic => Phase::Elastic,
            MaterialKind::Cloth => Phase::Cloth,
            MaterialKind::Granular => Phase::Granular,
        }
    }

    /// Display colour when the scene gives none.
    pub fn default_colour(self) -> [u8; 3] {
        match self {
            MaterialKind::Fluid => [40, 110, 230],
            MaterialKind::Rigid => [190, 130, 60],
            MaterialKind::Elastic => [220, 80, 140],
            MaterialKind::Cloth => [240, 240, 230],
            MaterialKind::Granular => [200, 170, 115],
        }
    }

    /// The name scene files use.
    pub fn name(self) -> &'static str {
        match self {
            MaterialKind::Fluid => "fluid",
            MaterialKind::Rigid => "rigid",
            MaterialKind::Elastic => "elastic",
            MaterialKind::Cloth => "cloth",
            MaterialKind::Granular => "granular",
        }
    }
}

const SPEED_OF_SOUND: &str = "speed_of_sound_m_s";
const REST_DENSITY: &str = "rest_density_kg_m3";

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
    /// Keyframed behaviour weights, by method (thesis 7.2.1); a method without one weighs 1.
    pub weights: Vec<(&'static str, Track)>,
    /// Keyframed properties on the time line, by live parameter name (below `materials.NAME.`).
    pub properties: Vec<(String, Track)>,
    /// The time the timeline was last evaluated at (s).
    pub timeline_time_s: Real,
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

    /// The weight track of `method`, if the material's timeline has one.
    pub fn weight_track(&self, method: &str) -> Option<&Track> {
        self.weights.iter().find(|(m, _)| *m == method).map(|(_, t)| t)
    }

    /// The material's live parameters: `materials.NAME.speed_of_sound_m_s`,
    /// `rest_density_kg_m3` of a fluid (its particles' masses follow),
    /// `materials.NAME.<method>.<field>` for every ranged field of its tables,
    /// and `materials.NAME.weights.<method>` for every weight on the time line
    /// (setting one holds it at that value from then on).
    pub fn parameters(&self) -> Vec<ParameterSpec> {
        let name = |p: &str| format!("materials.{}.{p}", self.name);
        let mut out =
            vec![ParameterSpec::double(name(SPEED_OF_SOUND), self.speed_of_sound_m_s, ParameterBound::Positive)];
        if self.kind == MaterialKind::Fluid {
            out.push(ParameterSpec::double(name(REST_DENSITY), self.rest_density_kg_m3, ParameterBound::Positive));
        }
        for t in &self.methods {
            out.extend(t.params.specs(&format!("materials.{}.{}.", self.name, t.method)));
        }
        for (method, track) in self.weights.iter().filter(|(_, t)| t.on == crate::sources::timeline::Dimension::TimeS) {
            out.push(ParameterSpec::double(
                name(&format!("weights.{method}")),
                track.at(self.timeline_time_s),
                ParameterBound::Fraction,
            ));
        }
        out
    }

    /// Sets `parameter` (the name below `materials.NAME.`); `Ok(false)`: no such parameter.
    /// A fluid's rest density changes its sampled particle mass with it; the
    /// caller scales the particles' masses by [`Material::rest_density_kg_m3`]'s ratio.
    pub fn set_parameter(&mut self, parameter: &str, v: Real) -> Result<bool, ParameterError> {
        let full = format!("materials.{}.{parameter}", self.name);
        let positive =
            |v: Real| crate::params::live::checked(&ParameterSpec::double(&full, v, ParameterBound::Positive), v);
        if parameter == SPEED_OF_SOUND {
            positive(v)?;
            self.speed_of_sound_m_s = v;
            return Ok(true);
        }
        if parameter == REST_DENSITY && self.kind == MaterialKind::Fluid {
            positive(v)?;
            self.particle_mass_kg *= v / self.rest_density_kg_m3;
            self.rest_density_kg_m3 = v;
            return Ok(true);
        }
        if let Some(method) = parameter.strip_prefix("weights.") {
            let Some(slot) = self
                .weights
                .iter_mut()
                .find(|(m, t)| *m == method && t.on == crate::sources::timeline::Dimension::TimeS)
            else {
                return Ok(false);
            };
            crate::params::live::checked(&ParameterSpec::double(&full, v, ParameterBound::Fraction), v)?;
            slot.1 = Track::constant(v);
            return Ok(true);
        }
        let Some((method, field)) = parameter.split_once('.') else { return Ok(false) };
        let Some(table) = self.methods.iter_mut().find(|t| t.method == method) else { return Ok(false) };
        match table.params.with_value(field, v).map_err(|e| e.renamed(full))? {
            Some(changed) => {
                table.params = changed;
                Ok(true)
            }
            None => Ok(false),
        }
    }
}
