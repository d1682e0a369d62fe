use super::*;
use crate::contact::ThesisContact;
use crate::integrate::Integrator;
use crate::run::Run;

/// Every array of the grains, as bytes (force and torque scratch left out).
fn bits(p: &Particles) -> Vec<u8> {
    bincode::serialize(p).expect("grains serialise")
}

/// The first grain whose state differs, for the failure message.
fn first_difference(a: &Particles, b: &Particles) -> String {
    if a.len() != b.len() {
        return format!("{} grains against {}", a.len(), b.len());
    }
    for i in 0..a.len() {
        if a.id[i] != b.id[i]
            || a.position[i] != b.position[i]
            || a.velocity[i] != b.velocity[i]
            || a.omega[i] != b.omega[i]
        {
            return format!(
                "grain at {i}: id {} / {}, x {:?} / {:?}, v {:?} / {:?}",
                a.id[i], b.id[i], a.position[i], b.position[i], a.velocity[i], b.velocity[i]
            );
        }
    }
    "a derivative array".into()
}

/// The reference: one process, `steps` steps; its grains and its pair slots (ids, history).
fn single(world: World<ThesisContact>, steps: u64) -> (Particles, Vec<(u32, u32, TangentialHistory)>, u64) {
    let mut w = world;
    w.run_steps(steps).expect("the column runs");
    (w.particles.clone(), w.pair_histories(), w.neighbours.builds)
}

/// The column on 1 to 4 ranks (threads of this process, one or two threads each; the layers cut by
/// grain count, or by the measured work, which moves the cut from run to run) ends, after
/// 1200 steps with a dozen rebuilds and grains moving between ranks, with the single process's
/// grains bit for bit (every array of the state: positions to the fourth derivative, spins and
/// theirs) and its contact history slot for slot, for both integrators. Fails on any difference
/// in the order of a grain's force sum, a missing partner (a ghost layer too thin), history
/// lost in a migration, or a rebuild at another step.
#[test]
fn ranks_reproduce_the_single_process_bit_for_bit() {
    let steps = 1200;
    for (integrator, seed) in [(Integrator::VelocityVerlet, 3), (Integrator::default(), 4)] {
        let (want, want_pairs, builds) = single(crate::testing::falling_column(8, 24, integrator, seed), steps);
        assert!(builds >= 6, "only {builds} rebuilds: the test would not move grains between ranks");
        let (g, w) = (Balance::Grains, Balance::Work);
        for (size, threads, balance) in [(1, 1, w), (2, 1, g), (2, 1, w), (3, 1, w), (4, 1, g), (4, 1, w), (2, 2, w)] {
            let got = Threads::run(size, threads, |comm| {
                let world = crate::testing::falling_column(8, 24, integrator, seed);
                let mut rank = Rank::with_balance(world, comm, balance).expect("a rank");
                rank.run_steps(steps).expect("the column runs on ranks");
                let (layers, owned, rebuilds) = rank.balance();
                (rank.gather_grains(), rank.gather_pairs(), layers, owned, rebuilds)
            });
            let (grains, pairs, layers, _, rebuilds) = &got[0];
            let owned: Vec<usize> = got.iter().map(|g| g.3).collect();
            let what = format!(
                "{integrator:?}, {size} ranks × {threads} threads, {balance:?}, layers {layers:?}, owned {owned:?}"
            );
            assert_eq!(*rebuilds, builds, "{what}: rebuilds");
            assert!(bits(grains) == bits(&want), "{what}: {}", first_difference(grains, &want));
            assert!(pairs == &want_pairs, "{what}: the pair slots or their history differ");
            if size > 1 && balance == Balance::Grains {
                assert!(owned.iter().all(|&n| n > 0), "{what}: a rank without grains");
            }
        }
    }
}

/// The cut gives every rank a run of layers with about its share of the grains, and a rank no
/// layer only when there are fewer layers than ranks.
#[test]
fn the_cut_balances_the_grains() {
    assert_eq!(cut(&[10.0, 10.0, 10.0, 10.0], 2), vec![0, 2, 4]);
    assert_eq!(cut(&[10.0, 10.0, 10.0, 10.0], 4), vec![0, 1, 2, 3, 4]);
    assert_eq!(cut(&[40.0, 0.0, 0.0, 0.0], 2), vec![0, 1, 4]);
    assert_eq!(cut(&[5.0, 5.0], 3), vec![0, 1, 2, 2]);
    assert_eq!(cut(&[1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 100.0], 2), vec![0, 9, 10]);
    assert_eq!(cut(&[3.0, 3.0, 3.0], 1), vec![0, 3]);
}

/// A failure on one rank stops every rank at the same step with that rank's error, naming the
/// grain, whether it is found before the rebuild check (a non-finite predicted position: a NaN
/// velocity) or after the forces (a non-finite state: a NaN spin, which reaches the velocities
/// through the contacts): each of the four ranks returns the same `Error::Distributed` instead of
/// waiting for the others forever.
#[test]
fn a_failure_on_one_rank_stops_every_rank() {
    for spin in [false, true] {
        let errors = Threads::run(4, 1, |comm| {
            let mut rank =
                Rank::new(crate::testing::falling_column(4, 16, Integrator::VelocityVerlet, 5), comm).expect("a rank");
            rank.run_steps(50).expect("a sound start");
            if rank.rank().0 == 2 {
                let i = rank.owned_range().start + 3;
                match spin {
                    true => rank.world.particles.omega[i] = Vec3::new(f64::NAN, 0.0, 0.0),
                    false => rank.world.particles.velocity[i] = Vec3::new(0.0, f64::NAN, 0.0),
                }
            }
            rank.run_steps(100).err().map(|e| e.to_string())
        });
        let first = errors[0].clone().unwrap_or_else(|| panic!("the run goes on with a NaN (spin: {spin})"));
        assert!(first.starts_with("rank 2 of 4: grain ") && first.contains("non-finite"), "{first}");
        assert!(errors.iter().all(|e| e.as_ref() == Some(&first)), "{errors:?}");
    }
}

/// A [`Comm`] that notes the ranks each [`Comm::exchange`] names, over [`Threads`].
struct Noting {
    inner: Threads,
    /// Every (to or from) rank of the exchanges so far.
    partners: std::cell::RefCell<std::collections::BTreeSet<usize>>,
    exchanges: std::cell::Cell<u64>,
}

impl Comm for Noting {
    fn rank(&self) -> usize {
        self.inner.rank()
    }
    fn size(&self) -> usize {
        self.inner.size()
    }
    fn allgather(&self, bytes: Vec<u8>) -> Vec<Vec<u8>> {
        self.inner.allgather(bytes)
    }
    fn alltoall(&self, bytes: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        self.inner.alltoall(bytes)
    }
    fn send(&self, to: usize, bytes: Vec<u8>) {
        self.inner.send(to, bytes)
    }
    fn recv(&self, from: usize) -> Vec<u8> {
        self.inner.recv(from)
    }
    fn exchange(&self, out: Vec<(usize, Vec<u8>)>, from: &[usize]) -> Vec<Vec<u8>> {
        self.exchanges.set(self.exchanges.get() + 1);
        self.partners.borrow_mut().extend(out.iter().map(|o| o.0).chain(from.iter().copied()));
        self.inner.exchange(out, from)
    }
}

/// The step's ghosts go between neighbours only: on 4 ranks with the layers cut by grain count
/// (every rank has layers, so the neighbours of rank r are r ± 1), no rank's exchange names a
/// rank two or more away over 600 steps and their rebuilds, each step (and each rebuild, for the
/// ghosts' indices) has one exchange, and
/// the run keeps the single process's bits (the halo's messages are the ghosts' only source).
/// Fails if the halo went back to all ranks, or if a ghost range were filled from another rank
/// than its owner.
#[test]
fn the_halo_goes_between_neighbours_only() {
    let steps = 600;
    let (want, _, _) = single(crate::testing::falling_column(8, 24, Integrator::VelocityVerlet, 3), steps);
    let got = Threads::run(4, 1, |inner| {
        let comm = Noting { inner, partners: Default::default(), exchanges: Default::default() };
        let world = crate::testing::falling_column(8, 24, Integrator::VelocityVerlet, 3);
        let mut rank = Rank::with_balance(world, comm, Balance::Grains).expect("a rank");
        let (start, rebuilds) = (rank.part.comm.exchanges.get(), rank.part.cost.rebuilds);
        rank.run_steps(steps).expect("the column runs on ranks");
        let c = &rank.part.comm;
        let (exchanges, rebuilds) = (c.exchanges.get() - start, rank.part.cost.rebuilds - rebuilds);
        (c.partners.borrow().clone(), (exchanges, rebuilds), rank.gather_grains(), rank.balance().1)
    });
    for (r, (partners, (exchanges, rebuilds), _, owned)) in got.iter().enumerate() {
        assert!(*owned > 0 && *rebuilds >= 3, "rank {r}: grains, and rebuilds that move them");
        assert_eq!(*exchanges, steps + rebuilds, "rank {r}: one exchange a step and one a rebuild");
        let far: Vec<&usize> = partners.iter().filter(|&&q| q.abs_diff(r) != 1).collect();
        assert!(far.is_empty(), "rank {r} exchanged with {far:?} (partners {partners:?})");
        assert!(!partners.is_empty(), "rank {r} exchanged with nobody");
    }
    assert!(bits(&got[0].2) == bits(&want), "{}", first_difference(&got[0].2, &want));
}

/// The single process's world after `steps` more steps of `world`.
fn stepped(world: &World<ThesisContact>, steps: u64) -> World<ThesisContact> {
    let mut w = world.clone();
    w.run_steps(steps).expect("the column runs");
    w
}

/// Whether two worlds hold the same grains and the same list, bit for bit: every array of the
/// grains, every slot with its history, the reference positions and reaches, the builds, the clock.
fn same_world(a: &World<ThesisContact>, b: &World<ThesisContact>) -> Result<(), String> {
    let (na, nb) = (&a.neighbours, &b.neighbours);
    let checks = [
        ("grains", bits(&a.particles) == bits(&b.particles)),
        ("pairs", na.pairs == nb.pairs),
        ("pair history", na.pair_history == nb.pair_history),
        ("wall slots", na.wall_pairs == nb.wall_pairs && na.wall_start == nb.wall_start),
        ("wall history", na.wall_history == nb.wall_history),
        ("reference positions", na.reference == nb.reference),
        ("reaches", na.reach() == nb.reach()),
        ("builds", na.builds == nb.builds),
        ("clock", a.step_count == b.step_count && a.time.to_bits() == b.time.to_bits()),
    ];
    match checks.iter().find(|c| !c.1) {
        Some((what, _)) if *what == "grains" => Err(first_difference(&a.particles, &b.particles)),
        Some((what, _)) => Err(format!("the {what} differ")),
        None => Ok(()),
    }
}

/// The world gathered from the ranks is the single process's, list and history included; and a
/// world that has run continues on any number of ranks with the single process's bits: from the
/// single process's own world (as its checkpoint would restore it, through serde), and from a
/// world gathered from two ranks, continued on three. Fails when the gathered list misses or
/// misorders a slot, or the continuation rebuilds where the single process does not (it must
/// continue with the list it was given, reaches included).
#[test]
fn a_world_that_has_run_continues_on_any_number_of_ranks() {
    let start = crate::testing::falling_column(8, 24, Integrator::VelocityVerlet, 7);
    let (first, then) = (500, 500);
    let half = stepped(&start, first);
    let whole = stepped(&half, then);
    // Gathered from 2 ranks after the first part: the single process's world.
    let gathered = Threads::run(2, 1, |comm| {
        let mut rank = Rank::new(start.clone(), comm).expect("a rank");
        rank.run_steps(first).expect("the column runs");
        rank.gather_world()
    });
    for g in &gathered {
        same_world(g, &half).unwrap_or_else(|e| panic!("gathered from 2 ranks: {e}"));
    }
    // Through serde, as a checkpoint restores it: the laws come back as defaults and are set
    // again, and the reaches, outside the serde form, are written beside it (io::checkpoint).
    let bytes = bincode::serialize(&half).expect("a world serialises");
    let mut restored: World<ThesisContact> = bincode::deserialize(&bytes).expect("and reads back");
    restored.law = start.law;
    restored.wall_law = start.wall_law;
    restored.neighbours.set_reach(half.neighbours.reach().to_vec());
    restored.restore_scratch();
    for (from, world, size) in
        [("the single process", &restored, 3), ("2 ranks", &gathered[0], 3), ("2 ranks", &gathered[0], 1)]
    {
        let ends = Threads::run(size, 1, |comm| {
            let mut rank = Rank::new(world.clone(), comm).expect("a rank");
            rank.run_steps(then).expect("the column runs on");
            rank.gather_world()
        });
        same_world(&ends[0], &whole).unwrap_or_else(|e| panic!("from {from}, continued on {size} ranks: {e}"));
    }
}

/// The small hopper of the tests at 2e-6 s, fresh.
fn small_hopper() -> Run<ThesisContact> {
    Run::<ThesisContact>::new(crate::testing::small_hopper_scene(), 2e-6).expect("the small hopper")
}

/// [`small_hopper`] run to its end on one process: the reference of the runs on ranks.
fn small_hopper_to_the_end() -> Run<ThesisContact> {
    let mut single = small_hopper();
    while !single.finished() {
        single.steps(u64::MAX).expect("the hopper runs");
    }
    single
}

/// A scene run on ranks is the single process's run, bookkeeping included: the small hopper of the
/// tests (150 grains filled, settled 3 ms, discharged 150 ms with a reinsertion every 5 ms) on 2
/// and 3 ranks ends with the single process's grains, list and history, outflow counts, energy
/// rows and reinsertions, bit for bit, its energy rows summed from the ranks' tallies. Fails when a
/// reinsertion or the opening reaches the ranks differently (they must continue from the changed
/// world), a bookkeeping step reads a world the ranks gathered wrong, a tally sums the kinetic
/// energy or counts the contacts otherwise than the single process, or a rank other than 0 holds
/// the world after the start.
#[test]
fn a_scene_runs_on_ranks_as_on_one_process() {
    let fresh = small_hopper;
    let single = small_hopper_to_the_end();
    assert!(single.reinserted > 10, "{} grains reinserted: the test would not test the reinsertion", single.reinserted);
    let energy = |r: &Run<ThesisContact>| bincode::serialize(&r.energy).expect("rows serialise");
    let outflow = |r: &Run<ThesisContact>| bincode::serialize(&r.outflow).expect("the counter serialises");
    for size in [2, 3] {
        let ends = Threads::run(size, 1, |comm| {
            let mut run = RankRun::new(fresh(), comm).expect("a run on ranks");
            let lead = run.rank().rank().0 == 0;
            while !run.finished() {
                run.steps(u64::MAX).expect("the hopper runs on ranks");
                // Only the lead holds the world (gathered at the outputs); the others their share.
                assert!(lead || run.run.world.particles.is_empty(), "a rank other than 0 holds the world");
            }
            ((run.gathers(), run.reinsertions()), run.run)
        });
        let (((tallied, gathered), (planned, partial)), end) = (ends[0].0, &ends[0].1);
        // Every reinsertion (one each 5 ms of the 150 ms) was planned from the ranks' grains, not
        // the world, some from the packing's top layers alone (150 grains make a shallow packing).
        let d = &single.scene.discharge;
        let reinsertions = (d.duration / d.reinsert_interval).round() as u64;
        assert!(
            planned == reinsertions && partial > 0,
            "{size} ranks: {planned} of {reinsertions} reinsertions planned without the world, {partial} from the top layers"
        );
        // Every energy row was summed from the ranks' tallies, the opening's included; no rank
        // gathered the world but rank 0 at the outputs.
        assert!(
            tallied == end.energy.len() as u64 && gathered == 0,
            "{size} ranks: {tallied} rows tallied, {gathered} worlds gathered, {} energy rows",
            end.energy.len()
        );
        same_world(&end.world, &single.world).unwrap_or_else(|e| panic!("{size} ranks: {e}"));
        assert_eq!(
            (end.reinserted, end.reinsert_failures),
            (single.reinserted, single.reinsert_failures),
            "{size} ranks"
        );
        assert!(energy(end) == energy(&single), "{size} ranks: the energy rows differ");
        assert!(outflow(end) == outflow(&single), "{size} ranks: the outflow counts differ");
    }
}

/// A run on ranks checkpointed in its discharge at a step whose bookkeeping did not gather the
/// world (an outflow count, every 50 steps here: [`RankRun::run`]'s world is then that of the
/// last step that gathered it), through [`RankRun::gathered`] as an interruption does, and resumed on one
/// process, ends as the single process's run, bit for bit: grains, list and history, outflow
/// counts, energy rows. Fails if the checkpoint took the world of the last gathering step (its
/// step count is the current one, its grains older), or if the outflow count on ranks
/// ([`Rank::gather_crossings`]) counted other grains, or in another order, than the single process.
#[test]
fn a_run_on_ranks_checkpointed_between_bookkeeping_steps_resumes_with_the_same_bits() {
    use crate::run::Phase;
    let fresh = small_hopper;
    let single = small_hopper_to_the_end();
    let bytes = Threads::run(2, 1, |comm| {
        let mut run = RankRun::new(fresh(), comm).expect("a run on ranks");
        loop {
            run.steps(137).expect("the hopper runs on ranks");
            let (r, s) = (&run.run, run.run.world.step_count);
            assert!(!r.finished(), "the discharge ended before a step that gathered no world");
            let counted = r.outflow.as_ref().map_or(0, |o| o.total());
            if r.phase == Phase::Discharging && counted > 10 && !r.book_reads(s).world {
                break;
            }
        }
        crate::io::checkpoint::to_bytes(run.gathered())
    });
    let mut resumed = crate::io::checkpoint::from_bytes::<ThesisContact>(&bytes[0], "memory").expect("it reads back");
    while !resumed.finished() {
        resumed.steps(u64::MAX).expect("the resumed hopper runs");
    }
    same_world(&resumed.world, &single.world).unwrap_or_else(|e| panic!("resumed: {e}"));
    let energy = |r: &Run<ThesisContact>| bincode::serialize(&r.energy).expect("rows serialise");
    let outflow = |r: &Run<ThesisContact>| bincode::serialize(&r.outflow).expect("the counter serialises");
    assert!(energy(&resumed) == energy(&single), "the energy rows differ");
    assert!(outflow(&resumed) == outflow(&single), "the outflow counts differ");
}

/// A run dealt from rank 0 ([`RankRun::lead`] there, [`RankRun::follow`] on the others, which get
/// the run without its grains and their share of them, never the world) is the run given whole
/// to every rank, bit for bit: the small hopper on 2 and 3 thread ranks, fresh (its grains dealt
/// before the first rebuild) and resumed in its discharge from the single process's world (its
/// list cut among the ranks with its history), ends with the single process's grains, list and
/// history, energy rows and outflow counts. Fails when a share is dealt to the wrong rank or
/// loses a slot, when the run's bookkeeping does not reach the others, or when a rank other than 0
/// holds the grains.
#[test]
fn a_run_dealt_from_rank_0_is_the_run_given_to_every_rank() {
    use crate::run::Phase;
    let single = small_hopper_to_the_end();
    let mut midway = small_hopper();
    while midway.phase != Phase::Discharging || midway.outflow.as_ref().map_or(0, |o| o.total()) < 10 {
        midway.steps(u64::MAX).expect("the hopper runs");
    }
    let energy = |r: &Run<ThesisContact>| bincode::serialize(&r.energy).expect("rows serialise");
    let outflow = |r: &Run<ThesisContact>| bincode::serialize(&r.outflow).expect("the counter serialises");
    for (start, name) in [(small_hopper(), "fresh"), (midway, "resumed")] {
        for size in [2, 3] {
            let ends = Threads::run(size, 1, |comm| {
                let lead = comm.rank() == 0;
                let mut run = if lead {
                    RankRun::lead(start.clone(), comm)
                } else {
                    let bytes = receive_run(&comm).expect("rank 0 sends the run");
                    let husk = crate::io::checkpoint::from_bytes::<ThesisContact>(&bytes, "rank 0").expect("it reads");
                    assert!(husk.world.particles.is_empty(), "rank 0 sent the grains with the run");
                    RankRun::follow(husk, comm)
                }
                .expect("a run dealt from rank 0");
                while !run.finished() {
                    run.steps(u64::MAX).expect("the hopper runs on ranks");
                    assert!(lead || run.run.world.particles.is_empty(), "a rank other than 0 holds the world");
                }
                run.run
            });
            let end = &ends[0];
            same_world(&end.world, &single.world).unwrap_or_else(|e| panic!("{name}, {size} ranks: {e}"));
            assert!(energy(end) == energy(&single), "{name}, {size} ranks: the energy rows differ");
            assert!(outflow(end) == outflow(&single), "{name}, {size} ranks: the outflow counts differ");
        }
    }
}
