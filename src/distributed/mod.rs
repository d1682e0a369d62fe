//! Domain decomposition over ranks (MPI processes, or threads of one process), with the single
//! process's bits on any number of ranks.
//!
//! The grains are cut into slabs of whole cell layers along z, the axis of the flow: the cells
//! are those of the single process's neighbour grid ([`GridFrame`]), found from the bounding box,
//! largest radius and count of all grains, which the ranks reduce at every rebuild. Each rank
//! owns the grains of its layers and keeps ghost copies of the layer below and the layer above
//! (every partner of an owned grain, and every grain of its 27 cells, lies there). Its world
//! holds owned grains and ghosts together, in the single process's order restricted to them
//! (z-major cells, each in the order of the last rebuild), so that its neighbour list is the single
//! process's restricted to them, slot for slot.
//!
//! A step on every rank ([`Rank::step`]):
//! 1. the integrator's first half on all its grains (ghosts included: their state is an exact
//!    copy of their owner's, so their predicted state is too);
//! 2. whether any rank needs a rebuild (one gathered flag per rank); if so, every rank rebuilds
//!    ([`Rank`]'s `rebuild`): the frame and the layer counts reduced, the layers cut among the
//!    ranks by their measured work or grain counts ([`Balance`]: the cut follows the grains as
//!    they flow), every grain
//!    sent with its state and its contacts' history to the ranks that hold it next (all to
//!    all), the list rebuilt in the global frame, and the single process's slabs of the force
//!    evaluation found by a scan that passes from rank to rank ([`slabs`]);
//! 3. the contact forces and the integrator's second half: every contact of an owned grain is
//!    evaluated here from exact copies, and summed in the single process's order (its slabs), so
//!    each owned grain ends the step with the single process's bits; a pair across two ranks is
//!    evaluated on both, with the same result;
//! 4. every rank says whether its step failed (a small gather: a failure anywhere stops every rank
//!    with the failing rank's error), then the owners send their boundary grains' motion (what
//!    the next first half reads) to the ranks that hold them as ghosts, neighbour to neighbour.
//!
//! The pieces that depend on the decomposition (which rank holds what, the ghost layers, the
//! balance) change no bit of the result: `tests` runs the same scene on 1-4 ranks against one
//! process, bit for bit.
//!
//! A world that has run continues on any number of ranks with its list (`restart`), and
//! [`Rank::gather_world`] gives the single process's world back (what a checkpoint writes;
//! [`Rank::gather_world_to`] on one rank). A scene's run ([`RankRun`]) steps on the ranks and
//! does its bookkeeping on what they gather of the grains.
//!
//! Limits today: spheres (no clumps); the reinsertion of fallen grains (not their removal); the
//! world held whole by rank 0, which fills it (or reads it) and deals it, and gathers it for the
//! outputs ([`RankRun`], [`Rank::scattered`]); slabs along z only, so at most one rank per cell layer. Each step's ghosts go
//! between neighbours only; a rebuild's migration is an all-to-all (a recut may move a grain to
//! any rank).

pub mod comm;
mod motion;
#[cfg(feature = "mpi")]
pub mod mpi;
mod restart;
mod run;
mod slabs;

pub use comm::{Comm, Threads};
pub use run::{RankRun, abandon_run, receive_run};

use crate::contact::{ContactLaw, TangentialHistory};
use crate::neighbour::{Carried, Global, GridFrame};
use crate::{Error, Particles, Vec3, World};
use comm::{decode, encode, gather_all, gather_to};
use motion::{motion_len, read_motion, write_motion};
use serde::{Deserialize, Serialize};
use slabs::{Scan, local_slabs, scan};
use std::collections::HashMap;
use std::ops::Range;

/// One rank of a distributed run: its world (owned grains and ghosts) and its part of the
/// decomposition.
pub struct Rank<L: ContactLaw, C: Comm> {
    /// The grains this rank holds, owned and ghosts, with their list and history.
    pub world: World<L>,
    part: Part<C>,
}

/// What a rank knows of the decomposition besides its world.
struct Part<C> {
    comm: C,
    /// Local indices of the grains this rank owns.
    owned: Range<usize>,
    /// Each local grain's index in the single process's order at the last rebuild.
    gidx: Vec<u64>,
    /// The first layer (cell row along z of the frame) of each rank, `size + 1` entries.
    layers: Vec<usize>,
    /// The step's ghost exchange: for each rank that holds some owned grains as ghosts, their
    /// local indices, in order.
    sends: Vec<(usize, Vec<usize>)>,
    /// Where the ghosts from each rank go (local indices).
    recvs: Vec<(usize, Range<usize>)>,
    /// Grains in all.
    total: usize,
    /// Where the time went, and what was sent.
    cost: Cost,
    /// The integrator is Gear-5 (its predictor reads the higher derivatives too).
    gear: bool,
    /// What the cut balances.
    balance: Balance,
    /// Compute time of this rank since the last rebuild (s), for [`Balance::Work`].
    since: f64,
    /// Every cut so far, with the imbalance before and after it.
    history: Vec<Cut>,
}

/// One rebuild's cut of the layers among the ranks, as every rank knows it.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct Cut {
    /// The step of the rebuild.
    pub step: u64,
    /// Its time (s).
    pub time: f64,
    /// Ranks (those with no layer included).
    pub layers: usize,
    /// The largest owned grain count over the mean, after the cut.
    pub grains: f64,
    /// The largest compute time over the mean since the cut before (NaN at the first): the
    /// imbalance of the work the cut before left.
    pub work: f64,
}

/// What the cut of the layers among the ranks balances at each rebuild. Either way the results
/// are the same bits: only the speed depends on it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Balance {
    /// The grain counts.
    Grains,
    /// The work: each grain weighs its rank's compute time per grain since the last rebuild (a
    /// grain in a dense, slow region weighs more than one falling alone), so that the cut follows
    /// the measured cost as the flow moves the grains. At the first rebuild, the grain counts.
    #[default]
    Work,
}

/// Where a rank's time went since its start (s), and what it sent (bytes): the split of a step
/// into compute, halo exchange and rebuild (migration, balance and list), and the imbalance of
/// the cuts.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct Cost {
    /// Steps done.
    pub steps: u64,
    /// Rebuilds done (the first, at the start, included).
    pub rebuilds: u64,
    /// Time in the step outside the rebuilds: integrator, forces, checks (s).
    pub compute: f64,
    /// Time in the ghost exchange at the end of each step, waiting for the others included (s).
    pub halo: f64,
    /// Time at the rebuild check of each step, mostly waiting for the slowest rank (s).
    pub wait: f64,
    /// Time in the rebuilds: the reductions, the cut, the migration, the list and the slab scan (s).
    pub rebuild: f64,
    /// Bytes this rank sent in the ghost exchanges.
    pub halo_bytes: u64,
    /// Bytes this rank sent in the migrations.
    pub migrated_bytes: u64,
    /// Sum over the rebuilds of the largest owned count over the mean: the average imbalance is
    /// this over `rebuilds`.
    pub imbalance: f64,
}

impl Cost {
    /// Bytes sent in the ghost exchanges per step.
    pub fn halo_bytes_per_step(&self) -> f64 {
        self.halo_bytes as f64 / self.steps.max(1) as f64
    }

    /// Bytes sent in the migrations per rebuild.
    pub fn migrated_bytes_per_rebuild(&self) -> f64 {
        self.migrated_bytes as f64 / self.rebuilds.max(1) as f64
    }

    /// The mean over the rebuilds of the largest owned count over the mean count.
    pub fn mean_imbalance(&self) -> f64 {
        self.imbalance / self.rebuilds.max(1) as f64
    }
}

/// A rank's say at the rebuild check of a step.
#[derive(Serialize, Deserialize)]
enum Status {
    /// Whether some of its grains moved beyond their reach.
    Moved(bool),
    /// Its step failed before the check, with this error.
    Failed(String),
}

/// What a rank reduces with the others before a rebuild: over its owned grains, the bounding box
/// of the centres (m), the largest radius (m), the largest squared speed (m²/s²) and the count.
#[derive(Serialize, Deserialize)]
struct Stats {
    lo: [f64; 3],
    hi: [f64; 3],
    r_max: f64,
    v2_max: f64,
    count: u64,
}

/// A pair slot for the ranks that hold its grains next: the two ids (the first one earlier in
/// the order), the tangential history and the rolling spring (N m).
type PairRecord = (u32, u32, TangentialHistory, Vec3);
/// A wall slot: grain id, wall index, tangential history, rolling spring (N m).
type WallRecord = (u32, u32, TangentialHistory, Vec3);

/// The grains a rank sends to another at a rebuild, with their index in the order and the
/// history of their slots.
#[derive(Serialize, Deserialize, Default)]
struct Migrants {
    grains: Particles,
    gidx: Vec<u64>,
    pairs: Vec<PairRecord>,
    walls: Vec<WallRecord>,
}

/// The step's ghost message, from a rank to a neighbour that holds some of its grains as ghosts:
/// their motion, the arrays the integrator's first half reads ([`write_motion`]), all that a
/// ghost's next step needs of its owner.
#[derive(Serialize, Deserialize)]
struct Ghosts {
    #[serde(with = "serde_bytes")]
    motion: Vec<u8>,
    /// Their ids and indices in the order, right after a rebuild.
    gidx: Option<(Vec<u32>, Vec<u64>)>,
}

impl<L: ContactLaw, C: Comm> Rank<L, C> {
    /// This rank of a run of `world`, which every rank is given whole. At its start (its list
    /// never built), it keeps its share of the grains, the ranks rebuild together, and the forces
    /// of the initial state are evaluated; a world that has run (a checkpoint's, gathered from
    /// any number of ranks or written by one process: [`Rank::gather_world`]) continues with its
    /// list. Needs spheres, grains sorted by cell at rebuilds (the single process's order is the
    /// cells'), and at least two grains. The cut balances the work ([`Balance::Work`]).
    pub fn new(world: World<L>, comm: C) -> Result<Self, Error> {
        Self::with_balance(world, comm, Balance::default())
    }

    /// [`Rank::new`], the cut balancing `balance`.
    pub fn with_balance(mut world: World<L>, comm: C, balance: Balance) -> Result<Self, Error> {
        Self::check(&world)?;
        if world.neighbours.builds != 0 {
            return Self::restricted(world, comm, balance);
        }
        let n = world.particles.len();
        let (rank, size) = (comm.rank(), comm.size());
        let mine: Vec<usize> = (rank..n).step_by(size).collect();
        world.particles = world.particles.subset(&mine);
        Self::fresh(world, mine.iter().map(|&i| i as u64).collect(), n, comm, balance)
    }

    /// What a distributed run needs of its world (or of the world without its grains, which
    /// keeps these settings): spheres, grains sorted by cell at rebuilds.
    fn check(world: &World<L>) -> Result<(), Error> {
        if world.clumps.is_some() {
            return Err(Error::invalid("clumps", "clump bodies", "spheres in a distributed run"));
        }
        if !world.sort_grains {
            return Err(Error::invalid("sort_grains", false, "true in a distributed run (the grains in cell order)"));
        }
        Ok(())
    }

    /// A fresh world's rank (its list never built), from its grains in `world` (those of the
    /// single process's indices `gidx`, of `total`): the first rebuild cuts the layers and sends
    /// every grain to its owner (a collective).
    fn fresh(world: World<L>, gidx: Vec<u64>, total: usize, comm: C, balance: Balance) -> Result<Self, Error> {
        let n = total;
        let part = Part {
            owned: 0..gidx.len(),
            gidx,
            comm,
            layers: Vec::new(),
            sends: Vec::new(),
            recvs: Vec::new(),
            total: n,
            cost: Cost::default(),
            gear: matches!(world.integrator, crate::integrate::Integrator::Gear5(_)),
            balance,
            since: 0.0,
            history: Vec::new(),
        };
        let mut rank = Rank { world, part };
        rank.part.rebuild(&mut rank.world)?;
        rank.world.initialise();
        rank.part.exchange(&mut rank.world.particles, None, false)?;
        Ok(rank)
    }

    /// One step on every rank: the single process's [`World::step`], grain for grain. A failure
    /// on any rank (a diverged grain, say) stops every rank at the same step with that rank's
    /// error ([`Error::Distributed`]).
    pub fn step(&mut self) -> Result<(), Error> {
        let Rank { world, part } = self;
        let mut joined = false;
        let started = std::time::Instant::now();
        let rebuild_before = part.cost.rebuild;
        let mut waited = 0.0;
        let result = world.step_with(&mut |w, moved| {
            joined = true;
            let asked = std::time::Instant::now();
            let all: Vec<Status> = gather_all(&part.comm, &Status::Moved(moved));
            waited = asked.elapsed().as_secs_f64();
            if let Some((r, what)) = all.iter().enumerate().find_map(|(r, s)| match s {
                Status::Failed(what) => Some((r, what.clone())),
                Status::Moved(_) => None,
            }) {
                return Err(Error::Distributed { rank: r, size: all.len(), what });
            }
            if all.iter().any(|s| matches!(s, Status::Moved(true))) {
                part.rebuild(w)?;
                return Ok(true);
            }
            Ok(false)
        });
        let failed = match result {
            Ok(()) => None,
            Err(Error::Distributed { rank, what, .. }) => Some((rank, what)),
            Err(e) => Some((part.comm.rank(), e.to_string())),
        };
        if let (Some((_, what)), false) = (&failed, joined) {
            // The others wait at the rebuild check: tell them there.
            let _: Vec<Status> = gather_all(&part.comm, &Status::Failed(what.clone()));
        }
        let exchanged = std::time::Instant::now();
        let compute = (exchanged - started).as_secs_f64() - (part.cost.rebuild - rebuild_before) - waited;
        part.cost.compute += compute;
        part.cost.wait += waited;
        part.since += compute;
        let result = part.exchange(&mut world.particles, failed, false);
        part.cost.halo += exchanged.elapsed().as_secs_f64();
        part.cost.steps += 1;
        result
    }

    /// Where this rank's time went and what it sent, since its start.
    pub fn cost(&self) -> Cost {
        self.part.cost
    }

    /// Run `steps` steps.
    pub fn run_steps(&mut self, steps: u64) -> Result<(), Error> {
        for _ in 0..steps {
            self.step()?;
        }
        Ok(())
    }

    /// The bitwise OR of every rank's `flags` (a collective): for decisions all ranks must take
    /// together, such as stopping on an interruption.
    pub fn any(&self, flags: u8) -> u8 {
        gather_all(&self.part.comm, &flags).into_iter().fold(0, |a, b| a | b)
    }

    /// Every cut so far (the same on every rank).
    pub fn cuts(&self) -> &[Cut] {
        &self.part.history
    }

    /// Every rank's cost, in rank order, on every rank (a collective), with its owned grain count.
    pub fn gather_costs(&self) -> Vec<(Cost, usize)> {
        gather_all(&self.part.comm, &(self.part.cost, self.part.owned.len()))
    }

    /// Every rank's `value`, in rank order, on every rank (a collective).
    pub(crate) fn gather_all<T: Serialize + serde::de::DeserializeOwned>(&self, value: &T) -> Vec<T> {
        gather_all(&self.part.comm, value)
    }

    /// This rank's number and the number of ranks.
    pub fn rank(&self) -> (usize, usize) {
        (self.part.comm.rank(), self.part.comm.size())
    }

    /// The grains this rank owns (a copy).
    pub fn owned(&self) -> Particles {
        self.world.particles.subset(&self.part.owned.clone().collect::<Vec<_>>())
    }

    /// Local indices of the grains this rank owns (the others are ghosts).
    pub fn owned_range(&self) -> Range<usize> {
        self.part.owned.clone()
    }

    /// Each local grain's index in the single process's order (owned grains and ghosts).
    pub(crate) fn order(&self) -> &[u64] {
        &self.part.gidx
    }

    /// Every grain, in the single process's order, on every rank (a collective).
    pub fn gather_grains(&self) -> Particles {
        let all: Vec<Particles> = gather_all(&self.part.comm, &self.owned());
        let mut out = Particles::new(self.world.particles.orientation.is_some());
        for p in &all {
            out.append(p);
        }
        out
    }

    /// The grains below `counter`'s plane not counted yet, of every rank, in the single process's
    /// order, on every rank (a collective): what [`OutflowCounter::observe`](crate::measure::discharge::OutflowCounter::observe)
    /// would count on the gathered grains, for the price of the few that crossed.
    pub fn gather_crossings(&self, counter: &crate::measure::discharge::OutflowCounter) -> Vec<(u32, f64)> {
        let mine = counter.crossings(&self.world.particles, self.part.owned.clone());
        gather_all(&self.part.comm, &mine).concat()
    }

    /// Every pair slot of the single process's list, in its order, on every rank (a collective):
    /// the two grain ids and the tangential history.
    pub fn gather_pairs(&self) -> Vec<(u32, u32, TangentialHistory)> {
        let nl = &self.world.neighbours;
        let p = &self.world.particles;
        let own = self.part.owned.clone();
        let a = nl.pair_start[own.start] as usize;
        let b = nl.pair_start[own.end] as usize;
        let mine: Vec<(u32, u32, TangentialHistory)> = (a..b)
            .map(|s| {
                let [i, j] = nl.pairs[s];
                let h = nl.pair_history.get(s).copied().unwrap_or(TangentialHistory::NEW);
                (p.id[i as usize], p.id[j as usize], h)
            })
            .collect();
        gather_all(&self.part.comm, &mine).concat()
    }

    /// How the layers are cut among the ranks at the last rebuild: each rank's first layer and
    /// its owned grain count, and the rebuilds so far.
    pub fn balance(&self) -> (Vec<usize>, usize, u64) {
        (self.part.layers.clone(), self.part.owned.len(), self.part.cost.rebuilds)
    }
}

impl<C: Comm> Part<C> {
    /// The rebuild of every rank at once (see the module's step 2); `w`'s grains are then this
    /// rank's owned grains and ghosts of the new cut, in the order, with their lists and slabs.
    fn rebuild<L: ContactLaw>(&mut self, w: &mut World<L>) -> Result<(), Error> {
        let started = std::time::Instant::now();
        let result = self.rebuild_timed(w);
        self.cost.rebuild += started.elapsed().as_secs_f64();
        self.cost.rebuilds += 1;
        result
    }

    /// [`Self::rebuild`], untimed.
    fn rebuild_timed<L: ContactLaw>(&mut self, w: &mut World<L>) -> Result<(), Error> {
        let (me, size) = (self.comm.rank(), self.comm.size());
        let p = &w.particles;
        let own = self.owned.clone();

        // The frame and the fastest grain of all.
        let mut stats = Stats {
            lo: [f64::INFINITY; 3],
            hi: [f64::NEG_INFINITY; 3],
            r_max: 0.0,
            v2_max: 0.0,
            count: own.len() as u64,
        };
        for i in own.clone() {
            for a in 0..3 {
                stats.lo[a] = stats.lo[a].min(p.position[i][a]);
                stats.hi[a] = stats.hi[a].max(p.position[i][a]);
            }
            stats.r_max = stats.r_max.max(p.radius[i]);
            stats.v2_max = stats.v2_max.max(p.velocity[i].norm_squared());
        }
        let all: Vec<Stats> = gather_all(&self.comm, &stats);
        let (mut lo, mut hi) = (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY));
        let (mut r_max, mut v2_max, mut total) = (0.0f64, 0.0f64, 0u64);
        for s in &all {
            lo = lo.inf(&Vec3::from(s.lo));
            hi = hi.sup(&Vec3::from(s.hi));
            r_max = r_max.max(s.r_max);
            v2_max = v2_max.max(s.v2_max);
            total += s.count;
        }
        if total < 2 {
            return Err(Error::invalid("grains", total, "at least 2 in a distributed run"));
        }
        let frame = GridFrame::of(lo, hi, r_max, total as usize, w.neighbours.skin);
        let global = Global { frame, v2_max };
        let layer = |x: &Vec3| frame.cell_of(x)[2];

        // The cut: layers in order, balanced by grain count or by measured work. The work since
        // the last rebuild (compute time of each rank) is also the imbalance the cut leaves.
        let spent: Vec<(f64, u64)> = gather_all(&self.comm, &(self.since, own.len() as u64));
        let (time, grains) = spent.iter().fold((0.0, 0), |(t, n), &(s, k)| (t + s, n + k));
        let slowest = spent.iter().map(|s| s.0).fold(0.0, f64::max);
        let work_imbalance = if time > 0.0 { slowest * size as f64 / time } else { f64::NAN };
        let weight = match (self.balance, self.since > 0.0 && !own.is_empty(), time > 0.0 && grains > 0) {
            (Balance::Work, true, true) => self.since / own.len() as f64 / (time / grains as f64),
            _ => 1.0,
        };
        self.since = 0.0;
        let mut weights = vec![0.0f64; frame.dims[2]];
        for i in own.clone() {
            weights[layer(&p.position[i])] += weight;
        }
        let weights = gather_all(&self.comm, &weights)
            .into_iter()
            .reduce(|a, b| a.iter().zip(&b).map(|(x, y)| x + y).collect())
            .expect("one rank at least");
        let layers = cut(&weights, size);
        // The ranks that hold layer z: its owner, and the nonempty ranks just above and below.
        let cuts = &layers;
        let holders =
            move |z: usize| (0..size).filter(move |&q| cuts[q] < cuts[q + 1] && z + 1 >= cuts[q] && z <= cuts[q + 1]);

        // Each owned grain to the ranks that hold it next, with its slots' history.
        let mut out: Vec<(Vec<usize>, Migrants)> = (0..size).map(|_| (Vec::new(), Migrants::default())).collect();
        let mut dest: Vec<Vec<usize>> = vec![Vec::new(); p.len()];
        for i in own.clone() {
            for q in holders(layer(&p.position[i])) {
                out[q].0.push(i);
                out[q].1.gidx.push(self.gidx[i]);
                dest[i].push(q);
            }
        }
        let nl = &w.neighbours;
        for (s, &[i, j]) in nl.pairs.iter().enumerate() {
            let record = || {
                let h = nl.pair_history.get(s).copied().unwrap_or(TangentialHistory::NEW);
                let r = nl.pair_rolling.get(s).copied().unwrap_or(Vec3::zeros());
                (p.id[i as usize], p.id[j as usize], h, r)
            };
            for g in [i as usize, j as usize] {
                for &q in &dest[g] {
                    out[q].1.pairs.push(record());
                }
            }
        }
        for (s, &[g, wall]) in nl.wall_pairs.iter().enumerate() {
            for &q in &dest[g as usize] {
                let h = nl.wall_history.get(s).copied().unwrap_or(TangentialHistory::NEW);
                let r = nl.wall_rolling.get(s).copied().unwrap_or(Vec3::zeros());
                out[q].1.walls.push((p.id[g as usize], wall, h, r));
            }
        }
        // This rank's own block stays here, as the round trip through its bytes would leave it (the
        // force and torque scratch are not serialised); the others go through the all-to-all.
        let mut kept = Migrants::default();
        let bytes: Vec<Vec<u8>> = out
            .into_iter()
            .enumerate()
            .map(|(q, (idx, mut m))| {
                m.grains = p.subset(&idx);
                if q == me {
                    m.grains.force.clear();
                    m.grains.torque.clear();
                    kept = m;
                    return Vec::new();
                }
                encode(&m)
            })
            .collect();
        self.cost.migrated_bytes += bytes.iter().map(|b| b.len() as u64).sum::<u64>();
        let mut got: Vec<Migrants> = self
            .comm
            .alltoall(bytes)
            .iter()
            .enumerate()
            .map(|(q, b)| if q == me { Migrants::default() } else { decode(b) })
            .collect();
        got[me] = kept;

        // The grains in the order of the last rebuild, their slots between them.
        let mut arrived = Particles::new(p.orientation.is_some());
        let mut gidx = Vec::new();
        for m in &got {
            arrived.append(&m.grains);
            gidx.extend_from_slice(&m.gidx);
        }
        let mut order: Vec<usize> = (0..gidx.len()).collect();
        order.sort_unstable_by_key(|&k| gidx[k]);
        let grains = arrived.subset(&order);
        let index: HashMap<u32, u32> = grains.id.iter().enumerate().map(|(k, &id)| (id, k as u32)).collect();
        let mut pairs: Vec<([u32; 2], TangentialHistory, Vec3)> = got
            .iter()
            .flat_map(|m| &m.pairs)
            .filter_map(|&(a, b, h, r)| Some(([*index.get(&a)?, *index.get(&b)?], h, r)))
            .collect();
        pairs.sort_unstable_by_key(|p| p.0);
        pairs.dedup_by_key(|p| p.0);
        let mut walls: Vec<([u32; 2], TangentialHistory, Vec3)> = got
            .iter()
            .flat_map(|m| &m.walls)
            .filter_map(|&(g, wall, h, r)| Some(([*index.get(&g)?, wall], h, r)))
            .collect();
        walls.sort_unstable_by_key(|p| p.0);
        walls.dedup_by_key(|p| p.0);
        debug_assert!(pairs.iter().all(|p| p.0[0] < p.0[1]), "a pair's first grain earlier in the order");
        let carried = Carried {
            pair_history: pairs.iter().map(|p| p.1).collect(),
            pair_rolling: pairs.iter().map(|p| p.2).collect(),
            pairs: pairs.iter().map(|p| p.0).collect(),
            wall_history: walls.iter().map(|p| p.1).collect(),
            wall_rolling: walls.iter().map(|p| p.2).collect(),
            wall_pairs: walls.iter().map(|p| p.0).collect(),
        };
        w.particles = grains;
        w.particles.restore_scratch();
        w.neighbours.rebuild_in_frame(&mut w.particles, &w.walls, &global, carried);

        // Owned grains: the layers of this rank, one run of the cell order.
        let p = &w.particles;
        let z: Vec<usize> = p.position.iter().map(layer).collect();
        let owned = z.partition_point(|&z| z < layers[me])..z.partition_point(|&z| z < layers[me + 1]);
        let counts: Vec<u64> = gather_all(&self.comm, &(owned.len() as u64));
        let offset: u64 = counts[..me].iter().sum();
        let largest = counts.iter().copied().max().unwrap_or(0) as f64;
        self.cost.imbalance += largest * size as f64 / total as f64;
        self.history.push(Cut {
            step: w.step_count + 1,
            time: (w.step_count + 1) as f64 * w.dt,
            layers: layers.len() - 1,
            grains: largest * size as f64 / total as f64,
            work: work_imbalance,
        });
        let mut gidx = vec![u64::MAX; p.len()];
        for (k, g) in owned.clone().enumerate() {
            gidx[g] = offset + k as u64;
        }
        let owner = |z: usize| (0..size).find(|&q| layers[q] <= z && z < layers[q + 1]);
        let mut sends = Vec::new();
        for q in (0..size).filter(|&q| q != me) {
            let idx: Vec<usize> = owned.clone().filter(|&i| holders(z[i]).any(|h| h == q)).collect();
            if !idx.is_empty() {
                sends.push((q, idx));
            }
        }
        let mut recvs = Vec::new();
        if owned.start > 0 {
            recvs.push((owner(z[0]).expect("a ghost's layer has an owner"), 0..owned.start));
        }
        if owned.end < p.len() {
            recvs.push((owner(z[owned.end]).expect("a ghost's layer has an owner"), owned.end..p.len()));
        }
        self.owned = owned;
        self.gidx = gidx;
        self.layers = layers;
        self.sends = sends;
        self.recvs = recvs;
        self.total = total as usize;
        // The ghosts' indices in the order, from their owners.
        self.exchange(&mut w.particles, None, true)?;
        debug_assert!(self.gidx.is_sorted() && self.gidx.iter().all(|&g| g != u64::MAX));

        self.set_slabs(w, offset);
        Ok(())
    }

    /// The single process's slabs, by a scan from rank to rank ([`slabs`]), set on this rank's
    /// list: the owned grains are the single process's `offset ..` in its order.
    fn set_slabs<L: ContactLaw>(&mut self, w: &mut World<L>, offset: u64) {
        let (me, size) = (self.comm.rank(), self.comm.size());
        let n = self.total as u64;
        let s = offset;
        let e = offset + self.owned.len() as u64;
        let incoming = if me == 0 { Scan::start(n) } else { decode(&self.comm.recv(me - 1)) };
        let nl = &w.neighbours;
        let (o0, gidx) = (self.owned.start, &self.gidx);
        let j_max = |a: u64, b: u64| {
            let (la, lb) = (o0 + (a - s) as usize, o0 + (b - s) as usize);
            let slots = nl.pair_start[la] as usize..nl.pair_start[lb] as usize;
            nl.pairs[slots].iter().map(|p| gidx[p[1] as usize]).max().unwrap_or(0)
        };
        let (found, handed) = scan(incoming, s, e, n, j_max);
        if me + 1 < size {
            self.comm.send(me + 1, encode(&handed));
        }
        let slabs = local_slabs(incoming, &found, gidx.len(), |b| gidx.partition_point(|&g| g < b));
        w.neighbours.set_slabs(slabs);
    }

    /// The step's ghost exchange: first every rank's failure, if any (a small gather: then every
    /// rank returns the lowest failing rank's error), then the owned grains' state to the ranks
    /// that hold them as ghosts and theirs into this rank's ghosts (with their indices in the
    /// order when `indices`, right after a rebuild), between neighbours only ([`Comm::exchange`]:
    /// the ranks of the layers just below and above), so that a step's messages do not grow with
    /// the number of ranks.
    fn exchange(&mut self, p: &mut Particles, failed: Option<(usize, String)>, indices: bool) -> Result<(), Error> {
        let size = self.comm.size();
        let gear = self.gear;
        if let Some((rank, what)) = gather_all(&self.comm, &failed).into_iter().flatten().min_by_key(|f| f.0) {
            return Err(Error::Distributed { rank, size, what });
        }
        let out: Vec<(usize, Vec<u8>)> = self
            .sends
            .iter()
            .map(|(q, idx)| {
                let gidx = indices
                    .then(|| (idx.iter().map(|&i| p.id[i]).collect(), idx.iter().map(|&i| self.gidx[i]).collect()));
                (*q, encode(&Ghosts { motion: write_motion(p, idx, gear), gidx }))
            })
            .collect();
        self.cost.halo_bytes += out.iter().map(|(_, b)| b.len() as u64).sum::<u64>();
        let from: Vec<usize> = self.recvs.iter().map(|r| r.0).collect();
        let got: Vec<Ghosts> = self.comm.exchange(out, &from).iter().map(|b| decode(b)).collect();
        for ((q, range), got) in self.recvs.iter().zip(&got) {
            let motion = Some(&got.motion).filter(|m| m.len() == 8 * range.len() * motion_len(p, gear));
            let motion = motion.ok_or_else(|| Error::Distributed {
                rank: *q,
                size,
                what: format!("sent no motion for the {} ghosts of rank {}", range.len(), self.comm.rank()),
            })?;
            if indices {
                let (ids, gidx) = got.gidx.as_ref().expect("indices sent after a rebuild");
                if ids[..] != p.id[range.clone()] {
                    return Err(Error::Distributed {
                        rank: *q,
                        size,
                        what: format!("ghosts of rank {} in another order than their owner's", self.comm.rank()),
                    });
                }
                self.gidx[range.clone()].copy_from_slice(gidx);
            }
            read_motion(p, range.clone(), gear, motion);
        }
        Ok(())
    }
}

/// The first layer of each of `size` ranks (and the end, `weights.len()`): consecutive runs of
/// layers with about the same weight (`weights` per layer: grains, or their measured cost), the
/// first rank from layer 0.
fn cut(weights: &[f64], size: usize) -> Vec<usize> {
    let total: f64 = weights.iter().sum();
    let mut layers = vec![0usize];
    let (mut z, mut below) = (0usize, 0.0f64);
    for r in 1..size {
        let target = total * r as f64 / size as f64;
        while z < weights.len() && below + weights[z] <= target {
            below += weights[z];
            z += 1;
        }
        // A rank below with no layer yet takes the next one (if any remain).
        if z == *layers.last().expect("not empty") && z < weights.len() && below < target {
            below += weights[z];
            z += 1;
        }
        layers.push(z);
    }
    layers.push(weights.len());
    layers
}

#[cfg(test)]
mod tests;
