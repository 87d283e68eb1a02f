//! `absorption_sqrt_t` case (VALIDATION.md "Diffusion front"): a porous column
//! (static, no gravity) whose top layer is held saturated, as if it touched a
//! reservoir. In the diffusion regime the absorbed mass grows as √t for any
//! diffusivity that depends on the saturation only (Boltzmann's similarity
//! x/√t), so the fitted power of absorbed mass against time must be 0.5.
//!
//! The fit takes the samples while the front (the deepest particle with
//! S > 1 %) is between 0.05 and 0.35 m below the face (5 and 35 spacings at
//! the default 1 cm): past the first layers, before the bottom. The column is
//! 3 particles square and 0.5 m long (3 × 50 × 3 at dx = 1 cm) with the
//! thesis' k_c, α, β and φ; K = 1e-9 m² (a coarse sand) so the front crosses
//! the column in seconds instead of hours.
//!
//! The prefactor is held to the model's own continuum equation
//! ([`super::porous_1d`]: Darcy–Richards flow with relative permeability
//! S^(β+1), solved on a fine 1-D grid, Richardson-extrapolated), with the
//! constant C that the particles' sums give on this lattice (measured on the
//! column itself: the flux of a linear potential through a plane between two
//! layers, over the continuum's) and the particles' pore room per lattice
//! cell ([`storage_factor`]). It is reported against the sharp-front
//! (Lucas–Washburn, Green–Ampt without gravity) Darcy solution too: a
//! saturated zone of depth L behind the front, Darcy flux K/µ · k_c/L
//! through it, so L² = 2 K k_c t/(φ µ) and the absorbed mass per face area is
//! ρ_f φ L = ρ_f √(2 φ K k_c t/µ). The model's front is not sharp (S^8 and
//! (1 − S)^0.1 spread it): its own equation takes up 0.875 of Washburn's in
//! the continuum, and √(σC) of that on a lattice (0.79 of Washburn on this
//! column).
//!
//! That comparison is reported, not yet bounded. The model takes in about
//! 0.46 of Washburn, 0.59 of its own equation: each receiver's gross inflow
//! is capped at its free room, so a saturated particle that passes on what
//! it takes must keep room for its throughput, and its capillary potential
//! stays near 0.6 k_c where the equation has 0 (issue 40; a cap on the net
//! gain took the uptake to 0.61–0.65 of Washburn, at 3.3× the exchange's
//! cost, bench/results/porous-netcap-2026-12-24). The face is refilled
//! before every mechanical step, so it is held only where an exchange
//! starts: where an exchange is cut into sub-steps the face drains in the
//! later ones, which moves the figure too (0.58–0.68 of Washburn at 2 cm
//! with the net cap, for sub-step bounds of 0.002–0.05 of the capacity). A
//! reservoir the exchange itself holds (free fluid above the face, or a held
//! saturation) is what would make it a bound.

use super::{CaseReport, Check};
use soak_core::behaviours::porous_lenaerts2009::pore_capacity_kg;
use soak_core::behaviours::porous_lenaerts2009::PorousFields;
use soak_core::kernels::{averaged_gradient_factor, averaged_laplacian, Kernel, Spiky, ViscosityKernel};
use soak_core::{Real, Simulation};
use std::time::Instant;

/// The column at spacing `dx`: 3 particles square, 0.5 m long.
fn scene(dx: Real) -> String {
    let side = 3.0 * dx;
    format!(
        r#"
name = "absorption_sqrt_t"
[solver]
particle_spacing_m = {dx}
gravity_m_s2 = [0.0, 0.0, 0.0]
max_dt_s = 0.01
[materials.sponge]
kind = "rigid"
rest_density_kg_m3 = 300.0
[materials.sponge.porous_lenaerts2009]
porosity = {POROSITY}
permeability_m2 = {PERMEABILITY_M2:e}
capillary_pressure_pa = {CAPILLARY_PA:?}
capillary_exponent = {CAPILLARY_EXPONENT:?}
saturation_exponent = {SATURATION_EXPONENT:?}
fluid_viscosity_pa_s = {WATER_VISCOSITY_PA_S:e}
fluid_density_kg_m3 = {WATER_DENSITY:?}
[[bodies]]
material = "sponge"
motion = "static"
shape = {{ box = {{ min = [0.0, 0.0, 0.0], max = [{side}, {COLUMN_M}, {side}] }} }}
"#
    )
}

/// Length of the column (m) and its default spacing.
const COLUMN_M: Real = 0.5;
pub const DEFAULT_SPACING_M: Real = 0.01;
/// The thesis' parameters of the scene, for the Washburn reference.
const POROSITY: Real = 0.7;
const PERMEABILITY_M2: Real = 1e-9;
const CAPILLARY_PA: Real = 15000.0;
const WATER_VISCOSITY_PA_S: Real = 1e-3;
const WATER_DENSITY: Real = 1000.0;

/// ρ_f √(2 φ K k_c/µ): absorbed mass per face area per √s of a sharp Darcy front (kg m⁻² s^-½).
pub fn washburn_prefactor() -> Real {
    WATER_DENSITY * (2.0 * POROSITY * PERMEABILITY_M2 * CAPILLARY_PA / WATER_VISCOSITY_PA_S).sqrt()
}

/// Accepted |exponent − 0.5|.
pub const MAX_EXPONENT_ERROR: Real = 0.05;
/// Exponents of Eq 6.3 and 6.8 in the scene.
const CAPILLARY_EXPONENT: Real = 0.1;
const SATURATION_EXPONENT: Real = 7.0;
const FIT_FROM_M: Real = 0.05;
const FIT_TO_M: Real = 0.35;
const MAX_SIMULATED_S: Real = 600.0;
/// A column into which no water has moved by then has no front to fit.
const NO_FRONT_BY_S: Real = 30.0;

/// Indices of the face layer and the pore capacity ρ_f φ V of each particle.
fn face_and_capacity(sim: &Simulation, top: Real, dx: Real) -> (Vec<bool>, Vec<Real>) {
    let p = &sim.particles;
    let face = p.x.iter().map(|x| x.y > top - dx).collect();
    let capacity = (0..p.len()).map(|i| pore_capacity_kg(p, &sim.materials, i)).collect();
    (face, capacity)
}

/// C of the continuum equation on the column's lattice: the flux the
/// particles' sums carry through the plane halfway down the column, for a
/// uniform saturation and a potential rising by 1 per metre downwards, over
/// the continuum's. The flow of Eq 6.7–6.8 from i to j is
/// v_i·(x_j − x_i) S^β V_i m_p,i ∇²W_ij with v_i = K/(φµ) ∇P^c_i and
/// m_p,i = ρ_f φ S V_i, and ∇P^c_i is the difference-form Spiky gradient
/// (Eq 6.2), so C = Σ V_i² G_i |y_i − y_j| ∇²W_ij / A over the pairs across
/// the plane, with G_i the gradient that the sums give for P = −y.
pub fn lattice_constant(sim: &Simulation, top: Real, dx: Real) -> Real {
    let p = &sim.particles;
    let porous = p.optional.block::<PorousFields>().expect("porous column");
    let plane = top - (0.5 * COLUMN_M / dx).round() * dx;
    let neighbours = move |i: usize| {
        (0..p.len()).map(move |j| (j, (p.x[i] - p.x[j]).norm())).filter(move |&(j, r)| j != i && r < p.h[i].max(p.h[j]))
    };
    // ∂P/∂y by the sums of Eq 6.2 for P = −y (1 in the continuum).
    let gradient = |i: usize| -> Real {
        let kernel = Spiky::new(p.h[i]);
        neighbours(i)
            .map(|(j, r)| {
                -porous.volume_m3[j] * averaged_gradient_factor(&kernel, p.h[j], r) * (p.x[i].y - p.x[j].y).powi(2)
            })
            .sum()
    };
    let mut flux = 0.0;
    for i in (0..p.len()).filter(|&i| p.x[i].y > plane && p.x[i].y < plane + 2.0 * p.h[i]) {
        let (g, v, laplacian) = (gradient(i), porous.volume_m3[i], ViscosityKernel::new(p.h[i]));
        for (j, r) in neighbours(i).filter(|&(j, _)| p.x[j].y < plane) {
            flux += v * v * g * (p.x[i].y - p.x[j].y) * averaged_laplacian(&laplacian, p.h[j], r).max(0.0);
        }
    }
    flux / (3.0 * dx).powi(2)
}

/// σ: the pore room per lattice cell over φ dx³ (the particles' volumes V,
/// from the lattice's density sum, are not dx³). Stored mass per volume is
/// ρ_f φ σ S, so the uptake grows with √σ.
pub fn storage_factor(sim: &Simulation, dx: Real) -> Real {
    let porous = sim.particles.optional.block::<PorousFields>().expect("porous column");
    let volumes = &porous.volume_m3;
    volumes.iter().sum::<Real>() / (volumes.len() as Real * dx.powi(3))
}

/// a of the model's 1-D equation (∫S dy = a √τ, [`super::porous_1d`]): the
/// Richardson limit of three grids, and the finest grid's relative distance
/// from it. Solved once per process (about 5 s), however many spacings run.
pub fn continuum_sorptivity() -> (Real, Real) {
    static SOLVED: std::sync::OnceLock<(Real, Real)> = std::sync::OnceLock::new();
    *SOLVED.get_or_init(richardson_sorptivity)
}

fn richardson_sorptivity() -> (Real, Real) {
    let [coarse, mid, fine] =
        [200, 400, 800].map(|cells| super::porous_1d::sorptivity(CAPILLARY_EXPONENT, SATURATION_EXPONENT, cells));
    // The observed order; the grids converge from above at about 0.75.
    let ratio = ((mid - coarse) / (fine - mid)).max(1.0 + 1e-3);
    let limit = fine - (mid - fine) / (ratio - 1.0);
    (limit, (fine - limit).abs() / limit)
}

/// Least-squares slope of ln y against ln t.
fn power_fit(samples: &[(Real, Real)]) -> Real {
    let points: Vec<(Real, Real)> = samples.iter().map(|&(t, m)| (t.ln(), m.ln())).collect();
    let n = points.len() as Real;
    let (mx, my) = points.iter().fold((0.0, 0.0), |(a, b), &(x, y)| (a + x / n, b + y / n));
    let (sxy, sxx) = points.iter().fold((0.0, 0.0), |(a, b), &(x, y)| (a + (x - mx) * (y - my), b + (x - mx).powi(2)));
    sxy / sxx
}

/// Least-squares c of y = c √t.
fn sqrt_prefactor(samples: &[(Real, Real)]) -> Real {
    let (my, tt) = samples.iter().fold((0.0, 0.0), |(a, b), &(t, m)| (a + m * t.sqrt(), b + t));
    my / tt
}

pub fn run() -> Result<CaseReport, String> {
    run_at(DEFAULT_SPACING_M)
}

/// The case at spacing `dx`.
pub fn run_at(dx: Real) -> Result<CaseReport, String> {
    let scene = super::parse_scene(&scene(dx), "validation:absorption_sqrt_t").map_err(|e| e.to_string())?;
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    let top = sim.particles.x.iter().map(|x| x.y).fold(Real::MIN, Real::max) + 0.5 * dx;
    let lattice = lattice_constant(&sim, top, dx);
    let storage = storage_factor(&sim, dx);
    let (sorptivity, sorptivity_error) = continuum_sorptivity();
    // ρ_f a √(φ σ C K k_c/µ): the uptake of the model's own equation on this lattice.
    let reference = WATER_DENSITY
        * sorptivity
        * (POROSITY * storage * lattice * PERMEABILITY_M2 * CAPILLARY_PA / WATER_VISCOSITY_PA_S).sqrt();
    let start = Instant::now();
    let mut samples = Vec::new();
    let mut front_depth: Real = 0.0;
    while sim.time_s() < MAX_SIMULATED_S && front_depth < FIT_TO_M {
        // The face is the reservoir: it is refilled before every step.
        let (face, capacity) = face_and_capacity(&sim, top, dx);
        let p = &mut sim.particles;
        let porous = p.optional.block_mut::<PorousFields>().expect("porous column");
        for i in (0..face.len()).filter(|&i| face[i]) {
            porous.absorbed_mass_kg[i] = capacity[i];
        }
        sim.step().map_err(|e| e.to_string())?;
        let p = &sim.particles;
        let porous = p.optional.block::<PorousFields>().expect("porous column");
        let (face, capacity) = face_and_capacity(&sim, top, dx);
        let absorbed: Real = (0..p.len()).filter(|&i| !face[i]).map(|i| porous.absorbed_mass_kg[i]).sum();
        front_depth = (0..p.len())
            .filter(|&i| !face[i] && porous.absorbed_mass_kg[i] > 0.01 * capacity[i])
            .map(|i| top - p.x[i].y)
            .fold(0.0, Real::max);
        if front_depth >= FIT_FROM_M && absorbed > 0.0 {
            samples.push((sim.time_s(), absorbed));
        }
        if front_depth == 0.0 && sim.time_s() > NO_FRONT_BY_S {
            return Err(format!("no water moved into the column in {NO_FRONT_BY_S} s"));
        }
    }
    if samples.len() < 10 {
        return Err(format!(
            "the front reached {:.3} m in {:.1} s: too few samples ({}) to fit",
            front_depth,
            sim.time_s(),
            samples.len()
        ));
    }
    let exponent = power_fit(&samples);
    let area = (3.0 * dx).powi(2);
    let per_area: Vec<(Real, Real)> = samples.iter().map(|&(t, m)| (t, m / area)).collect();
    let prefactor = sqrt_prefactor(&per_area);
    let (t0, t1) = (samples[0].0, samples[samples.len() - 1].0);
    Ok(CaseReport::from_checks(
        "absorption_sqrt_t",
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!(
            "absorbed mass ∝ t^0.5 from a saturated face (diffusion regime); |exponent − 0.5| ≤ {MAX_EXPONENT_ERROR}"
        ),
        vec![
            Check::reported("exponent", exponent),
            Check::bounded("exponent_error", (exponent - 0.5).abs(), MAX_EXPONENT_ERROR),
            Check::reported("fit_from_s", t0),
            Check::reported("fit_to_s", t1),
            Check::reported("front_depth_m", front_depth),
            Check::reported("prefactor_kg_m2_s05", prefactor),
            Check::reported("washburn_prefactor_kg_m2_s05", washburn_prefactor()),
            Check::reported("prefactor_ratio", prefactor / washburn_prefactor()),
            Check::reported("lattice_constant", lattice),
            Check::reported("storage_factor", storage),
            Check::reported("continuum_sorptivity", sorptivity),
            Check::reported("continuum_grid_error", sorptivity_error),
            Check::reported("continuum_prefactor_kg_m2_s05", reference),
            Check::reported("continuum_prefactor_error", (prefactor / reference - 1.0).abs()),
            Check::reported("continuum_prefactor_signed", prefactor / reference - 1.0),
            Check::reported("washburn_lattice_ratio", prefactor / (washburn_prefactor() * (storage * lattice).sqrt())),
        ],
    )
    .simulated(sim.time_s()))
}
