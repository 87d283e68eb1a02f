//! The evaluation of the exchange's rates (Eq 6.1–6.8): who takes part, the
//! capillary potential and pore pressure, the pore velocity, every pair's raw
//! rates and the bounds they set.
//!
//! A full evaluation after the particles moved, and a partial one between the
//! sub-steps of an exchange (the positions are the same, only the masses of
//! the particles that exchanged changed): a particle's state is evaluated
//! again only if it exchanged, its pore velocity only if it or a neighbour
//! did, a pair's rates only if one of its two pore velocities was. Every other
//! value is what a full evaluation would compute from the same inputs, so the
//! two give the same numbers bit for bit (tested).

use super::PorousFields;
use super::{Coefficients, Participant, PairRates, PorousLenaerts2009, Flow, MIN_FLUID_MASS_SHARE, RATE_HOLDING_SHARE};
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
        self.evaluate(ctx, None);
        self.bounds_over_ranks(ctx);
    }

    /// The partial evaluation between two sub-steps of an exchange: the
    /// particles have not moved since [`Self::prepare`], and only those whose
    /// mass `self.change` moved are evaluated again, with what depends on them.
    pub(super) fn refresh(&mut self, ctx: &mut StepContext) {
        let change = std::mem::take(&mut self.change);
        self.evaluate(ctx, Some(&change));
        self.change = change;
        self.bounds_over_ranks(ctx);
    }

    /// The bounds of [`Self::bounds`] over every rank's own particles.
    fn bounds_over_ranks(&mut self, ctx: &mut StepContext) {
        if ctx.decomposition.is_some() {
            self.max_outflow_rate = ctx.max_over_ranks(self.max_outflow_rate);
            self.max_interval_outflow_rate = ctx.max_over_ranks(self.max_interval_outflow_rate);
            self.max_fill_rate = ctx.max_over_ranks(self.max_fill_rate);
        }
    }

    /// Eq 6.1–6.8 where `changed` (a mass change per particle) says so, or
    /// everywhere without it.
    fn evaluate(&mut self, ctx: &StepContext, changed: Option<&[Real]>) {
        let p = &*ctx.particles;
        if p.optional.block::<PorousFields>().is_none() {
            return;
        }
        let lists = ctx.neighbours;
        let n = p.len();
        let exchanged = |i: usize| changed.is_none_or(|c| c[i] != 0.0);

        // Porous particles (Eq 6.1, 6.3–6.5), then fluid particles beside them.
        self.participants.resize(n, Participant::default());
        let (table, solid_density) = (&self.table, &self.solid_density);
        self.participants.par_iter_mut().enumerate().for_each(|(i, part)| {
            if exchanged(i) {
                *part = participant(i, table, solid_density, ctx);
            }
        });

        // Whose pore velocity moves: those who exchanged and their neighbours.
        let near = &mut self.near;
        near.resize(n, true);
        if changed.is_some() {
            near.par_iter_mut().enumerate().for_each(|(i, near)| {
                *near = exchanged(i) || lists.of(i).0.iter().any(|&j| exchanged(j as usize));
            });
        } else {
            near.fill(true);
        }
        self.pore_velocities(ctx);
        self.pair_rates(ctx);
        self.bounds(ctx);
    }

    /// ∇P^c (Eq 6.2, difference form), ∇P^p alike, and the pore velocity
    /// (Eq 6.6) of every particle near an exchange.
    fn pore_velocities(&mut self, ctx: &StepContext) {
        let (p, lists) = (&*ctx.particles, ctx.neighbours);
        let n = p.len();
        let near = &self.near;
        let parts = &self.participants;
        let (x, h) = (&p.x, &p.h);
        let gravity = ctx.gravity_m_s2;
        self.pore_velocity.resize(n, Vec3::zeros());
        self.expulsion_velocity.resize(n, Vec3::zeros());
        self.pore_velocity.par_iter_mut().zip(self.expulsion_velocity.par_iter_mut()).enumerate().for_each(
            |(i, (vp, expulsion))| {
                if !near[i] {
                    return;
                }
                let part = parts[i];
                (*vp, *expulsion) = (Vec3::zeros(), Vec3::zeros());
                if part.mobility == 0.0 {
                    return;
                }
                let kernel = Spiky::new(h[i]);
                let (mut capillary, mut pressure) = (Vec3::zeros(), Vec3::zeros());
                for_each_neighbour(lists, i, &x[i], x, |j, xij, r| {
                    let other = parts[j];
                    if other.mobility > 0.0 && (other.porous || part.porous) {
                        let g = averaged_gradient(&kernel, h[j], xij, r) * other.volume;
                        capillary += g * (other.capillary - part.capillary);
                        pressure += g * (other.pore_pressure - part.pore_pressure);
                    }
                });
                // Eq 6.6: v_p = −K/(φµ) (∇P^p − ∇P^c − ρ g); into air only what
                // presses (pore pressure, gravity), not what sucks (capillarity).
                let pushed = gravity * part.fluid_density - pressure;
                *vp = (capillary + pushed) * part.mobility;
                *expulsion = pushed * part.mobility;
            },
        );

    }

    /// Eq 6.7–6.8: every pair's raw rates (the limiters and the transfers
    /// read them), where one of the pair's pore velocities was evaluated.
    fn pair_rates(&mut self, ctx: &StepContext) {
        let (p, lists) = (&*ctx.particles, ctx.neighbours);
        let (parts, near) = (&self.participants, &self.near);
        let (x, h) = (&p.x, &p.h);
        let flow = Flow { parts, x, h, pore_velocity: &self.pore_velocity };
        self.pair_rates.resize(lists.slot_count(), PairRates::default());
        lists.par_fill_per_slot(&mut self.pair_rates, |i, rates| {
            let part = parts[i];
            let (gives, takes) = (part.source_weight > 0.0, part.mobility > 0.0);
            for (rate, &j) in rates.iter_mut().zip(lists.of(i).0) {
                let j = j as usize;
                if near[i] || near[j] {
                    *rate = PairRates {
                        out: if gives { flow.rate(i, j) } else { 0.0 },
                        inflow: if takes { flow.rate(j, i) } else { 0.0 },
                    };
                }
            }
        });
    }

    /// The total outflow of every particle and the fastest outflow and
    /// filling of this rank's own particles, which bound the sub-steps and
    /// the exchange interval.
    fn bounds(&mut self, ctx: &StepContext) {
        let lists = ctx.neighbours;
        let owned = ctx.decomposition.as_deref().map(|d| d.owned());
        let own = |i: usize| owned.is_none_or(|o| o[i]);
        let (parts, pair_rates) = (&self.participants, &self.pair_rates);
        let n = parts.len();
        self.total_out.resize(n, 0.0);
        self.total_out.par_iter_mut().enumerate().for_each(|(i, out)| {
            *out = lists.per_slot(pair_rates, i).iter().map(|r| r.out).sum();
        });
        // Against at least a tenth of what a particle can hold: a nearly empty
        // one is kept in bounds by the limiters, and would otherwise bound every
        // step of the scene (to 1e-6 s in four_sponges, measured).
        let total_out = &self.total_out;
        (self.max_outflow_rate, self.max_interval_outflow_rate) = (0..n)
            .into_par_iter()
            .filter(|&i| parts[i].held > 0.0 && own(i))
            .map(|i| {
                let held = parts[i].held;
                (total_out[i] / held.max(RATE_HOLDING_SHARE * parts[i].capacity), total_out[i] / held)
            })
            .reduce(|| (0.0, 0.0), |a, b| (a.0.max(b.0), a.1.max(b.1)));
        // A particle that is empty gives nothing until the next evaluation of the
        // rates, so the wet front moves at most one neighbour per exchange: the
        // exchange must come before a receiver has filled.
        self.max_fill_rate = (0..n)
            .into_par_iter()
            .filter(|&i| parts[i].porous && parts[i].capacity > 0.0 && own(i))
            .map(|i| lists.per_slot(pair_rates, i).iter().map(|r| r.inflow).sum::<Real>() / parts[i].capacity)
            .reduce(|| 0.0, Real::max);
    }
}

/// How particle `i` takes part: a porous particle by Eq 6.1 and 6.3–6.5; a
/// fluid particle beside a porous one as a saturated pore in the medium of its
/// most permeable porous neighbour (6.5); otherwise not at all.
fn participant(i: usize, table: &[Option<Coefficients>], solid_density: &[Real], ctx: &StepContext) -> Participant {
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
