//! The evaluation of the exchange's rates (Eq 6.1–6.8): who takes part, the
//! capillary potential and pore pressure, the pore velocity, every pair's raw
//! rates and the bounds they set, in full after the particles moved. Between
//! the sub-steps of an exchange only the fast particles' region is evaluated
//! again (`local.rs`).

use super::PorousFields;
use super::{Coefficients, Flow, PairRates, Participant, PorousLenaerts2009, MIN_FLUID_MASS_SHARE, RATE_HOLDING_SHARE};
use crate::kernels::{averaged_gradient, averaged_w, Kernel, Poly6, Spiky};
use crate::materials::TAIT_GAMMA;
use crate::neighbours::for_each_neighbour;
use crate::particles::Phase;
use crate::pipeline::StepContext;
use crate::{Real, Vec3};
use rayon::prelude::*;

impl PorousLenaerts2009 {
    /// ρ^s of Eq 6.4 for deformable (elastic, cloth) porous particles: SPH over
    /// their deformable porous neighbours' solid masses; 0 for the others.
    fn solid_densities(table: &[Option<Coefficients>], ctx: &StepContext, out: &mut Vec<Real>) {
        out.clear();
        let p = &*ctx.particles;
        let Some(porous) = p.optional.block::<PorousFields>() else { return };
        let (x, h, material, phase) = (&p.x, &p.h, &p.material, &p.phase);
        let lists = ctx.neighbours;
        let deformable = |i: usize| {
            matches!(phase[i], Phase::Elastic | Phase::Cloth)
                && porous.porosity[i] > 0.0
                && table[material[i] as usize].is_some()
        };
        out.resize(p.len(), 0.0);
        out.par_iter_mut().enumerate().for_each(|(i, rho)| {
            *rho = 0.0;
            if !deformable(i) {
                return;
            }
            let kernel = Poly6::new(h[i]);
            *rho = porous.solid_mass_kg[i] * kernel.w(0.0);
            for_each_neighbour(lists, i, &x[i], x, |j, _, r| {
                if j != i && deformable(j) {
                    *rho += porous.solid_mass_kg[j] * averaged_w(&kernel, h[j], r);
                }
            });
        });
    }

    /// The full evaluation of the step, after the particles moved.
    pub(super) fn prepare(&mut self, ctx: &mut StepContext) {
        Self::solid_densities(&self.table, ctx, &mut self.solid_density);
        // The first density a particle shows is its rest density ρ^s_0.
        if let Some(porous) = ctx.particles.optional.block_mut::<PorousFields>() {
            for (rest, &d) in porous.rest_solid_density.iter_mut().zip(&self.solid_density) {
                if *rest == 0.0 {
                    *rest = d;
                }
            }
        }
        self.evaluate(ctx);
        self.bounds_over_ranks(ctx);
    }

    /// The bounds of [`Self::bounds`] over every rank's own particles.
    fn bounds_over_ranks(&mut self, ctx: &mut StepContext) {
        if ctx.decomposition.is_some() {
            self.max_outflow_rate = ctx.max_over_ranks(self.max_outflow_rate);
            self.max_interval_outflow_rate = ctx.max_over_ranks(self.max_interval_outflow_rate);
            self.max_fill_rate = ctx.max_over_ranks(self.max_fill_rate);
            self.max_interval_fill_rate = ctx.max_over_ranks(self.max_interval_fill_rate);
        }
    }

    /// Eq 6.1–6.8 for every particle and pair.
    fn evaluate(&mut self, ctx: &StepContext) {
        let p = &*ctx.particles;
        if p.optional.block::<PorousFields>().is_none() {
            return;
        }
        let n = p.len();
        // Porous particles (Eq 6.1, 6.3–6.5), then fluid particles beside them.
        self.participants.resize(n, Participant::default());
        let (table, solid_density) = (&self.table, &self.solid_density);
        self.participants.par_iter_mut().enumerate().for_each(|(i, part)| {
            *part = participant(i, table, solid_density, ctx);
        });
        let parts = &self.participants;
        self.pore_velocity.resize(n, Vec3::zeros());
        self.expulsion_velocity.resize(n, Vec3::zeros());
        self.pore_velocity.par_iter_mut().zip(self.expulsion_velocity.par_iter_mut()).enumerate().for_each(
            |(i, (vp, expulsion))| (*vp, *expulsion) = pore_velocity(i, parts, ctx),
        );
        let (x, h) = (&p.x, &p.h);
        let flow = Flow { parts, x, h, pore_velocity: &self.pore_velocity };
        let lists = ctx.neighbours;
        self.pair_rates.resize(lists.slot_count(), PairRates::default());
        lists.par_fill_per_slot(&mut self.pair_rates, |i, rates| {
            for (rate, &j) in rates.iter_mut().zip(lists.of(i).0) {
                *rate = flow.rates(i, j as usize);
            }
        });
        self.bounds(ctx);
    }

    /// The total outflow of every particle and the fastest outflow and
    /// filling of this rank's own particles, which bound the sub-steps and
    /// the exchange interval.
    fn bounds(&mut self, ctx: &StepContext) {
        let lists = ctx.neighbours;
        let owned = ctx.decomposition.as_deref().map(|d| d.owned());
        let own = |i: usize| owned.is_none_or(|o| o[i]);
        let pair_rates = &self.pair_rates;
        let n = self.participants.len();
        self.total_out.resize(n, 0.0);
        self.total_out.par_iter_mut().enumerate().for_each(|(i, out)| *out = total_outflow(lists, pair_rates, i));
        let this = &*self;
        let (outflow, interval_outflow) = (0..n)
            .into_par_iter()
            .filter(|&i| own(i))
            .map(|i| this.outflow_rates(i))
            .reduce(|| (0.0, 0.0), |a, b| (a.0.max(b.0), a.1.max(b.1)));
        let fill =
            (0..n).into_par_iter().filter(|&i| own(i)).map(|i| this.fill_rate(lists, i)).reduce(|| 0.0, Real::max);
        (self.max_outflow_rate, self.max_interval_outflow_rate) = (outflow, interval_outflow);
        (self.max_fill_rate, self.max_interval_fill_rate) = (fill, fill);
    }

    /// Particle `i`'s raw outflow over what it holds (1/s): measured against
    /// at least [`RATE_HOLDING_SHARE`] of its capacity (the sub-step's bound),
    /// and against what it holds (the exchange interval's); 0 if it holds
    /// nothing. A nearly empty particle is kept in bounds by the limiters, and
    /// would otherwise bound every step of the scene (to 1e-6 s in
    /// four_sponges, measured).
    pub(super) fn outflow_rates(&self, i: usize) -> (Real, Real) {
        let (part, out) = (self.participants[i], self.total_out[i]);
        if part.held > 0.0 {
            (out / part.held.max(RATE_HOLDING_SHARE * part.capacity), out / part.held)
        } else {
            (0.0, 0.0)
        }
    }

    /// Porous particle `i`'s raw inflow over its capacity (1/s); 0 for the
    /// others. A particle that is empty gives nothing until the next
    /// evaluation of the rates, so the wet front moves at most one neighbour
    /// per evaluation: it must come before a receiver has filled.
    pub(super) fn fill_rate(&self, lists: &crate::neighbours::PairLists, i: usize) -> Real {
        let part = self.participants[i];
        if part.porous && part.capacity > 0.0 {
            lists.per_slot(&self.pair_rates, i).iter().map(|r| r.inflow).sum::<Real>() / part.capacity
        } else {
            0.0
        }
    }
}

/// The sum of particle `i`'s raw outflow rates (kg/s).
pub(super) fn total_outflow(lists: &crate::neighbours::PairLists, pair_rates: &[PairRates], i: usize) -> Real {
    lists.per_slot(pair_rates, i).iter().map(|r| r.out).sum()
}

/// ∇P^c (Eq 6.2, difference form), ∇P^p alike, and particle `i`'s pore
/// velocity (Eq 6.6) with the part of it that presses water out.
pub(super) fn pore_velocity(i: usize, parts: &[Participant], ctx: &StepContext) -> (Vec3, Vec3) {
    let part = parts[i];
    if part.mobility == 0.0 {
        return (Vec3::zeros(), Vec3::zeros());
    }
    let p = &*ctx.particles;
    let (x, h) = (&p.x, &p.h);
    let kernel = Spiky::new(h[i]);
    let (mut capillary, mut pressure) = (Vec3::zeros(), Vec3::zeros());
    for_each_neighbour(ctx.neighbours, i, &x[i], x, |j, xij, r| {
        let other = parts[j];
        if other.mobility > 0.0 && (other.porous || part.porous) {
            let g = averaged_gradient(&kernel, h[j], xij, r) * other.volume;
            capillary += g * (other.capillary - part.capillary);
            pressure += g * (other.pore_pressure - part.pore_pressure);
        }
    });
    // Eq 6.6: v_p = −K/(φµ) (∇P^p − ∇P^c − ρ g); into air only what
    // presses (pore pressure, gravity), not what sucks (capillarity).
    let pushed = ctx.gravity_m_s2 * part.fluid_density - pressure;
    ((capillary + pushed) * part.mobility, pushed * part.mobility)
}

/// How particle `i` takes part: a porous particle by Eq 6.1 and 6.3–6.5; a
/// fluid particle beside a porous one as a saturated pore in the medium of its
/// most permeable porous neighbour (6.5); otherwise not at all.
pub(super) fn participant(i: usize, table: &[Option<Coefficients>], solid_density: &[Real], ctx: &StepContext) -> Participant {
    let p = &*ctx.particles;
    let porous = p.optional.block::<PorousFields>().expect("checked by evaluate");
    let (x, material) = (&p.x, &p.material);
    let porous_coefficients = |i: usize| table[material[i] as usize].filter(|_| porous.porosity[i] > 0.0);
    if let Some(c) = porous_coefficients(i) {
        // Eq 6.4: the pores of a squeezed matrix shrink; Eq 6.5: their water is pressed.
        let compression = match solid_density[i] {
            d if d > 0.0 && porous.rest_solid_density[i] > 0.0 => d / porous.rest_solid_density[i],
            _ => 1.0,
        };
        let porosity = (porous.porosity[i] / compression).min(1.0);
        let capacity = c.fluid_density * porosity * porous.volume_m3[i];
        let held = porous.absorbed_mass_kg[i];
        let fullness = held / capacity;
        let s = fullness.clamp(0.0, 1.0);
        return Participant {
            capillary: c.capillary_pressure * (1.0 - s).powf(c.capillary_exponent),
            pore_pressure: c.pore_pressure * fullness * (compression.powi(TAIT_GAMMA) - 1.0),
            source_weight: s.powf(c.saturation_exponent) * porous.volume_m3[i] * held,
            held,
            capacity,
            floor: 0.0,
            volume: porous.volume_m3[i],
            mobility: porous.permeability_m2[i] / (porosity * c.viscosity),
            permeability: porous.permeability_m2[i],
            fluid_density: c.fluid_density,
            porous: true,
            fluid: false,
        };
    }
    if p.phase[i] != Phase::Fluid {
        return Participant::default();
    }
    let mut medium: Option<(Real, Coefficients)> = None;
    for_each_neighbour(ctx.neighbours, i, &x[i], x, |j, _, _| {
        if let Some(c) = porous_coefficients(j) {
            if medium.is_none_or(|(k, _)| porous.permeability_m2[j] > k) {
                medium = Some((porous.permeability_m2[j], c));
            }
        }
    });
    let Some((k, c)) = medium else { return Participant::default() };
    // A saturated pore of the particle's full volume, however much it still holds.
    let fluid = &ctx.materials[material[i] as usize];
    let volume = fluid.particle_mass_kg / fluid.rest_density_kg_m3;
    let mass = p.mass[i];
    Participant {
        capillary: 0.0,
        pore_pressure: 0.0,
        source_weight: volume * mass,
        held: mass,
        capacity: fluid.particle_mass_kg.max(mass),
        floor: MIN_FLUID_MASS_SHARE * fluid.particle_mass_kg,
        volume,
        mobility: k / c.viscosity,
        permeability: k,
        fluid_density: c.fluid_density,
        porous: false,
        fluid: true,
    }
}
