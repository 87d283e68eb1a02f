//! Thin boundaries between fluid and thin solids (thesis 4.4.1): cloth and thin
//! elastic shells, where fluid pressure and the solid's own forces alone let
//! particles slip through the gaps of a stretched sheet.
//!
//! Two regions around each particle of a thin material (Fig 4.3):
//! - closer than R_i + R_j = dx (the particle spacing: two particle radii),
//!   explicit collision handling (Eq 4.13–4.14): the fluid particle is put back
//!   at distance dx along the line between the pair, and the pair's approaching
//!   relative velocity is removed — an inelastic collision, through the reduced
//!   mass m_i m_j/(m_i + m_j), so the sheet takes exactly the momentum the fluid
//!   loses (the thesis writes the correction for one particle of the pair; an
//!   earlier soak corrected only the fluid one, and a collision lost up to 45 %
//!   of the momentum). Friction removes the share `friction` of the tangential
//!   relative velocity the same way, the thesis' "corrected velocity can be
//!   scaled down". A sheet stays leak-proof while its spacing stays below
//!   2 dx/√2, i.e. stretches below 41 %: taking the water's momentum, a soft
//!   membrane stretches more than when collisions threw it away (see `leaks`);
//! - from dx out to h, the boundary force of Eq 4.11,
//!   f_ij = k_b m_j/(m_i + m_j) Γ(r, h/2) x̂_ij on the fluid particle i, with the
//!   kernel Γ of Eq 4.12 (Fig 4.2). The thesis' q = r/R leaves R open; soak uses
//!   R = h/2, so Γ reaches to the influence range h as Fig 4.3 draws it (with
//!   R = dx/2 it would end where collision handling begins). The solid particle
//!   takes the exact reaction, so momentum is conserved. k_b (N·m) is
//!   `boundary_stiffness_n_m`: at r = dx and equal masses the force is about
//!   0.13 k_b/dx, so k_b ≈ 8 ρ g dx⁴ holds one particle's weight per shell
//!   neighbour. Default 0: the pressure coupling already slows fluid before it
//!   touches, and collision handling alone keeps it out.
//!
//! Cloth materials always have this behaviour (defaults unless their table
//! `[materials.NAME.thin_boundary_lenaerts2009]` is given); elastic materials
//! when they have the table.

use super::{per_material, BuildContext, Method, Use};
use crate::materials::{Material, MaterialKind};
use crate::neighbours::for_each_neighbour;
use crate::particles::Phase;
use crate::pipeline::{Behaviour, Stage, StepContext};
use crate::params::ranges::{Fraction, NonNegative, Ranged};
use crate::{Real, Vec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Scene parameters (`[materials.NAME.thin_boundary_lenaerts2009]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, crate::params::live::Described)]
#[serde(deny_unknown_fields)]
pub struct ThinBoundaryParams {
    /// k_b of Eq 4.11 (N·m), ≥ 0. Default 0 (collision handling only).
    #[serde(default = "zero")]
    pub boundary_stiffness_n_m: Ranged<NonNegative>,
    /// Share of the tangential relative velocity removed on contact, in [0, 1]. Default 0.
    #[serde(default = "zero")]
    pub friction: Ranged<Fraction>,
}

impl Default for ThinBoundaryParams {
    fn default() -> Self {
        Self { boundary_stiffness_n_m: zero(), friction: zero() }
    }
}

fn zero<B: crate::params::ranges::Bound>() -> Ranged<B> {
    Ranged::new(0.0)
}

/// Γ(r, R) of Eq 4.12 (1/m).
pub fn boundary_kernel(r: Real, radius: Real) -> Real {
    let q = r / radius;
    let shape = if q <= 0.0 {
        0.0
    } else if q < 2.0 / 3.0 {
        2.0 / 3.0
    } else if q < 1.0 {
        2.0 * q - 1.5 * q * q
    } else if q < 2.0 {
        0.5 * (2.0 - q).powi(2)
    } else {
        0.0
    };
    if r > 0.0 {
        shape / r
    } else {
        0.0
    }
}

#[derive(Clone, Copy, Debug)]
struct Coefficients {
    stiffness: Real,
    keep_tangential: Real,
}

pub struct ThinBoundaryLenaerts2009 {
    /// Per material; `None` where the material is not a thin boundary.
    table: Vec<Option<Coefficients>>,
    /// Contact distance R_i + R_j = dx.
    contact_m: Real,
    any_force: bool,
    /// Per slot of the fluid pairs: the impulse a contact gives the thin particle (reused every step).
    slot_impulse: Vec<Option<Vec3>>,
    /// Per particle: its corrected position and velocity, if it touched a thin particle.
    corrected: Vec<Option<(Vec3, Vec3)>>,
}

impl ThinBoundaryLenaerts2009 {
    pub fn for_materials(materials: &[Material], spacing_m: Real) -> Option<Self> {
        let table = per_material(materials, |_, p: &ThinBoundaryParams| Coefficients {
            stiffness: p.boundary_stiffness_n_m.get(),
            keep_tangential: 1.0 - p.friction.get(),
        })?;
        let any_force = table.iter().flatten().any(|c| c.stiffness > 0.0);
        Some(Self { table, contact_m: spacing_m, any_force, slot_impulse: Vec::new(), corrected: Vec::new() })
    }

    /// Eq 4.11: boundary force on fluid particles near thin particles, and its reaction.
    fn boundary_forces(&self, ctx: &mut StepContext) {
        let p = &mut *ctx.particles;
        let (x, mass, material, phase, h) = (&p.x, &p.mass, &p.material, &p.phase, &p.h);
        let lists = ctx.neighbours;
        let (table, contact) = (&self.table, self.contact_m);
        let thin = |j: usize| if phase[j] == Phase::Fluid { None } else { table[material[j] as usize] };
        p.a.par_iter_mut().enumerate().for_each(|(i, ai)| {
            let fluid = phase[i] == Phase::Fluid;
            let own = thin(i);
            if !fluid && own.is_none() {
                return;
            }
            let mut accel = Vec3::zeros();
            for_each_neighbour(lists, i, &x[i], x, |j, xij, _| {
                let r = xij.norm();
                if r <= contact || r == 0.0 {
                    return;
                }
                let radius = 0.5 * h[i].max(h[j]);
                let total = mass[i] + mass[j];
                if fluid {
                    if let Some(c) = thin(j) {
                        accel += xij / r * (c.stiffness * mass[j] / total * boundary_kernel(r, radius) / mass[i]);
                    }
                } else if let Some(c) = own.filter(|_| phase[j] == Phase::Fluid) {
                    // The reaction of j's force: k_b m_i/(m_i+m_j) Γ x̂_ij, over m_i.
                    accel += xij / r * (c.stiffness / total * boundary_kernel(r, radius));
                }
            });
            *ai += accel;
        });
    }

    /// Eq 4.13–4.14 with friction, for every fluid particle against the thin
    /// particles it touches, conserving momentum: each contact is an inelastic
    /// collision of the pair, its relative normal approach (and the friction
    /// share of its tangential relative velocity) removed with the reduced mass
    /// m_i m_j/(m_i + m_j), the fluid particle taking +J/m_i and the thin one
    /// −J/m_j. The fluid particle is put back at the contact distance (a position
    /// correction, which carries no momentum). Contacts are found in parallel and
    /// the thin particles' impulses summed in fluid-particle order, so runs stay
    /// bitwise reproducible.
    fn collide(&mut self, ctx: &mut StepContext) {
        let p = &mut *ctx.particles;
        let (x, v, mass, phase, material) = (&p.x, &p.v, &p.mass, &p.phase, &p.material);
        let lists = ctx.neighbours;
        let (table, contact) = (&self.table, self.contact_m);
        self.slot_impulse.resize(lists.slot_count(), None);
        self.corrected.resize(p.len(), None);
        lists.par_fill_per_slot_and_point(&mut self.slot_impulse, &mut self.corrected, |i, slots, corrected| {
            *corrected = None;
            slots.iter_mut().for_each(|s| *s = None);
            if phase[i] != Phase::Fluid {
                return;
            }
            let (mut xi, mut vi) = (x[i], v[i]);
            let mut touched = false;
            let (js, _) = lists.of(i);
            for (&j, slot) in js.iter().zip(slots.iter_mut()) {
                let j = j as usize;
                {
                    if phase[j] == Phase::Fluid {
                        continue;
                    }
                    let Some(c) = table[material[j] as usize] else { continue };
                    let d = xi - x[j];
                    let r = d.norm();
                    if r >= contact || r == 0.0 {
                        continue;
                    }
                    let n = d / r;
                    xi = x[j] + n * contact;
                    let reduced = mass[i] * mass[j] / (mass[i] + mass[j]);
                    let relative = vi - v[j];
                    let normal = relative.dot(&n);
                    let mut dv_relative = Vec3::zeros();
                    if normal < 0.0 {
                        dv_relative -= n * normal;
                    }
                    if c.keep_tangential < 1.0 {
                        dv_relative -= (relative - n * normal) * (1.0 - c.keep_tangential);
                    }
                    // The pair's relative velocity changes by dv_relative: J = μ dv_relative.
                    let impulse = dv_relative * reduced;
                    vi += impulse / mass[i];
                    *slot = Some(-impulse);
                    touched = true;
                }
            }
            if touched {
                *corrected = Some((xi, vi));
            }
        });
        // In fluid-particle order, each thin particle's impulses in neighbour order.
        for i in 0..p.len() {
            let Some((xi, vi)) = self.corrected[i] else { continue };
            p.x[i] = xi;
            p.v[i] = vi;
            let (js, _) = lists.of(i);
            for (&j, impulse) in js.iter().zip(lists.per_slot(&self.slot_impulse, i)) {
                if let Some(impulse) = impulse {
                    p.v[j as usize] += impulse / p.mass[j as usize];
                }
            }
        }
    }
}

impl Method for ThinBoundaryLenaerts2009 {
    const NAME: &'static str = "thin_boundary_lenaerts2009";
    const SUMMARY: &'static str = "Keeps fluid from slipping through cloth and thin shells: a repulsion and a friction layer one spacing deep (thesis 4.4.1, Fig 4.3).";
    type Params = ThinBoundaryParams;
    const USE: Use = Use {
        kinds: &[MaterialKind::Elastic, MaterialKind::Cloth],
        implied_for: &[MaterialKind::Cloth],
        required_for: &[],
        has_table: true,
    };

    fn implied_params() -> Option<ThinBoundaryParams> {
        Some(ThinBoundaryParams::default())
    }

    fn build(ctx: &mut BuildContext) -> Option<Box<dyn Behaviour>> {
        Self::for_materials(ctx.materials, ctx.spacing_m).map(|b| Box::new(b) as Box<dyn Behaviour>)
    }
}

impl Behaviour for ThinBoundaryLenaerts2009 {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    /// No state: the coefficients are read again.
    fn update_parameters(&mut self, materials: &[Material]) {
        if let Some(fresh) = Self::for_materials(materials, self.contact_m) {
            *self = fresh;
        }
    }

    fn stages(&self) -> &'static [Stage] {
        if self.any_force {
            &[Stage::PairForces, Stage::Integrate]
        } else {
            &[Stage::Integrate]
        }
    }

    fn run(&mut self, stage: Stage, ctx: &mut StepContext) {
        if stage == Stage::PairForces {
            self.boundary_forces(ctx);
        }
    }

    fn after_integrate(&mut self, _dt: Real, ctx: &mut StepContext) {
        self.collide(ctx);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boundary_kernel_is_continuous_and_ends_at_two_radii() {
        let radius = 0.5;
        for q in [2.0 / 3.0, 1.0] {
            let below = boundary_kernel(radius * (q - 1e-9), radius) * radius * (q - 1e-9);
            let above = boundary_kernel(radius * (q + 1e-9), radius) * radius * (q + 1e-9);
            assert!((below - above).abs() < 1e-6, "q = {q}: {below} vs {above}");
        }
        assert_eq!(boundary_kernel(2.0 * radius, radius), 0.0);
        assert!(boundary_kernel(0.2, radius) > boundary_kernel(0.6, radius));
    }

    /// Mean x velocity of a water block sliding at 1 m/s over a pinned cloth, after 0.2 s.
    /// Water thrown at a free cloth in zero gravity: the collisions stop the
    /// water's approach, and the cloth takes what the water loses.
    #[test]
    fn momentum_is_conserved_through_a_collision_with_a_sheet() {
        let text = r#"
name = "t"
[solver]
particle_spacing_m = 0.02
gravity_m_s2 = [0.0, 0.0, 0.0]
[materials.water]
kind = "fluid"
speed_of_sound_m_s = 20.0
[materials.linen]
kind = "cloth"
[materials.linen.thin_boundary_lenaerts2009]
friction = 0.3
[[bodies]]
material = "linen"
shape = { sheet = { corner = [0.0, 0.1, 0.0], edge_u = [0.3, 0.0, 0.0], edge_v = [0.0, 0.0, 0.3] } }
[[bodies]]
material = "water"
shape = { box = { min = [0.08, 0.13, 0.08], max = [0.22, 0.19, 0.22] } }
velocity_m_s = [0.3, -1.0, 0.0]
"#;
        let mut sim = crate::Scene::parse(text, "t").unwrap().instantiate().unwrap();
        let all = |_: Phase| true;
        let water = |phase: Phase| phase == Phase::Fluid;
        let (before, water_before) = (momentum(&sim, all), momentum(&sim, water));
        while sim.time_s() < 0.06 {
            sim.step().unwrap();
        }
        let (after, water_after) = (momentum(&sim, all), momentum(&sim, water));
        // The sheet (at rest before) took a good part of the water's downward momentum …
        let sheet = after - water_after;
        assert!(sheet.y < -0.2 * water_before.y.abs(), "sheet {sheet}, water {water_before} → {water_after}");
        // … and the total is what it was, to round-off.
        assert!((after - before).norm() <= 1e-9 * before.norm(), "{before} → {after}");
    }

    /// Σ m v over the particles whose phase `keep` accepts.
    fn momentum(sim: &crate::Simulation, keep: impl Fn(Phase) -> bool) -> Vec3 {
        let p = &sim.particles;
        (0..p.len()).filter(|&i| keep(p.phase[i])).fold(Vec3::zeros(), |sum, i| sum + p.v[i] * p.mass[i])
    }

    fn sliding_speed(friction: Real) -> Real {
        let text = format!(
            r#"
name = "t"
[solver]
particle_spacing_m = 0.02
[materials.water]
kind = "fluid"
speed_of_sound_m_s = 20.0
[materials.linen]
kind = "cloth"
[materials.linen.thin_boundary_lenaerts2009]
friction = {friction}
[[bodies]]
material = "linen"
shape = {{ sheet = {{ corner = [0.0, 0.1, 0.0], edge_u = [1.0, 0.0, 0.0], edge_v = [0.0, 0.0, 0.3] }} }}
pinned = [{{ box = {{ min = [-1.0, 0.0, -1.0], max = [2.0, 0.11, 1.0] }} }}]
[[bodies]]
material = "water"
shape = {{ box = {{ min = [0.05, 0.12, 0.07], max = [0.19, 0.2, 0.23] }} }}
velocity_m_s = [1.0, 0.0, 0.0]
"#
        );
        let mut sim = crate::Scene::parse(&text, "t").unwrap().instantiate().unwrap();
        while sim.time_s() < 0.2 {
            sim.step().unwrap();
        }
        let p = &sim.particles;
        let fluid: Vec<usize> = (0..p.len()).filter(|&i| p.phase[i] == Phase::Fluid).collect();
        fluid.iter().map(|&i| p.v[i].x).sum::<Real>() / fluid.len() as Real
    }

    #[test]
    fn friction_slows_water_sliding_over_cloth() {
        let (free, rough) = (sliding_speed(0.0), sliding_speed(0.5));
        assert!(free > 0.5, "without friction the water keeps sliding: {free} m/s");
        assert!(rough < 0.7 * free, "friction 0.5 should slow it: {rough} against {free} m/s");
    }
}
