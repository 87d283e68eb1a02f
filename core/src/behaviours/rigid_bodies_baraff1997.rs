//! Rigid bodies (thesis 4.3, after Baraff 1997): the forces on a body's
//! particles are summed into a force and a torque about the centre of mass
//! (Eq 4.7–4.8); the angular momentum takes the torque (Eq 4.10) and the angular
//! velocity follows from the inertia tensor, ω = I⁻¹ L with I = R I_body Rᵀ
//! (Eq 4.9). The particles are then placed exactly where the body's pose puts
//! them, x = x_cm + R r′ and v = v_cm + ω × (R r′), so a body never deforms.
//!
//! Coupling with fluid needs nothing here: the pressure solver treats solid
//! particles as boundary particles (Akinci et al. 2012) and gives them the
//! reaction of the pressure force, so buoyancy emerges from the pressure field.
//!
//! Contacts (the thesis is silent; soak's choice): a body particle is a sphere of
//! radius dx/2. Against analytic colliders and against particles of other bodies
//! it feels a spring–damper force k·d·n − c·(v·n)·n − c·v_t with
//! k = m ω_c², c = 2 ζ m ω_c, ω_c = c_s / h and ζ = 0.5. Since the time step
//! is bounded by 0.4 h / c_s (Eq 3.15), ω_c Δt ≤ 0.4 and the contact is
//! stable for symplectic Euler; a resting 10-layer box sinks 5 µm into the floor.
//! An implicit pressure solver steps far longer than that; with its Δt known
//! before the contacts, ω_c is lowered to 0.4/Δt so that ω_c Δt ≤ 0.4 still
//! holds (a resting box then sinks g (Δt/0.4)² per layer, 0.3 mm at Δt 2 ms).
//!
//! The body sums are in fixed point ([`crate::decomposition::exact`]), so a
//! step gives the same bits whatever the thread count (replays are bitwise)
//! and however the particles are split over ranks: on a rank of a split
//! simulation each body sums its own particles there, the ranks add their
//! sums, and every rank moves every body the same.

use crate::behaviours::porous_lenaerts2009::PorousFields;
use crate::decomposition::exact::{self, FixedVec3};
use crate::decomposition::Decomposition;
use super::body_keys::BodyKeys;
use super::{BuildContext, Method, NoTable, Use};
use crate::geometry::colliders::Collider;
use crate::materials::{Material, MaterialKind};
use crate::neighbours::for_each_neighbour;
use crate::particles::{Particles, Phase, NO_BODY};
use crate::params::ranges::Finite3;
use crate::pipeline::{Behaviour, Stage, StepContext};
use crate::{Real, Vec3};
use nalgebra::{Matrix3, UnitQuaternion};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// How a rigid body moves (scene `motion`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Motion {
    /// Moved by gravity, fluid and contacts.
    #[default]
    Dynamic,
    /// Never moves (other bodies and the fluid still feel it).
    Static,
    /// Moves with its initial linear and angular velocity whatever acts on it.
    Kinematic,
}

/// One rigid body's state.
#[derive(Clone, Debug)]
pub struct RigidBody {
    pub motion: Motion,
    pub mass_kg: Real,
    pub x_cm: Vec3,
    pub v_cm: Vec3,
    pub orientation: UnitQuaternion<Real>,
    pub angular_momentum: Vec3,
    pub angular_velocity: Vec3,
    inertia_body: Matrix3<Real>,
    inertia_body_inverse: Matrix3<Real>,
    force: Vec3,
    torque: Vec3,
}

impl RigidBody {
    /// World-frame inertia tensor I = R I_body Rᵀ.
    pub fn inertia(&self) -> Matrix3<Real> {
        let r = self.orientation.to_rotation_matrix();
        r.matrix() * self.inertia_body * r.matrix().transpose()
    }

    fn inertia_inverse(&self) -> Matrix3<Real> {
        let r = self.orientation.to_rotation_matrix();
        r.matrix() * self.inertia_body_inverse * r.matrix().transpose()
    }
}

/// What a body's particles add up to on one rank: force and torque, and
/// (for porous bodies, whose masses change) mass and inertia, all in fixed point.
#[derive(Default)]
struct BodySums {
    forces: Vec<(FixedVec3, FixedVec3)>,
    masses: Option<Vec<i128>>,
}

/// Fixed-point values per body in [`BodySums::masses`]: the mass and the
/// inertia's nine entries.
const MASS_SUMS: usize = 10;

/// The inertia tensor of a point mass `m` at offset `r` from the centre of
/// mass, m (|r|² 1 − r rᵀ): a body's I sums it over its particles.
pub(crate) fn point_inertia(r: &Vec3, m: Real) -> Matrix3<Real> {
    (Matrix3::identity() * r.norm_squared() - r * r.transpose()) * m
}

/// Principal moments below this share of the inertia's trace count as zero
/// in [`move_rigidly`].
const INERTIA_CUTOFF: Real = 1e-3;

/// Moves the particles `members` (their positions, velocities and masses)
/// as one rigid body with their linear and
/// angular momentum (Eq 4.7–4.10 with the forces already in the velocities):
/// each takes v_cm + ω × r, ω = I⁻¹ L, blended by `weight(i)` in [0, 1] with
/// its own velocity, and its position follows the change over `dt`. At weight
/// 1 the momenta are kept exactly and the members do not deform. A line or a
/// near-line of particles cannot turn about its own axis: the pseudo-inverse
/// drops the directions its inertia barely has. Sums run in the order given.
pub(crate) fn move_rigidly(
    (x, v, mass): (&mut [Vec3], &mut [Vec3], &[Real]),
    members: &[u32],
    dt: Real,
    weight: impl Fn(usize) -> Real,
) {
    let (mut total, mut centre, mut momentum) = (0.0, Vec3::zeros(), Vec3::zeros());
    for &i in members {
        let i = i as usize;
        total += mass[i];
        centre += x[i] * mass[i];
        momentum += v[i] * mass[i];
    }
    centre /= total;
    let (mut angular, mut inertia) = (Vec3::zeros(), Matrix3::zeros());
    for &i in members {
        let i = i as usize;
        let r = x[i] - centre;
        angular += r.cross(&v[i]) * mass[i];
        inertia += point_inertia(&r, mass[i]);
    }
    let cutoff = INERTIA_CUTOFF * inertia.trace();
    let omega = inertia.pseudo_inverse(cutoff).map_or(Vec3::zeros(), |inv| inv * angular);
    let v_cm = momentum / total;
    for &i in members {
        let i = i as usize;
        let rigid = v_cm + omega.cross(&(x[i] - centre));
        let w = weight(i);
        let target = if w == 1.0 { rigid } else { v[i] + (rigid - v[i]) * w };
        x[i] += (target - v[i]) * dt;
        v[i] = target;
    }
}

/// A rigid body's keys on its `[[bodies]]` table.
#[derive(Clone, Debug, Default, Deserialize, Serialize, crate::params::live::Described)]
#[serde(default, deny_unknown_fields)]
pub struct RigidBodyKeys {
    /// `dynamic` (default), `static` or `kinematic` (keeps its velocities).
    pub motion: Motion,
    /// Initial angular velocity about the centre of mass (rad/s). Default 0.
    pub angular_velocity_rad_s: Finite3,
}

/// What a body starts with (from the scene).
#[derive(Clone, Copy, Debug)]
pub struct BodyStart {
    pub motion: Motion,
    pub velocity: Vec3,
    pub angular_velocity: Vec3,
}

pub struct RigidBodiesBaraff1997 {
    pub bodies: Vec<RigidBody>,
    colliders: Vec<Collider>,
    /// Contact radius (dx/2) and spring–damper rate ω_c (1/s).
    radius_m: Real,
    contact_rate: Real,
}

const DAMPING_RATIO: Real = 0.5;
/// ω_c Δt at most.
const CONTACT_STEP_SHARE: Real = 0.4;

impl RigidBodiesBaraff1997 {
    /// Builds the bodies from the particles already tagged with their body
    /// index (`optional.solid.body`), sets each particle's rest offset and
    /// velocity, and returns `None` when no particle belongs to a body.
    pub fn from_particles(
        particles: &mut Particles,
        starts: &[BodyStart],
        colliders: Vec<Collider>,
        spacing_m: Real,
        contact_rate: Real,
    ) -> Option<Self> {
        if starts.is_empty() {
            return None;
        }
        let p = &mut *particles;
        let mut solid = p.optional.solid.take()?;
        let mut bodies: Vec<RigidBody> = starts
            .iter()
            .map(|s| RigidBody {
                motion: s.motion,
                mass_kg: 0.0,
                x_cm: Vec3::zeros(),
                v_cm: s.velocity,
                orientation: UnitQuaternion::identity(),
                angular_momentum: Vec3::zeros(),
                angular_velocity: s.angular_velocity,
                inertia_body: Matrix3::zeros(),
                inertia_body_inverse: Matrix3::zeros(),
                force: Vec3::zeros(),
                torque: Vec3::zeros(),
            })
            .collect();
        for i in 0..p.len() {
            if let Some(b) = bodies.get_mut(solid.body[i] as usize) {
                b.mass_kg += p.mass[i];
                b.x_cm += p.x[i] * p.mass[i];
            }
        }
        for b in &mut bodies {
            b.x_cm /= b.mass_kg.max(Real::MIN_POSITIVE);
        }
        for i in 0..p.len() {
            let Some(b) = bodies.get_mut(solid.body[i] as usize) else { continue };
            let r = p.x[i] - b.x_cm;
            solid.rest_offset[i] = r;
            b.inertia_body += point_inertia(&r, p.mass[i]);
        }
        for b in &mut bodies {
            // A body of one particle or a line has no inverse: it does not turn.
            b.inertia_body_inverse = b.inertia_body.try_inverse().unwrap_or_else(Matrix3::zeros);
            b.angular_momentum = b.inertia_body * b.angular_velocity;
        }
        p.optional.solid = Some(solid);
        let rigid = Self { bodies, colliders, radius_m: 0.5 * spacing_m, contact_rate };
        rigid.place_particles(p);
        Some(rigid)
    }

    /// Total linear and angular momentum (about the origin) of the bodies, from their state.
    pub fn momenta(&self) -> (Vec3, Vec3) {
        self.bodies.iter().fold((Vec3::zeros(), Vec3::zeros()), |(p, l), b| {
            let momentum = b.v_cm * b.mass_kg;
            (p + momentum, l + b.x_cm.cross(&momentum) + b.angular_momentum)
        })
    }

    /// Eq 4.7–4.8 plus contacts: force and torque on every body. Returns the
    /// contact reactions on elastic particles (index, force): every rigid body,
    /// dynamic or not, pushes elastic bodies away.
    fn sum_forces(&mut self, ctx: &StepContext) -> (BodySums, Vec<(usize, Vec3)>) {
        let p = &*ctx.particles;
        let Some(solid) = p.optional.solid.as_ref() else { return (BodySums::default(), Vec::new()) };
        let owned = ctx.decomposition.as_deref().map(|d| d.owned());
        let masses = p.optional.block::<PorousFields>().map(|_| self.mass_sums(p, solid, owned));
        let radius = self.radius_m;
        let rate = ctx.dt_s.map_or(self.contact_rate, |dt| self.contact_rate.min(CONTACT_STEP_SHARE / dt));
        // Spring–damper of stiffness m ω_c² and damping ratio ζ for mass m.
        let spring = |m: Real, depth: Real, n: Vec3, v_rel: Vec3| {
            let (k, c) = (m * rate * rate, 2.0 * DAMPING_RATIO * m * rate);
            let vn = v_rel.dot(&n);
            n * (k * depth - c * vn) - (v_rel - n * vn) * c
        };
        let mut reactions = Vec::new();
        let mut sums = vec![(FixedVec3::default(), FixedVec3::default()); self.bodies.len()];
        for i in (0..p.len()).filter(|&i| owned.is_none_or(|o| o[i])) {
            let body = solid.body[i];
            let Some(b) = self.bodies.get(body as usize) else { continue };
            let dynamic = b.motion == Motion::Dynamic;
            let (m, vi) = (p.mass[i], p.v[i]);
            let mut f = p.a[i] * m;
            if dynamic {
                for collider in &self.colliders {
                    collider.for_each_contact(&p.x[i], radius, |depth, n| f += spring(m, depth, n, vi));
                }
            }
            // Particles of other bodies closer than two contact radii, with the
            // lighter particle's spring; an elastic particle takes the reaction
            // (other rigid bodies sum their own side).
            for_each_neighbour(ctx.neighbours, i, &p.x[i], &p.x, |j, xij, r| {
                let other = solid.body[j];
                let elastic = p.phase[j] == Phase::Elastic;
                if other == body || other == NO_BODY || r >= 2.0 * radius || r <= 0.0 || !(dynamic || elastic) {
                    return;
                }
                let contact = spring(m.min(p.mass[j]), 2.0 * radius - r, xij / r, vi - p.v[j]);
                f += contact;
                if elastic {
                    reactions.push((j, -contact));
                }
            });
            if dynamic {
                let (force, torque) = &mut sums[body as usize];
                force.add(&f);
                torque.add(&(p.x[i] - b.x_cm).cross(&f));
            }
        }
        (BodySums { forces: sums, masses }, reactions)
    }

    /// The bodies' forces and torques (and masses) from the sums of this
    /// rank's particles (and, split over ranks, every other rank's, in one exchange).
    fn apply_sums(&mut self, mut sums: BodySums, split: Option<&mut Decomposition>) {
        if let Some(d) = split {
            let mut flat: Vec<i128> = sums.forces.iter().flat_map(|(f, t)| f.0.into_iter().chain(t.0)).collect();
            let forces = flat.len();
            flat.extend(sums.masses.iter().flatten());
            d.sum_exact_all(&mut flat);
            for (k, (f, t)) in sums.forces.iter_mut().enumerate() {
                f.0.copy_from_slice(&flat[6 * k..6 * k + 3]);
                t.0.copy_from_slice(&flat[6 * k + 3..6 * k + 6]);
            }
            if let Some(masses) = &mut sums.masses {
                masses.copy_from_slice(&flat[forces..]);
            }
        }
        for (b, (f, t)) in self.bodies.iter_mut().zip(sums.forces) {
            b.force = f.get();
            b.torque = t.get();
        }
        if let Some(masses) = sums.masses {
            for (b, m) in self.bodies.iter_mut().zip(masses.chunks_exact(MASS_SUMS)) {
                b.mass_kg = exact::unfixed(m[0]);
                b.inertia_body = Matrix3::from_iterator(m[1..].iter().map(|&v| exact::unfixed(v)));
                b.inertia_body_inverse = b.inertia_body.try_inverse().unwrap_or_else(Matrix3::zeros);
            }
        }
    }

    /// Mass and inertia from the particles' current masses (porous particles
    /// get heavier as they absorb, thesis 6.6), in fixed point per body
    /// ([`MASS_SUMS`] values: the mass, then the inertia's entries) over this
    /// rank's own particles. The reference point stays the dry centre of
    /// mass: the torque of the wet particles' weight about it tips an
    /// unevenly soaked body, while the shift of the true centre of mass is
    /// neglected in the inertia.
    fn mass_sums(&self, p: &Particles, solid: &crate::particles::SolidFields, owned: Option<&[bool]>) -> Vec<i128> {
        let mut sums = vec![0i128; MASS_SUMS * self.bodies.len()];
        for i in (0..p.len()).filter(|&i| owned.is_none_or(|o| o[i])) {
            let body = solid.body[i] as usize;
            if body >= self.bodies.len() {
                continue;
            }
            let sum = &mut sums[MASS_SUMS * body..MASS_SUMS * (body + 1)];
            sum[0] = sum[0].saturating_add(exact::fixed(p.mass[i]));
            for (s, &v) in sum[1..].iter_mut().zip(point_inertia(&solid.rest_offset[i], p.mass[i]).iter()) {
                *s = s.saturating_add(exact::fixed(v));
            }
        }
        sums
    }

    /// Advances every body by `dt` (Eq 4.9–4.10) and places its particles.
    fn advance(&mut self, dt: Real, particles: &mut Particles) {
        for b in &mut self.bodies {
            match b.motion {
                Motion::Static => {
                    b.v_cm = Vec3::zeros();
                    b.angular_velocity = Vec3::zeros();
                    b.angular_momentum = Vec3::zeros();
                }
                Motion::Kinematic => {
                    b.x_cm += b.v_cm * dt;
                    b.orientation = UnitQuaternion::from_scaled_axis(b.angular_velocity * dt) * b.orientation;
                    b.angular_momentum = b.inertia() * b.angular_velocity;
                }
                Motion::Dynamic => {
                    b.v_cm += b.force / b.mass_kg * dt;
                    b.x_cm += b.v_cm * dt;
                    b.angular_momentum += b.torque * dt;
                    // Rotate by the current ω, then ω from L and the new orientation.
                    b.orientation = UnitQuaternion::from_scaled_axis(b.angular_velocity * dt) * b.orientation;
                    b.angular_velocity = b.inertia_inverse() * b.angular_momentum;
                }
            }
        }
        self.place_particles(particles);
    }

    /// x = x_cm + R r′, v = v_cm + ω × R r′ for every body particle (each
    /// particle on its own, so in parallel).
    fn place_particles(&self, p: &mut Particles) {
        let Some(solid) = p.optional.solid.as_ref() else { return };
        let poses: Vec<(Vec3, Vec3, Vec3, Matrix3<Real>)> = self
            .bodies
            .iter()
            .map(|b| (b.x_cm, b.v_cm, b.angular_velocity, *b.orientation.to_rotation_matrix().matrix()))
            .collect();
        p.x.par_iter_mut()
            .zip(p.v.par_iter_mut())
            .zip(solid.body.par_iter())
            .zip(solid.rest_offset.par_iter())
            .for_each(|(((x, v), body), rest)| {
                if let Some((x_cm, v_cm, omega, rotation)) = poses.get(*body as usize) {
                    let r = rotation * rest;
                    *x = x_cm + r;
                    *v = v_cm + omega.cross(&r);
                }
            });
    }
}

/// Contact stiffness rate ω_c: the fastest speed of sound over h, as the fluid's pressure waves.
fn contact_rate(materials: &[Material]) -> Real {
    let fastest_sound = materials.iter().map(|m| m.speed_of_sound_m_s).fold(0.0, Real::max);
    let h = materials.iter().map(|m| m.smoothing_length_m).fold(0.0, Real::max);
    fastest_sound / h
}

impl Method for RigidBodiesBaraff1997 {
    const NAME: &'static str = "rigid_bodies_baraff1997";
    const SUMMARY: &'static str = "Rigid bodies: their particles' forces summed into a force and a torque, the body moved as one, contacts between bodies and walls (thesis 4.3; Eq 4.7–4.10).";
    /// No table: every rigid material has it; a body's motion comes with the body.
    type Params = NoTable;
    const USE: Use = Use { kinds: &[MaterialKind::Rigid], implied_for: &[], required_for: &[], has_table: false };

    const BODY_KEYS: Option<BodyKeys> = Some(BodyKeys::of::<RigidBodyKeys>());

    /// The scene's rigid bodies, numbered in its order (as the builder numbers
    /// their particles' `SolidFields::body`).
    fn build(ctx: &mut BuildContext) -> Option<Box<dyn Behaviour>> {
        let rate = contact_rate(ctx.materials);
        let starts: Vec<BodyStart> = ctx
            .bodies
            .iter()
            .filter(|b| ctx.materials[b.material as usize].phase == Phase::Rigid)
            .map(|b| {
                let keys = b.params::<RigidBodyKeys>().cloned().unwrap_or_default();
                BodyStart { motion: keys.motion, velocity: b.velocity, angular_velocity: keys.angular_velocity_rad_s.vec() }
            })
            .collect();
        Self::from_particles(ctx.particles, &starts, ctx.colliders.to_vec(), ctx.spacing_m, rate)
            .map(|b| Box::new(b) as Box<dyn Behaviour>)
    }
}

impl Behaviour for RigidBodiesBaraff1997 {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    /// The contact rate follows the speed of sound; the bodies keep their state.
    fn update_parameters(&mut self, materials: &[Material]) {
        self.contact_rate = contact_rate(materials);
    }

    /// Every rank moves every body from the sums over all ranks' particles,
    /// porous bodies with their masses.
    fn decomposes(&self) -> bool {
        true
    }

    fn stages(&self) -> &'static [Stage] {
        &[Stage::Clusters, Stage::Integrate]
    }

    fn run(&mut self, stage: Stage, ctx: &mut StepContext) {
        if stage == Stage::Clusters {
            let (sums, reactions) = self.sum_forces(ctx);
            self.apply_sums(sums, ctx.decomposition.as_deref_mut());
            let p = &mut *ctx.particles;
            for (j, f) in reactions {
                p.a[j] += f / p.mass[j];
            }
        }
    }

    fn after_integrate(&mut self, dt: Real, ctx: &mut StepContext) {
        let particles = &mut *ctx.particles;
        self.advance(dt, particles);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::{NewParticle, Phase};

    fn cube(n: usize, spacing: Real) -> Particles {
        let mut p = Particles::default();
        for a in 0..n {
            for b in 0..n {
                for c in 0..n {
                    p.push(NewParticle {
                        x: Vec3::new(a as Real, b as Real, c as Real) * spacing + Vec3::new(0.3, 0.1, -0.2),
                        v: Vec3::zeros(),
                        mass: 1.0 + (a + 2 * b) as Real * 0.1,
                        h: 1.55 * spacing,
                        rest_density: 500.0,
                        material: 0,
                        phase: Phase::Rigid,
                    });
                }
            }
        }
        p.solid_mut().body.iter_mut().for_each(|b| *b = 0);
        p
    }

    #[test]
    fn particles_start_with_the_body_velocity_field() {
        let mut p = cube(3, 0.1);
        let start = BodyStart {
            motion: Motion::Dynamic,
            velocity: Vec3::new(1.0, 0.0, 0.0),
            angular_velocity: Vec3::new(0.0, 0.0, 2.0),
        };
        let rigid = RigidBodiesBaraff1997::from_particles(&mut p, &[start], vec![], 0.1, 100.0).unwrap();
        let b = &rigid.bodies[0];
        // Σ m v = M v_cm and Σ m r × v = I ω = L.
        let (mut momentum, mut angular) = (Vec3::zeros(), Vec3::zeros());
        for i in 0..p.len() {
            momentum += p.v[i] * p.mass[i];
            angular += (p.x[i] - b.x_cm).cross(&(p.v[i] * p.mass[i]));
        }
        assert!((momentum - b.v_cm * b.mass_kg).norm() < 1e-12);
        assert!((angular - b.angular_momentum).norm() < 1e-12 * b.angular_momentum.norm());
    }

    #[test]
    fn free_rotation_keeps_angular_momentum_and_shape() {
        let mut p = cube(3, 0.1);
        let start =
            BodyStart { motion: Motion::Dynamic, velocity: Vec3::zeros(), angular_velocity: Vec3::new(1.0, 2.0, 0.5) };
        let mut rigid = RigidBodiesBaraff1997::from_particles(&mut p, &[start], vec![], 0.1, 100.0).unwrap();
        let d01 = (p.x[0] - p.x[13]).norm();
        let l0 = rigid.momenta().1;
        for _ in 0..1000 {
            rigid.advance(1e-3, &mut p);
        }
        let l = rigid.momenta().1;
        assert!((l - l0).norm() / l0.norm() < 1e-12, "L drifted {:e}", (l - l0).norm() / l0.norm());
        assert!(((p.x[0] - p.x[13]).norm() - d01).abs() < 1e-12, "the body deformed");
    }
}
