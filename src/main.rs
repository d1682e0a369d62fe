//! The `sablier` command line. No physics here: it parses arguments, builds a run from the
//! library, drives it with a progress bar and hands the outputs to the run writer.

use clap::{Parser, Subcommand};
use sablier::Error;
use sablier::scene::Scene;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

mod analyze;
mod bench;
mod cli;
#[path = "../validation/src/mod.rs"]
mod validate;

/// Set by Ctrl-C (the handler is installed once per process): the running case writes its
/// checkpoint and stops, and a study stops after it.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Throughput used by `sablier check` to estimate the run time of a sphere scene (sphere-steps
/// per second, 2 threads): whole runs on the 2-core Intel Xeon VM, 2026-12-15, were at 1.60-1.67e7
/// (the built-in hopper with Gear-5, the thesis D = 8R case with Verlet; docs/performance.md).
const REFERENCE_THROUGHPUT: f64 = 1.6e7;

/// The same for clump scenes (member-sphere-steps per second, 2 threads): `scenes/dimer_hopper.toml`
/// with 0.3 s of discharge ran at 7.8e6 on that machine that day; the clump step runs its passes
/// one parallel loop after the other, and scales worse than the spheres' fused step.
const REFERENCE_THROUGHPUT_CLUMPS: f64 = 7.8e6;

#[derive(Parser)]
#[command(name = "sablier", version, about = "DEM simulation of granular flow out of hoppers and silos")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene: fill, settle with the orifice closed, discharge with reinsertion. Without a
    /// scene file, the built-in small hopper (2,000 grains, a few minutes on 2 cores).
    Run {
        /// Scene file (TOML); see scenes/ and docs/scenes.md.
        scene: Option<PathBuf>,
        /// Output folder; default runs/NAME (runs/NAME-2, ... if taken).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Continue the run in this folder from its checkpoint.
        #[arg(long, conflicts_with_all = ["scene", "out", "seed", "sets"])]
        resume: Option<PathBuf>,
        /// Replace the output folder if it exists (only a sablier run folder).
        #[arg(long)]
        overwrite: bool,
        /// Run even if the time step is beyond the stability limit.
        #[arg(long)]
        force: bool,
        /// Run even if the estimated memory or disk exceeds what is free (`sablier check` prints
        /// the estimate).
        #[arg(long)]
        ignore_resources: bool,
        /// Worker threads (default: all cores). Results are the same bits for any count.
        #[arg(long)]
        threads: Option<usize>,
        /// Override the scene's seed.
        #[arg(long)]
        seed: Option<u64>,
        /// Override a scene key, e.g. `--set discharge.duration=0.5` (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// No progress bar (the log file is still written).
        #[arg(long)]
        quiet: bool,
        /// Cut the grains among this many ranks, threads of this process (`--threads` shared
        /// among them), with the same bits as one; under `mpirun` with the `mpi` feature, the
        /// processes are the ranks and this is ignored (docs/performance.md).
        #[arg(long, default_value_t = 1)]
        ranks: usize,
    },
    /// The thesis studies of a finished run: velocity field, profiles, I_LMF, wall-force spectra and
    /// distributions; CSV tables and a report in RUN_DIR/analysis/.
    Analyze {
        /// The run folder.
        run: PathBuf,
        /// Only the factor table of the I_LMF study (analysis/factors.csv): I_LMF in the lower and
        /// upper halves of the fit range, four I_MF definitions, n_c, n_w and the rate, for four
        /// window placements, over the first SPAN seconds of the steady window and over all of it.
        #[arg(long)]
        factors: bool,
        /// The shorter averaging time of the factor table (s).
        #[arg(long, default_value_t = 2.0, requires = "factors")]
        span: f64,
    },
    /// Cross-validation against a peer code, `sablier validate liggghts collisions [--live]`, and
    /// the benchmark tests of Chung & Ooi (2011), `sablier validate benchmarks [--live]`.
    Validate {
        /// `liggghts` (the peer code) or `benchmarks` (Chung & Ooi's tests 1-8 against their
        /// theory and LIGGGHTS).
        code: String,
        /// For `liggghts`, the case family: `collisions`, `incline`, `clumps`, `hopper`
        /// (settling, discharge and run time of 3,000 grains, about 30 min), or `all`.
        #[arg(default_value = "all")]
        case: String,
        /// Re-run LIGGGHTS (it must be installed) and compare with its fresh results, and check
        /// that they equal the stored ones.
        #[arg(long)]
        live: bool,
        /// With --live: store the fresh LIGGGHTS results in reference-data/liggghts/.
        #[arg(long, requires = "live")]
        store: bool,
        /// With --live, hopper cases: read a finished LIGGGHTS run of the same inputs from
        /// validation/scratch/ instead of re-running it (after a change of the analysis).
        #[arg(long, requires = "live")]
        reuse: bool,
    },
    /// Benchmarks with their tables: `sablier bench sort|threads|sizes|stability|accuracy|liggghts`
    /// (docs/performance.md). Timings are ratios measured in one run.
    Bench {
        #[command(subcommand)]
        what: BenchKind,
    },
    /// Studies over a matrix of runs: `sablier study thesis` runs the 14 thesis cases that are
    /// missing (resuming interrupted ones, skipping finished ones) and analyses each.
    Study {
        /// The study: `thesis`, `factors RUN...` (the factor tables of runs side by side), or `report`
        /// (rewrite docs/thesis/README.md from the kept cases).
        study: String,
        /// For `factors`: the run folders.
        runs: Vec<PathBuf>,
        /// The folder of the thesis scenes.
        #[arg(long, default_value = "scenes/thesis")]
        scenes: PathBuf,
        /// The folder of the runs (one per case); for `factors`, the folder of the page.
        #[arg(long, default_value = "runs/thesis")]
        out: PathBuf,
        /// For `thesis`: where each finished case's tables, plots, scene and log are kept (a kept
        /// case is done even where its run folder is gone).
        #[arg(long, default_value = "docs/thesis/cases")]
        keep: PathBuf,
        /// Only these cases (repeatable), e.g. `--only d8r_theta60_kt100`.
        #[arg(long)]
        only: Vec<String>,
        /// Print each case's status and stop.
        #[arg(long)]
        plan: bool,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// No progress bars.
        #[arg(long)]
        quiet: bool,
    },
    /// Domain decomposition: the falling column of the tests on several ranks (threads of this
    /// process, or the MPI processes under `mpirun` with the `mpi` feature) against one process:
    /// the same bits or not (exit code 1), the time split and the bytes sent per rank.
    Ranks {
        /// Ranks, as threads of this process (under `mpirun`: the processes, and this is ignored).
        #[arg(long, default_value_t = 2)]
        ranks: usize,
        /// Threads per rank (and of the single process).
        #[arg(long, default_value_t = 1)]
        threads: usize,
        /// Grains along x and y.
        #[arg(long, default_value_t = 8)]
        nx: usize,
        /// Grain layers along z.
        #[arg(long, default_value_t = 24)]
        nz: usize,
        /// Steps (5 µs each).
        #[arg(long, default_value_t = 1200)]
        steps: u64,
        /// `verlet` or `gear5`.
        #[arg(long, default_value = "verlet")]
        integrator: String,
        /// Seed of the column.
        #[arg(long, default_value_t = 3)]
        seed: u64,
        /// Skip the single-process run (no bit check), for scaling at large sizes.
        #[arg(long)]
        no_reference: bool,
        /// What the cut of the layers balances: `grains` (counts) or `work` (measured time per
        /// grain of each rank since the last rebuild).
        #[arg(long, default_value = "work")]
        balance: String,
    },
    /// Validate a scene, print the time-step advice and the estimated cost; run nothing.
    Check {
        /// Scene file (TOML); without one, the built-in scene.
        scene: Option<PathBuf>,
        /// Override a scene key, e.g. `--set grains.count=5000` (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Accept a time step beyond the stability limit, as `sablier run --force` would (without
        /// it, such a scene fails the check with exit code 1, as the run would refuse it).
        #[arg(long)]
        force: bool,
        /// Accept a memory or disk estimate beyond what is free, as `sablier run --ignore-resources`
        /// would (without it, such a scene fails the check with exit code 1).
        #[arg(long)]
        ignore_resources: bool,
        /// The output folder the run would write to, for the free disk space (default runs/).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

#[derive(Subcommand)]
enum BenchKind {
    /// Grain-steps per second with and without sorting the grains by cell, alternately on the same
    /// state, and their ratio.
    Sort {
        /// Grains (the thesis hopper geometry, random fill).
        #[arg(long, default_value_t = 20_000)]
        grains: usize,
        /// Warm-up steps before measuring (the grains start to fall and touch).
        #[arg(long, default_value_t = 3_000)]
        warmup: u64,
        /// Steps per measurement; 5 alternating rounds of each variant.
        #[arg(long, default_value_t = 1_000)]
        steps: u64,
    },
    /// Parallel efficiency on a packed box for 1..N threads, and bit-identity of the results.
    Threads {
        /// Grains.
        #[arg(long, default_value_t = 20_000)]
        grains: usize,
        /// Steps per round.
        #[arg(long, default_value_t = 200)]
        steps: u64,
        /// Rounds per thread count, the counts alternating; each count's rate is its median round's.
        #[arg(long, default_value_t = 7)]
        rounds: usize,
        /// Largest thread count (default: all cores).
        #[arg(long)]
        max_threads: Option<usize>,
        /// Start from the world of this run checkpoint (e.g. `RUN/checkpoint.bin` of a hopper in
        /// discharge) instead of the packed box; its grains, law, integrator and time step.
        #[arg(long)]
        checkpoint: Option<PathBuf>,
    },
    /// Grain-steps per second and memory per grain for packed boxes of 1e3, 1e4 and 1e5 grains.
    Sizes {
        /// Grain-steps per size.
        #[arg(long, default_value_t = 2e7)]
        grain_steps: f64,
    },
    /// Time step pushed up to and past the advised limit for three models and both integrators.
    Stability,
    /// Work-precision: collision errors against the cost of a simulated second, per integrator and dt.
    /// The plot goes to runs/bench/ (with --store: the tracked validation/results/).
    Accuracy {
        /// Write the plot to validation/results/ (tracked) instead of runs/bench/.
        #[arg(long)]
        store: bool,
    },
    /// Work-precision on the built-in hopper: discharge rate and v_c(ρ) against wall time for
    /// Gear-5 and velocity Verlet at several dt, against Gear-5 at its advised dt (half its limit).
    AccuracyHopper {
        /// Discharge duration of each run (s), after a 0.15 s transient.
        #[arg(long, default_value_t = 0.6)]
        discharge: f64,
    },
    /// Work skipped when a scene does not need it: spheres integrate no quaternions (saving, and
    /// the same bits).
    Skip {
        /// Grains.
        #[arg(long, default_value_t = 20_000)]
        grains: usize,
        /// Steps per round (3 rounds per variant, alternating).
        #[arg(long, default_value_t = 200)]
        steps: u64,
    },
    /// Throughput of LIGGGHTS and sablier on the same packed box, one thread each (needs `liggghts`).
    Liggghts {
        /// Grains.
        #[arg(long, default_value_t = 20_000)]
        grains: usize,
        /// Steps.
        #[arg(long, default_value_t = 2_000)]
        steps: u64,
        /// Rounds, each a LIGGGHTS run, a sablier run and a LAMMPS run in turn (the median ratio
        /// is the figure: on a shared machine single runs vary by tens of percent).
        #[arg(long, default_value_t = 3)]
        rounds: usize,
    },
    /// Throughput of LIGGGHTS and sablier on the hopper of the LIGGGHTS cross-validation, on one
    /// process and on `--processes` MPI processes each (`mpirun -n P liggghts`; sablier's ranks need
    /// this binary built with `--features mpi`), one thread a process, the same grains and steps.
    LiggghtsHopper {
        /// MPI processes of the second measurement (the first is one process).
        #[arg(long, default_value_t = 2)]
        processes: usize,
        /// Simulated time of the settling from the fill (s), the orifice closed.
        #[arg(long, default_value_t = 0.05)]
        time: f64,
        /// Orifice diameter of the case over R: 8, 12 or 16 (3,000, 3,000 or 6,000 grains).
        #[arg(long, default_value_t = 8.0)]
        d_over_r: f64,
        /// Rounds, each the two codes on one process then on `--processes`, in turn.
        #[arg(long, default_value_t = 3)]
        rounds: usize,
        /// (internal) Run sablier's side as one of the MPI processes, and print its time.
        #[arg(long, hide = true)]
        rank_side: bool,
    },
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run { scene, out, resume, overwrite, force, ignore_resources, threads, seed, sets, quiet, ranks } => {
            set_threads(threads).and_then(|()| match (resume, ranks) {
                (_, 0) => Err(Error::invalid("--ranks", 0, "at least 1")),
                (Some(dir), _) => cli::run::resume_run(&dir, quiet, ranks),
                (None, _) => cli::run::new_run(
                    scene,
                    &sets,
                    out,
                    seed,
                    cli::run::Flags { overwrite, force, ignore_resources, quiet, ranks },
                ),
            })
        }
        Command::Bench { what } => match what {
            BenchKind::Sort { grains, warmup, steps } => cli::bench::bench(grains, warmup, steps),
            BenchKind::Threads { grains, steps, rounds, max_threads, checkpoint } => {
                cli::bench::bench_threads(grains, steps, rounds, max_threads, checkpoint.as_deref())
            }
            BenchKind::Sizes { grain_steps } => cli::bench::bench_sizes(grain_steps),
            BenchKind::Stability => cli::bench::bench_stability(),
            BenchKind::Accuracy { store } => cli::bench::bench_accuracy(store),
            BenchKind::AccuracyHopper { discharge } => cli::bench::bench_accuracy_hopper(discharge),
            BenchKind::Liggghts { grains, steps, rounds } => cli::bench::bench_liggghts(grains, steps, rounds),
            BenchKind::LiggghtsHopper { processes, time, d_over_r, rounds, rank_side } => {
                cli::bench::bench_liggghts_hopper(processes, time, d_over_r, rounds, rank_side)
            }
            BenchKind::Skip { grains, steps } => cli::bench::bench_skip(grains, steps),
        },
        Command::Analyze { run, factors: true, span } => cli::analyze_factors(&run, span),
        Command::Analyze { run, factors: false, .. }
            if sablier::scene::Scene::from_run_folder(&run)
                .is_ok_and(|s| s.geometry.kind == sablier::scene::GeometryKind::Pile) =>
        {
            crate::analyze::repose::analyze(&run).map(|s| {
                println!(
                    "pile at t = {:.3} s: {} grains on the floor (largest speed {:.2e} m/s), height {:.4} m, foot radius {:.4} m, \
                     angle of repose {:.2}° ± {:.2}° over {} sectors",
                    s.time,
                    s.grains,
                    s.max_speed,
                    s.repose.height,
                    s.repose.foot_radius,
                    s.repose.angle_deg,
                    s.repose.angle_error_deg,
                    s.repose.sectors.len()
                );
                println!("written: {}", s.files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(", "));
                0
            })
        }
        Command::Analyze { run, factors: false, .. } => crate::analyze::analyze(&run, &crate::analyze::Options::default()).map(|s| {
            println!(
                "{} snapshots ({:.3}-{:.3} s): v_c exponent {}, v_w exponent {}, I_LMF {:.3}-{:.3}, I_MF {:.3}, α plateau {:.2}, \
                 pooled force tail {:?}",
                s.snapshots,
                s.window.0,
                s.window.1,
                s.centre_exponent.map_or("n/a".into(), |f| format!("{:.3} ± {:.3}", f.exponent, f.exponent_error)),
                s.wall_exponent.map_or("n/a".into(), |f| format!("{:.3} ± {:.3}", f.exponent, f.exponent_error)),
                s.i_lmf_range.0,
                s.i_lmf_range.1,
                s.i_mf,
                s.alpha_plateau,
                s.pooled_tail
            );
            println!("written: {}", s.files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(", "));
            0
        }),
        Command::Ranks { ranks, threads, nx, nz, steps, integrator, seed, no_reference, balance } => {
            cli::ranks::ranks(&cli::ranks::Options {
                ranks,
                threads,
                nx,
                nz,
                steps,
                integrator,
                seed,
                no_reference,
                balance,
            })
        }
        Command::Validate { code, case, live, store, reuse } => cli::validate::validate(&code, &case, live, store, reuse),
        Command::Check { scene, sets, force, ignore_resources, out } => load(scene.as_deref(), &sets)
            .and_then(|s| check(&s, force, ignore_resources, out.as_deref().unwrap_or(Path::new("runs")))),
        Command::Study { study, runs, scenes, out, keep, only, plan, threads, quiet } => match study.as_str() {
            "thesis" if runs.is_empty() => {
                set_threads(threads).and_then(|()| cli::study::thesis(&scenes, &out, &keep, &only, plan, quiet))
            }
            "factors" => cli::study::factors(&runs, &out),
            "report" => cli::study::report(&keep).map(|()| 0),
            other => Err(Error::invalid("study", other, "`thesis` (no run folders), `factors RUN...` or `report`")),
        },
    };
    match result {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}

fn set_threads(threads: Option<usize>) -> Result<(), Error> {
    if let Some(t) = threads {
        if t == 0 {
            return Err(Error::invalid("threads", t, "at least 1"));
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global()
            .map_err(|e| Error::invalid("threads", t, &format!("a thread count the system accepts ({e})")))?;
    }
    Ok(())
}

fn load(path: Option<&Path>, sets: &[String]) -> Result<Scene, Error> {
    match path {
        Some(p) => Scene::from_file(p),
        None => Ok(Scene::default_small()),
    }?
    .with_overrides(sets)
}

/// `sablier check`: the scene, its time-step advice and its cost; exit code 1 where `sablier run`
/// would refuse the scene (a step beyond the stability limit without `force`).
fn check(scene: &Scene, force: bool, ignore_resources: bool, out: &Path) -> Result<i32, Error> {
    let advice = scene.advice()?;
    let dt = scene.time_step()?;
    let c = scene.container();
    println!("scene `{}`: valid", scene.name);
    if c.kind == sablier::scene::GeometryKind::Pile {
        println!(
            "  {} grains, R = {} m ± {} %, {}",
            scene.grains.count,
            scene.grains.radius,
            100.0 * scene.grains.radius_tolerance,
            scene.describe_container(&c)
        );
    } else {
        println!(
            "  {} grains, R = {} m ± {} %, {:?} Θ = {}°, D = {} m ({:.1} R), top radius {:.4} m, orifice at z = {:.4} m",
            scene.grains.count,
            scene.grains.radius,
            100.0 * scene.grains.radius_tolerance,
            c.kind,
            scene.geometry.theta_deg,
            scene.geometry.orifice_diameter,
            scene.geometry.orifice_diameter / scene.grains.radius,
            c.top_radius,
            c.z_orifice
        );
    }
    let r = scene.rolling.rolling();
    if r.model != sablier::contact::RollingModel::None {
        println!(
            "  rolling resistance {:?}: μ_r = {} (grain-grain), {} (grain-wall){}",
            r.model,
            r.pair.mu,
            r.wall.mu,
            match r.model {
                sablier::contact::RollingModel::Epsd =>
                    format!(", η_r = {}, c_k = {}", r.pair.damping, r.pair.stiffness),
                sablier::contact::RollingModel::Epsd2 => ", k_r = k_t R*², no dashpot".to_string(),
                _ => String::new(),
            }
        );
    }
    println!("{advice}");
    let unstable = match advice.check(dt) {
        Ok(()) => {
            println!("  time step {dt:.3e} s: stable");
            None
        }
        Err(e) => {
            println!("  time step {dt:.3e} s: {e}");
            Some(e)
        }
    };
    let time = scene.fill.settle_max_time + scene.discharge.duration;
    let steps = time / dt;
    // The cost is per contact sphere: a clump counts its members.
    let (spheres, rate) = match scene.clump_template() {
        Some(t) => (t.radii.len(), REFERENCE_THROUGHPUT_CLUMPS),
        None => (1, REFERENCE_THROUGHPUT),
    };
    let grain_steps = steps * (scene.grains.count * spheres) as f64;
    let r = scene.resources();
    let free = sablier::scene::resources::Free::for_output(out);
    let b = sablier::scene::resources::bytes;
    let or_unknown = |v: Option<u64>| v.map_or("unknown".into(), |v| b(v as f64));
    println!(
        "  cost: at most {:.3} s simulated = {:.3e} steps = {:.3e} sphere-steps, about {:.0} s on 2 cores \
         at {rate:.1e} sphere-steps/s",
        time,
        steps,
        grain_steps,
        grain_steps / rate,
    );
    println!(
        "  memory: about {} ({} available); disk: about {} (snapshots {}, VTK {}, checkpoint {}; {} free in {})",
        b(r.memory),
        or_unknown(free.memory),
        b(r.disk()),
        b(r.snapshots),
        b(r.vtk),
        b(r.checkpoint),
        or_unknown(free.disk),
        out.display()
    );
    if let Err(e) = r.check(&free)
        && !ignore_resources
    {
        eprintln!("error: {e}");
        return Ok(1);
    }
    match unstable {
        Some(e) if !force => {
            eprintln!("error: {e}");
            Ok(1)
        }
        _ => Ok(0),
    }
}
