//! Cloth (thesis 4.4.2): the elastic model's reference neighbourhood with the
//! orientations discarded — each particle keeps only the rest *distances* to
//! its neighbours within h — so the sheet resists stretching but bends and
//! folds freely.
//!
//! Per bond (i, j) with rest length r⁰: a spring along the bond,
//! f = k (|x_ij| − r⁰)/r⁰ · x̂_ij, with k = S·dx the sheet's stretch stiffness
//! S (N/m) over a particle's width, and the artificial-viscosity damping the
//! thesis uses to stabilise cloth (Eq 3.11's idea, here along the bond:
//! −c (v_ij·x̂) x̂ with c = 2 ζ √(k m/2), ζ = `damping_ratio`). Both are
//! antisymmetric, so momentum is conserved.
//!
//! Self-collision: particles of the sheet that are not bonded and come closer
//! than dx push apart with a penalty proportional to the overlap (the thesis'
//! "simple penalty force"), with the bond stiffness; the same penalty keeps
//! the cloth off the particles of other solids (rigid and elastic bodies, which
//! feel the cloth through their own contact models).
//!
//! Fluid and cloth (thesis 4.4.1): the cloth is a boundary to the fluid in the
//! pressure solver (one layer, with the walls' planar volume calibration), and
//! the thin boundary of [`super::thin_boundary_lenaerts2009`] (Eq 4.11–4.14),
//! which every cloth material has, keeps fluid from slipping through it.
//!
//! Wet cloth (thesis 6.8, Fig 6.8): a porous cloth (with a
//! `porous_lenaerts2009` table) sticks to colliders in proportion to its
//! saturation S: on contact it loses `wet_friction` × S of its tangential
//! velocity and is pulled on by `wet_adhesion_m_s2` × S.
//!
//! Held particles (scene `pinned` and `grips`, [`super::holds`]) feel no force
//! and go where their pin or grip has them. The time step is
//! bounded by 0.4 / ω, ω = √(Σ k / m) over a particle's bonds.

use super::body_keys::BodyKeys;
use super::holds::{HoldKeys, Holds};
use super::porous_lenaerts2009::{own_masses, PorousParams};
use super::{rest_neighbourhoods, BuildContext, Method, Use};
use crate::materials::{Material, MaterialKind};
use crate::neighbours::for_each_neighbour;
use crate::particles::{Particles, Phase};
use crate::pipeline::{Behaviour, Stage, StepContext};
use crate::params::ranges::{Fraction, NonNegative, Positive, Ranged};
use crate::{Real, Vec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Scene parameters (`[materials.NAME.cloth_lenaerts2009]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, crate::params::live::Described)]
#[serde(deny_unknown_fields)]
pub struct ClothParams {
    /// In-plane stretch stiffness S (N/m), > 0. Default 2000.
    #[serde(default = "default_stiffness")]
    pub stretch_stiffness_n_m: Ranged<Positive>,
    /// Damping ratio ζ of the bond springs, in [0, 1]. Default 0.5.
    #[serde(default = "default_damping")]
    pub damping_ratio: Ranged<Fraction>,
    /// Porous cloth (thesis 6.8, Fig 6.8): share of the tangential velocity a
    /// fully wet particle loses on a collider each step (× S), in [0, 1]. Default 0.8.
    #[serde(default = "default_wet_friction")]
    pub wet_friction: Ranged<Fraction>,
    /// Porous cloth: pull towards a collider it touches at full saturation
    /// (m/s², × S), ≥ 0. Default 5.
    #[serde(default = "default_wet_adhesion")]
    pub wet_adhesion_m_s2: Ranged<NonNegative>,
}

impl Default for ClothParams {
    fn default() -> Self {
        Self {
            stretch_stiffness_n_m: default_stiffness(),
            damping_ratio: default_damping(),
            wet_friction: default_wet_friction(),
            wet_adhesion_m_s2: default_wet_adhesion(),
        }
    }
}

fn default_stiffness() -> Ranged<Positive> {
    Ranged::new(2000.0)
}
fn default_damping() -> Ranged<Fraction> {
    Ranged::new(0.5)
}
fn default_wet_friction() -> Ranged<Fraction> {
    Ranged::new(0.8)
}
fn default_wet_adhesion() -> Ranged<NonNegative> {
    Ranged::new(5.0)
}

/// Wet friction and adhesion of a cloth material (0 where not porous).
#[derive(Clone, Copy, Debug)]
struct WetContact {
    friction: Real,
    adhesion: Real,
}

#[derive(Clone, Copy, Debug)]
struct Bond {
    neighbour_id: u32,
    rest_length: Real,
}

pub struct ClothLenaerts2009 {
    /// Stretch stiffness k and damping ratio per material; `None` if not cloth.
    table: Vec<Option<(Real, Real)>>,
    /// Wet contact of porous cloth materials, per material.
    wet: Vec<Option<WetContact>>,
    /// Bonds by particle id.
    bonds: Vec<Vec<Bond>>,
    holds: Holds,
    index_of_id: Vec<u32>,
    spacing: Real,
    min_dt: Real,
    /// Per cloth particle: its material and m / Σ_bonds 1/r⁰, for the step bound
    /// after a stiffness change.
    dt_terms: Vec<(u16, Real)>,
}

impl ClothLenaerts2009 {
    /// Bonds every cloth particle to the particles of its own body within h at
    /// rest (as the particles are now).
    pub fn from_rest_state(
        particles: &Particles,
        materials: &[Material],
        body: &[u32],
        holds: Holds,
        spacing: Real,
    ) -> Option<Self> {
        let p = particles;
        let (table, wet) = Self::coefficients(materials, spacing);
        let cloth = |i: usize| p.phase[i] == Phase::Cloth && table[p.material[i] as usize].is_some();
        if !(0..p.len()).any(cloth) {
            return None;
        }
        let ids = p.id.iter().copied().max().unwrap_or(0) as usize + 1;
        let members: Vec<usize> = (0..p.len()).filter(|&i| cloth(i)).collect();
        let mut bonds = vec![Vec::new(); ids];
        let mut min_dt = Real::INFINITY;
        let mut dt_terms = Vec::with_capacity(members.len());
        let own_mass = own_masses(p);
        for (&i, neighbours) in members.iter().zip(rest_neighbourhoods(p, &members, body)) {
            let own: Vec<Bond> =
                neighbours.into_iter().map(|(j, _, r)| Bond { neighbour_id: p.id[j], rest_length: r }).collect();
            let (k, _) = table[p.material[i] as usize].expect("cloth");
            let stiffness: Real = own.iter().map(|b| k / b.rest_length).sum();
            if stiffness > 0.0 {
                min_dt = min_dt.min(0.4 * (own_mass[i] / stiffness).sqrt());
                let compliance: Real = own.iter().map(|b| 1.0 / b.rest_length).sum();
                dt_terms.push((p.material[i], own_mass[i] / compliance));
            }
            bonds[p.id[i] as usize] = own;
        }
        Some(Self { table, wet, bonds, holds, index_of_id: Vec::new(), spacing, min_dt, dt_terms })
    }

    /// Bond stiffness k = S dx and damping ratio per cloth material, and the
    /// wet contact of porous ones.
    #[allow(clippy::type_complexity)]
    fn coefficients(materials: &[Material], spacing: Real) -> (Vec<Option<(Real, Real)>>, Vec<Option<WetContact>>) {
        fn params(m: &Material) -> Option<&ClothParams> {
            m.params::<ClothParams>().filter(|_| m.kind == MaterialKind::Cloth)
        }
        let table = materials
            .iter()
            .map(|m| params(m).map(|c| (c.stretch_stiffness_n_m.get() * spacing, c.damping_ratio.get())))
            .collect();
        let wet = materials
            .iter()
            .map(|m| {
                params(m)
                    .filter(|_| m.params::<PorousParams>().is_some())
                    .map(|c| WetContact { friction: c.wet_friction.get(), adhesion: c.wet_adhesion_m_s2.get() })
            })
            .collect();
        (table, wet)
    }

    /// Largest relative stretch |x_ij|/r⁰ − 1 over all bonds now.
    pub fn max_stretch(&self, p: &Particles) -> Real {
        let mut index = Vec::new();
        p.index_by_id(&mut index);
        let mut worst: Real = 0.0;
        for i in 0..p.len() {
            for b in self.bonds.get(p.id[i] as usize).map(Vec::as_slice).unwrap_or(&[]) {
                let j = index[b.neighbour_id as usize] as usize;
                worst = worst.max((p.x[j] - p.x[i]).norm() / b.rest_length - 1.0);
            }
        }
        worst
    }

    /// The energy stored in the bonds now, Σ ½ (k/r⁰)(|x_ij| − r⁰)² over
    /// every bond (each pair is bonded both ways, so each way counts half).
    pub fn stretch_energy_j(&self, p: &Particles) -> Real {
        let mut index = Vec::new();
        p.index_by_id(&mut index);
        let mut energy = 0.0;
        for i in 0..p.len() {
            let Some((k, _)) = self.table.get(p.material[i] as usize).copied().flatten() else { continue };
            for b in self.bonds.get(p.id[i] as usize).map(Vec::as_slice).unwrap_or(&[]) {
                let j = index[b.neighbour_id as usize] as usize;
                let extension = (p.x[j] - p.x[i]).norm() - b.rest_length;
                energy += 0.25 * k / b.rest_length * extension * extension;
            }
        }
        energy
    }

    fn forces(&mut self, ctx: &mut StepContext) {
        let p = &mut *ctx.particles;
        p.index_by_id(&mut self.index_of_id);
        let (x, v, mass, id, material, phase) = (&p.x, &p.v, &p.mass, &p.id, &p.material, &p.phase);
        let (bonds, table, index, holds) = (&self.bonds, &self.table, &self.index_of_id, &self.holds);
        let lists = ctx.neighbours;
        let overlap_distance = self.spacing;
        p.a.par_iter_mut().enumerate().for_each(|(i, ai)| {
            if phase[i] != Phase::Cloth {
                return;
            }
            let Some((k, zeta)) = table[material[i] as usize] else { return };
            if holds.holds(id[i]) {
                *ai = Vec3::zeros();
                return;
            }
            let own = &bonds[id[i] as usize];
            let mut force = Vec3::zeros();
            for b in own {
                let j = index[b.neighbour_id as usize] as usize;
                let d = x[j] - x[i];
                let r = d.norm();
                if r == 0.0 {
                    continue;
                }
                let n = d / r;
                let spring = k / b.rest_length;
                let damping = 2.0 * zeta * (spring * 0.5 * (mass[i] + mass[j]) * 0.5).sqrt();
                force += n * (spring * (r - b.rest_length) + damping * (v[j] - v[i]).dot(&n));
            }
            // Self-collision and contact with other solids: unbonded solid particles closer than dx.
            for_each_neighbour(lists, i, &x[i], x, |j, xij, r| {
                if phase[j] != Phase::Fluid
                    && r < overlap_distance
                    && r > 0.0
                    && !own.iter().any(|b| b.neighbour_id == id[j])
                {
                    force += xij / r * (k / overlap_distance * (overlap_distance - r));
                }
            });
            *ai += force / mass[i];
        });
    }

    /// Wet cloth on colliders (thesis 6.8): where a porous cloth particle
    /// touches a collider, its tangential velocity loses `wet_friction` × S
    /// and it is pulled onto the surface by `wet_adhesion_m_s2` × S, so wet
    /// cloth clings and folds around what it lies on.
    fn wet_contact(&self, dt: Real, ctx: &mut StepContext) {
        if self.wet.iter().all(Option::is_none) {
            return;
        }
        let materials = ctx.materials;
        let colliders = ctx.colliders;
        let p = &mut *ctx.particles;
        let reach = self.spacing;
        for i in 0..p.len() {
            let Some(wet) = self.wet[p.material[i] as usize] else { continue };
            let (s, _) = super::porous_lenaerts2009::saturation_and_wetness(p, materials, i);
            if s <= 0.0 || p.phase[i] != Phase::Cloth {
                continue;
            }
            let mut normal: Option<Vec3> = None;
            for c in colliders {
                c.for_each_contact(&p.x[i], reach, |_, n| normal = Some(n));
            }
            let Some(n) = normal else { continue };
            let v = p.v[i];
            let vn = v.dot(&n);
            let tangential = v - n * vn;
            p.v[i] = n * vn + tangential * (1.0 - wet.friction * s) - n * (wet.adhesion * s * dt);
        }
    }
}

impl Method for ClothLenaerts2009 {
    const NAME: &'static str = "cloth_lenaerts2009";
    const SUMMARY: &'static str = "Cloth: springs along the rest distances to the neighbours within h, so a sheet resists stretching and bends freely (thesis 4.4.2).";
    type Params = ClothParams;
    const BODY_KEYS: Option<BodyKeys> = Some(BodyKeys::of::<HoldKeys>());
    const USE: Use =
        Use { kinds: &[MaterialKind::Cloth], implied_for: &[MaterialKind::Cloth], required_for: &[], has_table: true };

    fn implied_params() -> Option<ClothParams> {
        Some(ClothParams::default())
    }

    fn build(ctx: &mut BuildContext) -> Option<Box<dyn Behaviour>> {
        let holds = Holds::of_phase(ctx, Phase::Cloth);
        let p = &*ctx.particles;
        let body = &p.optional.solid.as_ref()?.body;
        Self::from_rest_state(p, ctx.materials, body, holds, ctx.spacing_m)
            .map(|b| Box::new(b) as Box<dyn Behaviour>)
    }
}

impl Behaviour for ClothLenaerts2009 {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    /// The stiffness, damping and wet contact are read again (and the step
    /// bound with them); the bonds stay.
    fn update_parameters(&mut self, materials: &[Material]) {
        (self.table, self.wet) = Self::coefficients(materials, self.spacing);
        let table = &self.table;
        self.min_dt = self
            .dt_terms
            .iter()
            .filter_map(|&(m, term)| table[m as usize].map(|(k, _)| 0.4 * (term / k).sqrt()))
            .fold(Real::INFINITY, Real::min);
    }

    fn stages(&self) -> &'static [Stage] {
        &[Stage::Stress, Stage::Integrate]
    }

    fn run(&mut self, stage: Stage, ctx: &mut StepContext) {
        if stage == Stage::Stress {
            self.forces(ctx);
        }
    }

    fn max_dt_s(&self, _ctx: &StepContext) -> Option<Real> {
        self.min_dt.is_finite().then_some(self.min_dt)
    }

    fn after_integrate(&mut self, dt: Real, ctx: &mut StepContext) {
        self.wet_contact(dt, ctx);
        self.holds.place(ctx.particles, ctx.time_s + dt, Phase::Cloth);
    }
}

#[cfg(test)]
mod tests {
    use crate::particles::Phase;
    use crate::{Real, Simulation};

    /// A cloth lying on a 30° slope (frictionless for dry cloth), at saturation `s`.
    fn cloth_on_slope(s: Real) -> Simulation {
        let text = format!(
            r#"
name = "t"
[solver]
particle_spacing_m = 0.02
[materials.velvet]
kind = "cloth"
rest_density_kg_m3 = 300.0
[materials.velvet.porous_lenaerts2009]
initial_saturation = {s}
[[bodies]]
material = "velvet"
shape = {{ sheet = {{ corner = [0.094, 0.068, 0.0], edge_u = [0.26, 0.15, 0.0], edge_v = [0.0, 0.0, 0.2] }} }}
[[colliders]]
plane = {{ point = [0.0, 0.0, 0.0], normal = [-0.5, 0.866, 0.0] }}
"#
        );
        crate::Scene::parse(&text, "t").unwrap().instantiate().unwrap()
    }

    fn mean_x(sim: &Simulation) -> Real {
        let p = &sim.particles;
        let cloth: Vec<usize> = (0..p.len()).filter(|&i| p.phase[i] == Phase::Cloth).collect();
        cloth.iter().map(|&i| p.x[i].x).sum::<Real>() / cloth.len() as Real
    }

    #[test]
    fn wet_cloth_clings_to_a_slope_that_dry_cloth_slides_down() {
        let (mut dry, mut wet) = (cloth_on_slope(0.0), cloth_on_slope(0.8));
        let start = mean_x(&dry);
        while dry.time_s() < 0.3 {
            dry.step().unwrap();
        }
        while wet.time_s() < 0.3 {
            wet.step().unwrap();
        }
        let (slid_dry, slid_wet) = (start - mean_x(&dry), start - mean_x(&wet));
        assert!(slid_dry > 0.1, "dry cloth slides down the slope: {slid_dry} m");
        assert!(slid_wet < 0.2 * slid_dry, "wet cloth clings: {slid_wet} m against {slid_dry} m");
    }
}
