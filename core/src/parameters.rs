//! Parameters that can change while a simulation runs (the node's ROS 2
//! parameters, DESIGN.md "Parameters"): named `group.name` in SI units, each
//! with its allowed range. A refused value leaves the simulation as it was; an
//! accepted one takes effect at the next step.

use crate::behaviours;
use crate::materials::Material;
use crate::scene::ranges::{
    AnyFinite, Bound, Fraction, IterationCount, NonNegative, Percent, Positive, Ranged, UnitInterval,
};
use crate::simulation::Simulation;
use crate::Real;

/// A parameter's value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParameterValue {
    Double(Real),
    Bool(bool),
}

/// The allowed range of a parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParameterBound {
    UnitInterval,
    AnyFinite,
    Positive,
    NonNegative,
    Fraction,
    Percent,
    IterationCount,
}

impl ParameterBound {
    /// The range as people write it, e.g. "(0, 1]".
    pub fn text(self) -> &'static str {
        match self {
            ParameterBound::UnitInterval => UnitInterval::TEXT,
            ParameterBound::AnyFinite => AnyFinite::TEXT,
            ParameterBound::Positive => Positive::TEXT,
            ParameterBound::NonNegative => NonNegative::TEXT,
            ParameterBound::Fraction => Fraction::TEXT,
            ParameterBound::Percent => Percent::TEXT,
            ParameterBound::IterationCount => IterationCount::TEXT,
        }
    }

    pub fn contains(self, v: Real) -> bool {
        match self {
            ParameterBound::UnitInterval => UnitInterval::contains(v),
            ParameterBound::AnyFinite => AnyFinite::contains(v),
            ParameterBound::Positive => Positive::contains(v),
            ParameterBound::NonNegative => NonNegative::contains(v),
            ParameterBound::Fraction => Fraction::contains(v),
            ParameterBound::Percent => Percent::contains(v),
            ParameterBound::IterationCount => IterationCount::contains(v),
        }
    }
}

/// A parameter, its current value and its allowed range.
#[derive(Clone, Debug, PartialEq)]
pub struct ParameterSpec {
    pub name: String,
    pub value: ParameterValue,
    pub bound: ParameterBound,
}

/// Checks `value` for the parameter `name` of `specs` without touching a
/// simulation (what the node answers a SetParameters request with).
pub fn check_parameter(specs: &[ParameterSpec], name: &str, value: ParameterValue) -> Result<(), String> {
    let spec = specs.iter().find(|s| s.name == name).ok_or_else(|| {
        let known: Vec<&str> = specs.iter().map(|s| s.name.as_str()).collect();
        format!("unknown parameter {name}; this simulation has: {}", known.join(", "))
    })?;
    let ParameterValue::Double(v) = value else { return Err(format!("{name} takes a double, got {value:?}")) };
    if spec.bound.contains(v) {
        Ok(())
    } else {
        Err(format!("{name}: {v} is out of range, allowed {}", spec.bound.text()))
    }
}

impl Simulation {
    /// Every parameter of this simulation with its current value.
    pub fn parameters(&self) -> Vec<ParameterSpec> {
        let mut out = vec![
            spec("solver.cfl_factor", self.settings.cfl_factor, ParameterBound::UnitInterval),
            spec("gravity.y_m_s2", self.settings.gravity_m_s2.y, ParameterBound::AnyFinite),
        ];
        out.extend(self.solver_parameters());
        for m in &self.materials {
            let name = |p: &str| format!("materials.{}.{p}", m.name);
            out.push(spec(&name("speed_of_sound_m_s"), m.speed_of_sound_m_s, ParameterBound::Positive));
            if let Some(v) = &m.viscosity {
                out.push(spec(&name("viscosity_monaghan1992.alpha"), v.alpha.get(), ParameterBound::NonNegative));
                out.push(spec(
                    &name("viscosity_monaghan1992.wall_alpha"),
                    v.wall_alpha.get(),
                    ParameterBound::NonNegative,
                ));
            }
            if let Some(s) = &m.surface_tension {
                out.push(spec(&name("surface_tension_becker2007.kappa"), s.kappa.get(), ParameterBound::NonNegative));
            }
            if let Some(c) = &m.control {
                out.push(spec(
                    &name("control_thuerey2006.strength_m_s2"),
                    c.strength_m_s2.get(),
                    ParameterBound::NonNegative,
                ));
                out.push(spec(
                    &name("control_thuerey2006.velocity_rate_1_s"),
                    c.velocity_rate_1_s.get(),
                    ParameterBound::NonNegative,
                ));
                out.push(spec(&name("control_thuerey2006.radius_m"), c.radius_m.get(), ParameterBound::Positive));
            }
            if let Some(q) = &m.porous {
                let porous = |p: &str| name(&format!("porous_lenaerts2009.{p}"));
                out.push(spec(
                    &porous("capillary_pressure_pa"),
                    q.capillary_pressure_pa.get(),
                    ParameterBound::NonNegative,
                ));
                out.push(spec(&porous("capillary_exponent"), q.capillary_exponent.get(), ParameterBound::UnitInterval));
                out.push(spec(&porous("saturation_exponent"), q.saturation_exponent.get(), ParameterBound::Positive));
                out.push(spec(&porous("fluid_viscosity_pa_s"), q.fluid_viscosity_pa_s.get(), ParameterBound::Positive));
                out.push(spec(&porous("wet_darkening"), q.wet_darkening.get(), ParameterBound::UnitInterval));
            }
            if let Some(t) = &m.thin_boundary {
                out.push(spec(
                    &name("thin_boundary_lenaerts2009.boundary_stiffness_n_m"),
                    t.boundary_stiffness_n_m.get(),
                    ParameterBound::NonNegative,
                ));
                out.push(spec(
                    &name("thin_boundary_lenaerts2009.friction"),
                    t.friction.get(),
                    ParameterBound::Fraction,
                ));
            }
        }
        out
    }

    /// Sets one parameter, or explains why not (unknown name, wrong type, out of range).
    pub fn set_parameter(&mut self, name: &str, value: ParameterValue) -> Result<(), String> {
        let ParameterValue::Double(v) = value else {
            return Err(format!("{name} takes a double, got {value:?}"));
        };
        match name {
            "solver.cfl_factor" => self.settings.cfl_factor = checked::<UnitInterval>(name, v)?,
            "gravity.y_m_s2" => self.settings.gravity_m_s2.y = checked::<AnyFinite>(name, v)?,
            _ if name.starts_with("solver.") => {
                self.set_solver_parameter(name, v).unwrap_or_else(|| Err(unknown(name, self)))?
            }
            _ => {
                let (material, parameter) = name
                    .strip_prefix("materials.")
                    .and_then(|rest| rest.split_once('.'))
                    .ok_or_else(|| unknown(name, self))?;
                let index =
                    self.materials.iter().position(|m| m.name == material).ok_or_else(|| unknown(name, self))?;
                let mut changed = self.materials[index].clone();
                set_material_parameter(&mut changed, parameter, v)
                    .map_err(|e| e.unwrap_or_else(|| unknown(name, self)))?;
                self.materials[index] = changed;
                // Behaviours copy their coefficients: rebuild them from the new materials.
                self.replace_behaviours(behaviours::build(&self.materials, self.settings.particle_spacing_m));
            }
        }
        Ok(())
    }
}

/// `Err(None)`: no such parameter; `Err(Some(reason))`: refused.
fn set_material_parameter(m: &mut Material, parameter: &str, v: Real) -> Result<(), Option<String>> {
    let full = |p: &str| format!("materials.{}.{p}", m.name);
    match parameter {
        "speed_of_sound_m_s" => m.speed_of_sound_m_s = checked::<Positive>(&full(parameter), v).map_err(Some)?,
        "viscosity_monaghan1992.alpha" | "viscosity_monaghan1992.wall_alpha" => {
            let value = ranged::<NonNegative>(&full(parameter), v)?;
            let params = m.viscosity.as_mut().ok_or(None)?;
            if parameter.ends_with("wall_alpha") {
                params.wall_alpha = value;
            } else {
                params.alpha = value;
            }
        }
        "surface_tension_becker2007.kappa" => {
            let value = ranged::<NonNegative>(&full(parameter), v)?;
            m.surface_tension.as_mut().ok_or(None)?.kappa = value;
        }
        "control_thuerey2006.strength_m_s2" => {
            let value = ranged::<NonNegative>(&full(parameter), v)?;
            m.control.as_mut().ok_or(None)?.strength_m_s2 = value;
        }
        "control_thuerey2006.velocity_rate_1_s" => {
            let value = ranged::<NonNegative>(&full(parameter), v)?;
            m.control.as_mut().ok_or(None)?.velocity_rate_1_s = value;
        }
        "control_thuerey2006.radius_m" => {
            let value = ranged::<Positive>(&full(parameter), v)?;
            m.control.as_mut().ok_or(None)?.radius_m = value;
        }
        "porous_lenaerts2009.capillary_pressure_pa" => {
            let value = ranged::<NonNegative>(&full(parameter), v)?;
            m.porous.as_mut().ok_or(None)?.capillary_pressure_pa = value;
        }
        "porous_lenaerts2009.capillary_exponent" => {
            let value = ranged::<UnitInterval>(&full(parameter), v)?;
            m.porous.as_mut().ok_or(None)?.capillary_exponent = value;
        }
        "porous_lenaerts2009.saturation_exponent" => {
            let value = ranged::<Positive>(&full(parameter), v)?;
            m.porous.as_mut().ok_or(None)?.saturation_exponent = value;
        }
        "porous_lenaerts2009.fluid_viscosity_pa_s" => {
            let value = ranged::<Positive>(&full(parameter), v)?;
            m.porous.as_mut().ok_or(None)?.fluid_viscosity_pa_s = value;
        }
        "porous_lenaerts2009.wet_darkening" => {
            let value = ranged::<UnitInterval>(&full(parameter), v)?;
            m.porous.as_mut().ok_or(None)?.wet_darkening = value;
        }
        "thin_boundary_lenaerts2009.boundary_stiffness_n_m" => {
            let value = ranged::<NonNegative>(&full(parameter), v)?;
            m.thin_boundary.as_mut().ok_or(None)?.boundary_stiffness_n_m = value;
        }
        "thin_boundary_lenaerts2009.friction" => {
            let value = ranged::<Fraction>(&full(parameter), v)?;
            m.thin_boundary.as_mut().ok_or(None)?.friction = value;
        }
        _ => return Err(None),
    }
    Ok(())
}

fn spec(name: &str, v: Real, bound: ParameterBound) -> ParameterSpec {
    ParameterSpec { name: name.to_string(), value: ParameterValue::Double(v), bound }
}

fn checked<B: Bound>(name: &str, v: Real) -> Result<Real, String> {
    Ranged::<B>::checked(v).map(Ranged::get).map_err(|e| format!("{name}: {e}"))
}

fn ranged<B: Bound>(name: &str, v: Real) -> Result<Ranged<B>, Option<String>> {
    Ranged::<B>::checked(v).map_err(|e| Some(format!("{name}: {e}")))
}

fn unknown(name: &str, sim: &Simulation) -> String {
    let known: Vec<String> = sim.parameters().into_iter().map(|p| p.name).collect();
    format!("unknown parameter {name}; this simulation has: {}", known.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sim() -> Simulation {
        let scene = crate::Scene::parse_with_overrides(
            crate::scene::BUILTIN_SCENES[0].1,
            "t",
            // WCSPH: its acoustic step scales with the CFL factor at rest too.
            &["solver.particle_spacing_m=0.1".into(), "solver.pressure=\"wcsph_becker2007\"".into()],
        )
        .unwrap();
        scene.instantiate().unwrap()
    }

    #[test]
    fn accepted_values_take_effect() {
        let mut s = sim();
        s.step().unwrap();
        let dt = s.diagnostics().dt_s;
        s.set_parameter("solver.cfl_factor", ParameterValue::Double(0.5)).unwrap();
        s.step().unwrap();
        assert!((s.diagnostics().dt_s / dt - 0.5).abs() < 0.05, "dt {dt} → {}", s.diagnostics().dt_s);
        s.set_parameter("gravity.y_m_s2", ParameterValue::Double(-3.0)).unwrap();
        assert_eq!(s.settings.gravity_m_s2.y, -3.0);
        s.set_parameter("materials.water.viscosity_monaghan1992.alpha", ParameterValue::Double(0.3)).unwrap();
        let alpha = s.parameters().into_iter().find(|p| p.name.ends_with("viscosity_monaghan1992.alpha")).unwrap();
        assert_eq!(alpha.value, ParameterValue::Double(0.3));
    }

    #[test]
    fn refused_values_leave_the_simulation_as_it_was() {
        let mut s = sim();
        let before = s.parameters();
        let e = s.set_parameter("solver.cfl_factor", ParameterValue::Double(1.5)).unwrap_err();
        assert!(e.contains("(0, 1]"), "{e}");
        let e =
            s.set_parameter("materials.water.viscosity_monaghan1992.alpha", ParameterValue::Double(-1.0)).unwrap_err();
        assert!(e.contains("[0, inf)"), "{e}");
        let e = s.set_parameter("gravity.y_m_s2", ParameterValue::Double(Real::NAN)).unwrap_err();
        assert!(e.contains("out of range"), "{e}");
        let e = s.set_parameter("solver.cfl", ParameterValue::Double(0.5)).unwrap_err();
        assert!(e.contains("unknown parameter") && e.contains("solver.cfl_factor"), "{e}");
        let e = s
            .set_parameter("materials.water.surface_tension_becker2007.kappa", ParameterValue::Double(1.0))
            .unwrap_err();
        assert!(e.contains("unknown parameter"), "water has no surface tension in this scene: {e}");
        let e = s.set_parameter("solver.cfl_factor", ParameterValue::Bool(true)).unwrap_err();
        assert!(e.contains("double"), "{e}");
        assert_eq!(s.parameters(), before);
        // The check without a simulation agrees.
        assert!(check_parameter(&before, "solver.cfl_factor", ParameterValue::Double(0.5)).is_ok());
        assert!(check_parameter(&before, "solver.cfl_factor", ParameterValue::Double(2.0))
            .unwrap_err()
            .contains("(0, 1]"));
        assert!(check_parameter(&before, "nope", ParameterValue::Double(2.0)).unwrap_err().contains("unknown"));
    }
}
