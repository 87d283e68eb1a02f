//! The scene's domain: the box everything of a scene starts in (particles, wall
//! particles, jet nozzles, control keyframes), grown by its own largest extent
//! on every side, so a body can fall, splash and spread well outside where it
//! started and still be inside. Inputs from outside (control particles from other
//! nodes) are refused beyond it, and the hard-case validations count particles
//! that leave it.

use crate::{Real, Vec3};

/// An axis-aligned box (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Domain {
    pub min: Vec3,
    pub max: Vec3,
}

impl Domain {
    /// The box around `points`, grown by its largest extent (at least 1 m) on every side.
    pub fn around(points: impl IntoIterator<Item = Vec3>) -> Self {
        let mut min = Vec3::repeat(Real::INFINITY);
        let mut max = Vec3::repeat(Real::NEG_INFINITY);
        for p in points {
            min = min.inf(&p);
            max = max.sup(&p);
        }
        if min.x > max.x {
            (min, max) = (Vec3::zeros(), Vec3::zeros());
        }
        let margin = (max - min).max().max(1.0);
        Self { min: min.add_scalar(-margin), max: max.add_scalar(margin) }
    }

    pub fn contains(&self, p: &Vec3) -> bool {
        (0..3).all(|k| p[k] >= self.min[k] && p[k] <= self.max[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_domain_holds_the_scene_with_a_margin_and_refuses_far_points() {
        let d = Domain::around([Vec3::new(0.0, 0.0, 0.0), Vec3::new(2.0, 1.0, 0.5)]);
        assert_eq!(d.min, Vec3::new(-2.0, -2.0, -2.0));
        assert_eq!(d.max, Vec3::new(4.0, 3.0, 2.5));
        assert!(d.contains(&Vec3::new(3.9, -1.9, 0.0)));
        assert!(!d.contains(&Vec3::new(1e30, 0.0, 0.0)));
        assert!(!d.contains(&Vec3::new(Real::NAN, 0.0, 0.0)));
        let small = Domain::around([Vec3::new(0.1, 0.1, 0.1)]);
        assert_eq!(small.max - small.min, Vec3::repeat(2.0), "at least 1 m on every side");
    }
}
