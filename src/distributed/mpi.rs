//! The ranks as MPI processes (the `mpi` feature): [`Comm`] over rsmpi's world communicator.
//!
//! Build with `cargo build --release --features mpi` (Debian: `libopenmpi-dev openmpi-bin
//! libclang-dev`) and start with `mpirun -n 4 sablier …`. The collectives are MPI's
//! (`MPI_Allgatherv`, `MPI_Alltoallv`), each preceded by the exchange of the byte counts; the
//! pipeline's message is a standard send, small enough to leave at once; the halo's exchange with
//! the neighbours posts its sends as immediate ones (`MPI_Isend`) before it receives, so that two
//! ranks sending each other a large message do not wait for each other.

use super::Comm;
use mpi::Count;
use mpi::datatype::{Partition, PartitionMut};
use mpi::request::WaitGuard;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

/// The MPI world of this process: its universe (MPI is finalised when it is dropped) and its
/// communicator.
pub struct Mpi {
    /// Kept for its drop, which finalises MPI.
    _universe: mpi::environment::Universe,
    world: SimpleCommunicator,
}

impl Mpi {
    /// MPI started for this process; None if it was started already.
    pub fn start() -> Option<Self> {
        let universe = mpi::initialize()?;
        let world = universe.world();
        Some(Mpi { _universe: universe, world })
    }
}

/// The displacements of consecutive blocks of `counts` bytes.
fn displacements(counts: &[Count]) -> Vec<Count> {
    counts
        .iter()
        .scan(0, |at, &c| {
            let d = *at;
            *at += c;
            Some(d)
        })
        .collect()
}

/// `buf` cut into blocks of `counts` bytes.
fn split(buf: Vec<u8>, counts: &[Count]) -> Vec<Vec<u8>> {
    let mut out = Vec::with_capacity(counts.len());
    let mut at = 0;
    for &c in counts {
        out.push(buf[at..at + c as usize].to_vec());
        at += c as usize;
    }
    out
}

impl Comm for Mpi {
    fn rank(&self) -> usize {
        self.world.rank() as usize
    }

    fn size(&self) -> usize {
        self.world.size() as usize
    }

    fn allgather(&self, bytes: Vec<u8>) -> Vec<Vec<u8>> {
        let size = self.size();
        let count = Count::try_from(bytes.len()).expect("a message below 2 GiB");
        let mut counts = vec![0 as Count; size];
        self.world.all_gather_into(&count, &mut counts[..]);
        if counts.iter().all(|&c| c == 0) {
            // Nothing to gather (Open MPI refuses a varcount gather of no bytes at all).
            return vec![Vec::new(); size];
        }
        let displs = displacements(&counts);
        let mut buf = vec![0u8; counts.iter().map(|&c| c as usize).sum()];
        {
            let mut partition = PartitionMut::new(&mut buf[..], &counts[..], &displs[..]);
            self.world.all_gather_varcount_into(&bytes[..], &mut partition);
        }
        split(buf, &counts)
    }

    fn alltoall(&self, bytes: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        assert_eq!(bytes.len(), self.size(), "one message per rank");
        let send_counts: Vec<Count> =
            bytes.iter().map(|b| Count::try_from(b.len()).expect("a message below 2 GiB")).collect();
        let mut recv_counts = vec![0 as Count; self.size()];
        self.world.all_to_all_into(&send_counts[..], &mut recv_counts[..]);
        let flat = bytes.concat();
        let (send_displs, recv_displs) = (displacements(&send_counts), displacements(&recv_counts));
        let mut buf = vec![0u8; recv_counts.iter().map(|&c| c as usize).sum()];
        {
            let send = Partition::new(&flat[..], &send_counts[..], &send_displs[..]);
            let mut recv = PartitionMut::new(&mut buf[..], &recv_counts[..], &recv_displs[..]);
            self.world.all_to_all_varcount_into(&send, &mut recv);
        }
        split(buf, &recv_counts)
    }

    fn send(&self, to: usize, bytes: Vec<u8>) {
        self.world.process_at_rank(to as i32).send(&bytes[..]);
    }

    fn recv(&self, from: usize) -> Vec<u8> {
        self.world.process_at_rank(from as i32).receive_vec::<u8>().0
    }

    fn exchange(&self, out: Vec<(usize, Vec<u8>)>, from: &[usize]) -> Vec<Vec<u8>> {
        mpi::request::scope(|scope| {
            // The guards wait for their sends when they drop, at the end of the scope.
            let _sent: Vec<WaitGuard<'_, [u8], _>> = out
                .iter()
                .map(|(q, b)| WaitGuard::from(self.world.process_at_rank(*q as i32).immediate_send(scope, &b[..])))
                .collect();
            from.iter().map(|&q| self.world.process_at_rank(q as i32).receive_vec::<u8>().0).collect()
        })
    }
}
