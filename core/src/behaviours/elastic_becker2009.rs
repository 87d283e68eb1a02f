//! Elastic bodies (thesis 4.2, Solenthaler et al. 2007) with per-particle
//! corotation (Becker, Ihmsen & Teschner 2009), so parts of a body can turn on
//! their own without the reference shape of the whole body being rotated.
//!
//! Each elastic particle keeps its reference neighbourhood: the rest offsets
//! x⁰_ij and volumes V̄_j of the particles of its body within h at rest. Per step:
//! - deformation gradient F_i = Σ_j V̄_j x_ij ⊗ g_ij with the corrected kernel
//!   gradient g_ij = M_i⁻ᵀ ∇W(x⁰_ij), M_i = Σ_j V̄_j x⁰_ij ⊗ ∇W(x⁰_ij), so F = I
//!   at rest for any sampling (Eq 4.2 with a kernel correction);
//! - rotation R_i from the polar decomposition of F_i, displacement gradient in
//!   the particle's own frame ∇u_i = R_iᵀ F_i − I;
//! - strain: with the rotation taken out, the linear part of Green–Saint-Venant's
//!   ε = ½(∇u + ∇uᵀ + ∇uᵀ∇u) (Eq 4.1) is kept, as Becker et al. do;
//! - stress: Hooke's law σ = E/(1+ν) (ε + ν/(1−2ν) tr(ε) I). The thesis' Eq 4.3
//!   prints the deviator ε′ in the first term; that changes the bulk modulus, so
//!   soak uses the standard isotropic law (with Eq 4.4's ε′ only in the yield test);
//! - forces from the strain energy V̄_i ½ ε:σ (Eq 4.5–4.6): particle j gets
//!   −V̄_i R_i σ_i V̄_j g_ij and particle i the opposite sum, so momentum is
//!   conserved exactly;
//! - plasticity (O'Brien et al. 2002): where the deviatoric strain ‖ε′‖ passes
//!   the yield limit, the excess moves into a plastic strain that is subtracted
//!   from later strains; fracture: a bond whose stretch passes the limit is removed
//!   from the reference neighbourhood for good.
//!
//! Wet porous elastic bodies (thesis 6.6.1): the effective stress
//! σ_eff = σ − η k_p S I of Eq 6.11 takes the place of σ, so they swell and weaken.
//!
//! Held particles (scene `pinned` and `grips`, [`super::holds`]) feel no
//! force and go where their pin or grip has them.
//! The time step is bounded by 0.4 h / c with c = √((λ + 2μ)/ρ), the speed of
//! pressure waves in the solid.

use super::body_keys::BodyKeys;
use super::holds::{HoldKeys, Holds};
use super::porous_lenaerts2009::{own_masses, PorousFields, PorousParams};
use super::{rest_neighbourhoods, BuildContext, Method, Use};
use crate::kernels::{Kernel, Spiky};
use crate::materials::{Material, MaterialKind};
use crate::particles::{Particles, Phase};
use crate::pipeline::{Behaviour, Stage, StepContext};
use crate::sources::weights::BehaviourWeights;
use crate::params::ranges::{NonNegative, PoissonRatio, Positive, Ranged};
use crate::{Real, Vec3};
use nalgebra::Matrix3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Scene parameters (`[materials.NAME.elastic_becker2009]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, crate::params::live::Described)]
#[serde(deny_unknown_fields)]
pub struct ElasticParams {
    /// Young's modulus E (Pa), > 0.
    pub youngs_modulus_pa: Ranged<Positive>,
    /// Poisson's ratio ν, in [0, 0.5). Default 0.3.
    #[serde(default = "default_poisson")]
    pub poisson_ratio: Ranged<PoissonRatio>,
    /// Deviatoric strain beyond which the body deforms plastically, ≥ 0. Default: none.
    #[serde(default)]
    pub yield_strain: Option<Ranged<NonNegative>>,
    /// Relative stretch of a bond beyond which it breaks, > 0. Default: none.
    #[serde(default)]
    pub fracture_stretch: Option<Ranged<Positive>>,
}

fn default_poisson() -> Ranged<PoissonRatio> {
    Ranged::new(0.3)
}

/// One reference neighbour of a particle.
#[derive(Clone, Copy, Debug)]
struct Bond {
    /// Index of the neighbour, kept up to date through particle permutations by id.
    neighbour_id: u32,
    rest_offset: Vec3,
    /// V̄_j g_ij: the neighbour's volume times the corrected kernel gradient.
    weighted_gradient: Vec3,
    /// Position of the reverse bond (j → i) in the neighbour's list, `u32::MAX` if it has none.
    back: u32,
}

/// Sets every bond's `back` (after building, and after bonds were removed).
fn link_back(bonds: &mut [Vec<Bond>]) {
    for own_id in 0..bonds.len() {
        for k in 0..bonds[own_id].len() {
            let neighbour = bonds[own_id][k].neighbour_id as usize;
            let back = bonds[neighbour].iter().position(|c| c.neighbour_id as usize == own_id);
            bonds[own_id][k].back = back.map_or(u32::MAX, |b| b as u32);
        }
    }
}

#[derive(Clone, Copy, Debug)]
struct Lame {
    lambda: Real,
    mu: Real,
    /// η k_p (Pa) and ρ_f of a porous material: the effective stress of Eq 6.11.
    wet: Option<(Real, Real)>,
    yield_strain: Option<Real>,
    fracture_stretch: Option<Real>,
}

pub struct ElasticBecker2009 {
    /// Per material; `None` for non-elastic ones.
    table: Vec<Option<Lame>>,
    /// Per material: whether it has elastic particles (their waves bound the step).
    sampled: Vec<bool>,
    /// Reference neighbourhoods by particle id.
    bonds: Vec<Vec<Bond>>,
    /// By id: whether a particle of a weighted (non-elastic) material has taken
    /// its reference neighbourhood (thesis 7.2.3).
    joined: Vec<bool>,
    volume: Vec<Real>,
    plastic_strain: Vec<Matrix3<Real>>,
    holds: Holds,
    /// Index of each id this step ([`Particles::index_by_id`]).
    index_of_id: Vec<u32>,
    /// V̄_i R_i σ_i of every particle (by index), this step.
    stress_term: Vec<Matrix3<Real>>,
    /// The plastic strain each particle reaches this step, if it yields (by index).
    new_plastic: Vec<Option<Matrix3<Real>>>,
    max_wave_speed: Real,
    min_h: Real,
    broken_bonds: u64,
}

impl ElasticBecker2009 {
    /// Lamé constants of every elastic material, with the wet stress of porous ones.
    fn lame_table(materials: &[Material]) -> Vec<Option<Lame>> {
        materials
            .iter()
            .map(|m| {
                let wet = m
                    .params::<PorousParams>()
                    .map(|q| (q.effective_stress_factor.get() * q.pore_pressure_pa.get(), q.fluid_density_kg_m3.get()));
                m.params::<ElasticParams>().map(|p| {
                    let (e, nu) = (p.youngs_modulus_pa.get(), p.poisson_ratio.get());
                    Lame {
                        lambda: e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
                        mu: e / (2.0 * (1.0 + nu)),
                        wet,
                        yield_strain: p.yield_strain.map(|y| y.get()),
                        fracture_stretch: p.fracture_stretch.map(|f| f.get()),
                    }
                })
            })
            .collect()
    }

    /// Fastest pressure wave c = √((λ + 2μ)/ρ) over the sampled elastic materials.
    fn max_wave_speed(table: &[Option<Lame>], sampled: &[bool], materials: &[Material]) -> Real {
        table
            .iter()
            .zip(sampled)
            .zip(materials)
            .filter_map(|((l, &sampled), m)| l.filter(|_| sampled).map(|l| (l, m.rest_density_kg_m3)))
            .map(|(l, rho)| ((l.lambda + 2.0 * l.mu) / rho).sqrt())
            .fold(0.0, Real::max)
    }

    /// Builds the reference neighbourhoods of every particle whose material is
    /// elastic, from the particles as they are now (the rest state; the
    /// volumes from their dry masses). `body` gives each particle's body
    /// (bonds never join two bodies); `holds` has the particles held in place.
    pub fn from_rest_state(particles: &Particles, materials: &[Material], body: &[u32], holds: Holds) -> Option<Self> {
        let table = Self::lame_table(materials);
        let p = particles;
        let elastic = |i: usize| p.phase[i] == Phase::Elastic && table[p.material[i] as usize].is_some();
        // Particles of other materials with the table (sampled now or emitted
        // later) become elastic when their weight rises.
        if table.iter().all(Option::is_none) {
            return None;
        }
        let ids = p.id.iter().copied().max().unwrap_or(0) as usize + 1;
        let mut volume = vec![0.0; ids];
        let own_mass = own_masses(p);
        for i in 0..p.len() {
            volume[p.id[i] as usize] = own_mass[i] / materials[p.material[i] as usize].rest_density_kg_m3;
        }
        let members: Vec<usize> = (0..p.len()).filter(|&i| elastic(i)).collect();
        let mut bonds = vec![Vec::new(); ids];
        for (id, own) in reference_bonds(p, &members, body, &volume) {
            bonds[id as usize] = own;
        }
        link_back(&mut bonds);
        // Every material with the table bounds the step (an emitted one has no particles yet).
        let sampled: Vec<bool> = table.iter().map(Option::is_some).collect();
        let max_wave_speed = Self::max_wave_speed(&table, &sampled, materials);
        let min_h = (0..p.len())
            .filter(|&i| table[p.material[i] as usize].is_some())
            .map(|i| p.h[i])
            .chain(materials.iter().zip(&table).filter(|(_, l)| l.is_some()).map(|(m, _)| m.smoothing_length_m))
            .fold(Real::INFINITY, Real::min);
        Some(Self {
            table,
            sampled,
            bonds,
            joined: vec![false; ids],
            volume,
            plastic_strain: vec![Matrix3::zeros(); ids],
            holds,
            index_of_id: Vec::new(),
            stress_term: Vec::new(),
            new_plastic: Vec::new(),
            max_wave_speed,
            min_h,
            broken_bonds: 0,
        })
    }

    /// Bonds broken so far (fracture).
    pub fn broken_bonds(&self) -> u64 {
        self.broken_bonds
    }

    /// Transitions (thesis 7.2.3): a particle of a weighted material whose
    /// elastic weight has risen from 0 takes its reference neighbourhood as the
    /// particles are now, among the particles of its material joining with it;
    /// one whose weight fell to 0 drops its bonds, and its neighbours their
    /// bonds to it. Elastic bodies (kind `elastic`) keep the rest shape they
    /// were built with.
    fn follow_weights(&mut self, p: &Particles, materials: &[Material]) {
        let Some(weights) = p.optional.block::<BehaviourWeights>().and_then(|w| w.of(Self::NAME)) else { return };
        let ids = p.id.iter().copied().max().map_or(0, |m| m as usize + 1);
        if self.bonds.len() < ids {
            self.bonds.resize(ids, Vec::new());
            self.joined.resize(ids, false);
            self.volume.resize(ids, 0.0);
            self.plastic_strain.resize(ids, Matrix3::zeros());
        }
        let table = &self.table;
        let weighted = |i: usize| p.phase[i] != Phase::Elastic && table[p.material[i] as usize].is_some();
        let joined = &self.joined;
        let leaving: Vec<u32> =
            (0..p.len()).filter(|&i| weighted(i) && weights[i] == 0.0 && joined[p.id[i] as usize]).map(|i| p.id[i]).collect();
        let joining: Vec<usize> =
            (0..p.len()).filter(|&i| weighted(i) && weights[i] > 0.0 && !joined[p.id[i] as usize]).collect();
        if leaving.is_empty() && joining.is_empty() {
            return;
        }
        for &id in &leaving {
            self.bonds[id as usize].clear();
            self.joined[id as usize] = false;
            self.plastic_strain[id as usize] = Matrix3::zeros();
        }
        if !leaving.is_empty() {
            let mut gone = vec![false; ids];
            for &id in &leaving {
                gone[id as usize] = true;
            }
            self.bonds.par_iter_mut().for_each(|own| own.retain(|b| !gone[b.neighbour_id as usize]));
        }
        let own_mass = own_masses(p);
        for &i in &joining {
            let id = p.id[i] as usize;
            self.volume[id] = own_mass[i] / materials[p.material[i] as usize].rest_density_kg_m3;
            self.joined[id] = true;
        }
        // Bonds never join two materials.
        let body: Vec<u32> = p.material.iter().map(|&m| m as u32).collect();
        for (id, own) in reference_bonds(p, &joining, &body, &self.volume) {
            self.bonds[id as usize] = own;
        }
        link_back(&mut self.bonds);
    }

    fn stress(&mut self, ctx: &mut StepContext) {
        self.follow_weights(ctx.particles, ctx.materials);
        let p = &mut *ctx.particles;
        p.index_by_id(&mut self.index_of_id);
        // Fracture first: bonds past their stretch limit go for good.
        let (x, id, material) = (&p.x, &p.id, &p.material);
        let (table, index_of_id) = (&self.table, &self.index_of_id);
        let breaks = table.iter().flatten().any(|l| l.fracture_stretch.is_some());
        let broken: u64 = if !breaks {
            0
        } else {
            self.bonds
                .par_iter_mut()
                .enumerate()
                .map(|(own_id, bonds)| {
                    let i = match index_of_id.get(own_id) {
                        Some(&i) if i != u32::MAX && !bonds.is_empty() => i as usize,
                        _ => return 0,
                    };
                    let Some(limit) = table[material[i] as usize].and_then(|l| l.fracture_stretch) else { return 0 };
                    let before = bonds.len();
                    bonds.retain(|b| {
                        let j = index_of_id[b.neighbour_id as usize] as usize;
                        (x[j] - x[i]).norm() / b.rest_offset.norm() - 1.0 <= limit
                    });
                    (before - bonds.len()) as u64
                })
                .sum()
        };
        self.broken_bonds += broken;
        if broken > 0 {
            link_back(&mut self.bonds);
        }

        // F, R, ε, σ, and the stress term V̄ R σ of every elastic particle, with
        // its new plastic strain (into buffers kept from step to step).
        self.stress_term.resize(p.len(), Matrix3::zeros());
        self.new_plastic.resize(p.len(), None);
        let (bonds, volume) = (&self.bonds, &self.volume);
        let porous = p.optional.block::<PorousFields>();
        let plastic = &self.plastic_strain;
        let weights = p.optional.block::<BehaviourWeights>().and_then(|w| w.of(Self::NAME));
        self.stress_term.par_iter_mut().zip(self.new_plastic.par_iter_mut()).enumerate().for_each(
            |(i, (term, new_plastic))| {
                *new_plastic = None;
                *term = Matrix3::zeros();
                let Some(lame) = table[material[i] as usize] else { return };
                let Some(own) = bonds.get(id[i] as usize) else { return };
                if own.is_empty() {
                    return;
                }
                let mut f = Matrix3::zeros();
                for b in own {
                    let j = index_of_id[b.neighbour_id as usize] as usize;
                    f += (x[j] - x[i]) * b.weighted_gradient.transpose();
                }
                let rotation = polar_rotation(&f);
                let grad_u = rotation.transpose() * f - Matrix3::identity();
                let mut strain = 0.5 * (grad_u + grad_u.transpose());
                if let Some(limit) = lame.yield_strain {
                    let mut elastic_strain = strain - plastic[id[i] as usize];
                    let deviator = elastic_strain - Matrix3::identity() * (elastic_strain.trace() / 3.0);
                    let norm = deviator.norm();
                    if norm > limit {
                        let excess = deviator * ((norm - limit) / norm);
                        *new_plastic = Some(plastic[id[i] as usize] + excess);
                        elastic_strain -= excess;
                    }
                    strain = elastic_strain;
                }
                let mut stress = strain * (2.0 * lame.mu) + Matrix3::identity() * (lame.lambda * strain.trace());
                if let (Some((pore_stress, fluid_density)), Some(q)) = (lame.wet, porous) {
                    // Eq 6.11: σ_eff = σ − η k_p S I, so a wet body swells and weakens.
                    let capacity = fluid_density * q.pore_volume_m3(i);
                    if capacity > 0.0 {
                        stress -=
                            Matrix3::identity() * (pore_stress * (q.absorbed_mass_kg[i] / capacity).clamp(0.0, 1.0));
                    }
                }
                // The weight scales the particle's strain energy, so its pair forces stay equal and opposite.
                *term = rotation * stress * volume[id[i] as usize] * weights.map_or(1.0, |w| w[i]);
            },
        );
        for (i, new_plastic) in self.new_plastic.iter().enumerate() {
            if let Some(eps_p) = new_plastic {
                self.plastic_strain[id[i] as usize] = *eps_p;
            }
        }

        // Forces (Eq 4.5–4.6): j gets −P_i g_ij V̄_j from each bond i→j, i the opposite.
        let stress_term = &self.stress_term;
        let holds = &self.holds;
        let (mass, phase) = (&p.mass, &p.phase);
        // Bonds are symmetric at rest (same body, within h of both when h is uniform),
        // so each particle gathers its own term and its neighbours' terms.
        p.a.par_iter_mut().enumerate().for_each(|(k, ak)| {
            // Particles made after the build (emitted fluid) have no bonds.
            if phase[k] != Phase::Elastic && bonds.get(id[k] as usize).is_none_or(Vec::is_empty) {
                return;
            }
            if holds.holds(id[k]) {
                *ak = Vec3::zeros();
                return;
            }
            let mut force = Vec3::zeros();
            for b in &bonds[id[k] as usize] {
                // k's own energy term on itself: + P_k g_kj V̄_j.
                force += stress_term[k] * b.weighted_gradient;
                // Neighbour j's energy term on k: − P_j g_jk V̄_k, through j's bond to k.
                if let Some(back) = bonds[b.neighbour_id as usize].get(b.back as usize) {
                    let j = index_of_id[b.neighbour_id as usize] as usize;
                    force -= stress_term[j] * back.weighted_gradient;
                }
            }
            *ak += force / mass[k];
        });
    }
}

/// Largest entry of a kernel correction M⁻ᵀ accepted (M ≈ I inside a body,
/// entries up to about 3 at its surface).
const MAX_CORRECTION: Real = 1e3;

/// The reference bonds of `members` (particle indices) with their kernel-corrected
/// gradients (Eq 4.2 with the correction M_i⁻ᵀ), by particle id; `body` keeps
/// bonds within a body, `volume` is by id.
fn reference_bonds(p: &Particles, members: &[usize], body: &[u32], volume: &[Real]) -> Vec<(u32, Vec<Bond>)> {
    members
        .iter()
        .zip(rest_neighbourhoods(p, members, body))
        .map(|(&i, neighbours)| {
            let kernel = Spiky::new(p.h[i]);
            let raw: Vec<(usize, Vec3, Vec3)> =
                neighbours.into_iter().map(|(j, r, dist)| (j, r, kernel.gradient(&r, dist))).collect();
            // M_i = Σ V̄_j x⁰_ij ∇Wᵀ; g_ij = M_i⁻ᵀ ∇W_ij (identity when M is singular or
            // nearly so: too few neighbours, or neighbours in a plane or a line, where
            // the inverse's rounding alone would read as a strain of order 1).
            let m: Matrix3<Real> = raw.iter().map(|(j, r, g)| r * g.transpose() * volume[p.id[*j] as usize]).sum();
            let correction = m
                .try_inverse()
                .map(|inv| inv.transpose())
                .filter(|c| c.amax() <= MAX_CORRECTION)
                .unwrap_or_else(Matrix3::identity);
            let own = raw
                .iter()
                .map(|&(j, r, g)| Bond {
                    neighbour_id: p.id[j],
                    rest_offset: r,
                    weighted_gradient: correction * g * volume[p.id[j] as usize],
                    back: u32::MAX,
                })
                .collect();
            (p.id[i], own)
        })
        .collect()
}

/// The rotation of the polar decomposition F = R S (SVD, with a reflection removed).
fn polar_rotation(f: &Matrix3<Real>) -> Matrix3<Real> {
    let svd = f.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else { return Matrix3::identity() };
    let mut r = u * v_t;
    if r.determinant() < 0.0 {
        let mut u = u;
        u.column_mut(2).neg_mut();
        r = u * v_t;
    }
    r
}

impl Method for ElasticBecker2009 {
    const NAME: &'static str = "elastic_becker2009";
    const SUMMARY: &'static str = "Elastic bodies from each particle's reference neighbourhood with per-particle corotation, and plasticity (thesis 4.2; Becker et al. 2009).";
    type Params = ElasticParams;
    const BODY_KEYS: Option<BodyKeys> = Some(BodyKeys::of::<HoldKeys>());
    /// A fluid with the table turns elastic while its weight is above 0 (transitions).
    const USE: Use = Use {
        kinds: &[MaterialKind::Elastic, MaterialKind::Fluid],
        implied_for: &[],
        required_for: &[MaterialKind::Elastic],
        has_table: true,
    };

    fn build(ctx: &mut BuildContext) -> Option<Box<dyn Behaviour>> {
        let holds = Holds::of_phase(ctx, Phase::Elastic);
        let p = &*ctx.particles;
        // A scene of fluids that turn elastic has no bodies.
        let body = p.optional.solid.as_ref().map_or_else(|| vec![crate::particles::NO_BODY; p.len()], |s| s.body.clone());
        Self::from_rest_state(p, ctx.materials, &body, holds).map(|b| Box::new(b) as Box<dyn Behaviour>)
    }
}

impl Behaviour for ElasticBecker2009 {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    /// The Lamé constants and limits are read again; the reference
    /// neighbourhoods, plastic strains and broken bonds stay.
    fn update_parameters(&mut self, materials: &[Material]) {
        self.table = Self::lame_table(materials);
        self.max_wave_speed = Self::max_wave_speed(&self.table, &self.sampled, materials);
    }

    fn stages(&self) -> &'static [Stage] {
        &[Stage::Stress, Stage::Integrate]
    }

    fn run(&mut self, stage: Stage, ctx: &mut StepContext) {
        if stage == Stage::Stress {
            self.stress(ctx);
        }
    }

    fn max_dt_s(&self, _ctx: &StepContext) -> Option<Real> {
        (self.max_wave_speed > 0.0).then(|| 0.4 * self.min_h / self.max_wave_speed)
    }

    fn after_integrate(&mut self, dt: Real, ctx: &mut StepContext) {
        self.holds.place(ctx.particles, ctx.time_s + dt, Phase::Elastic);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polar_rotation_recovers_a_rotation_from_a_stretched_rotation() {
        let r = nalgebra::Rotation3::from_euler_angles(0.3, -0.8, 1.1).into_inner();
        let s = Matrix3::from_diagonal(&Vec3::new(1.2, 0.9, 1.05));
        let found = polar_rotation(&(r * s));
        assert!((found - r).norm() < 1e-10);
    }
}
