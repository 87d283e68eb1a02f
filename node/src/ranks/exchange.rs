//! [`Exchange`] over MPI (rsmpi): byte buffers by `MPI_Alltoallv` after their
//! sizes by `MPI_Alltoall`, reductions by `MPI_Allreduce`.

use mpi::collective::SystemOperation;
use mpi::datatype::{Partition, PartitionMut};
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use mpi::Count;
use soak_core::decomposition::{Exchange, Reduce};

pub struct MpiExchange {
    world: SimpleCommunicator,
}

impl MpiExchange {
    pub fn new(world: SimpleCommunicator) -> Self {
        Self { world }
    }
}

// SAFETY: MPI is initialised single-threaded (`MPI_THREAD_SINGLE`) and the
// exchange is only ever called by the simulation's thread (every method takes
// `&mut self`): it moves with the simulation, whose parallel stages share it
// by reference without calling it.
unsafe impl Send for MpiExchange {}
unsafe impl Sync for MpiExchange {}

fn displacements(counts: &[Count]) -> Vec<Count> {
    counts.iter().scan(0, |offset, &c| Some(std::mem::replace(offset, *offset + c))).collect()
}

impl Exchange for MpiExchange {
    fn rank(&self) -> usize {
        self.world.rank() as usize
    }

    fn ranks(&self) -> usize {
        self.world.size() as usize
    }

    fn all_to_all(&mut self, outgoing: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        let send_counts: Vec<Count> = outgoing.iter().map(|b| b.len() as Count).collect();
        let mut receive_counts = vec![0 as Count; self.ranks()];
        self.world.all_to_all_into(&send_counts[..], &mut receive_counts[..]);
        // One byte more than the counts ask for: OpenMPI refuses the dangling
        // pointer of an empty buffer ("invalid argument"), even for zero counts.
        let mut send: Vec<u8> = outgoing.concat();
        send.push(0);
        let mut receive = vec![0u8; receive_counts.iter().map(|&c| c as usize).sum::<usize>() + 1];
        let (send_displs, receive_displs) = (displacements(&send_counts), displacements(&receive_counts));
        {
            let send = Partition::new(&send[..], &send_counts[..], &send_displs[..]);
            let mut receive = PartitionMut::new(&mut receive[..], &receive_counts[..], &receive_displs[..]);
            self.world.all_to_all_varcount_into(&send, &mut receive);
        }
        receive_displs
            .iter()
            .zip(&receive_counts)
            .map(|(&start, &count)| receive[start as usize..(start + count) as usize].to_vec())
            .collect()
    }

    fn all_reduce(&mut self, value: f64, op: Reduce) -> f64 {
        let mut out = 0.0f64;
        let operation = match op {
            Reduce::Min => SystemOperation::min(),
            Reduce::Max => SystemOperation::max(),
            Reduce::Sum => SystemOperation::sum(),
        };
        self.world.all_reduce_into(&value, &mut out, operation);
        out
    }
}
