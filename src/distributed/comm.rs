//! What the ranks of a distributed run say to each other: a few collectives over bytes
//! ([`Comm`]), on MPI ([`super::mpi`], the `mpi` feature) or, for the tests and for one process,
//! on threads of one process ([`Threads`]).
//!
//! Every rank calls the same collectives in the same order; the messages between two ranks
//! arrive in the order they were sent. Reductions are done by each rank over the gathered values
//! in rank order, never by a library's reduction: the same bits on every rank and in every run.

use std::sync::mpsc::{Receiver, Sender, channel};

/// The collectives a rank needs: gather to all, all to all, a message to one rank, and the
/// exchange with its neighbours.
pub trait Comm {
    /// This rank, `0..size`.
    fn rank(&self) -> usize;
    /// The number of ranks.
    fn size(&self) -> usize;
    /// Every rank's `bytes`, in rank order, on every rank.
    fn allgather(&self, bytes: Vec<u8>) -> Vec<Vec<u8>>;
    /// `bytes[q]` to rank `q` (one entry per rank, this one's included); what each rank sent to
    /// this one, in rank order.
    fn alltoall(&self, bytes: Vec<Vec<u8>>) -> Vec<Vec<u8>>;
    /// `bytes` to rank `to`, without waiting for it to be received (or only as long as a small
    /// message takes).
    fn send(&self, to: usize, bytes: Vec<u8>);
    /// The next message from rank `from`, waiting for it.
    fn recv(&self, from: usize) -> Vec<u8>;
    /// The exchange with some ranks only (the halo's neighbours): each `(q, bytes)` of `out` to
    /// rank `q`, none waiting for its receiver, then the next message from each rank of `from`, in
    /// that order. Every rank named in `from` must name this one in its `out`, and the reverse;
    /// no other rank takes part.
    fn exchange(&self, out: Vec<(usize, Vec<u8>)>, from: &[usize]) -> Vec<Vec<u8>> {
        for (q, b) in out {
            self.send(q, b);
        }
        from.iter().map(|&q| self.recv(q)).collect()
    }
}

/// Serialise a message (bincode).
pub(super) fn encode<T: serde::Serialize>(value: &T) -> Vec<u8> {
    bincode::serialize(value).expect("an in-memory message serialises")
}

/// Read a message back (bincode); a message that does not decode is a bug of the sender, not bad
/// input, so it panics with what was expected.
pub(super) fn decode<T: serde::de::DeserializeOwned>(bytes: &[u8]) -> T {
    bincode::deserialize(bytes)
        .unwrap_or_else(|e| panic!("a message of {} bytes that is no {}: {e}", bytes.len(), std::any::type_name::<T>()))
}

/// Every rank's value, in rank order.
pub(super) fn gather_all<T: serde::Serialize + serde::de::DeserializeOwned>(comm: &impl Comm, value: &T) -> Vec<T> {
    comm.allgather(encode(value)).iter().map(|b| decode(b)).collect()
}

/// Every rank's value, in rank order, on rank `root` alone (none on the others, which send theirs
/// and hold nothing more; a collective).
pub(super) fn gather_to<T: serde::Serialize + serde::de::DeserializeOwned>(
    comm: &impl Comm,
    root: usize,
    value: &T,
) -> Option<Vec<T>> {
    if comm.rank() != root {
        comm.send(root, encode(value));
        return None;
    }
    Some((0..comm.size()).map(|q| if q == root { decode(&encode(value)) } else { decode(&comm.recv(q)) }).collect())
}

/// The ranks of one process, each on its own thread, joined by channels: the reference the MPI
/// ranks are tested against, and what `sablier` uses without MPI.
pub struct Threads {
    rank: usize,
    size: usize,
    /// `to[q]`: to rank `q`.
    to: Vec<Sender<Vec<u8>>>,
    /// `from[q]`: from rank `q`.
    from: Vec<Receiver<Vec<u8>>>,
}

impl Threads {
    /// Run `body(comm)` on `size` ranks, one thread each (each with a rayon pool of `threads`
    /// threads for its world), and return what each rank returned, in rank order.
    pub fn run<R: Send>(size: usize, threads: usize, body: impl Fn(Threads) -> R + Sync) -> Vec<R> {
        assert!(size >= 1 && threads >= 1, "at least one rank of one thread");
        // channel (a, b): from a to b.
        let mut senders: Vec<Vec<Option<Sender<Vec<u8>>>>> =
            (0..size).map(|_| (0..size).map(|_| None).collect()).collect();
        let mut receivers: Vec<Vec<Option<Receiver<Vec<u8>>>>> =
            (0..size).map(|_| (0..size).map(|_| None).collect()).collect();
        for a in 0..size {
            for b in 0..size {
                let (s, r) = channel();
                senders[a][b] = Some(s);
                receivers[b][a] = Some(r);
            }
        }
        let comms: Vec<Threads> = senders
            .into_iter()
            .zip(receivers)
            .enumerate()
            .map(|(rank, (to, from))| Threads {
                rank,
                size,
                to: to.into_iter().map(|s| s.expect("every channel made")).collect(),
                from: from.into_iter().map(|r| r.expect("every channel made")).collect(),
            })
            .collect();
        let body = &body;
        std::thread::scope(|scope| {
            let handles: Vec<_> = comms
                .into_iter()
                .map(|comm| {
                    scope.spawn(move || {
                        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a thread pool");
                        pool.install(|| body(comm))
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))).collect()
        })
    }
}

impl Comm for Threads {
    fn rank(&self) -> usize {
        self.rank
    }

    fn size(&self) -> usize {
        self.size
    }

    fn allgather(&self, bytes: Vec<u8>) -> Vec<Vec<u8>> {
        for q in 0..self.size {
            self.send(q, bytes.clone());
        }
        (0..self.size).map(|q| self.recv(q)).collect()
    }

    fn alltoall(&self, bytes: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        assert_eq!(bytes.len(), self.size, "one message per rank");
        for (q, b) in bytes.into_iter().enumerate() {
            self.send(q, b);
        }
        (0..self.size).map(|q| self.recv(q)).collect()
    }

    fn send(&self, to: usize, bytes: Vec<u8>) {
        // The receiving thread ends only after its last receive, or by a panic that the join
        // passes on: a failed send is part of that panic.
        let _ = self.to[to].send(bytes);
    }

    fn recv(&self, from: usize) -> Vec<u8> {
        self.from[from].recv().unwrap_or_else(|_| panic!("rank {} ended before rank {} heard from it", from, self.rank))
    }
}
