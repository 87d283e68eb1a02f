//! Sleeping sand (soak's choice; the thesis only says a pile at rest is one
//! rigid structure): sand that has come to rest leaves the method's work and
//! becomes ground for the rest of the scene until something moves next to it.
//!
//! - A dry sand particle at full behaviour weight falls asleep once it has
//!   moved slower than its sleep speed v_s = [`SLEEP_SPEED_SHARE`] · √(|g| dx)
//!   for [`SLEEP_AFTER_S`]; it then stops (v = 0).
//! - Asleep, it keeps its place: its acceleration is dropped, it takes no
//!   velocity gradient, Mohr–Coulomb test, friction, body contact or cluster
//!   motion, and it counts as rigid. Its density and pressure are still
//!   found, so its awake neighbours rest on it as on a wall.
//! - It wakes when it or a neighbour (of any material, a body's particle or
//!   a boundary particle) moves faster than [`WAKE_FACTOR`] · v_s,
//!   when it gets wet, when its behaviour weight drops below 1, and when the
//!   parameters change.
//!
//! Measured on the a = 2 column of `sand_collapse` at rest (dx 0.0075 m),
//! before sleeping: median speed 1.0 mm/s, 90 % below 3.2 mm/s, 99 % below
//! 7.2 mm/s, from the pressure solver's noise; √(|g| dx) = 0.27 m/s, so
//! v_s = 13.5 mm/s and a neighbour wakes it above 27 mm/s. With a share of
//! 0.02 (5.4 mm/s) only about two thirds of that pile fell asleep; with 0.05
//! all of it, and a step at rest costs 1.29 ms against 2.66 ms flowing.

use crate::geometry::boundary::BoundaryParticles;
use crate::neighbours::{for_each_neighbour, PairLists};
use crate::particles::Particles;
use crate::{Real, Vec3};
use rayon::prelude::*;

/// The sleep speed as a share of √(|g| dx).
const SLEEP_SPEED_SHARE: Real = 0.05;

/// How long (s) a particle moves slower than its sleep speed before it sleeps.
pub(super) const SLEEP_AFTER_S: Real = 0.1;

/// A neighbour faster than this many sleep speeds wakes a sleeping particle.
const WAKE_FACTOR: Real = 2.0;

/// v_s of a particle of `mass` and `density` (m/s) under gravity of magnitude `gravity`.
fn sleep_speed(mass: Real, density: Real, gravity: Real) -> Real {
    SLEEP_SPEED_SHARE * (gravity * (mass / density).cbrt()).sqrt()
}

/// What decides whether a sleeping particle sleeps on through this step.
pub(super) struct Surroundings<'a> {
    pub neighbours: &'a PairLists,
    pub walls: &'a BoundaryParticles,
    pub wall_neighbours: &'a PairLists,
    pub gravity: Real,
    /// Saturation of every particle (0 where dry or not porous).
    pub saturation: &'a [Real],
    /// This method's behaviour weight per particle, if keyframed.
    pub weights: Option<&'a [Real]>,
}

/// `asleep[i]`: particle `i` sleeps through this step. `still_s` holds how
/// long each particle has been still at the start of the step; a particle
/// that wakes has it set to 0. Every decision reads the states the step
/// started with, so the outcome does not depend on the order.
pub(super) fn sleepers(p: &Particles, around: &Surroundings, still_s: &mut [Real], asleep: &mut Vec<bool>) {
    asleep.clear();
    asleep.resize(p.len(), false);
    let was_asleep = |j: usize| still_s[j] >= SLEEP_AFTER_S;
    asleep.par_iter_mut().enumerate().for_each(|(i, sleeps)| {
        if !was_asleep(i) || around.saturation[i] > 0.0 || around.weights.is_some_and(|w| w[i] < 1.0) {
            return;
        }
        let wake = WAKE_FACTOR * sleep_speed(p.mass[i], p.density[i], around.gravity);
        // A sleeper's velocity is 0 unless something outside set it.
        let mut stirred = p.v[i].norm() > wake;
        for_each_neighbour(around.neighbours, i, &p.x[i], &p.x, |j, _, _| {
            stirred |= p.v[j].norm() > wake;
        });
        for_each_neighbour(around.wall_neighbours, i, &p.x[i], &around.walls.x, |b, _, _| {
            stirred |= around.walls.v[b].norm() > wake;
        });
        *sleeps = !stirred;
    });
    still_s.par_iter_mut().zip(asleep.par_iter()).for_each(|(s, &sleeps)| {
        if !sleeps && *s >= SLEEP_AFTER_S {
            *s = 0.0;
        }
    });
}

/// After the step's motion: every awake sand particle (of a material `sand`
/// says is sand) slower than
/// its sleep speed has been still `dt` longer, a faster one not at all; one
/// that reaches [`SLEEP_AFTER_S`] stops.
pub(super) fn settle(
    p: &mut Particles,
    still_s: &mut [Real],
    asleep: &[bool],
    sand: impl Fn(usize) -> bool + Sync,
    dt: Real,
    gravity: Real,
) {
    let (mass, density, material) = (&p.mass, &p.density, &p.material);
    p.v.par_iter_mut().zip(still_s.par_iter_mut()).enumerate().for_each(|(i, (v, still))| {
        if !sand(material[i] as usize) || asleep[i] {
            return;
        }
        if v.norm() < sleep_speed(mass[i], density[i], gravity) {
            *still += dt;
            if *still >= SLEEP_AFTER_S {
                *v = Vec3::zeros();
            }
        } else {
            *still = 0.0;
        }
    });
}
