//! The continuum equation of the porous model in one dimension, solved on a
//! fine finite-difference grid: the reference `absorption_sqrt_t` holds the
//! particles to (issue 40: a model must converge to an equation it can reach,
//! beside the sharp-front Washburn solution it only approaches).
//!
//! Expanding the transfer of Eq 6.7–6.8 (a source's pore velocity times the
//! offset times S^β m_p ∇²W) for a smooth field gives Darcy–Richards flow
//!
//!   φ ∂S/∂t = −∇·(C (K/µ) S^(β+1) ∇P^c),   P^c = k_c (1 − S)^α (Eq 6.3),
//!
//! (water flows up the capillary potential, towards the dry side) with a
//! relative permeability S^(β+1) and a constant C that is 1 in the
//! continuum (the upstream second moment of the viscosity kernel's Laplacian,
//! ½ · ⅓ ∫ r² ∇²W dV = 1, times the gradient's normalisation) and the
//! lattice's own sums on particles (`absorption_sqrt_t` measures it).
//!
//! With u = (1 − S)^α and τ = t C K k_c/(φ µ L²) the equation loses every
//! constant but α and β: ∂S/∂τ = −∂_y(S^(β+1) ∂_y u) on y ≥ 0, S = 1 at the
//! face and 0 ahead. The absorbed amount ∫S dy grows as a √τ (Boltzmann's
//! similarity), so the mass per face area is ρ_f a √(φ C K k_c t/µ); a sharp
//! front has a = √2 (Washburn). This module finds a by implicit Euler in u
//! (Newton on a tridiagonal system, upwind relative permeability as the
//! particles have it), which stays well posed where D(S) = dP^c/dS is
//! singular at S = 1 and S^(β+1) vanishes at the front.

use soak_core::Real;

/// a of ∫S dy = a √τ for the exponents α (Eq 6.3) and β (Eq 6.8), on
/// `cells` cells of the unit length, fitted while the front (the deepest
/// cell with S > 1 %) is between 0.2 and 0.6 of it.
pub fn sorptivity(alpha: Real, beta: Real, cells: usize) -> Real {
    let dy = 1.0 / cells as Real;
    let model = Model { alpha, beta, dy };
    // Nodes at y = (k + 1) dy; the face (u = 0) at y = 0.
    let mut u = vec![1.0; cells];
    let (mut t, mut dt) = (0.0, 1e-6 * dy * dy);
    let (mut sum_m_sqrt_t, mut sum_t) = (0.0, 0.0);
    loop {
        match model.implicit_step(&u, dt) {
            Some(next) => {
                u = next;
                t += dt;
            }
            None => {
                dt *= 0.5;
                continue;
            }
        }
        let s: Vec<Real> = u.iter().map(|&u| model.saturation(u)).collect();
        // The trapezoid rule from the held face (S = 1) at y = 0 over the nodes at k dy.
        let absorbed: Real = (0.5 + s.iter().sum::<Real>()) * dy;
        let front = s.iter().rposition(|&s| s > 0.01).map_or(0.0, |k| (k + 1) as Real * dy);
        if front >= 0.2 {
            sum_m_sqrt_t += absorbed * t.sqrt();
            sum_t += t;
        }
        if front > 0.6 {
            return sum_m_sqrt_t / sum_t;
        }
        // Steps of a fixed share of the time so far (the solution is self-similar).
        dt = (dt * 1.2).min(2e-3 * t);
    }
}

struct Model {
    alpha: Real,
    beta: Real,
    dy: Real,
}

impl Model {
    fn saturation(&self, u: Real) -> Real {
        1.0 - u.clamp(0.0, 1.0).powf(1.0 / self.alpha)
    }

    /// dS/du.
    fn saturation_slope(&self, u: Real) -> Real {
        -(1.0 / self.alpha) * u.clamp(0.0, 1.0).powf(1.0 / self.alpha - 1.0)
    }

    /// Relative permeability S^(β+1) at u and its slope in u.
    fn permeability(&self, u: Real) -> (Real, Real) {
        let s = self.saturation(u).max(0.0);
        let slope = if s > 0.0 { (self.beta + 1.0) * s.powf(self.beta) * self.saturation_slope(u) } else { 0.0 };
        (s.powf(self.beta + 1.0), slope)
    }

    /// One implicit Euler step of `dt` from `old`, or `None` where Newton does not converge.
    fn implicit_step(&self, old: &[Real], dt: Real) -> Option<Vec<Real>> {
        let n = old.len();
        let s_old: Vec<Real> = old.iter().map(|&u| self.saturation(u)).collect();
        let mut u = old.to_vec();
        let (mut lower, mut diag, mut upper, mut rhs) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for _ in 0..30 {
            for i in 0..n {
                diag[i] = self.saturation_slope(u[i]) / dt;
                rhs[i] = -(self.saturation(u[i]) - s_old[i]) / dt;
                lower[i] = 0.0;
                upper[i] = 0.0;
            }
            // Faces k + ½ between node k and k + 1; node −1 is the saturated face (u = 0), the
            // last face is closed.
            for k in 0..n {
                let (left, right) = (if k == 0 { 0.0 } else { u[k - 1] }, u[k]);
                let ((k_l, dk_l), (k_r, dk_r)) = (self.permeability(left), self.permeability(right));
                // Upwind: the wetter side (smaller u) is the source.
                let (perm, d_left, d_right) = if left <= right { (k_l, dk_l, 0.0) } else { (k_r, 0.0, dk_r) };
                let gradient = (right - left) / self.dy;
                let flux = perm * gradient;
                let (flux_d_left, flux_d_right) =
                    (d_left * gradient - perm / self.dy, d_right * gradient + perm / self.dy);
                // The flux leaves the cell on the left (k − 1) and enters cell k.
                let h = 1.0 / self.dy;
                rhs[k] -= -flux * h;
                diag[k] += -flux_d_right * h;
                if k > 0 {
                    lower[k] += -flux_d_left * h;
                    rhs[k - 1] -= flux * h;
                    diag[k - 1] += flux_d_left * h;
                    upper[k - 1] += flux_d_right * h;
                }
            }
            let step = solve_tridiagonal(&lower, &diag, &upper, &rhs)?;
            let mut largest: Real = 0.0;
            for (u, d) in u.iter_mut().zip(&step) {
                let next = (*u + d).clamp(0.0, 1.0);
                largest = largest.max((next - *u).abs());
                *u = next;
            }
            if largest < 1e-11 {
                return Some(u);
            }
        }
        None
    }
}

/// The Thomas algorithm; `None` for a zero pivot or a non-finite result.
fn solve_tridiagonal(lower: &[Real], diag: &[Real], upper: &[Real], rhs: &[Real]) -> Option<Vec<Real>> {
    let n = diag.len();
    let (mut c, mut d) = (vec![0.0; n], vec![0.0; n]);
    for i in 0..n {
        let pivot = diag[i] - if i > 0 { lower[i] * c[i - 1] } else { 0.0 };
        if pivot == 0.0 || !pivot.is_finite() {
            return None;
        }
        c[i] = upper[i] / pivot;
        d[i] = (rhs[i] - if i > 0 { lower[i] * d[i - 1] } else { 0.0 }) / pivot;
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        x[i] = d[i] - if i + 1 < n { c[i] * x[i + 1] } else { 0.0 };
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With a linear potential in S (α = 1) and a relative permeability of 1
    /// (β = −1) the equation is the heat equation from a held boundary, whose
    /// uptake is 2/√π √τ.
    #[test]
    fn the_heat_equation_takes_up_two_over_root_pi() {
        let a = sorptivity(1.0, -1.0, 200);
        let exact = 2.0 / std::f64::consts::PI.sqrt() as Real;
        assert!((a - exact).abs() < 0.01 * exact, "a = {a}, exact {exact}");
    }

    #[test]
    #[ignore = "prints the thesis exponents' a at four grids"]
    fn thesis_exponents_by_grid() {
        for cells in [100, 200, 400, 800] {
            println!("{cells}: a = {}", sorptivity(0.1, 7.0, cells));
        }
    }
}
