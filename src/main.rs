//! The `sablier` command line. No physics here: it parses arguments, builds a run from the
//! library, drives it with a progress bar and hands the outputs to the run writer.

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use sablier::Error;
use sablier::contact::ContactLaw;
use sablier::contact::{LiggghtsHertzHistory, ThesisContact};
use sablier::io::RunWriter;
use sablier::io::checkpoint::{self, AnyRun};
use sablier::run::{Phase, Run};
use sablier::scene::{Law, Scene, SceneLaw};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

mod cli;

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
    /// Cross-validation against a peer code: `sablier validate liggghts collisions [--live]`.
    Validate {
        /// The peer code: `liggghts`.
        code: String,
        /// The case family: `collisions`, `incline`, `hopper` (settling, discharge and run time of
        /// 3,000 grains, about 30 min), or `all`.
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
    /// Validate a scene, print the time-step advice and the estimated cost; run nothing.
    Check {
        /// Scene file (TOML); without one, the built-in scene.
        scene: Option<PathBuf>,
        /// Override a scene key, e.g. `--set grains.count=5000` (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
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
    Accuracy,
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
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run { scene, out, resume, overwrite, force, threads, seed, sets, quiet } => set_threads(threads)
            .and_then(|()| match resume {
                Some(dir) => resume_run(&dir, quiet),
                None => new_run(scene, &sets, out, overwrite, force, seed, quiet),
            }),
        Command::Bench { what } => match what {
            BenchKind::Sort { grains, warmup, steps } => bench(grains, warmup, steps),
            BenchKind::Threads { grains, steps, rounds, max_threads, checkpoint } => {
                bench_threads(grains, steps, rounds, max_threads, checkpoint.as_deref())
            }
            BenchKind::Sizes { grain_steps } => bench_sizes(grain_steps),
            BenchKind::Stability => bench_stability(),
            BenchKind::Accuracy => bench_accuracy(),
            BenchKind::AccuracyHopper { discharge } => bench_accuracy_hopper(discharge),
            BenchKind::Liggghts { grains, steps, rounds } => bench_liggghts(grains, steps, rounds),
            BenchKind::Skip { grains, steps } => bench_skip(grains, steps),
        },
        Command::Analyze { run, factors: true, span } => cli::analyze_factors(&run, span),
        Command::Analyze { run, factors: false, .. } => sablier::analyze::analyze(&run, &sablier::analyze::Options::default()).map(|s| {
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
        Command::Validate { code, case, live, store, reuse } => validate(&code, &case, live, store, reuse),
        Command::Check { scene, sets } => load(scene.as_deref(), &sets).and_then(|s| check(&s)),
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

fn check(scene: &Scene) -> Result<i32, Error> {
    let advice = scene.advice()?;
    let dt = scene.time_step()?;
    let c = scene.container();
    println!("scene `{}`: valid", scene.name);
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
    println!("{advice}");
    match advice.check(dt) {
        Ok(()) => println!("  time step {dt:.3e} s: stable"),
        Err(e) => println!("  time step {dt:.3e} s: {e}"),
    }
    let time = scene.fill.settle_max_time + scene.discharge.duration;
    let steps = time / dt;
    // The cost is per contact sphere: a clump counts its members.
    let (spheres, rate) = match scene.clump_template() {
        Some(t) => (t.radii.len(), REFERENCE_THROUGHPUT_CLUMPS),
        None => (1, REFERENCE_THROUGHPUT),
    };
    let grain_steps = steps * (scene.grains.count * spheres) as f64;
    let o = &scene.output;
    let snapshot_time = if o.snapshot_settling { time } else { scene.discharge.duration };
    let snaps = if o.snapshot_interval > 0.0 { snapshot_time / o.snapshot_interval } else { 0.0 };
    // Bytes per grain and snapshot: 11 eight-byte columns (8 without the spins), at about the
    // compression of the thesis runs (2.0 MB per 20,000-grain file: 92 bytes with spins).
    let per_grain = match o.snapshot_columns {
        sablier::scene::SnapshotColumns::All => 92.0,
        sablier::scene::SnapshotColumns::Analysis => 92.0 * 8.0 / 11.0,
    };
    println!(
        "  cost: at most {:.3} s simulated = {:.3e} steps = {:.3e} sphere-steps, about {:.0} s on 2 cores \
         at {rate:.1e} sphere-steps/s; snapshots about {:.0} MB",
        time,
        steps,
        grain_steps,
        grain_steps / rate,
        snaps * scene.grains.count as f64 * per_grain / 1e6
    );
    Ok(0)
}

/// Relative tolerance of the collision comparison: both codes integrate the same law with the same
/// integrator and time step, so they should agree to rounding; 1e-6 (the bound) leaves room
/// for the order of floating-point operations.
const COLLISION_TOLERANCE: f64 = 1e-6;

/// Relative tolerance of the incline comparison (positions relative to the distance travelled,
/// velocities to the largest speed): the same law, integrator and time step, but LIGGGHTS finds the
/// contact with a triangle mesh and sablier with an analytic plane; 1e-6 leaves room for the
/// rounding of the mesh distance computation.
const INCLINE_TOLERANCE: f64 = 1e-6;

/// Tolerance of the clump drops (positions relative to the distance travelled, velocities to the
/// largest speed, ω to the largest spin): same law and time step, different integrators (our
/// Gear-5, LIGGGHTS' multisphere scheme) and a start from LIGGGHTS' first step (its half-step
/// velocity, g dt / 2 = 5e-6 m/s against speeds of 0.3-0.5 m/s). Measured: 2.5e-4 and 6.9e-4, with
/// our own time-step error (dt against dt/4) 1.0e-4 and 2.0e-4; 2e-3 is about 3× the measured
/// difference (docs/validation.md, "Clump drops").
const CLUMP_TOLERANCE: f64 = 2e-3;

type Reference = Vec<(String, String, f64)>;
type LiveRun = Box<dyn Fn() -> Result<(Reference, String), Error>>;
type Compare = Box<dyn Fn(&Reference) -> Result<Vec<sablier::validate::liggghts::Row>, Error>>;

fn validate(code: &str, case: &str, live: bool, store: bool, reuse: bool) -> Result<i32, Error> {
    use sablier::validate::liggghts;
    if code != "liggghts" {
        return Err(Error::invalid("code", code, "liggghts"));
    }
    let families: &[&str] = match case {
        "all" => &["collisions", "incline", "clumps", "hopper"],
        "collisions" => &["collisions"],
        "incline" => &["incline"],
        "clumps" => &["clumps"],
        "hopper" => &["hopper"],
        _ => return Err(Error::invalid("case", case, "collisions, incline, clumps, hopper or all")),
    };
    let mut failures = 0;
    for &family in families {
        let work = Path::new("validation/scratch").join(family);
        let (live_run, compare): (LiveRun, Compare) = match family {
            "collisions" => (
                Box::new(move || {
                    let mut rows = Vec::new();
                    let mut version = String::new();
                    for c in liggghts::collision_cases() {
                        let (r, v) = liggghts::run_liggghts(&c, &work.join(&c.name))?;
                        version = v;
                        rows.extend(r.quantities().into_iter().map(|(q, x)| (c.name.clone(), q, x)));
                    }
                    Ok((rows, version))
                }),
                Box::new(|reference: &Reference| {
                    let mut rows = Vec::new();
                    for c in liggghts::collision_cases() {
                        rows.extend(liggghts::compare(&c, &liggghts::run_sablier(&c)?, reference, COLLISION_TOLERANCE));
                    }
                    Ok(rows)
                }),
            ),
            "clumps" => (
                Box::new(move || {
                    use sablier::validate::clumps;
                    let mut rows = Vec::new();
                    let mut version = String::new();
                    for c in clumps::clump_drop_cases() {
                        let (q, v) = clumps::run_liggghts_clump(&c, &work.join(&c.name))?;
                        version = v;
                        rows.extend(q.into_iter().map(|(q, x)| (c.name.clone(), q, x)));
                    }
                    let c = clumps::clump_pack_case();
                    let (q, _) = clumps::run_liggghts_pack(&c, &work.join(&c.name))?;
                    rows.extend(q.into_iter().map(|(q, x)| (c.name.clone(), q, x)));
                    Ok((rows, version))
                }),
                Box::new(|reference: &Reference| {
                    use sablier::validate::clumps;
                    let mut rows = Vec::new();
                    for c in clumps::clump_drop_cases() {
                        let ours = clumps::run_sablier_clump(&c, reference, c.dt)?;
                        rows.extend(clumps::compare_clump(&c, &ours, reference, CLUMP_TOLERANCE));
                    }
                    let c = clumps::clump_pack_case();
                    let mut runs = vec![clumps::run_sablier_pack(&c, reference, 0.0)?];
                    for shift in clumps::PACK_SHIFTS {
                        runs.push(clumps::run_sablier_pack(&c, reference, shift)?);
                    }
                    rows.extend(clumps::compare_pack(&c, &runs, reference, sablier::validate::hopper::T99_4DOF));
                    Ok(rows)
                }),
            ),
            "hopper" => (
                Box::new(move || {
                    use sablier::validate::hopper;
                    let mut rows = Vec::new();
                    let mut version = String::new();
                    for c in hopper::hopper_cases() {
                        println!("hopper: LIGGGHTS on {} ({} grains) ...", c.name, c.grains);
                        let (rec, v) = hopper::run_liggghts_hopper(&c, &work.join(&c.name), reuse)?;
                        version = v;
                        rows.extend(hopper::reference_rows(&c, &hopper::quantities(&c, &rec)?));
                    }
                    Ok((rows, version))
                }),
                Box::new(move |reference: &Reference| {
                    use sablier::validate::hopper;
                    let mut rows = Vec::new();
                    for c in hopper::hopper_cases() {
                        println!("hopper: sablier on {} ({} grains, 1 thread) ...", c.name, c.grains);
                        let ours = hopper::sablier_side(&c, true)?;
                        rows.extend(hopper::compare_settling(&c, &ours, reference));
                        rows.extend(hopper::compare_discharge(&c, &ours[0], reference));
                        rows.extend(hopper::compare_run_time(&c, &ours[0], reference));
                        // Tracked plots change only with --store; otherwise they go to runs/validate/.
                        let dir = Path::new(if store { "validation/results" } else { "runs/validate" });
                        std::fs::create_dir_all(dir)
                            .map_err(|e| Error::Io { path: dir.display().to_string(), source: e })?;
                        let files = hopper::plots(&c, &ours[0], reference, dir)?;
                        println!("  {} plots in {}/", files.len(), dir.display());
                    }
                    Ok(rows)
                }),
            ),
            _ => (
                Box::new(move || {
                    let mut rows = Vec::new();
                    let mut version = String::new();
                    for c in liggghts::incline_cases() {
                        let (q, v) = liggghts::run_liggghts_incline(&c, &work.join(&c.name))?;
                        version = v;
                        rows.extend(q.into_iter().map(|(q, x)| (c.name.clone(), q, x)));
                    }
                    Ok((rows, version))
                }),
                Box::new(|reference: &Reference| {
                    let mut rows = Vec::new();
                    for c in liggghts::incline_cases() {
                        let ours = liggghts::run_sablier_incline(&c)?;
                        rows.extend(liggghts::compare_incline(&c, &ours, reference, INCLINE_TOLERANCE));
                    }
                    Ok(rows)
                }),
            ),
        };
        failures += validate_family(family, live, store, &*live_run, &*compare)?;
    }
    Ok(if failures == 0 { 0 } else { 1 })
}

/// Compare one case family with LIGGGHTS (stored or live); returns the number of failures.
fn validate_family(
    family: &str,
    live: bool,
    store: bool,
    live_run: &dyn Fn() -> Result<(Reference, String), Error>,
    compare: &dyn Fn(&Reference) -> Result<Vec<sablier::validate::liggghts::Row>, Error>,
) -> Result<usize, Error> {
    use sablier::validate::liggghts;
    let reference_path = PathBuf::from(format!("reference-data/liggghts/{family}.csv"));
    let stored = match std::fs::read_to_string(&reference_path) {
        Ok(t) => liggghts::read_reference(&t),
        Err(e) if live && store => {
            let _ = e;
            Vec::new()
        }
        Err(e) => return Err(Error::Io { path: reference_path.display().to_string(), source: e }),
    };
    let mut drifted = false;
    let reference = if live {
        let (fresh, version) = live_run()?;
        let mut drift = 0;
        for (c, q, x) in &fresh {
            if q.starts_with("walltime") {
                continue; // run times vary from run to run
            }
            match stored.iter().find(|(sc, sq, _)| sc == c && sq == q) {
                Some((_, _, y)) if (x - y).abs() <= 1e-12 * x.abs().max(y.abs()).max(1e-30) => {}
                other => {
                    drift += 1;
                    if !store {
                        println!("LIGGGHTS now gives {c} {q} = {x:e}, stored: {:?}", other.map(|o| o.2));
                    }
                }
            }
        }
        println!(
            "{family}: live LIGGGHTS ({version}): {} of {} values equal the stored reference",
            fresh.len() - drift,
            fresh.len()
        );
        drifted = drift > 0 && !store;
        if store {
            let mut csv = format!(
                "# LIGGGHTS results ({family}) for sablier's harness (src/validate/liggghts.rs)\n# {version}\n"
            );
            csv.push_str(&format!(
                "# command: sablier validate liggghts {family} --live --store ({})\n# date: {}\ncase,quantity,value\n",
                if family == "hopper" {
                    "decks: reference-data/liggghts/hopper/*.in; data and STL regenerated in validation/scratch/hopper/*/"
                        .to_string()
                } else {
                    format!("inputs: validation/scratch/{family}/*/")
                },
                chrono_free_date()
            ));
            for (c, q, x) in &fresh {
                csv.push_str(&format!("{c},{q},{x:.17e}\n"));
            }
            std::fs::create_dir_all("reference-data/liggghts")
                .map_err(|e| Error::Io { path: "reference-data/liggghts".into(), source: e })?;
            sablier::io::write_atomic(&reference_path, csv.as_bytes())?;
            println!("LIGGGHTS results stored in {}", reference_path.display());
            if family == "hopper" {
                // The decks are small and name every setting; the data files and the STL cone are
                // regenerated deterministically by the command.
                let decks = Path::new("reference-data/liggghts/hopper");
                std::fs::create_dir_all(decks)
                    .map_err(|e| Error::Io { path: decks.display().to_string(), source: e })?;
                for c in sablier::validate::hopper::hopper_cases() {
                    let from = Path::new("validation/scratch/hopper").join(&c.name).join("in.case");
                    let to = decks.join(format!("{}.in", c.name));
                    std::fs::copy(&from, &to).map_err(|e| Error::Io { path: from.display().to_string(), source: e })?;
                }
                println!("LIGGGHTS decks stored in {}", decks.display());
            }
        }
        fresh
    } else {
        stored
    };
    let rows = compare(&reference)?;
    let table = liggghts::markdown(&rows);
    print!("{table}");
    std::fs::create_dir_all("validation/results")
        .map_err(|e| Error::Io { path: "validation/results".into(), source: e })?;
    sablier::io::write_atomic(Path::new(&format!("validation/results/liggghts_{family}.md")), table.as_bytes())?;
    let bad = rows.iter().filter(|r| !r.agrees()).count();
    let worst = rows.iter().map(|r| r.difference).fold(0.0, f64::max);
    println!(
        "{family}: {} of {} quantities agree (largest relative difference {worst:.2e})",
        rows.len() - bad,
        rows.len()
    );
    if drifted {
        println!("the stored LIGGGHTS reference is out of date: re-run with --live --store and review the change");
    }
    Ok(bad + usize::from(drifted))
}

/// Today's date (UTC, YYYY-MM-DD) from the system clock, without a date crate.
fn chrono_free_date() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let days = (secs / 86_400) as i64;
    // Civil from days (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

fn bench(grains: usize, warmup: u64, steps: u64) -> Result<i32, Error> {
    use sablier::scene::{Fill, FillMethod, Grains};
    let scene = Scene {
        grains: Grains { count: grains, ..Grains::default() },
        fill: Fill { method: FillMethod::Random, ..Fill::default() },
        // Warm up unsorted (insertion order), so that the unsorted variant starts from that order.
        integration: sablier::scene::Integration { sort_grains: false, ..Default::default() },
        output: sablier::scene::Output {
            snapshot_interval: 0.0,
            vtk_interval: 0.0,
            checkpoint_interval: 0.0,
            ..Default::default()
        },
        ..Scene::default()
    };
    let dt = scene.time_step()?;
    let mut base = Run::<ThesisContact>::new(scene, dt)?;
    for _ in 0..warmup {
        base.step()?;
    }
    let threads = rayon::current_num_threads();
    println!(
        "bench: {grains} grains (thesis hopper, random fill, {warmup} warm-up steps, {} contacts), {threads} threads",
        base.world.contact_count()
    );
    let mut plain = base.clone();
    plain.world.sort_grains = false;
    let mut sorted = base;
    sorted.world.sort_grains = true;
    sorted.world.neighbours.stale = true;
    let (mut t_plain, mut t_sorted) = (0.0, 0.0);
    for _ in 0..5 {
        for (run, t) in [(&mut plain, &mut t_plain), (&mut sorted, &mut t_sorted)] {
            let start = Instant::now();
            for _ in 0..steps {
                run.step()?;
            }
            *t += start.elapsed().as_secs_f64();
        }
    }
    let n = (5 * steps) as f64 * grains as f64;
    println!("  unsorted: {:.3e} grain-steps/s", n / t_plain);
    println!("  sorted by cell at each rebuild: {:.3e} grain-steps/s", n / t_sorted);
    println!("  ratio sorted/unsorted: {:.2}", t_plain / t_sorted);
    Ok(0)
}

fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    format!("{cpu}, {cores} cores, {}", chrono_free_date())
}

fn bench_threads(
    grains: usize,
    steps: u64,
    rounds: usize,
    max_threads: Option<usize>,
    checkpoint: Option<&Path>,
) -> Result<i32, Error> {
    let max = max_threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let what = match checkpoint {
        None => format!("packed box of {grains} grains, thesis law, Gear-5, dt 1e-6 s"),
        Some(path) => format!("the world of {}", path.display()),
    };
    println!("bench threads: {what}, {steps} steps x {rounds} rounds, median round ({})", machine());
    let rows = match checkpoint {
        None => sablier::bench::threads(grains, steps, rounds, max)?,
        Some(path) => {
            let (rows, about) = match checkpoint::read(path)? {
                AnyRun::Thesis(run) => {
                    (sablier::bench::threads_on(&run.world, steps, rounds, max)?, describe(&run.world))
                }
                AnyRun::Liggghts(run) => {
                    (sablier::bench::threads_on(&run.world, steps, rounds, max)?, describe(&run.world))
                }
            };
            println!("({about})");
            rows
        }
    };
    println!(
        "| threads | grain-steps/s | speed-up | efficiency | same bits as 1 thread | as many one-thread copies at once, \
         grain-steps/s | machine ceiling (copies / threads × 1 thread) | efficiency against the ceiling |\n\
         |---|---|---|---|---|---|---|---|"
    );
    let one = rows[0].grain_steps_per_s;
    for r in &rows {
        let ceiling = match r.independent {
            Some(c) => format!(
                "{c:.3e} | {:.0} % | {:.0} %",
                100.0 * c / (r.threads as f64 * one),
                100.0 * r.grain_steps_per_s / c
            ),
            None => "| |".into(),
        };
        println!(
            "| {} | {:.3e} | {:.2} | {:.0} % | {} | {ceiling} |",
            r.threads,
            r.grain_steps_per_s,
            r.speedup,
            100.0 * r.efficiency,
            if r.identical { "yes" } else { "NO" }
        );
    }
    Ok(if rows.iter().all(|r| r.identical) { 0 } else { 1 })
}

/// Grains, law, integrator and time step of a world, for a table's heading.
fn describe<L: ContactLaw>(w: &sablier::World<L>) -> String {
    format!(
        "{} grains, {} law, {:?}, dt {:.4e} s, t = {:.3} s",
        w.particles.len(),
        std::any::type_name::<L>().rsplit("::").next().unwrap_or("?"),
        w.integrator,
        w.dt,
        w.time
    )
}

fn bench_sizes(grain_steps: f64) -> Result<i32, Error> {
    println!(
        "bench sizes: packed boxes, thesis law, Gear-5, dt 1e-6 s, {} threads, ~{grain_steps:.0e} grain-steps each ({})",
        rayon::current_num_threads(),
        machine()
    );
    println!(
        "| grains | grain-steps/s | relative to 1e4 | heap bytes per grain | contacts per grain |\n|---|---|---|---|---|"
    );
    let rows = sablier::bench::sizes(&[1_000, 10_000, 100_000], grain_steps)?;
    let mid = rows[1].grain_steps_per_s;
    for r in &rows {
        println!(
            "| {} | {:.3e} | {:.2} | {:.0} | {:.2} |",
            r.grains,
            r.grain_steps_per_s,
            r.grain_steps_per_s / mid,
            r.bytes_per_grain,
            r.contacts_per_grain
        );
    }
    Ok(0)
}

fn bench_stability() -> Result<i32, Error> {
    use sablier::bench::{STABILITY_FACTORS, stability};
    println!(
        "bench stability: head-on grain-grain collisions (R = 5 mm, 8000 kg/m³), dt = f x the advised limit at 2 m/s, \
         f in {STABILITY_FACTORS:?} ({})",
        machine()
    );
    println!(
        "| model | integrator | impact speed (m/s) | limit at 2 m/s (s) | limit told this speed (s) | largest dt with e within \
         0.01 (s) | first failing dt (s) | failing dt / limit told this speed |\n|---|---|---|---|---|---|---|---|"
    );
    for r in stability()? {
        let f = |x: Option<f64>| x.map_or("none swept".into(), |v| format!("{v:.3e}"));
        println!(
            "| {} | {} | {} | {:.3e} | {:.3e} | {} | {} | {} |",
            r.model.name(),
            r.integrator,
            r.speed,
            r.predicted,
            r.predicted_at_speed,
            f(r.accurate_to),
            f(r.fails_at),
            r.fails_at.map_or("> 5".into(), |v| format!("{:.2}", v / r.predicted_at_speed))
        );
    }
    let l = sablier::bench::long_rigid_body(10_000_000)?;
    println!(
        "\nlong run: torque-free asymmetric clump (L-shaped, 3 spheres), Gear-5, dt = 1e-4 s, {} steps (1000 s, ~300 flips):\n\
         | ΔE/E | ΔL/L (world frame) | max ||q| − 1| |\n|---|---|---|\n| {:.1e} | {:.1e} | {:.1e} |",
        l.steps, l.energy_drift, l.momentum_drift, l.norm_error
    );
    Ok(0)
}

fn bench_accuracy_hopper(discharge: f64) -> Result<i32, Error> {
    use sablier::scene::IntegratorKind::{Gear5, Verlet};
    if !(discharge > 0.2 && discharge.is_finite()) {
        return Err(Error::invalid("--discharge", discharge, "a duration > 0.2 s"));
    }
    println!(
        "bench accuracy-hopper: built-in hopper (2,000 grains, Θ = 60°, D = 8R, thesis law), {discharge} s of discharge per run, \
         same seed; reference Gear-5 at half its limit (the advised dt) ({})",
        machine()
    );
    let cases =
        [(Gear5, 0.5), (Gear5, 1.0), (Gear5, 2.0), (Verlet, 1.0), (Verlet, 0.5), (Verlet, 0.25), (Verlet, 0.125)];
    let points = sablier::bench::hopper_accuracy(&cases, discharge, |p| {
        eprintln!(
            "  {} dt {:.3e} s: {} steps in {:.0} s, rate {:.4} ± {:.4} kg/s{}",
            p.integrator,
            p.dt,
            p.steps,
            p.wall_seconds,
            p.rate,
            p.rate_error,
            p.failure.as_ref().map_or(String::new(), |f| format!(" (stopped: {f})"))
        )
    })?;
    let reference = &points[0];
    println!(
        "| integrator | dt (s) | dt / own limit | wall s | rate (kg/s) | (W − W_ref)/W_ref | |W − W_ref| / σ | mean |Δv_c|/v_c | its noise | windows | mean |Δv_w|/v_w | its noise | windows |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for p in &points {
        let (dev, noise, n) = sablier::bench::profile_difference(&p.v_c, &reference.v_c);
        let (dev_w, noise_w, n_w) = sablier::bench::profile_difference(&p.v_w, &reference.v_w);
        let sigma = p.rate_error.hypot(reference.rate_error);
        println!(
            "| {} | {:.3e} | {} | {:.0} | {:.4} ± {:.4} | {:+.4} | {:.2} | {:.4} | {:.4} | {n} | {dev_w:.4} | {noise_w:.4} | {n_w} |",
            p.integrator,
            p.dt,
            p.dt_over_limit,
            p.wall_seconds,
            p.rate,
            p.rate_error,
            (p.rate - reference.rate) / reference.rate,
            (p.rate - reference.rate).abs() / sigma,
            dev,
            noise
        );
    }
    println!(
        "\nThe reference row compares with itself (0 by construction). Each run is its own realisation of a chaotic flow: a \
         difference within about 2 σ (rate) or within its noise (v_c) is no evidence of a time-step error."
    );
    Ok(0)
}

fn bench_accuracy() -> Result<i32, Error> {
    use sablier::bench::{Model, accuracy, cheapest};
    println!(
        "bench accuracy: head-on collision at the impact speed against dt = limit/1024 (Gear-5); cost = measured step time on a 2,000-grain packed box x 1/dt ({})",
        machine()
    );
    let points = accuracy()?;
    println!(
        "| model | integrator | dt (s) | restitution error (absolute) | duration error (relative) | wall s per simulated s (2,000 grains) |\n|---|---|---|---|---|---|"
    );
    for p in &points {
        println!(
            "| {} | {} | {:.3e} | {:.2e} | {:.2e} | {:.3e} |",
            p.model.name(),
            p.integrator,
            p.dt,
            p.restitution_error,
            p.duration_error,
            p.cost_per_simulated_second
        );
    }
    println!("\ncheapest combination per error target:\n| model | 1 % | 0.1 % | 0.01 % |\n|---|---|---|---|");
    for m in Model::ALL {
        let c = |t: f64| {
            cheapest(&points, m, t).map_or("none".into(), |p| {
                format!("{} dt {:.2e} s ({:.1} s/s)", p.integrator, p.dt, p.cost_per_simulated_second)
            })
        };
        println!("| {} | {} | {} | {} |", m.name(), c(1e-2), c(1e-3), c(1e-4));
    }
    let dir = Path::new("validation/results");
    if sablier::analyze::plots::font_available() {
        use sablier::analyze::plots::{Series, palette, xy};
        std::fs::create_dir_all(dir).map_err(|e| Error::Io { path: dir.display().to_string(), source: e })?;
        let mut series = Vec::new();
        for (k, m) in Model::ALL.iter().enumerate() {
            for (j, i) in ["gear5", "verlet"].iter().enumerate() {
                let pts: Vec<(f64, f64)> = points
                    .iter()
                    .filter(|p| p.model == *m && p.integrator == *i)
                    .map(|p| {
                        (
                            p.cost_per_simulated_second.log10(),
                            p.restitution_error.max(p.duration_error).max(1e-16).log10(),
                        )
                    })
                    .collect();
                series.push(Series {
                    name: format!("{} {i}", m.name()),
                    points: pts,
                    color: palette(2 * k + j),
                    markers: j == 1,
                    errors: vec![],
                });
            }
        }
        let files = xy(
            &dir.join("work_precision"),
            "work-precision: head-on collision",
            "log10 wall s per simulated s (2,000 grains)",
            "log10 max(restitution error, duration relative error)",
            &series,
        )
        .map_err(|e| Error::Io { path: dir.display().to_string(), source: std::io::Error::other(e) })?;
        println!("plot: {}", files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(", "));
    }
    Ok(0)
}

fn bench_skip(grains: usize, steps: u64) -> Result<i32, Error> {
    let s = sablier::bench::skip_orientation(grains, steps)?;
    println!(
        "bench skip: packed box of {grains} grains, thesis law, Gear-5, dt 1e-6 s, {steps} steps x 3 rounds, {} threads ({})",
        rayon::current_num_threads(),
        machine()
    );
    println!(
        "| work a scene may skip | grain-steps/s doing it | skipping it | saving | position difference / travel | spin difference / max spin |\n\
         |---|---|---|---|---|---|\n| quaternions of spheres (Gear-5, eq. 4.7-4.12) | {:.3e} | {:.3e} | {:.0} % | {:.1e} | {:.1e} |",
        s.with,
        s.without,
        100.0 * (1.0 - s.with / s.without),
        s.position_difference,
        s.spin_difference
    );
    let r = sablier::bench::skip_rebuild(grains, steps)?;
    println!(
        "| neighbour rebuilds at every step, instead of when a grain has moved half the skin ({} rebuilds in {} steps) | {:.3e} | {:.3e} | {:.0} % | {} | |",
        r.rebuilds,
        r.steps,
        r.every_step,
        r.when_needed,
        100.0 * (1.0 - r.every_step / r.when_needed),
        if r.identical { "0 (same bits)" } else { "differs" }
    );
    let same = |s: &sablier::bench::Skip| if s.identical { "0 (equal)" } else { "differs" };
    let row = |what: String, s: &sablier::bench::Skip| {
        println!(
            "| {what} | {:.3e} | {:.3e} | {:.0} % | {} | |",
            s.doing,
            s.skipping,
            100.0 * (1.0 - s.doing / s.skipping),
            same(s)
        )
    };
    let w = sablier::bench::skip_walls(grains, steps)?;
    row("every grain tested against every wall, instead of those within the skin of one".into(), &w);
    let (h, bytes) = sablier::bench::skip_history(grains, steps)?;
    row(
        format!(
            "a tangential history kept and carried for a frictionless law (Hertz, grains at 1 m/s, skin 0.1 mm; {bytes:.0} B per grain)"
        ),
        &h,
    );
    let o = sablier::bench::skip_pair_forces(grains, steps)?;
    row("pair forces kept at every step with no grain-contact output asked for (one thread)".into(), &o);
    match sablier::bench::skip_avx2(grains, steps)? {
        Some(a) => row("contact sweeps in the SSE2 baseline, instead of their AVX2 copy (same operations)".into(), &a),
        None => println!("| AVX2 copy of the contact sweeps | (no AVX2 on this processor) | | | | |"),
    }
    Ok(0)
}

fn bench_liggghts(grains: usize, steps: u64, rounds: usize) -> Result<i32, Error> {
    if rounds == 0 {
        return Err(Error::invalid("--rounds", 0, "an integer >= 1"));
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        let n = v.len();
        if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
    };
    let (mut ours, mut ligs, mut lams, mut r_lig, mut r_lam) = (vec![], vec![], vec![], vec![], vec![]);
    let mut rows = String::new();
    let mut lammps_version = None;
    let mut version = String::new();
    for round in 1..=rounds {
        let t = sablier::bench::liggghts_throughput(grains, steps, Path::new("validation/scratch/bench"))?;
        let lammps = sablier::bench::lammps_throughput(grains, steps, Path::new("validation/scratch/bench-lammps"));
        let lam = match lammps {
            Ok((l, v)) => {
                lammps_version = Some(v);
                lams.push(l);
                r_lam.push(t.sablier / l);
                format!("{l:.3e} | {:.2}", t.sablier / l)
            }
            Err(e) => {
                eprintln!("(LAMMPS not measured: {e})");
                "n/a | n/a".into()
            }
        };
        rows += &format!(
            "| {round} | {:.3e} ({:.0} % pair) | {:.3e} | {:.2} | {lam} |\n",
            t.liggghts,
            100.0 * t.liggghts_pair_fraction,
            t.sablier,
            t.sablier / t.liggghts
        );
        ours.push(t.sablier);
        ligs.push(t.liggghts);
        r_lig.push(t.sablier / t.liggghts);
        version = t.version;
    }
    println!(
        "bench liggghts: packed box of {grains} grains, hertz tangential history, 6 plane walls, dt 1e-5 s, {steps} steps, \
         one thread each, {rounds} rounds of LIGGGHTS, sablier, LAMMPS in turn ({})",
        machine()
    );
    println!("{version}; {}", lammps_version.as_deref().unwrap_or("LAMMPS not run"));
    println!(
        "| round | LIGGGHTS grain-steps/s | sablier grain-steps/s | sablier/LIGGGHTS | LAMMPS grain-steps/s | sablier/LAMMPS |"
    );
    println!("|---|---|---|---|---|---|");
    print!("{rows}");
    let med_lam =
        if lams.is_empty() { "n/a | n/a".to_string() } else { format!("{:.3e} | {:.2}", median(lams), median(r_lam)) };
    println!("| median | {:.3e} | {:.3e} | **{:.2}** | {med_lam} |", median(ligs), median(ours), median(r_lig.clone()));
    let (lo, hi) = r_lig.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &r| (a.min(r), b.max(r)));
    println!("ratio sablier/LIGGGHTS over the rounds: {lo:.2}-{hi:.2}, median {:.2}", median(r_lig));
    Ok(0)
}

fn free_folder(base: PathBuf) -> PathBuf {
    if !base.exists() {
        return base;
    }
    (2..).map(|k| PathBuf::from(format!("{}-{k}", base.display()))).find(|p| !p.exists()).expect("a free name")
}

fn new_run(
    scene: Option<PathBuf>,
    sets: &[String],
    out: Option<PathBuf>,
    overwrite: bool,
    force: bool,
    seed: Option<u64>,
    quiet: bool,
) -> Result<i32, Error> {
    let mut scene = load(scene.as_deref(), sets)?;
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
    if overwrite && dir.exists() {
        if !dir.join("scene.toml").exists() {
            return Err(Error::invalid("out", dir.display(), "a sablier run folder (with scene.toml) to overwrite"));
        }
        std::fs::remove_dir_all(&dir).map_err(|e| Error::Io { path: dir.display().to_string(), source: e })?;
    }
    let mut log = format!("{advice}\n");
    if !quiet {
        println!("{advice}");
    }
    match scene.law() {
        Law::Thesis(_) => {
            let run = Run::<ThesisContact>::new(scene, dt)?;
            let writer = RunWriter::create(&dir, &run, false)?;
            drive(run, writer, quiet, &mut log)
        }
        Law::Liggghts(_) => {
            let run = Run::<LiggghtsHertzHistory>::new(scene, dt)?;
            let writer = RunWriter::create(&dir, &run, false)?;
            drive(run, writer, quiet, &mut log)
        }
    }
}

fn resume_run(dir: &Path, quiet: bool) -> Result<i32, Error> {
    let mut log = format!("resumed from {}\n", dir.join("checkpoint.bin").display());
    match checkpoint::read(&dir.join("checkpoint.bin"))? {
        AnyRun::Thesis(run) => {
            let writer = RunWriter::create(dir, &run, true)?;
            drive(*run, writer, quiet, &mut log)
        }
        AnyRun::Liggghts(run) => {
            let writer = RunWriter::create(dir, &run, true)?;
            drive(*run, writer, quiet, &mut log)
        }
    }
}

fn append_log(dir: &Path, text: &str) {
    if let Ok(mut f) = std::fs::OpenOptions::new().create(true).append(true).open(dir.join("run.log")) {
        let _ = f.write_all(text.as_bytes());
    }
}

fn drive<L: SceneLaw>(mut run: Run<L>, mut writer: RunWriter, quiet: bool, log: &mut String) -> Result<i32, Error> {
    static HANDLER: std::sync::Once = std::sync::Once::new();
    // One handler per process, for every run it drives (a study drives several).
    HANDLER.call_once(|| {
        let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));
    });
    let interrupted = &INTERRUPTED;
    let dir = writer.dir.clone();
    let s = &run.scene;
    let head = format!(
        "run `{}`: {} grains, {:?} Θ = {}°, D = {:.1} R, {:?} law; dt = {:.3e} s; outputs in {}\n",
        s.name,
        run.world.particles.len(),
        run.container.kind,
        s.geometry.theta_deg,
        s.geometry.orifice_diameter / s.grains.radius,
        s.model.kind,
        run.world.dt,
        dir.display()
    );
    log.push_str(&head);
    if !quiet {
        print!("{head}");
    }
    append_log(&dir, log);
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
    // The time loop runs inside the thread pool, so that a step's parallel loops run inline on this
    // worker when they are too small to split, instead of waking a worker for each.
    let outcome = rayon::scope(|_| -> Result<Option<i32>, Error> {
        while !run.finished() {
            // As far as the next bookkeeping, 200 steps at most between the checks for an
            // interruption and the progress line below (under a second on 20,000 grains).
            let due = match run.steps(200) {
                Ok(d) => d,
                Err(e) => {
                    bar.abandon();
                    append_log(&dir, &format!("error: {e}\n"));
                    return Err(e);
                }
            };
            writer.write(&run, &due)?;
            if run.phase != phase {
                phase = run.phase;
                let msg = match phase {
                    Phase::Discharging => format!(
                        "t = {:.4} s: orifice opened (kinetic energy {:.3e} J, packing fraction {})\n",
                        run.world.time,
                        run.world.particles.kinetic_energy(),
                        run.packing_fraction.map_or("n/a".into(), |p| format!("{p:.3}"))
                    ),
                    _ => format!("t = {:.4} s: discharge over\n", run.world.time),
                };
                bar.println(msg.trim_end());
                append_log(&dir, &msg);
            }
            if interrupted.load(Ordering::Relaxed) {
                writer.tables(&run)?;
                checkpoint::write(&dir.join("checkpoint.bin"), &run)?;
                bar.abandon();
                let msg = format!(
                    "interrupted at t = {:.4} s (step {}); checkpoint written: resume with `sablier run --resume {}`\n",
                    run.world.time,
                    run.world.step_count,
                    dir.display()
                );
                eprint!("{msg}");
                append_log(&dir, &msg);
                return Ok(Some(130));
            }
            if last_report.elapsed().as_secs_f64() > 0.5 {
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
    })?;
    if let Some(code) = outcome {
        return Ok(code);
    }
    bar.finish_and_clear();
    writer.tables(&run)?;
    let elapsed = start.elapsed().as_secs_f64();
    let steps = (run.world.step_count - start_step) as f64;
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
    ];
    let mut text = String::new();
    match run.steady_rate() {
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
    print!("{text}");
    append_log(&dir, &text);
    Ok(0)
}
