//! When the exchange runs (multi-rate stepping, soak's choice beyond the
//! thesis, which applies Eq 6.9 with every mechanical step).
//!
//! Porous flow is slow next to the pressure waves that set the mechanical time
//! step: in `four_sponges` at 5 mm the fastest particle's outflow would empty
//! it in 4–18 × 10⁻⁴ s while the step is 1.3 × 10⁻⁵ s. So the exchange
//! (participants, pore velocities, pair rates, transfers, emission) runs over
//! the time gathered since its last run, before that interval would pass the
//! bound the last run found ([`super::MAX_OUTFLOW_SHARE_PER_INTERVAL`] of what
//! the fastest particle holds flowing out) — and at least every
//! [`MAX_STEPS_BETWEEN_EXCHANGES`] steps, so water arriving at a dry body
//! waits at most that many steps. Each run is exact (its limiters see the
//! whole interval), so only the timing of the transfers changes, never the
//! total.

use crate::Real;

/// The exchange runs at least every this many steps.
pub const MAX_STEPS_BETWEEN_EXCHANGES: u32 = 8;

#[derive(Clone, Debug)]
pub(super) struct ExchangeSchedule {
    /// Simulated time since the last exchange (s), this step's included once it ends.
    pending_s: Real,
    steps_since: u32,
    /// Whether this step exchanges.
    due: bool,
}

impl Default for ExchangeSchedule {
    fn default() -> Self {
        Self { pending_s: 0.0, steps_since: 0, due: true }
    }
}

impl ExchangeSchedule {
    /// Whether this step exchanges.
    pub fn due(&self) -> bool {
        self.due
    }

    /// Ends a step of `dt`: returns the interval to exchange over if this step
    /// was due (and starts a new interval), and decides about the next step,
    /// given the largest interval the last exchange allows (`bound_s`, infinite
    /// when nothing flowed).
    pub fn end_step(&mut self, dt: Real, bound_s: Real) -> Option<Real> {
        self.pending_s += dt;
        self.steps_since += 1;
        let interval = self.due.then_some(self.pending_s);
        if self.due {
            (self.pending_s, self.steps_since) = (0.0, 0);
        }
        // Steps are about as long as this one: the next one exchanges if waiting
        // one step more would take the interval past the bound.
        self.due = self.pending_s + 2.0 * dt > bound_s || self.steps_since + 1 >= MAX_STEPS_BETWEEN_EXCHANGES;
        interval
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intervals_add_up_to_the_simulated_time_and_keep_the_bound() {
        let mut schedule = ExchangeSchedule::default();
        let (mut total, mut exchanged) = (0.0, 0.0);
        for step in 0..1000 {
            let dt = 1e-4 * (1.0 + 0.1 * ((step % 7) as Real));
            assert!(step > 0 || schedule.due(), "the first step exchanges");
            if let Some(interval) = schedule.end_step(dt, 5e-4) {
                // Past the bound only by how much one step is longer than the one before.
                assert!(interval <= 5e-4 + 0.6e-4, "interval {interval} past the bound");
                exchanged += interval;
            }
            total += dt;
        }
        // Everything but the last open interval was exchanged.
        assert!(total - exchanged < 7e-4, "{total} against {exchanged}");
    }

    #[test]
    fn without_a_bound_it_still_exchanges_every_few_steps() {
        let mut schedule = ExchangeSchedule::default();
        let runs = (0..80).filter(|_| schedule.end_step(1e-5, Real::INFINITY).is_some()).count();
        assert_eq!(runs, 80 / MAX_STEPS_BETWEEN_EXCHANGES as usize);
    }
}
