//! `sablier run`: a new run or a resumed one, driven to its end with progress, ETA, Ctrl-C
//! (checkpoint and stop) and the end-of-run summary.

use indicatif::{ProgressBar, ProgressStyle};
use sablier::Error;
use sablier::distributed::{Comm, RankRun, Threads};
use sablier::io::RunWriter;
use sablier::io::checkpoint::{self, RunVisitor};
use sablier::run::{Due, Phase, Run};
use sablier::scene::resources::Free;
use sablier::scene::{LawVisitor, SceneLaw};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::Instant;

fn free_folder(base: PathBuf) -> PathBuf {
    if !base.exists() {
        return base;
    }
    (2..).map(|k| PathBuf::from(format!("{}-{k}", base.display()))).find(|p| !p.exists()).expect("a free name")
}

/// The switches of a new run.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Flags {
    /// Replace the output folder if it is a run folder.
    pub overwrite: bool,
    /// Run with a time step beyond the stability limit.
    pub force: bool,
    /// Run even where the memory or disk estimate exceeds what is free.
    pub ignore_resources: bool,
    /// No progress bar.
    pub quiet: bool,
    /// Ranks as threads of this process (1: none); under `mpirun` with the `mpi` feature, the
    /// processes are the ranks.
    pub ranks: usize,
}

/// What [`drive`] steps: a run on one process, or this rank's part of a run on ranks.
trait Driven<L: SceneLaw> {
    /// Steps and their bookkeeping ([`Run::steps`]).
    fn steps(&mut self, max: u64) -> Result<Due, Error>;
    /// The run as the single process holds it, as of its last bookkeeping that read the world.
    fn run(&self) -> &Run<L>;
    /// The run with the world as it is now (on ranks a collective that gathers it), for a
    /// checkpoint at any step.
    fn gathered(&mut self) -> &Run<L> {
        self.run()
    }
    /// The OR of every rank's `flags` (one process: its own).
    fn any(&self, flags: u8) -> u8;
    /// The ranks' tables, `ranks.csv` and `balance.csv` (a collective; none on one process).
    fn tables(&self) -> Option<(String, String)> {
        None
    }
}

impl<L: SceneLaw> Driven<L> for Run<L> {
    fn steps(&mut self, max: u64) -> Result<Due, Error> {
        Run::steps(self, max)
    }
    fn run(&self) -> &Run<L> {
        self
    }
    fn any(&self, flags: u8) -> u8 {
        flags
    }
}

impl<L: SceneLaw, C: Comm> Driven<L> for RankRun<L, C> {
    fn steps(&mut self, max: u64) -> Result<Due, Error> {
        RankRun::steps(self, max)
    }
    fn run(&self) -> &Run<L> {
        &self.run
    }
    fn any(&self, flags: u8) -> u8 {
        self.rank().any(flags)
    }
    fn tables(&self) -> Option<(String, String)> {
        Some(RankRun::tables(self))
    }
    fn gathered(&mut self) -> &Run<L> {
        RankRun::gathered(self)
    }
}

/// A stop all ranks agree on ([`Driven::any`]): an output could not be written.
const WRITE_FAILED: u8 = 1;
/// A stop all ranks agree on: Ctrl-C.
const INTERRUPTED: u8 = 2;

/// The number of processes `mpirun` started this one among (Open MPI's `OMPI_COMM_WORLD_SIZE`,
/// MPICH's `PMI_SIZE`), if it did: read without starting MPI.
pub(crate) fn mpi_world_size() -> Option<usize> {
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE"].iter().find_map(|k| std::env::var(k).ok()?.parse().ok())
}

/// Where a run's grains are stepped.
enum Place {
    /// On this process's threads.
    One,
    /// On this many ranks, threads of this process.
    Threads(usize),
    /// On the MPI processes under `mpirun` (the `mpi` feature), of which this is one.
    #[cfg(feature = "mpi")]
    Mpi(sablier::distributed::mpi::Mpi),
}

impl Place {
    /// The MPI processes when this is one of several under `mpirun`, else `ranks` thread ranks.
    /// Started by `mpirun` without the `mpi` feature, every process would run the whole run into
    /// the same folder: an error instead.
    fn of(ranks: usize) -> Result<Place, Error> {
        #[cfg(feature = "mpi")]
        if let Some(mpi) = sablier::distributed::mpi::Mpi::start().filter(|m| m.size() > 1) {
            return Ok(Place::Mpi(mpi));
        }
        #[cfg(not(feature = "mpi"))]
        if let Some(size) = mpi_world_size().filter(|&n| n > 1) {
            return Err(Error::invalid(
                "mpirun",
                format!("{size} processes"),
                "a sablier built with `cargo build --release --features mpi` (this one has no MPI: use --ranks N)",
            ));
        }
        Ok(if ranks > 1 { Place::Threads(ranks) } else { Place::One })
    }

    /// On the lead, when it cannot start the run: the other MPI processes, which wait for it
    /// ([`follow`]), stop with an error too.
    fn abandon(&self) {
        #[cfg(feature = "mpi")]
        if let Place::Mpi(m) = self {
            sablier::distributed::abandon_run(m);
        }
    }
}

/// On an MPI process other than rank 0: the run rank 0 starts (new or resumed), received without
/// its grains and stepped on this rank's share of them ([`RankRun::follow`]); rank 0 alone reads
/// the scene's checkpoint, fills the container and writes.
#[cfg(feature = "mpi")]
fn follow(mpi: sablier::distributed::mpi::Mpi, log: String) -> Result<i32, Error> {
    struct Follow {
        mpi: sablier::distributed::mpi::Mpi,
        log: String,
    }
    impl RunVisitor for Follow {
        type Output = Result<i32, Error>;
        fn visit<L: SceneLaw>(mut self, run: Run<L>) -> Self::Output {
            let ranked = RankRun::follow(run, self.mpi)?;
            drive(ranked, None, true, &mut self.log)
        }
    }
    let bytes = sablier::distributed::receive_run(&mpi)?;
    checkpoint::visit_bytes(&bytes, "rank 0's run", Follow { mpi, log })?
}

/// The other MPI processes of a run this process does not lead, if it is one: [`follow`].
fn follows(place: Place) -> Result<Result<i32, Error>, Place> {
    match place {
        #[cfg(feature = "mpi")]
        Place::Mpi(m) if m.rank() != 0 => Ok(follow(m, String::new())),
        p => Err(p),
    }
}

/// Drive `run` to its end where `place` says, the outputs written through `writer` (the lead
/// process's; none on the others).
/// The lead's run and writer, `started` (an error: the others are told, [`Place::abandon`]). On
/// ranks, rank 0 deals the run to the others ([`RankRun::lead`]), which never hold the whole of
/// its grains.
fn drive_ranked<L: SceneLaw>(
    started: Result<(Run<L>, RunWriter), Error>,
    quiet: bool,
    place: Place,
    log: &mut String,
) -> Result<i32, Error> {
    let (run, writer) = match started {
        Ok(s) => s,
        Err(e) => {
            place.abandon();
            return Err(e);
        }
    };
    match place {
        #[cfg(feature = "mpi")]
        Place::Mpi(mpi) => {
            let (size, me) = (mpi.size(), mpi.rank());
            log.push_str(&format!("on {size} MPI processes (rank {me})\n"));
            let ranked = RankRun::lead(run, mpi)?;
            drive(ranked, Some(writer), quiet, log)
        }
        Place::One => drive(run, Some(writer), quiet, log),
        Place::Threads(ranks) => {
            log.push_str(&format!("on {ranks} ranks (threads of this process)\n"));
            let threads = rayon::current_num_threads().div_ceil(ranks).max(1);
            let started = std::sync::Mutex::new(Some((run, writer)));
            let log0 = log.clone();
            let codes = Threads::run(ranks, threads, |comm| {
                let mut log = log0.clone();
                if comm.rank() == 0 {
                    let (run, writer) = started.lock().expect("the run's lock").take().expect("rank 0's run");
                    RankRun::lead(run, comm).and_then(|r| drive(r, Some(writer), quiet, &mut log))
                } else {
                    sablier::distributed::receive_run(&comm)
                        .and_then(|bytes| checkpoint::from_bytes::<L>(&bytes, "rank 0's run"))
                        .and_then(|husk| RankRun::follow(husk, comm))
                        .and_then(|r| drive(r, None, true, &mut log))
                }
            });
            codes.into_iter().next().expect("rank 0")
        }
    }
}

pub(crate) fn new_run(
    scene: Option<PathBuf>,
    sets: &[String],
    out: Option<PathBuf>,
    seed: Option<u64>,
    flags: Flags,
) -> Result<i32, Error> {
    let Flags { overwrite, force, ignore_resources, quiet, ranks } = flags;
    // The MPI processes other than rank 0 wait for the run it starts; it alone loads the scene,
    // fills the container, touches the output folder and prints.
    let place = match follows(Place::of(ranks)?) {
        Ok(followed) => return followed,
        Err(place) => place,
    };
    let prepared = (|| -> Result<_, Error> {
        let mut scene = crate::load(scene.as_deref(), sets)?;
        if let Some(s) = seed {
            scene.seed = s;
        }
        let advice = scene.advice()?;
        let dt = scene.time_step()?;
        if !force {
            advice.check(dt)?;
        }
        let dir = match out {
            Some(o) => o,
            None => free_folder(PathBuf::from("runs").join(&scene.name)),
        };
        if !ignore_resources {
            scene.resources().check(&Free::for_output(&dir))?;
        }
        if overwrite && dir.exists() {
            if !dir.join("scene.toml").exists() {
                return Err(Error::invalid(
                    "out",
                    dir.display(),
                    "a sablier run folder (with scene.toml) to overwrite",
                ));
            }
            std::fs::remove_dir_all(&dir).map_err(|e| Error::Io { path: dir.display().to_string(), source: e })?;
        }
        Ok((scene, advice, dt, dir))
    })();
    let (scene, advice, dt, dir) = match prepared {
        Ok(p) => p,
        Err(e) => {
            place.abandon();
            return Err(e);
        }
    };
    let mut log = format!("{advice}\n");
    if !quiet {
        println!("{advice}");
    }
    struct New<'a> {
        scene: sablier::scene::Scene,
        dt: f64,
        dir: &'a Path,
        quiet: bool,
        place: Place,
        log: &'a mut String,
    }
    impl LawVisitor for New<'_> {
        type Output = Result<i32, Error>;
        fn visit<L: SceneLaw>(self) -> Self::Output {
            let started = Run::<L>::new(self.scene, self.dt)
                .and_then(|run| RunWriter::create(self.dir, &run, false).map(|writer| (run, writer)));
            drive_ranked(started, self.quiet, self.place, self.log)
        }
    }
    let model = scene.model.clone();
    model.visit(New { scene, dt, dir: &dir, quiet, place, log: &mut log })
}

pub(crate) fn resume_run(dir: &Path, quiet: bool, ranks: usize) -> Result<i32, Error> {
    struct Resume<'a> {
        dir: &'a Path,
        quiet: bool,
        /// Taken by the visit: still here if the checkpoint could not be read.
        place: &'a std::cell::Cell<Option<Place>>,
        log: String,
    }
    impl RunVisitor for Resume<'_> {
        type Output = Result<i32, Error>;
        fn visit<L: SceneLaw>(mut self, run: Run<L>) -> Self::Output {
            let place = self.place.take().expect("the place, for one visit");
            let started = RunWriter::create(self.dir, &run, true).map(|writer| (run, writer));
            drive_ranked(started, self.quiet, place, &mut self.log)
        }
    }
    let log = format!("resumed from {}\n", dir.join("checkpoint.bin").display());
    // As for a new run, rank 0 alone reads the checkpoint; the others wait for its run.
    let place = match follows(Place::of(ranks)?) {
        Ok(followed) => return followed,
        Err(place) => std::cell::Cell::new(Some(place)),
    };
    let result = checkpoint::visit(&dir.join("checkpoint.bin"), Resume { dir, quiet, place: &place, log });
    if let Some(p) = place.take() {
        p.abandon();
    }
    result?
}

fn append_log(dir: &Path, text: &str) {
    if let Ok(mut f) = std::fs::OpenOptions::new().create(true).append(true).open(dir.join("run.log")) {
        let _ = f.write_all(text.as_bytes());
    }
}

/// Drive `d` to the end of its run, with progress and ETA, Ctrl-C (checkpoint and stop) and the
/// end-of-run summary. Only the driver with the `writer` (one process, or rank 0) writes and
/// prints; every rank takes the same decisions at the same steps ([`Driven::any`]).
fn drive<L: SceneLaw, D: Driven<L>>(
    mut d: D,
    mut writer: Option<RunWriter>,
    quiet: bool,
    log: &mut String,
) -> Result<i32, Error> {
    static HANDLER: std::sync::Once = std::sync::Once::new();
    // One handler per process, for every run it drives (a study drives several).
    HANDLER.call_once(|| {
        let _ = ctrlc::set_handler(|| crate::INTERRUPTED.store(true, Ordering::SeqCst));
    });
    let interrupted = &crate::INTERRUPTED;
    let lead = writer.is_some();
    let dir = writer.as_ref().map_or_else(PathBuf::new, |w| w.dir.clone());
    let run = d.run();
    let s = &run.scene;
    let head = format!(
        "run `{}`: {} grains, {}, {} law; dt = {:.3e} s; outputs in {}; sablier {}\n",
        s.name,
        run.world.particles.len(),
        s.describe_container(&run.container),
        s.model.kind(),
        run.world.dt,
        dir.display(),
        env!("SABLIER_BUILD_COMMIT")
    );
    log.push_str(&head);
    if !quiet {
        print!("{head}");
    }
    if lead {
        append_log(&dir, log);
    }
    let bar = if quiet { ProgressBar::hidden() } else { ProgressBar::new(1000) };
    bar.set_style(
        ProgressStyle::with_template("{bar:30.cyan/blue} {percent:>3}% {msg} ETA {eta}")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    let start = Instant::now();
    let start_step = run.world.step_count;
    let mut last_report = Instant::now();
    let mut last_log_permille = 0;
    let mut last_log = Instant::now();
    let mut phase = run.phase;
    // The time of the checkpoint on disk: a resumed run starts from one.
    let mut last_checkpoint = (lead && dir.join("checkpoint.bin").exists()).then_some(run.world.time);
    // (World::run_steps runs its steps inside the thread pool, so that their parallel loops run
    // inline on one worker when they are too small to split.)
    let mut time_loop = || -> Result<Option<i32>, Error> {
        while !d.run().finished() {
            // As far as the next bookkeeping, 200 steps at most between the checks for an
            // interruption and the progress line below (under a second on 20,000 grains).
            let due = match d.steps(200) {
                Ok(due) => due,
                Err(e) => {
                    bar.abandon();
                    if lead {
                        append_log(&dir, &format!("error: {e}\n"));
                    }
                    return Err(e);
                }
            };
            let run = d.run();
            let mut stop = 0;
            if let Some(w) = &mut writer
                && let Err(e) = w.write(run, &due)
            {
                bar.abandon();
                let msg = format!(
                    "error: {e}\nthe run stopped at t = {:.4} s; {}\n",
                    run.world.time,
                    match last_checkpoint {
                        Some(t) => format!(
                            "its last checkpoint (t = {t:.4} s) is intact: free space and resume with \
                             `sablier run --resume {}`",
                            dir.display()
                        ),
                        None => "it wrote no checkpoint yet: free space and start it again".into(),
                    }
                );
                eprint!("{msg}");
                append_log(&dir, &msg);
                stop |= WRITE_FAILED;
            }
            if due.checkpoint {
                last_checkpoint = Some(run.world.time);
            }
            if run.phase != phase {
                phase = run.phase;
                let msg = match phase {
                    Phase::Discharging => format!(
                        "t = {:.4} s: orifice opened (kinetic energy {:.3e} J, packing fraction {})\n",
                        run.world.time,
                        run.energy.last().map_or(f64::NAN, |e| e.kinetic_energy),
                        run.packing_fraction.map_or("n/a".into(), |p| format!("{p:.3}"))
                    ),
                    _ => format!("t = {:.4} s: discharge over\n", run.world.time),
                };
                bar.println(msg.trim_end());
                if lead {
                    append_log(&dir, &msg);
                }
            }
            if interrupted.load(Ordering::Relaxed) {
                stop |= INTERRUPTED;
            }
            let stop = d.any(stop);
            if stop & WRITE_FAILED != 0 {
                bar.abandon();
                return Ok(Some(1));
            }
            if stop & INTERRUPTED != 0 {
                bar.abandon();
                // Between two bookkeeping steps that gathered it, a distributed run's world is
                // that of the last one: the checkpoint takes the world as it is now.
                let run = d.gathered();
                if let Some(w) = &mut writer {
                    w.tables(run)?;
                    checkpoint::write(&dir.join("checkpoint.bin"), run)?;
                    let msg = format!(
                        "interrupted at t = {:.4} s (step {}); checkpoint written: resume with `sablier run --resume {}`\n",
                        run.world.time,
                        run.world.step_count,
                        dir.display()
                    );
                    eprint!("{msg}");
                    append_log(&dir, &msg);
                }
                return Ok(Some(130));
            }
            if lead && last_report.elapsed().as_secs_f64() > 0.5 {
                last_report = Instant::now();
                let end = run.end_time();
                let permille = ((run.world.time / end) * 1000.0) as u64;
                let rate = (run.world.step_count - start_step) as f64 / start.elapsed().as_secs_f64();
                let flow = run.recent_rate(0.1).map_or(String::from("closed"), |w| format!("{w:.3} kg/s"));
                let msg = format!("t = {:.3}/{:.3} s  {:.0} steps/s  outflow {flow}", run.world.time, end, rate);
                bar.set_position(permille.min(1000));
                bar.set_message(msg.clone());
                // The log (and stdout when no progress bar can be drawn) gets a line every 5 % of the run
                // or every minute, whichever comes first.
                if permille >= last_log_permille + 50 || last_log.elapsed().as_secs() >= 60 {
                    last_log_permille = permille;
                    last_log = Instant::now();
                    let eta = (end - run.world.time) / run.world.dt / rate;
                    let line = format!("{msg}  ETA {eta:.0} s\n");
                    append_log(&dir, &line);
                    if !quiet && bar.is_hidden() {
                        print!("{line}");
                    }
                }
            }
        }
        Ok(None)
    };
    if let Some(code) = time_loop()? {
        return Ok(code);
    }
    bar.finish_and_clear();
    let tables = d.tables();
    let Some(mut writer) = writer else { return Ok(0) };
    if let Some((ranks, balance)) = tables {
        for (name, text) in [("ranks.csv", ranks), ("balance.csv", balance)] {
            let path = dir.join(name);
            std::fs::write(&path, text).map_err(|e| Error::Io { path: path.display().to_string(), source: e })?;
        }
    }
    let run = d.run();
    let elapsed = start.elapsed().as_secs_f64();
    let steps = (run.world.step_count - start_step) as f64;
    let text = finish(run, &mut writer, elapsed, steps)?;
    print!("{text}");
    append_log(&dir, &text);
    Ok(0)
}

/// The end of a finished run: the tables written, the summary (counts, rates against Beverloo, the
/// run's speed over `steps` steps in `elapsed` s of wall time) written to summary.csv and returned
/// as the text for the terminal and run.log.
fn finish<L: SceneLaw>(run: &Run<L>, writer: &mut RunWriter, elapsed: f64, steps: f64) -> Result<String, Error> {
    let dir = writer.dir.clone();
    writer.tables(run)?;
    let n = run.world.particles.len() as f64;
    let beverloo = run.beverloo();
    let mut rows: Vec<(&str, f64, &str)> = vec![
        ("grains", n, "1"),
        ("time_step", run.world.dt, "s"),
        ("simulated_time", run.world.time, "s"),
        ("opening_time", run.open_step.map_or(f64::NAN, |s| s as f64 * run.world.dt), "s"),
        ("packing_fraction_at_opening", run.packing_fraction.unwrap_or(f64::NAN), "1"),
        ("grains_discharged", run.outflow.as_ref().map_or(0.0, |c| c.total() as f64), "1"),
        ("grains_reinserted", run.reinserted as f64, "1"),
        ("beverloo_mass_rate", beverloo, "kg/s"),
        ("wall_time", elapsed, "s"),
        ("steps_per_second", steps / elapsed, "1/s"),
        ("grain_steps_per_second", steps * n / elapsed, "1/s"),
        ("peak_memory", sablier::scene::resources::peak_memory().map_or(f64::NAN, |b| b as f64), "B"),
    ];
    let mut text = String::new();
    let pile = run.container.kind == sablier::scene::GeometryKind::Pile;
    match run.steady_rate() {
        _ if pile => {
            text += &format!(
                "pile: {} grains rolled off the base and were removed; `sablier analyze {}` measures the angle of repose\n",
                run.outflow.as_ref().map_or(0, |c| c.total()),
                dir.display()
            );
        }
        Some(r) => {
            rows.extend([
                ("steady_mass_rate", r.mass_rate, "kg/s"),
                ("steady_mass_rate_error", r.mass_rate_error, "kg/s"),
                ("steady_grain_rate", r.grain_rate, "1/s"),
                ("steady_grain_rate_error", r.grain_rate_error, "1/s"),
                ("steady_window", r.window, "s"),
                ("ratio_to_beverloo", r.mass_rate / beverloo, "1"),
            ]);
            text += &format!(
                "discharge rate {:.4} ± {:.4} kg/s ({:.1} ± {:.1} grains/s) over {:.2} s in {} blocks; \
                 Beverloo (C = 0.58, k = 1.5, packing fraction {:.3}) {:.4} kg/s; ratio {:.3}\n",
                r.mass_rate,
                r.mass_rate_error,
                r.grain_rate,
                r.grain_rate_error,
                r.window,
                r.blocks,
                run.packing_fraction.unwrap_or(0.6),
                beverloo,
                r.mass_rate / beverloo
            );
        }
        None => text += "discharge too short for a steady-state rate (see discharge.transient)\n",
    }
    writer.summary(&rows)?;
    text += &format!(
        "done: {} steps in {:.1} s ({:.0} steps/s, {:.2e} grain-steps/s)\noutputs: {}/ (summary.csv, discharge.csv, \
         energy.csv, snapshots/, vtk/grains.pvd, checkpoint.bin, run.log)\n",
        steps,
        elapsed,
        steps / elapsed,
        steps * n / elapsed,
        dir.display()
    );
    Ok(text)
}
