//! Regular lattice sampling of shapes into particle positions, and the lattice
//! kernel sums used to calibrate particle mass and boundary volume.

use crate::kernels::{Kernel, KernelFn, SolverKernel};
use crate::{Real, Vec3};

/// The sampling lattice of a scene and what its density kernel sums to on it:
/// the calibration of particle masses, wall and solid volumes, computed once
/// per scene for the solver's kernel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LatticeCalibration {
    pub kernel: SolverKernel,
    pub spacing_m: Real,
    /// h, the kernel's support (m).
    pub support_m: Real,
    /// 1 / Σ_lattice W: the volume of a sampled particle (m³); a material's
    /// particle mass is ρ0 times it, so a sampled body starts at ρ0.
    pub particle_volume_m3: Real,
    /// Σ_plane W / Σ_lattice W: a flat layer of boundary particles at spacing dx
    /// gets this share over its own kernel sum as volume, the volume of a
    /// fluid particle of the same lattice ([`crate::geometry::boundary`]).
    pub planar_share: Real,
}

impl LatticeCalibration {
    pub fn new(kernel: SolverKernel, spacing_m: Real, support_m: Real) -> Self {
        struct Sums(Real, Real);
        impl KernelFn for Sums {
            type Output = (Real, Real);
            fn call<K: Kernel>(self) -> (Real, Real) {
                (lattice_kernel_sum::<K>(self.0, self.1), planar_kernel_sum::<K>(self.0, self.1))
            }
        }
        let (lattice, planar) = kernel.dispatch(Sums(spacing_m, support_m));
        Self { kernel, spacing_m, support_m, particle_volume_m3: 1.0 / lattice, planar_share: planar / lattice }
    }

    /// ε = h/dx.
    pub fn smoothing_ratio(&self) -> Real {
        self.support_m / self.spacing_m
    }
}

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
/// one layer of boundary particles dx/2 outside each face of [min, max]. With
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

/// The largest eigenvalue of D⁻¹M, the Jacobi-scaled DFSPH pressure system
/// ([`crate::solvers::dfsph_bender2017`]), inside an infinite cubic lattice of
/// spacing dx with equal masses. The system is a convolution there: a
/// pressure wave β_j = e^(i k·x_j) is an eigenvector with eigenvalue
/// |S(k)|² / Σ_r |∇W(r)|², S(k) = Σ_r ∇W(r) sin(k·r). The relaxed Jacobi
/// iteration converges for ω λ_max < 2. Sampled over k ∈ [0, π/dx]³ (the
/// lattice's symmetry covers the rest of the zone), then refined around the
/// largest sample.
pub fn lattice_jacobi_spectral_radius<K: Kernel>(dx: Real, h: Real) -> Real {
    let kernel = K::new(h);
    let points: Vec<(Vec3, Vec3)> = lattice_points(dx, h, false)
        .filter(|p| p.norm() > 0.0)
        .map(|p| (p, kernel.gradient(&(p * dx), p.norm() * dx)))
        .filter(|(_, g)| g.norm_squared() > 0.0)
        .collect();
    let diagonal: Real = points.iter().map(|(_, g)| g.norm_squared()).sum();
    if diagonal <= 0.0 {
        return 0.0;
    }
    let eigenvalue = |k: Vec3| {
        let s = points.iter().fold(Vec3::zeros(), |s, (p, g)| s + g * k.dot(p).sin());
        s.norm_squared() / diagonal
    };
    let pi = std::f64::consts::PI as Real;
    let n = 24;
    let mut best = (Vec3::zeros(), 0.0);
    for a in 0..=n {
        for b in 0..=a {
            for c in 0..=b {
                let k = Vec3::new(a as Real, b as Real, c as Real) * (pi / n as Real);
                let lambda = eigenvalue(k);
                if lambda > best.1 {
                    best = (k, lambda);
                }
            }
        }
    }
    // Pattern search around the best sample, halving the step.
    let mut step = pi / n as Real;
    while step > 1e-4 {
        let mut moved = false;
        for axis in 0..3 {
            for sign in [-1.0, 1.0] {
                let mut k = best.0;
                k[axis] = (k[axis] + sign * step).clamp(0.0, pi);
                let lambda = eigenvalue(k);
                if lambda > best.1 {
                    best = (k, lambda);
                    moved = true;
                }
            }
        }
        if !moved {
            step *= 0.5;
        }
    }
    best.1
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

    /// Relaxed Jacobi diverges on the dam break at ω = 0.9 with Poly6 at
    /// 1.55 dx (measured): 2/λ_max = 0.93.
    #[test]
    fn jacobi_spectral_radius_of_the_kernels() {
        use crate::kernels::{CubicSpline, Poly6};
        let dx = 0.025;
        let poly6 = lattice_jacobi_spectral_radius::<Poly6>(dx, 1.55 * dx);
        let cubic = lattice_jacobi_spectral_radius::<CubicSpline>(dx, 2.0 * dx);
        assert!((poly6 - 2.14).abs() < 0.01, "{poly6}");
        assert!((cubic - 2.82).abs() < 0.01, "{cubic}");
        // Never more than the number of neighbours allows (Cauchy–Schwarz).
        assert!(poly6 < 18.0 && cubic < 26.0);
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
