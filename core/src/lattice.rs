//! Regular lattice sampling of shapes into particle positions, and the lattice
//! kernel sums used to calibrate particle mass and boundary volume.

use crate::kernels::Kernel;
use crate::{Real, Vec3};

/// Cell-centred lattice points of spacing `dx` filling the box [min, max]:
/// the first layer sits dx/2 inside each face, so a filled box meets a wall
/// sampled dx/2 outside the same face at exactly one spacing.
pub fn fill_box(min: Vec3, max: Vec3, dx: Real) -> Vec<Vec3> {
    let n = counts(max - min, dx);
    let mut out = Vec::with_capacity(n[0] * n[1] * n[2]);
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                out.push(min + Vec3::new(i as Real + 0.5, j as Real + 0.5, k as Real + 0.5) * dx);
            }
        }
    }
    out
}

/// Lattice points of spacing `dx` on the shell of the box [min − dx/2, max + dx/2]:
/// one layer of wall particles dx/2 outside each face of [min, max]. With
/// `open_top` the +y face is left out. No point appears twice on edges.
pub fn box_shell(min: Vec3, max: Vec3, dx: Real, open_top: bool) -> Vec<Vec3> {
    // The shell spans (max − min) + dx: n + 1 spacings for n cells inside.
    let n = counts(max - min, dx).map(|c| c + 1);
    let origin = min - Vec3::repeat(0.5 * dx);
    let mut out = Vec::new();
    for i in 0..=n[0] {
        for j in 0..=n[1] {
            for k in 0..=n[2] {
                let on_x = i == 0 || i == n[0];
                let on_y_bottom = j == 0;
                let on_y_top = j == n[1];
                let on_z = k == 0 || k == n[2];
                let on_shell = on_x || on_y_bottom || on_z || (on_y_top && !open_top);
                if !on_shell || (open_top && on_y_top && !(on_x || on_z)) {
                    continue;
                }
                out.push(origin + Vec3::new(i as Real, j as Real, k as Real) * dx);
            }
        }
    }
    out
}

/// Number of cells of size `dx` along each side (rounded to the nearest integer, at least 1).
pub fn counts(size: Vec3, dx: Real) -> [usize; 3] {
    [0, 1, 2].map(|a| ((size[a] / dx).round() as usize).max(1))
}

/// The lattice points (in units of dx) within reach of a kernel of support h,
/// the origin included: a cube, or with `planar` its y = 0 layer.
fn lattice_points(dx: Real, h: Real, planar: bool) -> impl Iterator<Item = Vec3> {
    let n = (h / dx).ceil() as i32 + 1;
    let layers = if planar { 0..=0 } else { -n..=n };
    (-n..=n).flat_map(move |i| {
        layers.clone().flat_map(move |j| (-n..=n).map(move |k| Vec3::new(i as Real, j as Real, k as Real)))
    })
}

/// Neighbours of a point inside an infinite cubic lattice of spacing dx:
/// the other lattice points closer than h.
pub fn lattice_neighbour_count(dx: Real, h: Real) -> usize {
    lattice_points(dx, h, false).filter(|p| p.norm() > 0.0 && p.norm() * dx < h).count()
}

/// Σ_j W(|x_j|, h) over an infinite cubic lattice of spacing dx, including the origin:
/// the raw SPH density of a particle of unit mass in the interior of a lattice.
pub fn lattice_kernel_sum<K: Kernel>(dx: Real, h: Real) -> Real {
    let kernel = K::new(h);
    lattice_points(dx, h, false).map(|p| kernel.w(p.norm() * dx)).fold(0.0, |sum, w| sum + w)
}

/// Σ_k W(|x_k|, h) over an infinite square lattice of spacing dx in a plane,
/// including the origin: what one flat wall layer sees of itself.
pub fn planar_kernel_sum<K: Kernel>(dx: Real, h: Real) -> Real {
    let kernel = K::new(h);
    lattice_points(dx, h, true).map(|p| kernel.w(p.norm() * dx)).fold(0.0, |sum, w| sum + w)
}

/// How well the discrete gradient Σ_j V ∇W(x_i − x_j) reproduces the gradient of
/// a linear field on an infinite cubic lattice of spacing dx with particle volume
/// `volume` (1 means exact): −Σ_j V (x_j − x_i)_y ∂W/∂y_i. The Spiky kernel at
/// h = 1.55 dx gives 0.774: its discrete pressure gradient is 23 % short.
pub fn lattice_gradient_normalisation<K: Kernel>(dx: Real, h: Real, volume: Real) -> Real {
    let kernel = K::new(h);
    let sum = lattice_points(dx, h, false)
        .map(|p| {
            let xij = -p * dx;
            // (x_j − x_i)_y ∂W/∂y_i with x_j − x_i = −x_ij
            -xij.y * kernel.gradient(&xij, xij.norm()).y
        })
        .fold(0.0, |sum, term| sum + term);
    volume * sum
}

/// Σ_j |∇W(x_j, h)|² over an infinite cubic lattice of spacing dx (the origin
/// adds nothing): with m² it is a sampled particle's own share of the DFSPH
/// diagonal (BK17's 1/α).
pub fn lattice_gradient_square_sum<K: Kernel>(dx: Real, h: Real) -> Real {
    let kernel = K::new(h);
    lattice_points(dx, h, false)
        .map(|p| kernel.gradient(&(p * dx), p.norm() * dx).norm_squared())
        .fold(0.0, |sum, term| sum + term)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gradient_normalisation_matches_the_measured_deficit() {
        use crate::kernels::{Poly6, Spiky};
        let dx = 0.025;
        let h = 1.55 * dx;
        let volume = 1.0 / lattice_kernel_sum::<Poly6>(dx, h);
        let spiky = lattice_gradient_normalisation::<Spiky>(dx, h, volume);
        assert!((spiky - 0.774).abs() < 1e-3, "{spiky}");
        // With many neighbours the discrete gradient converges to the continuous one.
        let wide =
            lattice_gradient_normalisation::<Spiky>(dx, 4.0 * dx, 1.0 / lattice_kernel_sum::<Poly6>(dx, 4.0 * dx));
        assert!((wide - 1.0).abs() < 0.02, "{wide}");
    }

    #[test]
    fn fill_box_counts_match_volume() {
        let p = fill_box(Vec3::zeros(), Vec3::new(0.5, 1.0, 0.5), 0.025);
        assert_eq!(p.len(), 20 * 40 * 20);
        assert!((p[0] - Vec3::repeat(0.0125)).norm() < 1e-12);
    }

    #[test]
    fn box_shell_has_no_duplicates() {
        let p = box_shell(Vec3::zeros(), Vec3::new(0.1, 0.1, 0.1), 0.025, false);
        // 4 cells inside: 6 points per side on the shell, 4 inside.
        assert_eq!(p.len(), 216 - 64);
        let open = box_shell(Vec3::zeros(), Vec3::new(0.1, 0.1, 0.1), 0.025, true);
        assert_eq!(open.len(), 216 - 64 - 16);
        // The walls sit half a spacing outside the box on both sides.
        let max_x = p.iter().map(|x| x.x).fold(Real::MIN, Real::max);
        let min_x = p.iter().map(|x| x.x).fold(Real::MAX, Real::min);
        assert!((max_x - 0.1125).abs() < 1e-12 && (min_x + 0.0125).abs() < 1e-12);
    }
}
