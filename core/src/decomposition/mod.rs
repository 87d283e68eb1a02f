//! Domain decomposition: one simulation split over ranks (processes on one or
//! many machines, or threads), the way DualSPHysics' multi-GPU version, GPUSPH
//! and SPH-flow scale. Core knows nothing of MPI: ranks talk through an
//! [`Exchange`] (the node's MPI ranks, or [`ThreadExchange`] in one process).
//!
//! - **Slabs** ([`Slabs`]) along the scene's longest axis, boundaries on
//!   multiples of the neighbour grid's cell, each rank starting with about the
//!   same number of particles.
//! - **Halos.** Each rank also holds copies (ghosts) of the other ranks'
//!   particles within [`Decomposition::halo_m`] of its slab: three supports
//!   plus the Verlet skin. Three, because an own particle's pressure force
//!   reads its neighbours' pressures, a pressure is WCSPH's Shepard-normalised
//!   density ρ' (Eq 3.5), a neighbour sum of the raw densities, and a raw
//!   density is a neighbour sum again: with ghosts three supports deep, every
//!   value an own particle reads is computed right on its own rank, and a step
//!   needs one exchange, not one per level (one support and an exchange after
//!   each level would send less per rebuild and more per step).
//! - **Migration.** When the neighbour lists are rebuilt (a decision all ranks
//!   take together, on the largest displacement of any rank), ghosts are
//!   dropped, particles that left a slab go to their new owner, and the halos
//!   are sent again. Between rebuilds a particle moves less than half the
//!   skin, which the halo's skin covers.
//! - **Refresh.** After each step's integration every ghost is overwritten
//!   with its owner's particle, all fields: at once where a model changes
//!   particles after the integration (and keeps the ghosts their owners'
//!   particles itself), else at the start of the next step unless that step
//!   redistributes (which sends the halos anew).
//! - **Reductions.** Δt is the minimum over ranks; the diagnostics sum and take
//!   maxima over ranks.
//! - **Implicit solvers** exchange their unknowns: DFSPH's Jacobi iteration
//!   refreshes the ghosts' β before its first sweep and after every sweep
//!   ([`Decomposition::refresh_values`]), and sums its errors over the ranks
//!   in fixed point ([`Decomposition::sum_exact`]), so every rank stops at the
//!   same iteration as one rank would.
//! - **Rigid bodies** sum the forces and torques of their particles on each
//!   rank in fixed point ([`exact`]), add the ranks' sums, and every rank moves
//!   every body the same.
//! - **Porous flow** (module docs of `porous_lenaerts2009`) refreshes on the ghosts
//!   every value a neighbour reads before it is read (the limiters' scales,
//!   the masses after each sub-step, the expulsion velocities), takes its
//!   bounds over all ranks, and chooses hand-overs and drops by rules that
//!   read only a neighbourhood. Absorbed and merged particles go on every
//!   rank that holds them ([`Decomposition::remove`]); new drops take ids in
//!   the order of their emitters' ids over all ranks, and rigid porous bodies
//!   sum their changing masses in fixed point like their forces.
//! - **Load balance** ([`balance`]): at a redistribution the cuts move by the
//!   ranks' measured busy time.
//!
//! **Results do not depend on the rank count.** A particle's every neighbour
//! sum runs over the same neighbours in the same order on any split: the
//! Z-order sorts by cell and then by id ([`crate::neighbours::zorder_permutation`]),
//! so a rank's particles (own and ghosts) come out in the order the whole set
//! does, and the grid search visits cells and their points in that order. The
//! minimum of Δt and the fixed-point error sums are exact. So positions are
//! bitwise those of one rank.
//!
//! Not decomposed yet, and refused with the reason by `Simulation::decompose`:
//! emitters (jets), and the methods with non-local state or deeper reach:
//! sand, elastic bodies, cloth and thin boundaries, heat diffusion and
//! material transitions.

pub mod balance;
mod changes;
pub mod exact;
mod slabs;
#[cfg(test)]
mod tests;
mod threads;

pub use slabs::Slabs;
pub use threads::ThreadExchange;

use crate::particles::{Particles, PermuteScratch, WireError};
use crate::Real;
use std::time::Instant;

/// An associative operation over one value per rank, applied in rank order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reduce {
    Min,
    Max,
    Sum,
}

impl Reduce {
    pub fn over(self, values: impl Iterator<Item = f64>) -> f64 {
        match self {
            Reduce::Min => values.fold(f64::INFINITY, f64::min),
            Reduce::Max => values.fold(f64::NEG_INFINITY, f64::max),
            Reduce::Sum => values.sum(),
        }
    }
}

/// How ranks talk: every rank calls the same methods in the same order.
pub trait Exchange: Send + Sync {
    fn rank(&self) -> usize;
    fn ranks(&self) -> usize;
    /// Sends `outgoing[r]` to every rank r (one entry per rank; this rank's own
    /// is handed back) and returns, by rank, what each sent to this one.
    fn all_to_all(&mut self, outgoing: Vec<Vec<u8>>) -> Vec<Vec<u8>>;
    /// `op` over every rank's `value`, on every rank.
    fn all_reduce(&mut self, value: f64, op: Reduce) -> f64;

    /// Every rank's bytes on rank 0 (by rank), `None` elsewhere.
    fn gather(&mut self, bytes: Vec<u8>) -> Option<Vec<Vec<u8>>> {
        let mut outgoing = vec![Vec::new(); self.ranks()];
        outgoing[0] = bytes;
        let received = self.all_to_all(outgoing);
        (self.rank() == 0).then_some(received)
    }

    /// Rank 0's bytes, on every rank.
    fn broadcast(&mut self, bytes: Vec<u8>) -> Vec<u8> {
        let outgoing = if self.rank() == 0 { vec![bytes; self.ranks()] } else { vec![Vec::new(); self.ranks()] };
        self.all_to_all(outgoing).swap_remove(0)
    }
}

/// What the exchange carried, for `soak bench --only mpi`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Traffic {
    /// Particle bytes this rank sent to other ranks: migrants, halos, refreshes.
    pub bytes_sent: u64,
    /// Rebuilds (migration and new halos) so far.
    pub redistributions: u64,
    /// Ghosts this rank holds now.
    pub ghosts: usize,
    /// Particles this rank owns now.
    pub owned: usize,
    /// Times the cuts moved to balance the measured load.
    pub rebalances: u64,
    /// Busiest over mean busy time of the ranks at the last redistribution.
    pub imbalance: f64,
}

/// One rank's share of a decomposed simulation.
pub struct Decomposition {
    exchange: Box<dyn Exchange>,
    pub slabs: Slabs,
    /// Per local index: whether this rank owns the particle (false: a ghost).
    owned: Vec<bool>,
    /// Ids of own particles that are ghosts on each rank, in the order sent.
    ghosts_sent: Vec<Vec<u32>>,
    /// Ids of the ghosts received from each rank, in the order received.
    ghosts_received: Vec<Vec<u32>>,
    /// Local index by id (refreshed after each redistribution and reordering).
    index_by_id: Vec<u32>,
    traffic: Traffic,
    /// The grid cell the cuts lie on.
    cell: Real,
    /// Since when, and how long of it this rank spent in the exchange (waiting for the others).
    busy_since: Instant,
    exchanging_s: f64,
    /// Busiest over mean busy time above which the cuts move.
    balance_limit: f64,
    /// The ghosts are older than their owners' particles ([`Decomposition::defer_refresh`]).
    ghosts_stale: bool,
}

impl Decomposition {
    /// This rank's share of `slabs`, whose cuts lie on multiples of `cell`.
    pub fn new(exchange: Box<dyn Exchange>, slabs: Slabs, cell: Real) -> Self {
        let ranks = exchange.ranks();
        Self {
            exchange,
            slabs,
            owned: Vec::new(),
            ghosts_sent: vec![Vec::new(); ranks],
            ghosts_received: vec![Vec::new(); ranks],
            index_by_id: Vec::new(),
            traffic: Traffic::default(),
            cell,
            busy_since: Instant::now(),
            exchanging_s: 0.0,
            balance_limit: balance::IMBALANCE_LIMIT,
            ghosts_stale: false,
        }
    }

    /// Moves the cuts when the busiest rank works more than `limit` times the
    /// mean (default [`balance::IMBALANCE_LIMIT`]; 0: at every redistribution).
    pub fn set_balance_limit(&mut self, limit: f64) {
        self.balance_limit = limit;
    }

    pub fn rank(&self) -> usize {
        self.exchange.rank()
    }

    pub fn ranks(&self) -> usize {
        self.exchange.ranks()
    }

    /// Neighbour levels a step reads through (module docs).
    pub const HALO_SUPPORTS: Real = 3.0;

    /// How deep the halos are for particles of support `max_h` and a Verlet skin `skin`.
    pub fn halo_m(max_h: Real, skin: Real) -> Real {
        Self::HALO_SUPPORTS * max_h + skin
    }

    /// Per local index: whether this rank owns the particle.
    pub fn owned(&self) -> &[bool] {
        &self.owned
    }

    pub fn traffic(&self) -> Traffic {
        self.traffic
    }

    pub fn reduce(&mut self, value: f64, op: Reduce) -> f64 {
        self.exchanging(|e| e.all_reduce(value, op))
    }

    /// Runs `f` on the exchange, its time booked as waiting for the other
    /// ranks, not as this rank's work ([`balance`]).
    fn exchanging<T>(&mut self, f: impl FnOnce(&mut dyn Exchange) -> T) -> T {
        let start = Instant::now();
        let result = f(self.exchange.as_mut());
        self.exchanging_s += start.elapsed().as_secs_f64();
        result
    }

    pub fn exchange(&mut self) -> &mut dyn Exchange {
        self.exchange.as_mut()
    }

    /// Keeps only this rank's particles of a simulation every rank built whole.
    pub fn keep_own(&mut self, particles: &mut Particles, scratch: &mut PermuteScratch) {
        let me = self.rank();
        let doomed: Vec<bool> = particles.x.iter().map(|x| self.slabs.owner(x) != me).collect();
        particles.remove(&doomed, scratch);
        self.owned = vec![true; particles.len()];
    }

    /// Drops the ghosts, sends particles that left this rank's slab to their
    /// owner, and exchanges new halos `halo_m` deep. The caller reorders the
    /// particles afterwards and then calls [`Decomposition::reindex`].
    pub fn redistribute(
        &mut self,
        particles: &mut Particles,
        halo_m: Real,
        scratch: &mut PermuteScratch,
    ) -> Result<(), WireError> {
        let (me, ranks) = (self.rank(), self.ranks());
        let ghosts: Vec<bool> = self.owned.iter().map(|o| !o).collect();
        particles.remove(&ghosts, scratch);
        self.rebalance(particles);

        let mut outgoing = vec![Vec::new(); ranks];
        let mut leaving = vec![false; particles.len()];
        for (k, x) in particles.x.iter().enumerate() {
            let owner = self.slabs.owner(x);
            if owner != me {
                particles.encode(k, &mut outgoing[owner]);
                leaving[k] = true;
            }
        }
        particles.remove(&leaving, scratch);
        for bytes in self.send(outgoing) {
            let mut rest = &bytes[..];
            while !rest.is_empty() {
                particles.push_encoded(&mut rest)?;
            }
        }
        let owned_count = particles.len();

        let mut outgoing = vec![Vec::new(); ranks];
        for sent in &mut self.ghosts_sent {
            sent.clear();
        }
        for (k, x) in particles.x.iter().enumerate() {
            for r in self.slabs.near(x, halo_m, me) {
                particles.encode(k, &mut outgoing[r]);
                self.ghosts_sent[r].push(particles.id[k]);
            }
        }
        for (from, bytes) in self.send(outgoing).into_iter().enumerate() {
            self.ghosts_received[from].clear();
            let mut rest = &bytes[..];
            while !rest.is_empty() {
                particles.push_encoded(&mut rest)?;
                self.ghosts_received[from].push(*particles.id.last().expect("just pushed"));
            }
        }
        self.owned = (0..particles.len()).map(|k| k < owned_count).collect();
        self.traffic.redistributions += 1;
        self.ghosts_stale = false;
        Ok(())
    }

    /// After the particles were reordered: which local indices are own.
    pub fn reindex(&mut self, particles: &Particles) {
        particles.index_by_id(&mut self.index_by_id);
        let mut owned = vec![true; particles.len()];
        for &id in self.ghosts_received.iter().flatten() {
            owned[self.index_by_id[id as usize] as usize] = false;
        }
        self.owned = owned;
        self.traffic.ghosts = self.owned.iter().filter(|o| !**o).count();
        self.traffic.owned = self.owned.len() - self.traffic.ghosts;
    }

    /// The ghosts are refreshed when next needed, not now
    /// ([`Decomposition::refresh_if_deferred`]): a redistribution that comes
    /// first sends them anew (DFSPH redistributes at every step).
    pub fn defer_refresh(&mut self) {
        self.ghosts_stale = true;
    }

    /// The refresh [`Decomposition::defer_refresh`] put off, if no
    /// redistribution has made it needless.
    pub fn refresh_if_deferred(&mut self, particles: &mut Particles) -> Result<(), WireError> {
        if self.ghosts_stale {
            self.refresh(particles)?;
        }
        Ok(())
    }

    /// Overwrites every ghost with its owner's particle as it is now.
    pub fn refresh(&mut self, particles: &mut Particles) -> Result<(), WireError> {
        self.ghosts_stale = false;
        let index = &self.index_by_id;
        let outgoing: Vec<Vec<u8>> = self
            .ghosts_sent
            .iter()
            .map(|ids| {
                let mut bytes = Vec::new();
                for &id in ids {
                    particles.encode(index[id as usize] as usize, &mut bytes);
                }
                bytes
            })
            .collect();
        let received = self.send(outgoing);
        for (bytes, ids) in received.iter().zip(&self.ghosts_received) {
            let mut rest = &bytes[..];
            for &id in ids {
                particles.overwrite_encoded(self.index_by_id[id as usize] as usize, &mut rest)?;
            }
        }
        Ok(())
    }

    /// Overwrites every ghost's entry of `values` (one per local particle)
    /// with its owner's: what a solver exchanges between its iterations.
    pub fn refresh_values(&mut self, values: &mut [Real]) {
        self.refresh_columns(&mut [values]);
    }

    /// [`Decomposition::refresh_values`] for several columns in one exchange.
    pub fn refresh_columns(&mut self, columns: &mut [&mut [Real]]) {
        const SIZE: usize = std::mem::size_of::<Real>();
        let index = &self.index_by_id;
        let outgoing: Vec<Vec<u8>> = self
            .ghosts_sent
            .iter()
            .map(|ids| {
                let mut bytes = Vec::with_capacity(ids.len() * columns.len() * SIZE);
                for &id in ids {
                    for column in columns.iter() {
                        bytes.extend_from_slice(&column[index[id as usize] as usize].to_le_bytes());
                    }
                }
                bytes
            })
            .collect();
        let received = self.send(outgoing);
        for (bytes, ids) in received.iter().zip(&self.ghosts_received) {
            let mut values = bytes.chunks_exact(SIZE).map(|c| Real::from_le_bytes(c.try_into().expect("one value")));
            for &id in ids {
                let k = self.index_by_id[id as usize] as usize;
                for column in columns.iter_mut() {
                    column[k] = values.next().expect("the owner sends every column");
                }
            }
        }
    }

    /// The sum of every rank's `value`: integers, so exact in any order.
    pub fn sum_exact(&mut self, value: i128) -> i128 {
        let mut values = [value];
        self.sum_exact_all(&mut values);
        values[0]
    }

    /// Each of `values` summed over every rank (every rank passes as many), in one exchange.
    pub fn sum_exact_all(&mut self, values: &mut [i128]) {
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let ranks = self.ranks();
        let received = self.exchanging(|e| e.all_to_all(vec![bytes; ranks]));
        values.fill(0);
        for part in received {
            for (v, chunk) in values.iter_mut().zip(part.chunks_exact(16)) {
                *v = v.saturating_add(i128::from_le_bytes(chunk.try_into().expect("16 bytes")));
            }
        }
    }

    /// Every rank's own particles on rank 0, in id order (`None` on the others).
    pub fn gather(
        &mut self,
        particles: &Particles,
        scratch: &mut PermuteScratch,
    ) -> Result<Option<Particles>, WireError> {
        let mut bytes = Vec::new();
        for k in (0..particles.len()).filter(|&k| self.owned[k]) {
            particles.encode(k, &mut bytes);
        }
        let Some(parts) = self.exchanging(|e| e.gather(bytes)) else { return Ok(None) };
        let mut all = particles.clone();
        all.remove(&vec![true; all.len()], scratch);
        for part in parts {
            let mut rest = &part[..];
            while !rest.is_empty() {
                all.push_encoded(&mut rest)?;
            }
        }
        let mut order: Vec<u32> = (0..all.len() as u32).collect();
        order.sort_unstable_by_key(|&k| all.id[k as usize]);
        all.permute(&order, scratch);
        Ok(Some(all))
    }

    /// Moves the cuts when the ranks' busy times since the last call differ
    /// too much ([`balance`]); `particles` are this rank's own, without ghosts.
    fn rebalance(&mut self, particles: &Particles) {
        let busy = (self.busy_since.elapsed().as_secs_f64() - self.exchanging_s).max(0.0);
        let ranks = self.ranks() as f64;
        let busiest = self.reduce(busy, Reduce::Max);
        let mean = self.reduce(busy, Reduce::Sum) / ranks;
        self.traffic.imbalance = if mean > 0.0 { busiest / mean } else { 1.0 };
        if self.traffic.imbalance > self.balance_limit {
            self.move_cuts(particles, busy);
        }
        self.busy_since = Instant::now();
        self.exchanging_s = 0.0;
    }

    /// New cuts that give each rank the same share of the cost `busy` spread over this rank's `particles`.
    fn move_cuts(&mut self, particles: &Particles, busy: f64) {
        let axis = self.slabs.axis;
        let along = || particles.x.iter().map(|x| crate::real_to_f64(x[axis]));
        let lo = self.reduce(along().fold(f64::INFINITY, f64::min), Reduce::Min) as Real;
        let hi = self.reduce(along().fold(f64::NEG_INFINITY, f64::max), Reduce::Max) as Real;
        // No particle on any rank: nothing to balance.
        if !(lo.is_finite() && hi.is_finite()) {
            return;
        }
        let (n, width) = balance::bins(lo, hi, self.cell);
        let per_particle = busy / particles.len().max(1) as f64;
        let mut cost = vec![0.0; n];
        for x in along() {
            cost[(((x as Real - lo) / width) as usize).min(n - 1)] += per_particle;
        }
        let ranks = self.ranks();
        let gathered = self.exchanging(|e| e.gather(balance::encode(&cost)));
        let cuts = gathered.map_or_else(Vec::new, |parts| {
            let mut total = vec![0.0; n];
            for part in parts {
                for (t, c) in total.iter_mut().zip(balance::decode(&part)) {
                    *t += c;
                }
            }
            let cuts: Vec<f64> =
                balance::cuts_for(&total, lo, width, ranks).into_iter().map(crate::real_to_f64).collect();
            balance::encode(&cuts)
        });
        let cuts = balance::decode(&self.exchanging(|e| e.broadcast(cuts)));
        self.slabs.cuts = cuts.into_iter().map(|c| c as Real).collect();
        self.traffic.rebalances += 1;
    }

    fn send(&mut self, mut outgoing: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        let me = self.rank();
        outgoing[me].clear();
        self.traffic.bytes_sent += outgoing.iter().map(|b| b.len() as u64).sum::<u64>();
        self.exchanging(|e| e.all_to_all(outgoing))
    }
}
