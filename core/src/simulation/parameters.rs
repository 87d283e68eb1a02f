//! Parameters that can change while a simulation runs (the node's ROS 2
//! parameters, DESIGN.md "Parameters"): named `group.name` in SI units, each
//! with its allowed range. A refused value leaves the simulation as it was; an
//! accepted one takes effect at the next step.
//!
//! The solver's and the materials' parameters are derived from their Params
//! types ([`crate::params::live`]); only the two global settings are named here.

use crate::params::live::{ParameterError, ParameterSpec, ParameterValue};
use crate::params::ranges::ParameterBound;
use crate::simulation::Simulation;
use crate::Real;

const CFL_FACTOR: &str = "solver.cfl_factor";
const GRAVITY_Y: &str = "gravity.y_m_s2";

impl Simulation {
    /// Every parameter of this simulation with its current value.
    pub fn parameters(&self) -> Vec<ParameterSpec> {
        let mut out = vec![
            ParameterSpec::double(CFL_FACTOR, self.settings.cfl_factor, ParameterBound::UnitInterval),
            ParameterSpec::double(GRAVITY_Y, self.settings.gravity_m_s2.y, ParameterBound::AnyFinite),
        ];
        out.extend(self.solver_parameters());
        out.extend(self.materials.iter().flat_map(|m| m.parameters()));
        out
    }

    /// Sets one parameter, or explains why not (unknown name, wrong type, out of range).
    pub fn set_parameter(&mut self, name: &str, value: ParameterValue) -> Result<(), ParameterError> {
        let ParameterValue::Double(v) = value else { return Err(crate::params::live::wrong_type(name, value)) };
        let global =
            |bound: ParameterBound| crate::params::live::checked(&ParameterSpec::double(name, v, bound), v).map(|()| v);
        match name {
            CFL_FACTOR => self.settings.cfl_factor = global(ParameterBound::UnitInterval)?,
            GRAVITY_Y => self.settings.gravity_m_s2.y = global(ParameterBound::AnyFinite)?,
            _ if name.starts_with("solver.") => {
                self.set_solver_parameter(name, v).unwrap_or_else(|| Err(self.unknown(name)))?
            }
            _ => {
                let (material, parameter) = name
                    .strip_prefix("materials.")
                    .and_then(|rest| rest.split_once('.'))
                    .ok_or_else(|| self.unknown(name))?;
                let index = self.materials.iter().position(|m| m.name == material).ok_or_else(|| self.unknown(name))?;
                if !self.set_material_parameter(index, parameter, v)? {
                    return Err(self.unknown(name));
                }
                self.update_parameters();
            }
        }
        Ok(())
    }

    /// Sets a material's parameter (`Ok(false)`: it has none of that name); a
    /// fluid's new rest density scales its particles' masses with it, so the
    /// fluid gets heavier or lighter at the same volume. The behaviours take
    /// the change at [`Simulation::update_parameters`].
    pub(crate) fn set_material_parameter(
        &mut self,
        index: usize,
        parameter: &str,
        v: Real,
    ) -> Result<bool, ParameterError> {
        let before = self.materials[index].rest_density_kg_m3;
        if !self.materials[index].set_parameter(parameter, v)? {
            return Ok(false);
        }
        let ratio = self.materials[index].rest_density_kg_m3 / before;
        if ratio != 1.0 {
            let p = &mut self.particles;
            for i in (0..p.len()).filter(|&i| p.material[i] as usize == index) {
                p.mass[i] *= ratio;
            }
        }
        Ok(true)
    }

    fn unknown(&self, name: &str) -> ParameterError {
        crate::params::live::unknown(name, &self.parameters())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::check_parameter;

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
        let e = s.set_parameter("solver.cfl_factor", ParameterValue::Double(1.5)).unwrap_err().to_string();
        assert!(e.contains("(0, 1]"), "{e}");
        let e = s
            .set_parameter("materials.water.viscosity_monaghan1992.alpha", ParameterValue::Double(-1.0))
            .unwrap_err()
            .to_string();
        assert!(e.contains("[0, inf)"), "{e}");
        let e = s.set_parameter("gravity.y_m_s2", ParameterValue::Double(Real::NAN)).unwrap_err().to_string();
        assert!(e.contains("out of range"), "{e}");
        let e = s.set_parameter("solver.cfl", ParameterValue::Double(0.5)).unwrap_err().to_string();
        assert!(e.contains("unknown parameter") && e.contains("solver.cfl_factor"), "{e}");
        let e = s
            .set_parameter("materials.water.surface_tension_becker2007.kappa", ParameterValue::Double(1.0))
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown parameter"), "water has no surface tension in this scene: {e}");
        let e = s.set_parameter("solver.cfl_factor", ParameterValue::Bool(true)).unwrap_err().to_string();
        assert!(e.contains("double"), "{e}");
        assert_eq!(s.parameters(), before);
        // The check without a simulation agrees.
        assert!(check_parameter(&before, "solver.cfl_factor", ParameterValue::Double(0.5)).is_ok());
        assert!(check_parameter(&before, "solver.cfl_factor", ParameterValue::Double(2.0))
            .unwrap_err()
            .to_string()
            .contains("(0, 1]"));
        assert!(check_parameter(&before, "nope", ParameterValue::Double(2.0))
            .unwrap_err()
            .to_string()
            .contains("unknown"));
        // Each refusal says what kind it is.
        let kinds = [
            s.set_parameter("solver.cfl", ParameterValue::Double(0.5)),
            s.set_parameter("solver.cfl_factor", ParameterValue::Bool(true)),
            s.set_parameter("solver.cfl_factor", ParameterValue::Double(2.0)),
        ];
        assert!(
            matches!(
                kinds,
                [
                    Err(ParameterError::Unknown { .. }),
                    Err(ParameterError::WrongType { .. }),
                    Err(ParameterError::OutOfRange { value: 2.0, range: "(0, 1]", .. })
                ]
            ),
            "{kinds:?}"
        );
    }

    /// Elastic bodies take a live Young's modulus: their step bound follows
    /// it, and the behaviour (with its reference shapes) is the same object
    /// afterwards, not one rebuilt from the deformed state.
    #[test]
    fn body_models_take_live_changes_and_keep_their_state() {
        use crate::behaviours::elastic_becker2009::ElasticBecker2009;
        let scene = crate::scene::builtin("jelly_in_tank").unwrap().unwrap();
        let mut s = scene.instantiate().unwrap();
        s.step().unwrap();
        let name = "materials.jelly.elastic_becker2009.youngs_modulus_pa";
        let spec = s.parameters().into_iter().find(|p| p.name == name).expect("elastic parameters are live");
        let ParameterValue::Double(e) = spec.value else { panic!("{spec:?}") };
        let before: *const ElasticBecker2009 = s.behaviour::<ElasticBecker2009>().unwrap();
        let dt_before = s.diagnostics().dt_s;
        s.set_parameter(name, ParameterValue::Double(1e4 * e)).unwrap();
        let after: *const ElasticBecker2009 = s.behaviour::<ElasticBecker2009>().unwrap();
        assert!(std::ptr::eq(before, after), "the elastic model was rebuilt");
        s.step().unwrap();
        // c = sqrt((λ + 2µ)/ρ) grows 100× with 10⁴ E: the elastic bound takes over.
        let dt_after = s.diagnostics().dt_s;
        assert!(dt_after < 0.2 * dt_before, "dt {dt_before} → {dt_after}");
    }
}
