//! The timeline stage's keyframes (thesis 7.2.1–7.2.2): each step, before any
//! force, the materials' keyframed properties take their values at the step's
//! time (through the live-parameter path, so a behaviour sees them as it sees
//! a change from outside), and every particle's behaviour weights are set from
//! its material's tracks: on the time line one value per material, on a
//! dimension (temperature) the track's value at the particle's own value of it,
//! read from the field a method publishes (`temperature`).

use super::Simulation;
use crate::sources::timeline::{Dimension, Track};
use crate::sources::weights::BehaviourWeights;
use crate::Real;
use rayon::prelude::*;

/// The published per-particle field a dimension is read from.
fn field_of(dimension: Dimension) -> Option<&'static str> {
    match dimension {
        Dimension::TimeS => None,
        Dimension::TemperatureK => Some("temperature"),
    }
}

impl Simulation {
    /// Gives the particles their weight columns if some material weights a method.
    pub(super) fn start_keyframes(&mut self) {
        self.applied_properties = self.materials.iter().map(|m| vec![Real::NAN; m.properties.len()]).collect();
        let mut methods: Vec<&'static str> = Vec::new();
        for m in &self.materials {
            for (method, _) in &m.weights {
                if !methods.contains(method) {
                    methods.push(method);
                }
            }
        }
        if !methods.is_empty() {
            let weights = BehaviourWeights::new(&methods, self.particles.len());
            *self.particles.block_or_insert::<BehaviourWeights>() = weights;
        }
    }

    pub(super) fn evaluate_keyframes(&mut self) {
        let t = self.time_s;
        for m in &mut self.materials {
            m.timeline_time_s = t;
        }
        self.apply_keyframed_properties(t);
        self.set_weights(t);
    }

    /// Applies each property's value at `t` when it differs from the last one applied.
    fn apply_keyframed_properties(&mut self, t: Real) {
        let mut changed = false;
        for k in 0..self.materials.len() {
            for p in 0..self.materials[k].properties.len() {
                let value = self.materials[k].properties[p].1.at(t);
                if value == self.applied_properties[k][p] {
                    continue;
                }
                let name = self.materials[k].properties[p].0.clone();
                // The scene reader checked every key against the parameter's range.
                if self.set_material_parameter(k, &name, value).is_ok() {
                    self.applied_properties[k][p] = value;
                    changed = true;
                }
            }
        }
        if changed {
            self.update_parameters();
        }
    }

    /// Every particle's weight of every weighted method at `t`.
    fn set_weights(&mut self, t: Real) {
        let Some(block) = self.particles.block::<BehaviourWeights>() else { return };
        let methods: Vec<&'static str> = block.methods().collect();
        for method in methods {
            let tracks: Vec<Option<&Track>> = self.materials.iter().map(|m| m.weight_track(method)).collect();
            let at_time: Vec<Real> = tracks.iter().map(|tr| tr.map_or(1.0, |tr| tr.at(t))).collect();
            let dimension_values = |d: Dimension| {
                let name = field_of(d)?;
                self.behaviours
                    .iter()
                    .flat_map(|b| b.published(&self.particles))
                    .find(|(n, _)| *n == name)
                    .map(|(_, v)| v)
            };
            let temperature = dimension_values(Dimension::TemperatureK);
            let material = &self.particles.material;
            let out = &mut self.weight_scratch;
            out.resize(material.len(), 1.0);
            out.par_iter_mut().enumerate().for_each(|(i, w)| {
                let m = material[i] as usize;
                *w = match tracks[m] {
                    Some(track) if track.on == Dimension::TemperatureK => {
                        track.at(temperature.map_or(Real::NAN, |v| v[i]))
                    }
                    _ => at_time[m],
                };
            });
            let scratch = std::mem::take(&mut self.weight_scratch);
            if let Some(block) = self.particles.block_mut::<BehaviourWeights>() {
                if let Some((_, column)) = block.columns_mut().find(|(m, _)| *m == method) {
                    column.copy_from_slice(&scratch);
                }
            }
            self.weight_scratch = scratch;
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::scene::Scene;

    /// A splashing box with viscosity, its weight held by a keyframe track at `weight`
    /// (`None`: no track), after 20 steps: the velocities.
    fn velocities(weight: Option<f64>, viscosity: bool) -> Vec<crate::Vec3> {
        let mut overrides = vec!["solver.particle_spacing_m=0.05".to_string()];
        if !viscosity {
            overrides.push("materials.water.viscosity_monaghan1992.alpha=0.0".into());
        }
        if let Some(w) = weight {
            overrides.push(format!("materials.water.weights.viscosity_monaghan1992={{ keys = [[0.0, {w}]] }}"));
        }
        let text = crate::scene::builtin_text("dam_break").unwrap();
        let mut sim = Scene::parse_with_overrides(text, "t", &overrides).unwrap().instantiate().unwrap();
        for _ in 0..20 {
            sim.step().unwrap();
        }
        let mut by_id: Vec<(u32, crate::Vec3)> =
            sim.particles.id.iter().copied().zip(sim.particles.v.iter().copied()).collect();
        by_id.sort_by_key(|(id, _)| *id);
        by_id.into_iter().map(|(_, v)| v).collect()
    }

    #[test]
    fn a_weight_of_one_changes_nothing_and_zero_turns_the_method_off() {
        let plain = velocities(None, true);
        assert_eq!(velocities(Some(1.0), true), plain, "weight 1 must be bitwise the scene without keyframes");
        assert_eq!(
            velocities(Some(0.0), true),
            velocities(None, false),
            "weight 0 must be the scene without viscosity"
        );
        assert_ne!(velocities(Some(0.5), true), plain);
    }
}
