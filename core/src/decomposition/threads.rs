//! Ranks as threads of one process, exchanging through shared memory: the
//! decomposition's own tests (and anyone who wants to see a split run without
//! MPI) use it; the node's MPI ranks implement the same [`Exchange`].

use super::{Exchange, Reduce};
use std::sync::{Arc, Barrier, Mutex};

struct Shared {
    barrier: Barrier,
    /// mail[to][from]
    mail: Mutex<Vec<Vec<Vec<u8>>>>,
    values: Mutex<Vec<f64>>,
}

pub struct ThreadExchange {
    rank: usize,
    shared: Arc<Shared>,
}

impl ThreadExchange {
    /// One exchange per rank, for `ranks` threads.
    pub fn group(ranks: usize) -> Vec<ThreadExchange> {
        let shared = Arc::new(Shared {
            barrier: Barrier::new(ranks),
            mail: Mutex::new(vec![vec![Vec::new(); ranks]; ranks]),
            values: Mutex::new(vec![0.0; ranks]),
        });
        (0..ranks).map(|rank| ThreadExchange { rank, shared: shared.clone() }).collect()
    }

    fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
        m.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }
}

impl Exchange for ThreadExchange {
    fn rank(&self) -> usize {
        self.rank
    }

    fn ranks(&self) -> usize {
        Self::lock(&self.shared.mail).len()
    }

    fn all_to_all(&mut self, outgoing: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        {
            let mut mail = Self::lock(&self.shared.mail);
            for (to, bytes) in outgoing.into_iter().enumerate() {
                mail[to][self.rank] = bytes;
            }
        }
        self.shared.barrier.wait();
        let received = std::mem::take(&mut Self::lock(&self.shared.mail)[self.rank]);
        let ranks = received.len();
        Self::lock(&self.shared.mail)[self.rank] = vec![Vec::new(); ranks];
        self.shared.barrier.wait();
        received
    }

    fn all_reduce(&mut self, value: f64, op: Reduce) -> f64 {
        Self::lock(&self.shared.values)[self.rank] = value;
        self.shared.barrier.wait();
        let result = op.over(Self::lock(&self.shared.values).iter().copied());
        self.shared.barrier.wait();
        result
    }
}
