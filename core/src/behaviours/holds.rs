//! Held particles of elastic and cloth bodies. A body's `pinned` shapes hold
//! their particles where they are; its `grips` move theirs rigidly, like
//! kinematic rigid bodies: translation at `velocity_m_s` and rotation at
//! `angular_velocity_rad_s` about the grip's centre, for `duration_s` (then
//! they hold still), as the two hands that wring a wet cloth in thesis
//! Fig 6.8 (bottom). A held particle feels no force; its position and velocity
//! are the grip's at the end of each step.

use super::BuildContext;
use crate::geometry::shapes::Shape;
use crate::params::ranges::{Finite3, Positive, Ranged};
use crate::particles::{Particles, Phase};
use crate::{Real, Vec3};
use nalgebra::{Rotation3, Unit};
use serde::{Deserialize, Serialize};

/// The holds' keys on an elastic or cloth `[[bodies]]` table.
#[derive(Clone, Debug, Default, Deserialize, Serialize, crate::params::live::Described)]
#[serde(default, deny_unknown_fields)]
pub struct HoldKeys {
    /// Particles inside any of these shapes are held in place.
    pub pinned: Vec<Shape>,
    /// Particles inside a grip's shape move with it (a rigid motion, like a
    /// kinematic body); the first pin or grip that contains a particle holds it.
    pub grips: Vec<GripSpec>,
}

/// `grips = [{ shape, velocity_m_s, angular_velocity_rad_s, centre, duration_s }]`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GripSpec {
    pub shape: Shape,
    /// Velocity of the grip's centre (m/s). Default 0.
    #[serde(default)]
    pub velocity_m_s: Finite3,
    /// Angular velocity about the centre (rad/s). Default 0.
    #[serde(default)]
    pub angular_velocity_rad_s: Finite3,
    /// Centre of rotation at t = 0 (m). Default: the centroid of the particles it holds.
    #[serde(default)]
    pub centre: Option<Finite3>,
    /// How long it moves (s), > 0; then it holds still. Default: the whole run.
    #[serde(default)]
    pub duration_s: Option<Ranged<Positive>>,
}

impl HoldKeys {
    /// The pins, then the grips, each with its motion and its centre if the scene gives one.
    fn motions(&self) -> impl Iterator<Item = (&Shape, GripMotion, Option<Vec3>)> {
        let pins = self.pinned.iter().map(|shape| (shape, GripMotion::pin(), None));
        let grips = self.grips.iter().map(|g| {
            let motion = GripMotion {
                centre: Vec3::zeros(),
                velocity: g.velocity_m_s.vec(),
                angular_velocity: g.angular_velocity_rad_s.vec(),
                duration_s: g.duration_s.map_or(Real::INFINITY, |d| d.get()),
            };
            (&g.shape, motion, g.centre.map(|c| c.vec()))
        });
        pins.chain(grips)
    }
}

/// The rigid motion of one grip from its rest placement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GripMotion {
    /// Centre of rotation at t = 0 (m).
    pub centre: Vec3,
    pub velocity: Vec3,
    pub angular_velocity: Vec3,
    /// How long it moves (s); afterwards it holds still.
    pub duration_s: Real,
}

impl GripMotion {
    /// A grip that holds its particles where they are.
    pub fn pin() -> Self {
        Self { centre: Vec3::zeros(), velocity: Vec3::zeros(), angular_velocity: Vec3::zeros(), duration_s: 0.0 }
    }

    /// Position and velocity at time `t` of the point that was at `rest` at t = 0.
    pub fn place(&self, rest: Vec3, t: Real) -> (Vec3, Vec3) {
        let moving = t.clamp(0.0, self.duration_s);
        let centre = self.centre + self.velocity * moving;
        let turned = self.angular_velocity * moving;
        let arm = match Unit::try_new_and_get(turned, 1e-300) {
            Some((axis, angle)) => Rotation3::from_axis_angle(&axis, angle) * (rest - self.centre),
            None => rest - self.centre,
        };
        let x = centre + arm;
        let v = if t < self.duration_s { self.velocity + self.angular_velocity.cross(&arm) } else { Vec3::zeros() };
        (x, v)
    }
}

/// Which grip holds a particle, and where the particle was at rest.
#[derive(Clone, Copy, Debug)]
struct Hold {
    grip: u16,
    rest: Vec3,
}

/// The held particles of a scene, by id.
#[derive(Clone, Debug, Default)]
pub struct Holds {
    by_id: Vec<Option<Hold>>,
    grips: Vec<GripMotion>,
}

impl Holds {
    /// `held`: (particle id, grip index, rest position) for every held particle.
    pub fn new(held: &[(u32, u16, Vec3)], grips: Vec<GripMotion>) -> Self {
        let ids = held.iter().map(|&(id, _, _)| id as usize + 1).max().unwrap_or(0);
        let mut by_id = vec![None; ids];
        for &(id, grip, rest) in held {
            by_id[id as usize] = Some(Hold { grip, rest });
        }
        Self { by_id, grips }
    }

    /// The holds of the bodies of `phase` ([`HoldKeys`] on their scene tables).
    pub fn of_phase(ctx: &BuildContext, phase: Phase) -> Self {
        let mut grips: Vec<(GripMotion, Option<Vec3>)> = Vec::new();
        // Per scene body, its holds' shapes and the index of its first grip.
        let mut of_body: Vec<Option<(Vec<&Shape>, usize)>> = Vec::with_capacity(ctx.bodies.len());
        for body in ctx.bodies {
            let keys = body.params::<HoldKeys>().filter(|_| ctx.materials[body.material as usize].phase == phase);
            of_body.push(keys.map(|keys| {
                let first = grips.len();
                let shapes = keys.motions().map(|(shape, motion, centre)| {
                    grips.push((motion, centre));
                    shape
                });
                (shapes.collect(), first)
            }));
        }
        let p = &*ctx.particles;
        let mut held: Vec<(u32, u16, Vec3)> = Vec::new();
        for i in 0..p.len() {
            let Some((shapes, first)) = &of_body[ctx.body_of_particle[i] as usize] else { continue };
            if let Some(k) = shapes.iter().position(|shape| shape.contains(&p.x[i])) {
                held.push((p.id[i], (first + k) as u16, p.x[i]));
            }
        }
        Self::new(&held, centred(grips, &held))
    }

    /// Whether particle `id` is held.
    #[inline]
    pub fn holds(&self, id: u32) -> bool {
        self.by_id.get(id as usize).is_some_and(|h| h.is_some())
    }

    /// Puts every held particle of `phase` where its grip has it at time `t`.
    pub fn place(&self, p: &mut Particles, t: Real, phase: Phase) {
        if self.by_id.is_empty() {
            return;
        }
        for i in 0..p.len() {
            let Some(Some(hold)) = self.by_id.get(p.id[i] as usize) else { continue };
            if p.phase[i] == phase {
                (p.x[i], p.v[i]) = self.grips[hold.grip as usize].place(hold.rest, t);
            }
        }
    }
}

/// The grips' motions, each centred where its scene says or else on the
/// centroid of the particles it holds.
fn centred(grips: Vec<(GripMotion, Option<Vec3>)>, held: &[(u32, u16, Vec3)]) -> Vec<GripMotion> {
    grips
        .into_iter()
        .enumerate()
        .map(|(k, (mut motion, centre))| {
            motion.centre = centre.unwrap_or_else(|| {
                let mine: Vec<Vec3> = held.iter().filter(|h| h.1 as usize == k).map(|h| h.2).collect();
                mine.iter().sum::<Vec3>() / mine.len().max(1) as Real
            });
            motion
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_grip_turns_and_moves_its_points_rigidly_then_stops() {
        let grip = GripMotion {
            centre: Vec3::new(1.0, 0.0, 0.0),
            velocity: Vec3::new(0.0, 0.1, 0.0),
            angular_velocity: Vec3::new(std::f64::consts::PI as Real, 0.0, 0.0),
            duration_s: 1.0,
        };
        let rest = Vec3::new(1.0, 0.0, 0.2);
        // Half a turn about x in 1 s, 0.1 m up.
        let (x, v) = grip.place(rest, 1.0);
        assert!((x - Vec3::new(1.0, 0.1, -0.2)).norm() < 1e-12, "{x}");
        assert_eq!(v, Vec3::zeros(), "stopped at the end of its motion");
        let (x_half, v_half) = grip.place(rest, 0.5);
        assert!((x_half - Vec3::new(1.0, 0.05 - 0.2, 0.0)).norm() < 1e-12, "{x_half}");
        // v = v_c + ω × arm, arm = (0, −0.2, 0): ω × arm = (0, 0, −0.2π).
        assert!((v_half - Vec3::new(0.0, 0.1, -0.2 * std::f64::consts::PI as Real)).norm() < 1e-12);
        assert_eq!(grip.place(rest, 2.0).0, x, "holds still afterwards");
        assert_eq!(GripMotion::pin().place(rest, 3.0), (rest, Vec3::zeros()));
    }

    /// A cloth strip along x, its left edge in a grip that rises 0.1 m in 0.5 s
    /// turning a quarter about x, its right edge pinned; checked 0.2 s after
    /// the grip stopped.
    #[test]
    fn gripped_cloth_goes_with_the_grip_and_pinned_cloth_stays() {
        let text = r#"
name = "t"
[solver]
particle_spacing_m = 0.02
[materials.cloth]
kind = "cloth"
[[bodies]]
material = "cloth"
shape = { sheet = { corner = [0.0, 0.5, -0.05], edge_u = [0.3, 0.0, 0.0], edge_v = [0.0, 0.0, 0.1] } }
pinned = [{ box = { min = [0.29, 0.4, -0.1], max = [0.31, 0.6, 0.1] } }]
grips = [{ shape = { box = { min = [-0.01, 0.4, -0.1], max = [0.01, 0.6, 0.1] } }, velocity_m_s = [0.0, 0.2, 0.0], angular_velocity_rad_s = [3.14159265358979, 0.0, 0.0], duration_s = 0.5 }]
"#;
        let mut sim = crate::Scene::parse(text, "t").unwrap().instantiate().unwrap();
        let start: Vec<(u32, Vec3)> = sim.particles.id.iter().copied().zip(sim.particles.x.iter().copied()).collect();
        while sim.time_s() < 0.7 {
            sim.step().unwrap();
        }
        let p = &sim.particles;
        let (mut gripped, mut pinned) = (0, 0);
        for &(id, x0) in &start {
            let x = p.x[p.id.iter().position(|&i| i == id).unwrap()];
            if x0.x < 0.01 {
                // Centre (0, 0.5, 0) rises to 0.6; a quarter turn about x takes (y, z) to (−z, y).
                let expected = Vec3::new(x0.x, 0.6 - x0.z, x0.y - 0.5);
                assert!(
                    (x - expected).norm() < 1e-9,
                    "gripped particle at {:?}, expected {:?} (from {:?})",
                    x.as_slice(),
                    expected.as_slice(),
                    x0.as_slice()
                );
                gripped += 1;
            } else if x0.x > 0.29 {
                assert_eq!(x, x0, "pinned particle moved");
                pinned += 1;
            }
        }
        assert!(gripped >= 5 && pinned >= 5, "{gripped} gripped, {pinned} pinned");
    }
}
