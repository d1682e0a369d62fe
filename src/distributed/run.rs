//! A run of a scene ([`Run`]) on ranks: the steps distributed, the bookkeeping on every rank.
//!
//! The ranks step their grains between two bookkeeping steps (the measurements, the outflow, the
//! reinsertion, the opening, the outputs: [`Run::quiet_steps`] says when), then gather the single
//! process's world ([`Rank::gather_world`]), and every rank does the single process's bookkeeping
//! on it ([`Run::book`]), with the same random draws; where it changed the grains (a reinsertion,
//! the opening), the ranks continue from the changed world ([`Rank::redistribute`]). So a run on
//! any number of ranks is the single process's run, outputs included, bit for bit.
//!
//! The cost of this first version: each rank holds the whole world besides its share. The steps
//! whose bookkeeping reads only the grains (the outflow count, every 1e-4 s) gather the grains that
//! crossed the counting plane since the last count, each rank its own in the single process's
//! order ([`Rank::gather_crossings`]). An energy row (every 1e-3 s) gathers each rank's tally of
//! its own grains ([`Run::tally`]: their two kinetic-energy terms, 16 B a grain, added on every
//! rank in the single process's order, so the same sum bit for bit; whether a grain escaped; the
//! contacts of their pair slots), unless the row opens the orifice or a grain escaped. The steps
//! that read more gather the world (the opening, the reinsertions, the end, the outputs:
//! [`Run::book_reads`]).

use super::{Comm, Rank};
use crate::Error;
use crate::run::{Due, Reads, Run};
use crate::scene::SceneLaw;

/// A run of a scene on ranks.
pub struct RankRun<L: SceneLaw, C: Comm> {
    /// The run's bookkeeping on this rank, with the world gathered at the last bookkeeping step
    /// that read it (what its outputs and its checkpoint write; [`RankRun::gathered`] between two).
    pub run: Run<L>,
    rank: Rank<L, C>,
    /// Bookkeeping steps so far that read an energy row's tally, and that gathered the world.
    tallies: (u64, u64),
}

impl<L: SceneLaw, C: Comm> RankRun<L, C> {
    /// `run` (given whole to every rank, at its start or restored from a checkpoint) on the ranks
    /// of `comm`. Needs the reinsertion of fallen grains (the removal without it is not
    /// distributed yet) and spheres.
    pub fn new(run: Run<L>, comm: C) -> Result<Self, Error> {
        if !run.scene.discharge.reinsert {
            return Err(Error::invalid(
                "discharge.reinsert",
                false,
                "true in a distributed run (the removal of fallen grains is not distributed yet)",
            ));
        }
        let rank = Rank::new(run.world.clone(), comm)?;
        Ok(RankRun { run, rank, tallies: (0, 0) })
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
        let crossings = |r: &Rank<L, C>, run: &Run<L>| r.gather_crossings(run.outflow.as_ref().expect("counting"));
        let (crossed, mut measured) = match reads {
            Reads::World => (None, None),
            Reads::Grains => (Some(crossings(&self.rank, &self.run)), None),
            Reads::Energy(grains) => {
                let p = &w.particles;
                let nl = &w.neighbours;
                let own = self.rank.owned_range();
                let pairs = &nl.pairs[nl.pair_start[own.start] as usize..nl.pair_start[own.end] as usize];
                let mine = self.run.tally(p, own, pairs);
                let tally = crate::run::Tally::join(self.rank.gather_all(&mine));
                let crossed = grains.then(|| crossings(&self.rank, &self.run));
                (crossed, Some(crate::run::Measured { tally, builds: nl.builds }))
            }
            Reads::Nothing => (None, None),
        };
        // A row that opens the orifice, or that stops on an escaped grain, reads the world.
        let opens = measured
            .as_ref()
            .is_some_and(|m| m.tally.escaped || self.run.opens_with(m.tally.kinetic_energy(), m.tally.kinetic.len()));
        if matches!(reads, Reads::World) || opens {
            self.run.world = self.rank.gather_world();
            measured = None;
            self.tallies.1 += 1;
        } else if measured.is_some() {
            self.tallies.0 += 1;
        }
        let before = (self.run.reinserted, self.run.open_step);
        let due = self.run.book_tallied(crossed, measured)?;
        if (self.run.reinserted, self.run.open_step) != before {
            self.rank.redistribute(self.run.world.clone())?;
        }
        Ok(due)
    }

    /// The run with the world its ranks hold now (a collective: every rank calls it), for a
    /// checkpoint between two bookkeeping steps that gathered the world (an interruption): between
    /// those, [`RankRun::run`]'s world is the one of the last such step.
    pub fn gathered(&mut self) -> &Run<L> {
        let w = self.rank.gather_world();
        self.run.world = w;
        &self.run
    }

    /// The tables of the ranks (a collective): `ranks.csv`, each rank's time split (s), bytes sent
    /// and grains owned at the end; `balance.csv`, each rebuild's cut with the imbalance of grains
    /// after it and of the work before it.
    pub fn tables(&self) -> (String, String) {
        let mut ranks = String::from(
            "rank,grains_owned,steps,rebuilds,compute_s,wait_s,halo_s,rebuild_s,halo_bytes_per_step,\
             migrated_bytes_per_rebuild,mean_grain_imbalance\n",
        );
        for (r, (c, owned)) in self.rank.gather_costs().iter().enumerate() {
            ranks += &format!(
                "{r},{owned},{},{},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}\n",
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

    /// Bookkeeping steps so far whose energy row read only its tally ([`Reads::Energy`]: each
    /// rank's grains' energy terms, 16 B a grain, and counts), and steps that gathered the world.
    pub fn gathers(&self) -> (u64, u64) {
        self.tallies
    }

    /// The rank stepping this run's grains.
    pub fn rank(&self) -> &Rank<L, C> {
        &self.rank
    }
}
