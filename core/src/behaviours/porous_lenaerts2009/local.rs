//! Local sub-steps of an exchange (soak's choice beyond the thesis, whose
//! Eq 6.9 takes one explicit step with every mechanical step).
//!
//! An exchange interval longer than the fastest particle's bound
//! ([`super::MAX_OUTFLOW_SHARE_PER_STEP`], [`super::MAX_FILL_SHARE`]) used to
//! be cut into sub-steps that every pair took, each followed by an evaluation
//! of the rates wherever a mass had moved: in `four_sponges` at 5 mm that was
//! 12 sub-steps per exchange over 4900 particles to keep 370 (the wet front,
//! the pool's edge) within their bounds, and the exchange cost 37 ms of a
//! 48 ms step (measured).
//!
//! Now only the pairs of the particles whose own rates bind them (the fast
//! particles) are sub-stepped, and only their region (the particles of those
//! pairs) is evaluated again between the sub-steps; every other pair moves
//! its mass over the whole interval at once, after them, with the rates of
//! the full evaluation (an operator split: each part is an explicit Euler
//! step of its own pairs, as accurate as the bound of its own particles
//! allows). A particle with both kinds of pairs is slow, so its own bound
//! holds for all its flows over the interval. The limiters see the masses
//! each part starts from, so the total stays exact and every particle
//! between empty and full.
//!
//! Split over ranks, the fast flags and the region are taken from their
//! owners on the ghosts, and the sub-steps' bound is the largest over every
//! rank's own fast particles, so every rank takes the same sub-steps.

use super::evaluation::{participant, pore_velocity, total_outflow};
use super::{sub_step_bound_s, Flow, PorousLenaerts2009, MAX_SUB_STEPS};
use crate::pipeline::StepContext;
use crate::Real;
use rayon::prelude::*;

/// Which pairs one sub-step of an exchange moves mass over.
#[derive(Clone, Copy)]
pub(super) enum Pairs<'a> {
    /// Every pair (an interval the bound of every particle allows).
    All,
    /// The pairs with a fast particle; `region` lists the particles they join.
    Fast { fast: &'a [bool], region: &'a [u32] },
    /// The pairs without one.
    Slow { fast: &'a [bool] },
}

impl Pairs<'_> {
    /// Whether the pair of `i` and `j` moves mass in this sub-step.
    #[inline]
    pub fn moves(&self, i: usize, j: usize) -> bool {
        match self {
            Pairs::All => true,
            Pairs::Fast { fast, .. } => fast[i] || fast[j],
            Pairs::Slow { fast } => !(fast[i] || fast[j]),
        }
    }

    /// The only particles whose mass can change, where not every one can.
    pub fn rows(&self) -> Option<&[u32]> {
        match self {
            Pairs::Fast { region, .. } => Some(region),
            _ => None,
        }
    }
}

/// `values` as `n` copies of `reset`, then `f(i)` for each of `rows` (every
/// particle without them), in parallel.
pub(super) fn fill_at<T: Copy + Send + Sync>(
    values: &mut Vec<T>,
    n: usize,
    reset: T,
    rows: Option<&[u32]>,
    f: impl Fn(usize) -> T + Sync,
) {
    values.clear();
    values.resize(n, reset);
    match rows {
        None => values.par_iter_mut().enumerate().for_each(|(i, v)| *v = f(i)),
        Some(rows) => for_rows(rows, |i| Some(f(i)), |i, v| values[i] = v),
    }
}

/// `compute(i)` for each of `rows` in parallel, then `apply(i, value)` in
/// order where it gave one.
fn for_rows<T: Send>(rows: &[u32], compute: impl Fn(usize) -> Option<T> + Sync, mut apply: impl FnMut(usize, T)) {
    let computed: Vec<Option<T>> = rows.par_iter().map(|&i| compute(i as usize)).collect();
    for (&i, value) in rows.iter().zip(computed) {
        if let Some(value) = value {
            apply(i as usize, value);
        }
    }
}

impl PorousLenaerts2009 {
    /// The exchange over `dt` when some particles' bounds are shorter: their
    /// pairs in sub-steps, then the other pairs at once (module docs).
    pub(super) fn exchange_locally(&mut self, dt: Real, ctx: &mut StepContext, doomed: &mut [bool]) {
        self.mark_fast(dt, ctx);
        let (fast, region) = (std::mem::take(&mut self.fast), std::mem::take(&mut self.region));
        let (mut remaining, mut sub_steps) = (dt, 0u32);
        loop {
            let last = sub_steps + 1 >= MAX_SUB_STEPS;
            let sub = if last { remaining } else { remaining.min(self.sub_step_bound_s()) };
            self.exchange_masses(sub, ctx, doomed, Pairs::Fast { fast: &fast, region: &region });
            remaining -= sub;
            sub_steps += 1;
            // What the region holds now: the next sub-step's limiters and the slow pairs' read it.
            self.refresh_participants(ctx, &region);
            if remaining <= 1e-9 * dt {
                break;
            }
            self.refresh_rates(ctx, &fast, &region);
        }
        self.exchange_masses(dt, ctx, doomed, Pairs::Slow { fast: &fast });
        (self.fast, self.region) = (fast, region);
    }

    /// The fast particles (own bound shorter than `dt`) and their region.
    pub(super) fn mark_fast(&mut self, dt: Real, ctx: &mut StepContext) {
        let (n, lists) = (ctx.particles.len(), ctx.neighbours);
        let mut fast = std::mem::take(&mut self.fast);
        fast.clear();
        let this = &*self;
        fast.par_extend(
            (0..n).into_par_iter().map(|i| sub_step_bound_s(this.outflow_rates(i).0, this.fill_rate(lists, i)) < dt),
        );
        self.fast = fast;
        ctx.refresh_ghosts(&mut [], &mut [], &mut [&mut self.fast]);
        let fast = &self.fast;
        let mut in_region: Vec<bool> =
            (0..n).into_par_iter().map(|i| fast[i] || lists.of(i).0.iter().any(|&j| fast[j as usize])).collect();
        ctx.refresh_ghosts(&mut [], &mut [], &mut [&mut in_region]);
        self.region.clear();
        self.region.extend((0..n as u32).filter(|&i| in_region[i as usize]));
        self.near.clear();
        self.near.resize(n, false);
    }

    /// How the region's particles that exchanged take part now.
    pub(super) fn refresh_participants(&mut self, ctx: &StepContext, region: &[u32]) {
        let (table, solid_density, change) = (&self.table, &self.solid_density, &self.change);
        let participants = &mut self.participants;
        for_rows(
            region,
            |i| (change[i] != 0.0).then(|| participant(i, table, solid_density, ctx)),
            |i, part| participants[i] = part,
        );
    }

    /// The pore velocities of the region's particles beside an exchange, the
    /// fast pairs' rates where one of their pore velocities moved, and the
    /// fast particles' bounds (the next sub-step's). A fast pair's particles
    /// are both in the region and every other particle kept its mass, so
    /// these are the values a full evaluation would give.
    pub(super) fn refresh_rates(&mut self, ctx: &mut StepContext, fast: &[bool], region: &[u32]) {
        let (lists, change) = (ctx.neighbours, &self.change);
        let exchanged = |i: usize| change[i] != 0.0;
        let near = &mut self.near;
        for_rows(region, |i| Some(exchanged(i) || lists.of(i).0.iter().any(|&j| exchanged(j as usize))), |i, is| {
            near[i] = is
        });
        let (parts, near) = (&self.participants, &self.near);
        let (pore, expulsion) = (&mut self.pore_velocity, &mut self.expulsion_velocity);
        for_rows(region, |i| near[i].then(|| pore_velocity(i, parts, ctx)), |i, v| (pore[i], expulsion[i]) = v);
        let p = &*ctx.particles;
        let flow = Flow { parts, x: &p.x, h: &p.h, pore_velocity: &self.pore_velocity };
        lists.par_fill_rows(&mut self.pair_rates, region, |i, rates| {
            for (rate, &j) in rates.iter_mut().zip(lists.of(i).0) {
                let j = j as usize;
                if (fast[i] || fast[j]) && (near[i] || near[j]) {
                    *rate = flow.rates(i, j);
                }
            }
        });
        // Every pair of a fast particle is fast: its total outflow is theirs.
        let fast_rows: Vec<u32> = region.iter().copied().filter(|&i| fast[i as usize]).collect();
        let (pair_rates, total_out) = (&self.pair_rates, &mut self.total_out);
        for_rows(&fast_rows, |i| Some(total_outflow(lists, pair_rates, i)), |i, total| total_out[i] = total);
        let owned = ctx.decomposition.as_deref().map(|d| d.owned());
        let this = &*self;
        let (outflow, fill): (Real, Real) = fast_rows
            .par_iter()
            .map(|&i| i as usize)
            .filter(|&i| owned.is_none_or(|o| o[i]))
            .map(|i| (this.outflow_rates(i).0, this.fill_rate(lists, i)))
            .reduce(|| (0.0, 0.0), |a, b| (a.0.max(b.0), a.1.max(b.1)));
        (self.max_outflow_rate, self.max_fill_rate) = (ctx.max_over_ranks(outflow), ctx.max_over_ranks(fill));
    }
}
