//! A run of a scene ([`Run`]) on ranks: the steps distributed, the bookkeeping on every rank.
//!
//! The ranks step their grains between two bookkeeping steps (the measurements, the outflow, the
//! reinsertion, the opening, the outputs: [`Run::quiet_steps`] says when), then gather what that
//! bookkeeping reads of the grains ([`Run::book_reads`], [`Gathered`]), and every rank does the
//! single process's bookkeeping on it ([`Run::book_tallied`]), with the same random draws, and
//! applies what it changed to the grains it holds. So a run on any number of ranks is the single
//! process's run, outputs included, bit for bit.
//!
//! What each bookkeeping step gathers:
//! - an outflow count (every 1e-4 s): the grains that crossed the counting plane since the last
//!   count, each rank its own in the single process's order ([`Rank::gather_crossings`]);
//! - an energy row (every 1e-3 s): each rank's tally of its own grains ([`Run::tally`]: their two
//!   kinetic-energy terms, 16 B a grain, added on every rank in the single process's order, so
//!   the same sum bit for bit; whether a grain escaped; the contacts of their pair slots; the
//!   highest centre and the largest id);
//! - the opening (once): the volumes of the grains in the slab of the packing fraction, in the
//!   order ([`Opening`]); every rank takes the plate away from its world;
//! - a reinsertion (every 0.1 s): the fallen grains (id, radius, index in the order) and the
//!   grains of the packing's top layers, deeper until every column height it reads is certain
//!   (`RankRun::plan_reinsertion`); every rank plans the same positions with the same draws and
//!   moves the grains it holds;
//! - an output (snapshots, frames, checkpoints, the end): the world after the bookkeeping, on
//!   rank 0 alone ([`Rank::gather_world_to`]), which writes it;
//! - a grain out of the container: the world, on every rank, to fail with the grain named.
//!
//! Rank 0 alone fills the container or reads the checkpoint, and deals the run to the others
//! ([`RankRun::lead`], [`RankRun::follow`]: the run without its grains, and each rank its share of
//! them); from then on rank 0 alone holds the world (gathered at the outputs), and the others
//! their share of the grains and no more ([`RankRun::run`]). [`RankRun::new`] starts from the run
//! given whole to every rank instead, with the same bits.

use super::{Balance, Comm, Rank};
use crate::Error;
use crate::Vec3;
use crate::io::checkpoint;
use crate::run::{Due, Gathered, Measured, Opening, Run, Tally};
use crate::scene::{SceneLaw, resources};

/// A run of a scene on ranks.
pub struct RankRun<L: SceneLaw, C: Comm> {
    /// The run's bookkeeping on this rank. On rank 0 (the lead), with the world gathered at the
    /// last output (what its outputs and its checkpoint write; [`RankRun::gathered`] between two);
    /// on the others, with the world's settings and clock but none of its grains.
    pub run: Run<L>,
    rank: Rank<L, C>,
    /// Bookkeeping steps so far that read an energy row's tally, and that gathered the world.
    tallies: (u64, u64),
    /// Reinsertions planned from the ranks' grains, without the world, and those of them planned
    /// from the packing's top layers alone.
    reinsertions: (u64, u64),
}

impl<L: SceneLaw, C: Comm> RankRun<L, C> {
    /// `run` (given whole to every rank, at its start or restored from a checkpoint) on the ranks
    /// of `comm`. Needs the reinsertion of fallen grains (the removal without it is not
    /// distributed yet) and spheres.
    pub fn new(mut run: Run<L>, comm: C) -> Result<Self, Error> {
        Self::check(&run)?;
        // Rank 0 keeps the world it was given (what its outputs know until the first gather);
        // the others give theirs to their rank, which keeps its share of it.
        let world = if comm.rank() == 0 {
            run.world.clone()
        } else {
            let husk = run.world.without_grains();
            std::mem::replace(&mut run.world, husk)
        };
        let rank = Rank::new(world, comm)?;
        Ok(RankRun { run, rank, tallies: (0, 0), reinsertions: (0, 0) })
    }

    /// [`RankRun::new`] without the whole world on the other ranks: on rank 0, which holds `run`
    /// (a collective, with [`RankRun::follow`] on the others). It sends them the run without its
    /// grains ([`checkpoint::to_bytes`] of it: every rank's bookkeeping) and each its share of the
    /// grains ([`Rank::scattered`]). The same run, bit for bit, as [`RankRun::new`] on every rank.
    pub fn lead(mut run: Run<L>, comm: C) -> Result<Self, Error> {
        let husk = run.world.without_grains();
        let world = std::mem::replace(&mut run.world, husk);
        let bytes = checkpoint::to_bytes(&run);
        run.world = world;
        comm.allgather(bytes);
        Self::check(&run)?;
        let husk = run.world.without_grains();
        let rank = Rank::scattered(Some(&run.world), husk, comm, Balance::default())?;
        Ok(RankRun { run, rank, tallies: (0, 0), reinsertions: (0, 0) })
    }

    /// On a rank other than 0, the run that rank 0 sends ([`RankRun::lead`]), a collective: the
    /// run's bytes without its grains, as [`receive_run`] got them and
    /// [`checkpoint::visit_bytes`] read them (`run`), then this rank's share of the grains.
    pub fn follow(run: Run<L>, comm: C) -> Result<Self, Error> {
        Self::check(&run)?;
        let husk = run.world.without_grains();
        let rank = Rank::scattered(None, husk, comm, Balance::default())?;
        Ok(RankRun { run, rank, tallies: (0, 0), reinsertions: (0, 0) })
    }

    /// What a distributed run needs of its scene: the reinsertion of fallen grains.
    fn check(run: &Run<L>) -> Result<(), Error> {
        if !run.scene.discharge.reinsert {
            return Err(Error::invalid(
                "discharge.reinsert",
                false,
                "true in a distributed run (the removal of fallen grains is not distributed yet)",
            ));
        }
        Ok(())
    }

    /// True once the discharge is over.
    pub fn finished(&self) -> bool {
        self.run.finished()
    }

    /// [`Run::steps`] on the ranks: up to `max` steps, as far as the next bookkeeping step, and its
    /// bookkeeping (a collective: every rank calls it).
    pub fn steps(&mut self, max: u64) -> Result<Due, Error> {
        if self.run.finished() {
            return Ok(Due::default());
        }
        self.rank.run_steps(self.run.quiet_steps().min(max.max(1)))?;
        let w = &self.rank.world;
        (self.run.world.step_count, self.run.world.time) = (w.step_count, w.time);
        let reads = self.run.book_reads(w.step_count);
        let mut gathered = Gathered {
            crossed: reads.crossings.then(|| self.rank.gather_crossings(self.run.outflow.as_ref().expect("counting"))),
            ..Gathered::default()
        };
        if reads.energy {
            let nl = &w.neighbours;
            let own = self.rank.owned_range();
            let pairs = &nl.pairs[nl.pair_start[own.start] as usize..nl.pair_start[own.end] as usize];
            let mine = self.run.tally(&w.particles, own, pairs);
            let tally = Tally::join(self.rank.gather_all(&mine));
            if tally.escaped {
                // To fail with the grain named: every rank gathers the world, whose check names it.
                self.run.world = self.rank.gather_world();
                self.tallies.1 += 1;
            } else {
                if self.run.opens_with(tally.kinetic_energy(), tally.kinetic.len()) {
                    gathered.opening = Some(self.opening(tally.top, tally.ids));
                    // The opening's step makes the first outflow count, from the grains below
                    // the counting plane then (any that went through the closed plate).
                    let mine = self.run.outflow_counter(tally.ids).crossings(&w.particles, self.rank.owned_range());
                    gathered.crossed.get_or_insert_with(|| self.rank.gather_all(&mine).concat());
                }
                gathered.measured = Some(Measured { tally, builds: nl.builds });
                self.tallies.0 += 1;
            }
        }
        let order = reads.reinsert.then(|| {
            let (plan, order, partial) = self.plan_reinsertion();
            gathered.planned = Some(plan);
            self.reinsertions.0 += 1;
            self.reinsertions.1 += partial as u64;
            order
        });
        let opened = self.run.open_step;
        let due = self.run.book_tallied(&gathered)?;
        if let (Some(plan), Some(order)) = (&gathered.planned, order) {
            self.move_reinserted(plan, &order);
        }
        if self.run.open_step != opened {
            self.rank.world.set_wall_enabled(self.run.held_by(), false)?;
        }
        if reads.world {
            self.gather_to_lead();
        }
        Ok(due)
    }

    /// What the opening reads of the ranks' grains (a collective): the highest centre (`top`, m,
    /// the ranks' tallies' largest) and the id count (`ids`), and every rank's volumes of its
    /// grains in the slab of the packing fraction, joined in the order.
    fn opening(&self, top: f64, ids: usize) -> Opening {
        let top = top.max(self.run.container.z_orifice);
        let (low, high) = self.run.opening_slab(top);
        let (p, own) = (&self.rank.world.particles, self.rank.owned_range());
        let mine: Vec<f64> =
            crate::measure::discharge::slab_volumes(p, own, self.run.scene.grains.density, low, high).collect();
        Opening { top, ids, volumes: self.rank.gather_all(&mine).concat() }
    }

    /// The world as the ranks hold it now, on rank 0 (the lead, which writes the outputs); the
    /// other ranks keep its settings and clock only (a collective).
    fn gather_to_lead(&mut self) {
        if let Some(world) = self.rank.gather_world_to(0) {
            self.run.world = world;
        }
    }

    /// The reinsertion of this step planned from the ranks' grains (a collective), without the
    /// world: the fallen grains of every rank in the single process's order, the largest radius
    /// and the packing's highest grain, then the grains of the packing's top layers, deeper until
    /// every column's height is certain ([`crate::scene::reinsert::place`]); the same plan on
    /// every rank. Returns it with each fallen grain's index in the single process's order, and
    /// whether the top layers sufficed (the packing below them was not read).
    fn plan_reinsertion(&self) -> (crate::run::Reinsertion, Vec<u64>, bool) {
        let (w, own) = (&self.rank.world, self.rank.owned_range());
        let (p, order, c) = (&w.particles, self.rank.order(), &self.run.container);
        let plane = c.z_orifice - self.run.scene.reinsert_below();
        let fallen: Vec<(u64, u32, f64)> =
            own.clone().filter(|&i| p.position[i].z < plane).map(|i| (order[i], p.id[i], p.radius[i])).collect();
        let r_max = own.clone().map(|i| p.radius[i]).fold(0.0, f64::max);
        let top = own.clone().map(|i| p.position[i].z).fold(c.z_orifice, f64::max);
        let all = self.rank.gather_all(&(fallen, r_max, top));
        let r_max = all.iter().map(|a| a.1).fold(0.0, f64::max);
        let top = all.iter().map(|a| a.2).fold(c.z_orifice, f64::max);
        let mut fallen: Vec<(u64, u32, f64)> = all.into_iter().flat_map(|a| a.0).collect();
        fallen.sort_unstable_by_key(|f| f.0);
        let ids: Vec<(u32, f64)> = fallen.iter().map(|&(_, id, r)| (id, r)).collect();
        // Four diameters of the packing at first, four times deeper at each retry, all of it
        // once the cut reaches the orifice.
        let mut depth = 8.0 * r_max;
        loop {
            let cut = top - depth;
            let (above, complete) = if cut <= c.z_orifice { (c.z_orifice, f64::NEG_INFINITY) } else { (cut, cut) };
            let tops = crate::scene::reinsert::tops(p, own.clone(), above);
            let tops: crate::scene::reinsert::Tops = self.rank.gather_all(&tops).concat();
            if let Some(plan) = self.run.plan_reinsertion(&ids, &tops, r_max, complete) {
                return (plan, fallen.iter().map(|f| f.0).collect(), complete > f64::NEG_INFINITY);
            }
            depth *= 4.0;
        }
    }

    /// Move the grains of `plan` that this rank holds (owned or ghosts), each fallen grain's index
    /// in the single process's order in `order`, and forget their contacts: the list is stale, so
    /// every rank rebuilds it at the next step, which takes each grain to its new owner.
    fn move_reinserted(&mut self, plan: &crate::run::Reinsertion, order: &[u64]) {
        let at: std::collections::HashMap<u64, Vec3> =
            order.iter().zip(&plan.places).filter_map(|(&g, &(_, place))| place.map(|x| (g, x))).collect();
        if at.is_empty() {
            return;
        }
        let held: Vec<(usize, Vec3)> =
            self.rank.order().iter().enumerate().filter_map(|(k, g)| at.get(g).map(|&x| (k, x))).collect();
        let w = &mut self.rank.world;
        for (k, x) in held {
            crate::scene::reinsert::reset(&mut w.particles, k, x, w.gravity);
            w.forget_grain(k);
        }
    }

    /// The run with the world its ranks hold now, on rank 0 (a collective; the other ranks' run
    /// has no grains), for a checkpoint between two bookkeeping steps that gathered the world (an
    /// interruption): between those, [`RankRun::run`]'s world is the one of the last such step
    /// on rank 0, and on the others the settings and clock alone.
    pub fn gathered(&mut self) -> &Run<L> {
        self.gather_to_lead();
        &self.run
    }

    /// The tables of the ranks (a collective): `ranks.csv`, each rank's time split (s), bytes sent,
    /// grains owned at the end and its process's resident memory now and at its peak (bytes;
    /// thread ranks share one process, and so the figures); `balance.csv`, each rebuild's cut with
    /// the imbalance of grains after it and of the work before it.
    pub fn tables(&self) -> (String, String) {
        let mut ranks = String::from(
            "rank,grains_owned,steps,rebuilds,compute_s,wait_s,halo_s,rebuild_s,halo_bytes_per_step,\
             migrated_bytes_per_rebuild,mean_grain_imbalance,resident_bytes,peak_resident_bytes\n",
        );
        let memory = |m: Option<u64>| m.map_or(f64::NAN, |b| b as f64);
        let mine = (memory(resources::resident_memory()), memory(resources::peak_memory()));
        let memories = self.rank.gather_all(&mine);
        for (r, ((c, owned), (resident, peak))) in self.rank.gather_costs().iter().zip(memories).enumerate() {
            ranks += &format!(
                "{r},{owned},{},{},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{resident:.6e},{peak:.6e}\n",
                c.steps,
                c.rebuilds,
                c.compute,
                c.wait,
                c.halo,
                c.rebuild,
                c.halo_bytes_per_step(),
                c.migrated_bytes_per_rebuild(),
                c.mean_imbalance()
            );
        }
        let mut balance = String::from("step,time_s,ranks,grain_imbalance,work_imbalance_before\n");
        for c in self.rank.cuts() {
            balance += &format!("{},{:.9e},{},{:.6e},{:.6e}\n", c.step, c.time, c.layers, c.grains, c.work);
        }
        (ranks, balance)
    }

    /// Bookkeeping steps so far whose energy row read the ranks' tallies ([`Run::tally`]: each
    /// rank's grains' energy terms, 16 B a grain, and counts), and those that gathered the world on
    /// every rank instead (a grain out of the container).
    pub fn gathers(&self) -> (u64, u64) {
        self.tallies
    }

    /// Reinsertions so far planned from the ranks' grains (not the world), and those of them
    /// planned from the packing's top layers alone.
    pub fn reinsertions(&self) -> (u64, u64) {
        self.reinsertions
    }

    /// The rank stepping this run's grains.
    pub fn rank(&self) -> &Rank<L, C> {
        &self.rank
    }
}

/// On a rank other than 0, the bytes of the run without its grains that rank 0 sends
/// ([`RankRun::lead`]), for [`checkpoint::visit_bytes`]; an error if rank 0 could not start the
/// run ([`abandon_run`]). A collective.
pub fn receive_run(comm: &impl Comm) -> Result<Vec<u8>, Error> {
    let bytes = comm.allgather(Vec::new()).swap_remove(0);
    if bytes.is_empty() {
        return Err(Error::Distributed {
            rank: 0,
            size: comm.size(),
            what: "rank 0 could not start the run (its output says why)".into(),
        });
    }
    Ok(bytes)
}

/// On rank 0, when it cannot start the run: tells the others ([`receive_run`] fails there) instead
/// of [`RankRun::lead`]. A collective.
pub fn abandon_run(comm: &impl Comm) {
    comm.allgather(Vec::new());
}
