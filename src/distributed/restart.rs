//! A distributed run from a world that has run (a checkpoint's, on any number of ranks), and the
//! single process's world gathered back from the ranks (what a checkpoint writes).
//!
//! A world that has run has a neighbour list whose slots carry the contacts' history and whose
//! reference positions and reaches decide the next rebuild: the ranks must continue with that list,
//! not a new one, to keep the single process's bits. So each rank takes a run of the order (its
//! owned grains) and, as ghosts, every partner of them in the list, and keeps the list's slots
//! between these grains; the cut into layers comes at the next rebuild.

use super::*;
use crate::neighbour::first_slots;

impl<L: ContactLaw, C: Comm> Rank<L, C> {
    /// This rank of a run continuing `world` (given whole to every rank), whose list is built:
    /// grains `n r / P .. n (r + 1) / P` of its order owned, their partners as ghosts, the list's
    /// slots between them kept with their history, reference positions and reaches.
    pub(super) fn restricted(world: World<L>, comm: C, balance: Balance) -> Result<Self, Error> {
        let gear = matches!(world.integrator, crate::integrate::Integrator::Gear5(_));
        let mut part = Part::empty(comm, balance, gear);
        let world = part.restrict(world)?;
        Ok(Rank { world, part })
    }

    /// [`Rank::with_balance`] from a world given to rank 0 alone (`world`: none on the others),
    /// which sends each rank its share, so that no other rank ever holds the whole world (a
    /// collective). `husk` is that world without its grains ([`World::without_grains`]), on
    /// every rank. The same bits as [`Rank::with_balance`] from the world given to all: a fresh
    /// world's grains dealt in blocks of the order (the first rebuild cuts the layers whatever
    /// the deal), a world that has run cut as it cuts it.
    pub fn scattered(world: Option<&World<L>>, husk: World<L>, comm: C, balance: Balance) -> Result<Self, Error> {
        Self::check(&husk)?;
        let (me, size) = (comm.rank(), comm.size());
        let fresh = husk.neighbours.builds == 0;
        // Rank 0 deals the shares; a share it cannot make stops every rank with its error.
        let mut own = None;
        if me == 0 {
            let Some(w) = world else {
                let what = "rank 0 was given no world to deal".to_string();
                for r in 1..size {
                    comm.send(r, encode(&Err::<Start, String>(what.clone())));
                }
                return Err(Error::Distributed { rank: 0, size, what });
            };
            let n = w.particles.len();
            for r in 0..size {
                let start = if fresh {
                    // A block of the order each (the fill's order is by height, close to the
                    // layers the first rebuild cuts), so that the rebuild moves few grains.
                    let mine: Vec<usize> = (n * r / size..n * (r + 1) / size).collect();
                    Ok(Start::Fresh(w.particles.subset(&mine), mine.iter().map(|&i| i as u64).collect(), n))
                } else {
                    Share::of(w, r, size).map(Start::Built).map_err(|e| e.to_string())
                };
                if r == 0 {
                    own = Some(start);
                } else {
                    comm.send(r, encode(&start));
                }
            }
        }
        let start = match own {
            Some(s) => s,
            None => decode::<Result<Start, String>>(&comm.recv(0)),
        };
        match start.map_err(|what| Error::Distributed { rank: 0, size, what })? {
            Start::Fresh(particles, gidx, n) => {
                let mut w = husk;
                w.particles = particles;
                w.restore_scratch();
                Self::fresh(w, gidx, n, comm, balance)
            }
            Start::Built(share) => {
                let mut part =
                    Part::empty(comm, balance, matches!(husk.integrator, crate::integrate::Integrator::Gear5(_)));
                let world = part.adopt(share, husk)?;
                Ok(Rank { world, part })
            }
        }
    }
}

impl<C: Comm> Part<C> {
    /// A part that holds nothing yet, for `comm`, balancing `balance`, Gear-5 or not (`gear`).
    fn empty(comm: C, balance: Balance, gear: bool) -> Self {
        Part {
            owned: 0..0,
            gidx: Vec::new(),
            comm,
            layers: Vec::new(),
            sends: Vec::new(),
            recvs: Vec::new(),
            total: 0,
            cost: Cost::default(),
            gear,
            balance,
            since: 0.0,
            history: Vec::new(),
        }
    }

    /// This rank's share of `world` (given whole, its list built): grains `n r / P .. n (r + 1) / P`
    /// of its order owned, their partners as ghosts, the list's slots between them kept with
    /// their history, reference positions and reaches; the ghost exchange and the slabs set up,
    /// the initial forces evaluated if they were not. Returns the rank's world.
    fn restrict<L: ContactLaw>(&mut self, mut world: World<L>) -> Result<World<L>, Error> {
        let share = Share::of(&world, self.comm.rank(), self.comm.size())?;
        world.particles = Particles::new(world.particles.orientation.is_some());
        world.neighbours = world.neighbours.settings();
        self.adopt(share, world)
    }

    /// Take `share` (this rank's, [`Share::of`]) as this rank's part, its grains and list into
    /// `world` (the run's world without its grains, [`World::without_grains`]): the slabs set up,
    /// the initial forces evaluated if they were not, the ghosts exchanged (a collective).
    fn adopt<L: ContactLaw>(&mut self, share: Share, mut world: World<L>) -> Result<World<L>, Error> {
        let Share { particles, mut list, reach, pair_rolling, wall_rolling, owned, gidx, sends, recvs, total, offset } =
            share;
        // What the list's serde form leaves out: its switches (the run's, as `world` has them),
        // the reaches, the rolling springs and the start of each grain's slots.
        let settings = &world.neighbours;
        (list.keep_history, list.keep_rolling, list.all_wall_candidates) =
            (settings.keep_history, settings.keep_rolling, settings.all_wall_candidates);
        if !reach.is_empty() {
            list.set_reach(reach);
        }
        (list.pair_rolling, list.wall_rolling) = (pair_rolling, wall_rolling);
        list.ensure_pair_start(particles.len());
        world.particles = particles;
        world.neighbours = list;
        world.restore_scratch();
        self.owned = owned;
        self.gidx = gidx;
        self.sends = sends;
        self.recvs = recvs;
        self.total = total;
        self.since = 0.0;
        self.set_slabs(&mut world, offset);
        world.initialise();
        self.exchange(&mut world.particles, None, false)?;
        Ok(world)
    }
}

/// What rank `me` of `size` takes of a world that has run (its list built): its grains and their
/// list, and its part of the decomposition ([`Part::restrict`]). Rank 0 of a scattered start
/// ([`Rank::scattered`]) finds every rank's and sends it.
#[derive(Serialize, Deserialize)]
struct Share {
    particles: Particles,
    /// The list, less what its serde form leaves out (carried apart below).
    list: crate::neighbour::NeighbourList,
    /// Each grain's reach (m², [`crate::neighbour::NeighbourList::reach`]; empty: none).
    reach: Vec<f64>,
    /// The rolling spring of each pair slot and wall slot (N m; empty: none).
    pair_rolling: Vec<Vec3>,
    wall_rolling: Vec<Vec3>,
    /// The rank's part of the decomposition, as [`Part`] holds it: owned grains, their indices
    /// in the order, the ghost exchange, the grain count.
    owned: Range<usize>,
    gidx: Vec<u64>,
    sends: Vec<(usize, Vec<usize>)>,
    recvs: Vec<(usize, Range<usize>)>,
    total: usize,
    /// The single process's index of the first owned grain.
    offset: u64,
}

/// What rank 0 of a scattered start sends each rank ([`Rank::scattered`]): a fresh world's grains
/// for it (with their indices in the order, and the grain count), or its share of a world that
/// has run.
// One message per rank, made once at the start: the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Serialize, Deserialize)]
enum Start {
    Fresh(Particles, Vec<u64>, usize),
    Built(Share),
}

impl Share {
    /// Rank `me`'s share of `world` among `size` ranks.
    fn of<L: ContactLaw>(world: &World<L>, me: usize, size: usize) -> Result<Share, Error> {
        let n = world.particles.len();
        if world.neighbours.reference.len() != n {
            return Err(Error::invalid(
                "world",
                format!("a list of {} grains for {n}", world.neighbours.reference.len()),
                "a world whose list is built for its grains",
            ));
        }
        let start = |r: usize| n * r / size;
        let owner = |i: usize| (0..size).find(|&r| i < start(r + 1)).expect("every grain has an owner");
        let (s, e) = (start(me), start(me + 1));
        let nl = &world.neighbours;
        // This rank's grains, and for each other rank the owned grains it holds.
        let mut local = vec![false; n];
        local[s..e].fill(true);
        let mut sends: Vec<Vec<usize>> = vec![Vec::new(); size];
        for &[i, j] in &nl.pairs {
            let (i, j) = (i as usize, j as usize);
            let (mine_i, mine_j) = ((s..e).contains(&i), (s..e).contains(&j));
            if mine_i && !mine_j {
                local[j] = true;
                sends[owner(j)].push(i);
            }
            if mine_j && !mine_i {
                local[i] = true;
                sends[owner(i)].push(j);
            }
        }
        let idx: Vec<usize> = (0..n).filter(|&i| local[i]).collect();
        let mut map = vec![u32::MAX; n];
        for (k, &i) in idx.iter().enumerate() {
            map[i] = k as u32;
        }
        // The list restricted to these grains: slots in the same order, renumbered.
        let mut list = nl.settings();
        let (history, rolling) = (nl.pair_history.len() == nl.pairs.len(), nl.pair_rolling.len() == nl.pairs.len());
        for (slot, &[i, j]) in nl.pairs.iter().enumerate() {
            let (a, b) = (map[i as usize], map[j as usize]);
            if a != u32::MAX && b != u32::MAX {
                list.pairs.push([a, b]);
                if history {
                    list.pair_history.push(nl.pair_history[slot]);
                }
                if rolling {
                    list.pair_rolling.push(nl.pair_rolling[slot]);
                }
            }
        }
        let (wall_history, wall_rolling) =
            (nl.wall_history.len() == nl.wall_pairs.len(), nl.wall_rolling.len() == nl.wall_pairs.len());
        for (slot, &[g, w]) in nl.wall_pairs.iter().enumerate() {
            let a = map[g as usize];
            if a != u32::MAX {
                list.wall_pairs.push([a, w]);
                if wall_history {
                    list.wall_history.push(nl.wall_history[slot]);
                }
                if wall_rolling {
                    list.wall_rolling.push(nl.wall_rolling[slot]);
                }
            }
        }
        list.wall_start = first_slots(&list.wall_pairs, idx.len());
        list.reference = idx.iter().map(|&i| nl.reference[i]).collect();
        if nl.reach().len() == n {
            list.set_reach(idx.iter().map(|&i| nl.reach()[i]).collect());
        }
        list.ensure_pair_start(idx.len());
        let particles = world.particles.subset(&idx);

        let owned = idx.partition_point(|&i| i < s)..idx.partition_point(|&i| i < e);
        let mut recvs = Vec::new();
        let mut k = 0;
        while k < idx.len() {
            let q = owner(idx[k]);
            let end = idx.partition_point(|&i| i < start(q + 1));
            if q != me {
                recvs.push((q, k..end));
            }
            k = end;
        }
        let sends: Vec<(usize, Vec<usize>)> = sends
            .into_iter()
            .enumerate()
            .filter(|(_, v)| !v.is_empty())
            .map(|(q, mut v)| {
                v.sort_unstable();
                v.dedup();
                (q, v.into_iter().map(|i| map[i] as usize).collect())
            })
            .collect();
        let gidx = idx.iter().map(|&i| i as u64).collect();
        let reach = list.reach().to_vec();
        let (pair_rolling, wall_rolling) =
            (std::mem::take(&mut list.pair_rolling), std::mem::take(&mut list.wall_rolling));
        Ok(Share {
            particles,
            list,
            reach,
            pair_rolling,
            wall_rolling,
            owned,
            gidx,
            sends,
            recvs,
            total: n,
            offset: s as u64,
        })
    }
}

impl<L: ContactLaw, C: Comm> Rank<L, C> {
    /// The single process's world, gathered from every rank onto every rank (a collective): its
    /// grains in its order, its neighbour list slot for slot with the history, the reference
    /// positions and the reaches, and this rank's laws, walls, clock and settings. What a
    /// checkpoint of the single process holds, so it restarts on any number of ranks
    /// ([`Rank::new`]) or on one process.
    pub fn gather_world(&self) -> World<L> {
        self.assemble(gather_all(&self.part.comm, &self.share()))
    }

    /// [`Rank::gather_world`] on rank `root` alone (none on the others, which hold no more than
    /// their share; a collective): what the outputs of a distributed run write.
    pub fn gather_world_to(&self, root: usize) -> Option<World<L>> {
        gather_to(&self.part.comm, root, &self.share()).map(|all| self.assemble(all))
    }

    /// This rank's share of the single process's world: its owned grains and their slots.
    fn share(&self) -> (Slots, Particles) {
        let p = &self.world.particles;
        let nl = &self.world.neighbours;
        let own = self.part.owned.clone();
        let gidx = &self.part.gidx;
        let (a, b) = (nl.pair_start[own.start] as usize, nl.pair_start[own.end] as usize);
        let (wa, wb) = (nl.wall_start[own.start] as usize, nl.wall_start[own.end] as usize);
        let g = |i: u32| gidx[i as usize] as u32;
        let slice =
            |v: &[TangentialHistory], a: usize, b: usize| if v.is_empty() { Vec::new() } else { v[a..b].to_vec() };
        let slice3 = |v: &[Vec3], a: usize, b: usize| if v.is_empty() { Vec::new() } else { v[a..b].to_vec() };
        let slots = Slots {
            pairs: nl.pairs[a..b].iter().map(|&[i, j]| [g(i), g(j)]).collect(),
            pair_history: slice(&nl.pair_history, a, b),
            pair_rolling: slice3(&nl.pair_rolling, a, b),
            wall_pairs: nl.wall_pairs[wa..wb].iter().map(|&[i, w]| [g(i), w]).collect(),
            wall_history: slice(&nl.wall_history, wa, wb),
            wall_rolling: slice3(&nl.wall_rolling, wa, wb),
            reference: nl.reference[own.clone()].to_vec(),
            reach: if nl.reach().len() == p.len() { nl.reach()[own.clone()].to_vec() } else { Vec::new() },
            wall_forces: self.world.wall_slot_forces().get(wa..wb).map_or(Vec::new(), |f| f.to_vec()),
            pair_forces: self.world.pair_slot_forces().get(a..b).map_or(Vec::new(), |f| f.to_vec()),
        };
        (slots, self.owned())
    }

    /// The single process's world from every rank's share, in rank order.
    fn assemble(&self, all: Vec<(Slots, Particles)>) -> World<L> {
        let nl = &self.world.neighbours;
        let mut list = nl.settings();
        let mut grains = Particles::new(self.world.particles.orientation.is_some());
        for (s, p) in &all {
            list.pairs.extend_from_slice(&s.pairs);
            list.pair_history.extend_from_slice(&s.pair_history);
            list.pair_rolling.extend_from_slice(&s.pair_rolling);
            list.wall_pairs.extend_from_slice(&s.wall_pairs);
            list.wall_history.extend_from_slice(&s.wall_history);
            list.wall_rolling.extend_from_slice(&s.wall_rolling);
            list.reference.extend_from_slice(&s.reference);
            grains.append(p);
        }
        let n = list.reference.len();
        if all.iter().all(|(s, _)| s.reach.len() == s.reference.len()) {
            list.set_reach(all.iter().flat_map(|(s, _)| s.reach.iter().copied()).collect());
        }
        list.wall_start = first_slots(&list.wall_pairs, n);
        list.ensure_pair_start(n);
        list.ensure_slabs(n);
        let mut world = self.world.without_grains();
        world.particles = grains;
        world.neighbours = list;
        world.restore_scratch();
        let wall_forces: Vec<Vec3> = all.iter().flat_map(|(s, _)| s.wall_forces.iter().copied()).collect();
        let pair_forces: Vec<Vec3> = all.iter().flat_map(|(s, _)| s.pair_forces.iter().copied()).collect();
        world.set_slot_forces(&wall_forces, &pair_forces);
        world
    }
}

/// A rank's share of the single process's list: the slots of its owned grains (pairs whose first
/// grain it owns) in their order, in the single process's indices, and its owned grains' reference
/// positions (m) and reaches (m²).
#[derive(Serialize, Deserialize)]
struct Slots {
    pairs: Vec<[u32; 2]>,
    pair_history: Vec<TangentialHistory>,
    pair_rolling: Vec<Vec3>,
    wall_pairs: Vec<[u32; 2]>,
    wall_history: Vec<TangentialHistory>,
    wall_rolling: Vec<Vec3>,
    reference: Vec<Vec3>,
    reach: Vec<f64>,
    /// The force of each wall slot at the last evaluation (N), for the wall contacts of a snapshot.
    wall_forces: Vec<Vec3>,
    /// The force of each pair slot, when the world keeps them ([`World::keep_pair_forces`]).
    pair_forces: Vec<Vec3>,
}
