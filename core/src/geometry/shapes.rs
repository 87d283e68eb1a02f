//! Shapes of the scene file: what bodies are filled with, what holds, regions
//! and sources cover (`shape = { box = { min, max } }`).

use crate::geometry::colliders::funnel_nearest;
use crate::params::ranges::{Finite3, Positive, Ranged};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Shape {
    /// Axis-aligned box [min, max] (m).
    Box { min: Finite3, max: Finite3 },
    /// Ball (m).
    Sphere { centre: Finite3, radius_m: Ranged<Positive> },
    /// A flat sheet of one particle layer: the parallelogram corner + s·edge_u + t·edge_v (m).
    Sheet { corner: Finite3, edge_u: Finite3, edge_v: Finite3 },
    /// The lower half of a spherical shell, open at the top: outer radius and wall thickness (m).
    Bowl { centre: Finite3, radius_m: Ranged<Positive>, thickness_m: Ranged<Positive> },
    /// A funnel's wall (the collider `funnel` filled): a conical shell about the
    /// vertical axis through `outlet`, from the outlet circle up to the rim circle
    /// `height_m` higher, `thickness_m` thick about that surface (m).
    Funnel {
        outlet: Finite3,
        outlet_radius_m: Ranged<Positive>,
        rim_radius_m: Ranged<Positive>,
        height_m: Ranged<Positive>,
        thickness_m: Ranged<Positive>,
    },
}

impl Shape {
    /// Corners of an axis-aligned box around the shape: the lattice a filled shape is cut from.
    pub fn bounding_box(&self) -> (crate::Vec3, crate::Vec3) {
        use crate::Vec3;
        match self {
            Shape::Box { min, max } => (min.vec(), max.vec()),
            Shape::Sphere { centre, radius_m: r } | Shape::Bowl { centre, radius_m: r, .. } => {
                (centre.vec() - Vec3::repeat(r.get()), centre.vec() + Vec3::repeat(r.get()))
            }
            Shape::Sheet { corner, edge_u, edge_v } => {
                let corners =
                    [Vec3::zeros(), edge_u.vec(), edge_v.vec(), edge_u.vec() + edge_v.vec()].map(|d| corner.vec() + d);
                let min = corners.iter().fold(corners[0], |m, c| m.inf(c));
                let max = corners.iter().fold(corners[0], |m, c| m.sup(c));
                (min, max)
            }
            Shape::Funnel { outlet, outlet_radius_m, rim_radius_m, height_m, thickness_m } => {
                let t = thickness_m.get();
                let reach = outlet_radius_m.get().max(rim_radius_m.get()) + t;
                (outlet.vec() - Vec3::new(reach, t, reach), outlet.vec() + Vec3::new(reach, height_m.get() + t, reach))
            }
        }
    }

    pub fn contains(&self, x: &crate::Vec3) -> bool {
        match self {
            Shape::Box { min, max } => (0..3).all(|a| x[a] >= min.0[a] && x[a] <= max.0[a]),
            Shape::Sphere { centre, radius_m } => (x - centre.vec()).norm() <= radius_m.get(),
            Shape::Sheet { .. } => false,
            Shape::Bowl { centre, radius_m, thickness_m } => {
                let d = (x - centre.vec()).norm();
                x.y <= centre.0[1] && d <= radius_m.get() && d >= radius_m.get() - thickness_m.get()
            }
            Shape::Funnel { outlet, outlet_radius_m, rim_radius_m, height_m, thickness_m } => {
                let (_, _, distance) =
                    funnel_nearest(x, &outlet.0, outlet_radius_m.get(), rim_radius_m.get(), height_m.get());
                distance <= 0.5 * thickness_m.get()
            }
        }
    }
}
