//! Analytic colliders: the last guard after the boundary particles, for a
//! particle that got through a wall anyway (for example after a violent impact).
//! They project the position back and remove the velocity into the surface;
//! they are not how walls act on the fluid.

use crate::{Real, Vec3};
use serde::{Deserialize, Serialize};

/// An analytic shape that keeps particles on one side of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Collider {
    /// Keeps particles inside the box [min, max]; with `open_top` the +y side is open.
    Container {
        min: [Real; 3],
        max: [Real; 3],
        #[serde(default)]
        open_top: bool,
    },
    /// Keeps particles outside a sphere.
    Sphere { centre: [Real; 3], radius_m: Real },
    /// Keeps particles on the side of the plane the normal points to.
    Plane { point: [Real; 3], normal: [Real; 3] },
    /// A funnel: a conical wall about the vertical axis through `outlet`, from
    /// the outlet circle (radius `outlet_radius_m`, at the outlet's height) up to
    /// the rim (radius `rim_radius_m`, `height_m` higher), `thickness_m` thick
    /// about that surface, with rounded edges. Keeps particles out of the wall,
    /// on whichever side they are.
    Funnel { outlet: [Real; 3], outlet_radius_m: Real, rim_radius_m: Real, height_m: Real, thickness_m: Real },
}

/// The funnel's wall in the half-plane (distance from the axis, height) of a
/// point: the closest point of the wall's mid-surface, the unit normal from
/// there to the point (3-D), and the distance. Also the body shape `funnel`.
pub(crate) fn funnel_nearest(
    x: &Vec3,
    outlet: &[Real; 3],
    outlet_radius: Real,
    rim_radius: Real,
    height: Real,
) -> (Vec3, Vec3, Real) {
    let axis = Vec3::new(outlet[0], 0.0, outlet[2]);
    let flat = Vec3::new(x.x, 0.0, x.z) - axis;
    let rho = flat.norm();
    let radial = if rho > 0.0 { flat / rho } else { Vec3::x() };
    // The mid-surface generator from (outlet_radius, 0) to (rim_radius, height), as (ρ, y − y_outlet).
    let (a, b) = ([outlet_radius, 0.0], [rim_radius, height]);
    let p = [rho, x.y - outlet[1]];
    let ab = [b[0] - a[0], b[1] - a[1]];
    let t = (((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / (ab[0] * ab[0] + ab[1] * ab[1])).clamp(0.0, 1.0);
    let q = [a[0] + t * ab[0], a[1] + t * ab[1]];
    let d = [p[0] - q[0], p[1] - q[1]];
    let distance = d[0].hypot(d[1]);
    // On the surface itself: the inner normal (towards the axis, upwards).
    let n2 = if distance > 0.0 { [d[0] / distance, d[1] / distance] } else { [-ab[1], ab[0]] };
    let n2_len = n2[0].hypot(n2[1]);
    let nearest = axis + radial * q[0] + Vec3::y() * (q[1] + outlet[1]);
    let normal = (radial * n2[0] + Vec3::y() * n2[1]) / n2_len;
    (nearest, normal, distance)
}

impl Collider {
    /// Pushes `x` back to the allowed side and removes the normal velocity into
    /// the surface. Returns true when the particle had to be corrected.
    #[inline]
    pub fn enforce(&self, x: &mut Vec3, v: &mut Vec3) -> bool {
        match self {
            Collider::Container { min, max, open_top } => {
                let mut hit = false;
                for a in 0..3 {
                    if x[a] < min[a] {
                        x[a] = min[a];
                        v[a] = v[a].max(0.0);
                        hit = true;
                    }
                    if x[a] > max[a] && !(a == 1 && *open_top) {
                        x[a] = max[a];
                        v[a] = v[a].min(0.0);
                        hit = true;
                    }
                }
                hit
            }
            Collider::Sphere { centre, radius_m } => {
                let c = Vec3::from(*centre);
                let d = *x - c;
                let r = d.norm();
                if r >= *radius_m {
                    return false;
                }
                let n = if r > 0.0 { d / r } else { Vec3::y() };
                *x = c + n * *radius_m;
                let vn = v.dot(&n);
                if vn < 0.0 {
                    *v -= n * vn;
                }
                true
            }
            Collider::Plane { point, normal } => {
                let n = Vec3::from(*normal).normalize();
                let depth = (*x - Vec3::from(*point)).dot(&n);
                if depth >= 0.0 {
                    return false;
                }
                *x -= n * depth;
                let vn = v.dot(&n);
                if vn < 0.0 {
                    *v -= n * vn;
                }
                true
            }
            Collider::Funnel { outlet, outlet_radius_m, rim_radius_m, height_m, thickness_m } => {
                let (nearest, n, distance) = funnel_nearest(x, outlet, *outlet_radius_m, *rim_radius_m, *height_m);
                let half = 0.5 * thickness_m;
                if distance >= half {
                    return false;
                }
                *x = nearest + n * half;
                let vn = v.dot(&n);
                if vn < 0.0 {
                    *v -= n * vn;
                }
                true
            }
        }
    }
}

impl Collider {
    /// Calls `contact(depth, normal)` for every surface a sphere of `radius` at `x`
    /// penetrates (depth > 0, normal pointing to the allowed side). Solid bodies
    /// turn these into contact forces on the whole body instead of moving particles.
    pub fn for_each_contact(&self, x: &Vec3, radius: Real, mut contact: impl FnMut(Real, Vec3)) {
        match self {
            Collider::Container { min, max, open_top } => {
                for a in 0..3 {
                    let below = min[a] + radius - x[a];
                    if below > 0.0 {
                        contact(below, Vec3::ith(a, 1.0));
                    }
                    let above = x[a] - (max[a] - radius);
                    if above > 0.0 && !(a == 1 && *open_top) {
                        contact(above, Vec3::ith(a, -1.0));
                    }
                }
            }
            Collider::Sphere { centre, radius_m } => {
                let d = *x - Vec3::from(*centre);
                let r = d.norm();
                let depth = radius_m + radius - r;
                if depth > 0.0 {
                    contact(depth, if r > 0.0 { d / r } else { Vec3::y() });
                }
            }
            Collider::Plane { point, normal } => {
                let n = Vec3::from(*normal).normalize();
                let depth = radius - (*x - Vec3::from(*point)).dot(&n);
                if depth > 0.0 {
                    contact(depth, n);
                }
            }
            Collider::Funnel { outlet, outlet_radius_m, rim_radius_m, height_m, thickness_m } => {
                let (_, n, distance) = funnel_nearest(x, outlet, *outlet_radius_m, *rim_radius_m, *height_m);
                let depth = 0.5 * thickness_m + radius - distance;
                if depth > 0.0 {
                    contact(depth, n);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn container_projects_and_stops_outward_motion() {
        let c = Collider::Container { min: [0.0; 3], max: [1.0; 3], open_top: true };
        let (mut x, mut v) = (Vec3::new(-0.1, 2.0, 0.5), Vec3::new(-1.0, 1.0, 0.3));
        assert!(c.enforce(&mut x, &mut v));
        assert_eq!(x, Vec3::new(0.0, 2.0, 0.5));
        assert_eq!(v, Vec3::new(0.0, 1.0, 0.3));
    }

    #[test]
    fn contacts_report_depth_and_outward_normal() {
        let c = Collider::Container { min: [0.0; 3], max: [1.0; 3], open_top: true };
        let mut seen = Vec::new();
        c.for_each_contact(&Vec3::new(0.01, 0.02, 0.5), 0.05, |d, n| seen.push((d, n)));
        assert_eq!(seen.len(), 2);
        assert!((seen[0].0 - 0.04).abs() < 1e-12 && seen[0].1 == Vec3::x());
        assert!((seen[1].0 - 0.03).abs() < 1e-12 && seen[1].1 == Vec3::y());
        let mut none = 0;
        c.for_each_contact(&Vec3::new(0.5, 5.0, 0.5), 0.05, |_, _| none += 1);
        assert_eq!(none, 0, "open top");
    }

    #[test]
    fn funnel_keeps_particles_out_of_its_wall_on_either_side() {
        // Outlet radius 0.05 at y = 0, rim radius 0.25 at y = 0.2: a 45° wall.
        let c = Collider::Funnel {
            outlet: [0.0; 3],
            outlet_radius_m: 0.05,
            rim_radius_m: 0.25,
            height_m: 0.2,
            thickness_m: 0.02,
        };
        let s = std::f64::consts::FRAC_1_SQRT_2 as Real;
        // Just inside the wall from the funnel's inside, moving outwards and down.
        let (mut x, mut v) = (Vec3::new(0.15 - 0.005 * s, 0.1 + 0.005 * s, 0.0), Vec3::new(1.0, -1.0, 0.0));
        assert!(c.enforce(&mut x, &mut v));
        let inner = Vec3::new(0.15 - 0.01 * s, 0.1 + 0.01 * s, 0.0);
        assert!((x - inner).norm() < 1e-12, "{x}");
        assert!(v.norm() < 1e-12, "the velocity into the wall goes: {v}");
        // From outside it is pushed outwards; through the outlet and far away nothing happens.
        let (mut x, mut v) = (Vec3::new(0.0, 0.1 - 0.005 * s, 0.15 + 0.005 * s), Vec3::zeros());
        assert!(c.enforce(&mut x, &mut v) && x.z > 0.15);
        for free in [Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.1, 0.15, 0.0), Vec3::new(0.5, 0.1, 0.0)] {
            let (mut x, mut v) = (free, Vec3::zeros());
            assert!(!c.enforce(&mut x, &mut v), "{free} is not in the wall");
        }
        let mut contacts = 0;
        c.for_each_contact(&Vec3::new(0.14, 0.11, 0.0), 0.01, |d, n| {
            assert!(d > 0.0 && n.x < 0.0 && n.y > 0.0);
            contacts += 1;
        });
        assert_eq!(contacts, 1);
    }

    #[test]
    fn sphere_pushes_out() {
        let c = Collider::Sphere { centre: [0.0; 3], radius_m: 1.0 };
        let (mut x, mut v) = (Vec3::new(0.5, 0.0, 0.0), Vec3::new(-1.0, 0.0, 0.0));
        assert!(c.enforce(&mut x, &mut v));
        assert!((x.norm() - 1.0).abs() < 1e-12 && v.x == 0.0);
    }
}
