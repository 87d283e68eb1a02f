//! Fluid ↔ rigid transitions (thesis 7.2.3): a fluid whose rigid weight w
//! rises above 0 sets into rigid bodies, and melts back where w falls to 0.
//!
//! - Joining: the particles of a material with this table whose weight has
//!   risen from 0 in this step, connected within h′ = `join_radius_ratio` · h
//!   of each other, form one new body each (union–find over the step's
//!   neighbour pairs, in index order). Bodies never merge: a particle that
//!   joins later, next to a body, starts a body of its own, as an elastic
//!   particle bonds only with those joining with it.
//! - While w > 0, after integration each body's particles take the rigid
//!   motion of the body's linear and angular momentum (Eq 4.7–4.10, through
//!   the forces already in their velocities), blended by w with their own:
//!   v ← v + w (v_cm + ω × r − v). At w = 1 the body does not deform and
//!   keeps its momenta exactly; in between it is a stiff, viscous fluid (the
//!   behaviours combine by weight, 7.2.1).
//! - Leaving: a particle whose weight falls to 0 leaves its body and flows.
//!
//! The particles stay fluid particles throughout: the pressure solver treats
//! them as fluid, so a rigid body of them floats by the pressure of the fluid
//! around it and rests on walls through the wall term. Their own pressure
//! forces are internal to the body and cancel in its momenta.
//!
//! A material with the table and no weight keyframes is rigid from the start.
//! Both pressure solvers carry it: with DFSPH before the kernel and boundary
//! rework of issue 26 a set body bounced off the floor (a resting sphere of
//! `fluid_rigid_transition` rose to 0.50 m, a block dropped into water
//! crushed the water under it); now `fluid_rigid_transition` passes on
//! DFSPH (displacement 4.7 % of R, WCSPH 2.0 %) and `fluid_to_rigid` runs its
//! 3 s at speeds below 0.45 m/s, 1.4× faster than on WCSPH (measured).

use super::rigid_bodies_baraff1997::move_rigidly;
use super::{per_material, BuildContext, Method, Use};
use crate::materials::{Material, MaterialKind};
use crate::particles::{columns, Particles, NO_BODY};
use crate::pipeline::{Behaviour, Stage, StepContext};
use crate::union_find::{find, union};
use crate::params::ranges::{Ranged, UnitInterval};
use crate::sources::weights::BehaviourWeights;
use crate::Real;
use serde::{Deserialize, Serialize};

/// Scene parameters (`[materials.NAME.rigid_transition_lenaerts2009]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, crate::params::live::Described)]
#[serde(deny_unknown_fields)]
pub struct RigidTransitionParams {
    /// h′/h: particles joining together within h′ of each other form one
    /// body, in (0, 1]. Default 1.
    #[serde(default = "one")]
    pub join_radius_ratio: Ranged<UnitInterval>,
}

fn one() -> Ranged<UnitInterval> {
    Ranged::new(1.0)
}

columns! {
    /// Per particle: the transition body it belongs to, [`NO_BODY`] while it flows.
    pub struct RigidTransitionFields for (id, new) {
        pub body: Vec<u32> = NO_BODY,
    }
}

pub struct RigidTransitionLenaerts2009 {
    /// Per material: h′/h where the material has the table.
    table: Vec<Option<Real>>,
    /// The next body's number.
    next_body: u32,
    /// Union–find parents over the particles, and each root's new body (reused).
    parent: Vec<u32>,
    root_body: Vec<u32>,
    /// The members of every body, as runs sorted by (body, index).
    members: Vec<u32>,
    body_starts: Vec<usize>,
}

impl RigidTransitionLenaerts2009 {
    fn coefficients(materials: &[Material]) -> Option<Vec<Option<Real>>> {
        per_material(materials, |_, p: &RigidTransitionParams| p.join_radius_ratio.get())
    }

    /// The transition bodies of the last step.
    pub fn bodies(&self) -> usize {
        self.body_starts.len().saturating_sub(1)
    }

    /// Particles leave their bodies where their weight is 0; those whose
    /// weight has risen from 0 join new bodies, one per connected set.
    fn follow_weights(&mut self, ctx: &mut StepContext) {
        let p = &mut *ctx.particles;
        let n = p.len();
        let mut body = p.block_mut::<RigidTransitionFields>().map(|f| std::mem::take(&mut f.body)).unwrap_or_default();
        body.resize(n, NO_BODY);
        let weights = p.optional.block::<BehaviourWeights>().and_then(|w| w.of(Self::NAME));
        let weight = |i: usize| weights.map_or(1.0, |w| w[i]);
        let ratio = |i: usize| self.table[p.material[i] as usize];
        // Marked first, so that every pair sees who joins in this step.
        let mut any = false;
        for (i, b) in body.iter_mut().enumerate() {
            if ratio(i).is_some() {
                if weight(i) == 0.0 {
                    *b = NO_BODY;
                } else if *b == NO_BODY {
                    *b = JOINING;
                    any = true;
                }
            }
        }
        if any {
            self.parent.clear();
            self.parent.extend(0..n as u32);
            for i in (0..n).filter(|&i| body[i] == JOINING) {
                let share = ratio(i).unwrap_or(0.0);
                let (js, rs) = ctx.neighbours.of(i);
                for (&j, &r) in js.iter().zip(rs) {
                    let j = j as usize;
                    let joins = j > i && body[j] == JOINING && p.material[j] == p.material[i];
                    if joins && r < share * p.h[i].max(p.h[j]) {
                        union(&mut self.parent, i, j);
                    }
                }
            }
            // Each set's root is its smallest index, so the bodies are numbered in index order.
            let root_body = &mut self.root_body;
            root_body.clear();
            root_body.resize(n, NO_BODY);
            for (i, b) in body.iter_mut().enumerate().filter(|(_, b)| **b == JOINING) {
                let root = find(&mut self.parent, i);
                if root_body[root] == NO_BODY {
                    root_body[root] = self.next_body;
                    self.next_body += 1;
                }
                *b = root_body[root];
            }
        }
        self.members.clear();
        self.members.extend((0..n as u32).filter(|&i| body[i as usize] != NO_BODY));
        self.members.sort_unstable_by_key(|&i| (body[i as usize], i));
        self.body_starts.clear();
        for (k, &i) in self.members.iter().enumerate() {
            if k == 0 || body[self.members[k - 1] as usize] != body[i as usize] {
                self.body_starts.push(k);
            }
        }
        self.body_starts.push(self.members.len());
        p.block_or_insert::<RigidTransitionFields>().body = body;
    }
}

/// A particle's body while it joins, before its body has a number.
const JOINING: u32 = NO_BODY - 1;

impl Method for RigidTransitionLenaerts2009 {
    const NAME: &'static str = "rigid_transition_lenaerts2009";
    const SUMMARY: &'static str = "A fluid sets into rigid bodies where its rigid weight rises above 0 and melts back where it falls to 0 (thesis 7.2.3).";
    type Params = RigidTransitionParams;
    const USE: Use = Use { kinds: &[MaterialKind::Fluid], implied_for: &[], required_for: &[], has_table: true };

    fn build(ctx: &mut BuildContext) -> Option<Box<dyn Behaviour>> {
        let table = Self::coefficients(ctx.materials)?;
        ctx.particles.block_or_insert::<RigidTransitionFields>();
        Some(Box::new(Self {
            table,
            next_body: 0,
            parent: Vec::new(),
            root_body: Vec::new(),
            members: Vec::new(),
            body_starts: Vec::new(),
        }))
    }
}

impl Behaviour for RigidTransitionLenaerts2009 {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    /// The radii are read again; the bodies stay as they are.
    fn update_parameters(&mut self, materials: &[Material]) {
        self.table = Self::coefficients(materials).unwrap_or_default();
    }

    fn stages(&self) -> &'static [Stage] {
        &[Stage::Clusters]
    }

    fn run(&mut self, _stage: Stage, ctx: &mut StepContext) {
        self.follow_weights(ctx);
    }

    fn after_integrate(&mut self, dt: Real, ctx: &mut StepContext) {
        let p: &mut Particles = ctx.particles;
        let weights = p.optional.block::<BehaviourWeights>().and_then(|w| w.of(Self::NAME));
        for body in self.body_starts.windows(2) {
            let members = &self.members[body[0]..body[1]];
            move_rigidly((&mut p.x, &mut p.v, &p.mass), members, dt, |i| weights.map_or(1.0, |w| w[i]));
        }
    }
}

#[cfg(test)]
mod tests;
