//! `sablier ranks`: the falling column ([`sablier::testing::falling_column`]) on several ranks
//! against one process: whether the bits are the same, where the time went, what was sent.
//!
//! Without MPI the ranks are threads of this process (`--ranks`); built with `--features mpi`
//! and started by `mpirun -n N`, they are the N processes. Exit code 1 when the grains or their
//! contact history differ from the single process's.

use sablier::distributed::{Balance, Comm, Cost, Rank, Threads};
use sablier::integrate::Integrator;
use sablier::{Error, Particles};

/// What to run.
pub struct Options {
    /// Ranks as threads of this process (when not under `mpirun`).
    pub ranks: usize,
    /// Threads per rank.
    pub threads: usize,
    /// Grains along x and y.
    pub nx: usize,
    /// Grain layers along z.
    pub nz: usize,
    /// Steps.
    pub steps: u64,
    /// `verlet` or `gear5`.
    pub integrator: String,
    /// Seed of the column.
    pub seed: u64,
    /// Skip the single-process run (for scaling at sizes where it takes long): no bit check.
    pub no_reference: bool,
    /// `grains` or `work`: what the cut balances.
    pub balance: String,
}

/// What one rank reports at the end: its cost, grains owned, and the gathered state (rank 0).
struct Report {
    cost: Cost,
    owned: usize,
    wall: f64,
    grains: Option<(Particles, Vec<u8>)>,
}

/// Run the column on the ranks of `comm` (one of them).
fn on_rank(comm: impl Comm, o: &Options, integrator: Integrator) -> Result<Report, Error> {
    let me = comm.rank();
    let started = std::time::Instant::now();
    let balance = match o.balance.as_str() {
        "grains" => Balance::Grains,
        "work" => Balance::Work,
        other => return Err(Error::invalid("--balance", other, "`grains` or `work`")),
    };
    let mut rank = Rank::with_balance(sablier::testing::falling_column(o.nx, o.nz, integrator, o.seed), comm, balance)?;
    rank.run_steps(o.steps)?;
    let wall = started.elapsed().as_secs_f64();
    let grains = rank.gather_grains();
    let pairs = bincode::serialize(&rank.gather_pairs()).expect("pairs serialise");
    Ok(Report {
        cost: rank.cost(),
        owned: rank.owned_range().len(),
        wall,
        grains: (me == 0).then_some((grains, pairs)),
    })
}

/// `sablier ranks`.
pub fn ranks(o: &Options) -> Result<i32, Error> {
    let integrator = match o.integrator.as_str() {
        "verlet" => Integrator::VelocityVerlet,
        "gear5" => Integrator::default(),
        other => return Err(Error::invalid("--integrator", other, "`verlet` or `gear5`")),
    };
    for (key, v) in [("--ranks", o.ranks), ("--threads", o.threads), ("--nx", o.nx), ("--nz", o.nz)] {
        if v == 0 {
            return Err(Error::invalid(key, v, "at least 1"));
        }
    }
    #[cfg(feature = "mpi")]
    if let Some(mpi) = sablier::distributed::mpi::Mpi::start()
        && mpi.size() > 1
    {
        let (me, size) = (mpi.rank(), mpi.size());
        // MPI is called from this thread only (the pool's threads do the per-grain work).
        rayon::ThreadPoolBuilder::new()
            .num_threads(o.threads)
            .build_global()
            .map_err(|e| Error::invalid("--threads", o.threads, &format!("a thread count the system accepts ({e})")))?;
        let report = on_rank(mpi, o, integrator)?;
        // Every rank prints its own line; rank 0 the rest.
        println!("{}", cost_line(me, report.owned, &report.cost, report.wall));
        return match report.grains {
            Some(g) => finish(o, integrator, size, "MPI processes", report.wall, g),
            None => Ok(0),
        };
    }
    let reports = Threads::run(o.ranks, o.threads, |comm| on_rank(comm, o, integrator));
    let reports: Vec<Report> = reports.into_iter().collect::<Result<_, _>>()?;
    for (r, rep) in reports.iter().enumerate() {
        println!("{}", cost_line(r, rep.owned, &rep.cost, rep.wall));
    }
    let wall = reports.iter().map(|r| r.wall).fold(0.0, f64::max);
    let grains = reports.into_iter().next().and_then(|r| r.grains).expect("rank 0 gathers");
    finish(o, integrator, o.ranks, "threads of one process", wall, grains)
}

/// One rank's line: grains owned, time split (s), bytes sent per step and per rebuild.
pub(crate) fn cost_line(rank: usize, owned: usize, c: &Cost, wall: f64) -> String {
    format!(
        "rank {rank:>3}: {owned:>8} grains owned at the end, wall {wall:.3} s = compute {:.3} + wait {:.3} + halo {:.3} \
         + rebuild {:.3} (+ start); {} rebuilds; sent {:.0} B/step (halo), {:.0} B/rebuild (migration); mean imbalance \
         {:.3}",
        c.compute,
        c.wait,
        c.halo,
        c.rebuild,
        c.rebuilds,
        c.halo_bytes_per_step(),
        c.migrated_bytes_per_rebuild(),
        c.mean_imbalance(),
    )
}

/// Rank 0's end: the single process's run, the comparison and the summary.
fn finish(
    o: &Options,
    integrator: Integrator,
    size: usize,
    how: &str,
    wall: f64,
    got: (Particles, Vec<u8>),
) -> Result<i32, Error> {
    let grains = o.nx * o.nx * o.nz;
    println!(
        "{size} ranks ({how}, {} threads each): {grains} grains, {} steps, {integrator:?}, {wall:.3} s, {:.3e} grain-steps/s",
        o.threads,
        o.steps,
        grains as f64 * o.steps as f64 / wall
    );
    if o.no_reference {
        return Ok(0);
    }
    let started = std::time::Instant::now();
    let mut w = sablier::testing::falling_column(o.nx, o.nz, integrator, o.seed);
    rayon::ThreadPoolBuilder::new()
        .num_threads(o.threads)
        .build()
        .expect("a thread pool")
        .install(|| w.run_steps(o.steps))?;
    let single = started.elapsed().as_secs_f64();
    let pairs = w.pair_histories();
    let same_grains = bincode::serialize(&w.particles).ok() == bincode::serialize(&got.0).ok();
    let same_pairs = bincode::serialize(&pairs).ok().as_deref() == Some(&got.1[..]);
    println!(
        "one process ({} threads): {single:.3} s, {} rebuilds; speed-up {:.2}; grains {}, contact history {}",
        o.threads,
        w.neighbours.builds,
        single / wall,
        if same_grains { "the same bits" } else { "DIFFERENT" },
        if same_pairs { "the same bits" } else { "DIFFERENT" },
    );
    Ok(if same_grains && same_pairs { 0 } else { 1 })
}
