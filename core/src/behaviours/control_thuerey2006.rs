//! Control particles as a force (thesis 7.2.3 after Thürey et al. 2006,
//! "Detail-preserving fluid control"). A control particle c pulls fluid particle i
//! within its radius R toward itself and blends i's velocity toward its own:
//! a_i += Σ_c w_ic (s_c (x_c − x_i)/|x_c − x_i| + k_v (v_c − v_i)),
//! with w_ic = (1 − |x_ic|²/R²)³ (the Poly6 shape, 1 at the centre), s_c the
//! attraction (m/s²) and k_v the velocity rate (1/s). Control particles take up no
//! volume (no density, no pressure), as in Thürey et al. The velocity term is
//! explicit, so the time step keeps k_v Δt ≤ ½.

use super::{per_material, BuildContext, Method};
use crate::materials::Material;
use crate::neighbours::{GridSearch, NeighbourLists, NeighbourSearch, PointSet};
use crate::pipeline::{Behaviour, Stage, StepContext};
use crate::sources::weights::BehaviourWeights;
use crate::params::ranges::{NonNegative, Positive, Ranged};
use crate::{Real, Vec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Scene parameters (`[materials.NAME.control_thuerey2006]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, crate::params::live::Described)]
#[serde(deny_unknown_fields)]
pub struct ControlParams {
    /// Attraction toward a control particle at its centre (m/s²), ≥ 0. Default 20.
    #[serde(default = "default_strength")]
    pub strength_m_s2: Ranged<NonNegative>,
    /// Rate at which velocities are blended toward the control particle's (1/s), ≥ 0. Default 10.
    #[serde(default = "default_velocity_rate")]
    pub velocity_rate_1_s: Ranged<NonNegative>,
    /// Radius of influence (m), > 0. Default 0.1.
    #[serde(default = "default_radius")]
    pub radius_m: Ranged<Positive>,
}

fn default_strength() -> Ranged<NonNegative> {
    Ranged::new(20.0)
}
fn default_velocity_rate() -> Ranged<NonNegative> {
    Ranged::new(10.0)
}
fn default_radius() -> Ranged<Positive> {
    Ranged::new(0.1)
}

#[derive(Clone, Copy, Debug)]
struct Coefficients {
    strength: Real,
    velocity_rate: Real,
    radius: Real,
}

pub struct ControlThuerey2006 {
    table: Vec<Option<Coefficients>>,
    search: GridSearch,
    lists: NeighbourLists,
    radii: Vec<Real>,
}

impl ControlThuerey2006 {
    pub fn for_materials(materials: &[Material]) -> Option<Self> {
        per_material(materials, |_, p: &ControlParams| Coefficients {
            strength: p.strength_m_s2.get(),
            velocity_rate: p.velocity_rate_1_s.get(),
            radius: p.radius_m.get(),
        })
        .map(|table| Self {
            table,
            search: GridSearch::default(),
            lists: NeighbourLists::default(),
            radii: Vec::new(),
        })
    }

    fn largest_default_radius(&self) -> Real {
        self.table.iter().flatten().map(|c| c.radius).fold(0.0, Real::max)
    }
}

impl Method for ControlThuerey2006 {
    const NAME: &'static str = "control_thuerey2006";
    const SUMMARY: &'static str = "Control particles pull the fluid within their radius toward them and blend its velocity toward theirs (thesis 7.2.3, Thürey et al. 2006).";
    type Params = ControlParams;

    fn build(ctx: &mut BuildContext) -> Option<Box<dyn Behaviour>> {
        Self::for_materials(ctx.materials).map(|b| Box::new(b) as Box<dyn Behaviour>)
    }
}

impl Behaviour for ControlThuerey2006 {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    /// The coefficients are read again; the search buffers stay.
    fn update_parameters(&mut self, materials: &[Material]) {
        if let Some(fresh) = Self::for_materials(materials) {
            self.table = fresh.table;
        }
    }

    /// Pair forces from neighbours (or control points) onto the particle itself alone.
    fn decomposes(&self) -> bool {
        true
    }

    fn stages(&self) -> &'static [Stage] {
        &[Stage::PairForces]
    }

    fn run(&mut self, _stage: Stage, ctx: &mut StepContext) {
        let control = ctx.control;
        if control.is_empty() {
            return;
        }
        let default_radius = self.largest_default_radius();
        self.radii.clear();
        self.radii.extend(control.radius_m.iter().map(|r| r.unwrap_or(default_radius)));
        let p = &mut *ctx.particles;
        let targets = PointSet { x: &control.x, h: &self.radii };
        self.search.search(PointSet { x: &p.x, h: &p.h }, targets, false, 0.0, &mut self.lists);
        let (x, v, material) = (&p.x, &p.v, &p.material);
        let (table, lists, radii) = (&self.table, &self.lists, &self.radii);
        // The weight fades a particle's following in and out (thesis 7.2.3).
        let weights = p.optional.block::<BehaviourWeights>().and_then(|w| w.of(Self::NAME));
        p.a.par_iter_mut().enumerate().for_each(|(i, ai)| {
            let Some(ci) = table[material[i] as usize] else { return };
            let own_weight = weights.map_or(1.0, |w| w[i]);
            for &c in lists.of(i) {
                let c = c as usize;
                let radius = control.radius_m[c].unwrap_or(ci.radius).min(radii[c]);
                let d = control.x[c] - x[i];
                let r2 = d.norm_squared();
                if r2 >= radius * radius {
                    continue;
                }
                let q = 1.0 - r2 / (radius * radius);
                let w = q * q * q;
                let r = r2.sqrt();
                let strength = control.strength_m_s2[c].unwrap_or(ci.strength);
                let pull = if r > 1e-9 * radius { d * (strength / r) } else { Vec3::zeros() };
                *ai += (pull + (control.v[c] - v[i]) * ci.velocity_rate) * (w * own_weight * control.weight[c]);
            }
        });
    }

    fn max_dt_s(&self, ctx: &StepContext) -> Option<Real> {
        let rate = self.table.iter().flatten().map(|c| c.velocity_rate).fold(0.0, Real::max);
        (rate > 0.0 && !ctx.control.is_empty()).then(|| 0.5 / rate)
    }
}

#[cfg(test)]
mod tests {
    use crate::scene::Scene;
    use crate::Vec3;

    const SCENE: &str = r#"
name = "one"
[solver]
particle_spacing_m = 0.02
gravity_m_s2 = [0.0, 0.0, 0.0]
[materials.water]
kind = "fluid"
[materials.water.control_thuerey2006]
strength_m_s2 = 10.0
velocity_rate_1_s = 5.0
radius_m = 0.1
[[bodies]]
material = "water"
shape = { box = { min = [0.0, 0.0, 0.0], max = [0.02, 0.02, 0.02] } }
[[control_particles]]
keyframes = [{ time_s = 0.0, position = [0.06, 0.01, 0.01] }, { time_s = 10.0, position = [1.06, 0.01, 0.01] }]
"#;

    #[test]
    fn a_lone_particle_is_pulled_and_carried() {
        let mut sim = Scene::parse(SCENE, "one").unwrap().instantiate().unwrap();
        sim.step().unwrap();
        // 5 cm from the centre of a 10 cm control: w = (1 − 0.25)³; pull 10 m/s² · w toward +x,
        // plus 5/s · w · (0.1 m/s − 0).
        let w = 0.75f64.powi(3);
        let expected = w * (10.0 + 5.0 * 0.1);
        let a = sim.particles.a[0];
        assert!((a.x - expected).abs() < 1e-9 * expected.max(1.0) + 1e-6, "a = {a:?}, expected {expected}");
        assert!(a.y.abs() < 1e-9 && a.z.abs() < 1e-9);
        let _ = Vec3::zeros();
    }
}
