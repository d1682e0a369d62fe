//! `sablier bench WHAT`: the benchmarks of docs/performance.md, each a ratio measured in one run
//! (against a baseline variant or a peer code), never a timed test.

use sablier::Error;
use sablier::contact::{ContactLaw, ThesisContact};
use sablier::io::checkpoint::{self, RunVisitor};
use sablier::run::Run;
use sablier::scene::{Scene, SceneLaw};
use std::path::Path;
use std::time::Instant;

pub(crate) fn bench(grains: usize, warmup: u64, steps: u64) -> Result<i32, Error> {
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
    format!("{cpu}, {cores} cores, {}", super::chrono_free_date())
}

pub(crate) fn bench_threads(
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
        None => crate::bench::threads(grains, steps, rounds, max)?,
        Some(path) => {
            struct Threads {
                steps: u64,
                rounds: usize,
                max: usize,
            }
            impl RunVisitor for Threads {
                type Output = Result<(Vec<crate::bench::ThreadsRow>, String), Error>;
                fn visit<L: SceneLaw>(self, run: Run<L>) -> Self::Output {
                    Ok((crate::bench::threads_on(&run.world, self.steps, self.rounds, self.max)?, describe(&run.world)))
                }
            }
            let (rows, about) = checkpoint::visit(path, Threads { steps, rounds, max })??;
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

pub(crate) fn bench_sizes(grain_steps: f64) -> Result<i32, Error> {
    println!(
        "bench sizes: packed boxes, thesis law, Gear-5, dt 1e-6 s, {} threads, ~{grain_steps:.0e} grain-steps each ({})",
        rayon::current_num_threads(),
        machine()
    );
    println!(
        "| grains | grain-steps/s | relative to 1e4 | heap bytes per grain | contacts per grain |\n|---|---|---|---|---|"
    );
    let rows = crate::bench::sizes(&[1_000, 10_000, 100_000], grain_steps)?;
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

pub(crate) fn bench_stability() -> Result<i32, Error> {
    use crate::bench::{STABILITY_FACTORS, stability};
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
    let l = crate::bench::long_rigid_body(10_000_000)?;
    println!(
        "\nlong run: torque-free asymmetric clump (L-shaped, 3 spheres), Gear-5, dt = 1e-4 s, {} steps (1000 s, ~300 flips):\n\
         | ΔE/E | ΔL/L (world frame) | max ||q| − 1| |\n|---|---|---|\n| {:.1e} | {:.1e} | {:.1e} |",
        l.steps, l.energy_drift, l.momentum_drift, l.norm_error
    );
    Ok(0)
}

pub(crate) fn bench_accuracy_hopper(discharge: f64) -> Result<i32, Error> {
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
    let points = crate::bench::hopper_accuracy(&cases, discharge, |p| {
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
        let (dev, noise, n) = crate::bench::profile_difference(&p.v_c, &reference.v_c);
        let (dev_w, noise_w, n_w) = crate::bench::profile_difference(&p.v_w, &reference.v_w);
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

pub(crate) fn bench_accuracy(store: bool) -> Result<i32, Error> {
    use crate::bench::{Model, accuracy, cheapest};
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
    // The tracked plot changes only with --store, as for `sablier validate`.
    let dir = Path::new(if store { "validation/results" } else { "runs/bench" });
    if crate::analyze::plots::font_available() {
        use crate::analyze::plots::{Series, palette, xy};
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

pub(crate) fn bench_skip(grains: usize, steps: u64) -> Result<i32, Error> {
    let s = crate::bench::skip_orientation(grains, steps)?;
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
    let r = crate::bench::skip_rebuild(grains, steps)?;
    println!(
        "| neighbour rebuilds at every step, instead of when a grain has moved half the skin ({} rebuilds in {} steps) | {:.3e} | {:.3e} | {:.0} % | {} | |",
        r.rebuilds,
        r.steps,
        r.every_step,
        r.when_needed,
        100.0 * (1.0 - r.every_step / r.when_needed),
        if r.identical { "0 (same bits)" } else { "differs" }
    );
    let same = |s: &crate::bench::Skip| if s.identical { "0 (equal)" } else { "differs" };
    let row = |what: String, s: &crate::bench::Skip| {
        println!(
            "| {what} | {:.3e} | {:.3e} | {:.0} % | {} | |",
            s.doing,
            s.skipping,
            100.0 * (1.0 - s.doing / s.skipping),
            same(s)
        )
    };
    let w = crate::bench::skip_walls(grains, steps)?;
    row("every grain tested against every wall, instead of those within the skin of one".into(), &w);
    let (h, bytes) = crate::bench::skip_history(grains, steps)?;
    row(
        format!(
            "a tangential history kept and carried for a frictionless law (Hertz, grains at 1 m/s, skin 0.1 mm; {bytes:.0} B per grain)"
        ),
        &h,
    );
    let o = crate::bench::skip_pair_forces(grains, steps)?;
    row("pair forces kept at every step with no grain-contact output asked for (one thread)".into(), &o);
    match crate::bench::skip_avx2(grains, steps)? {
        Some(a) => row("contact sweeps in the SSE2 baseline, instead of their AVX2 copy (same operations)".into(), &a),
        None => println!("| AVX2 copy of the contact sweeps | (no AVX2 on this processor) | | | | |"),
    }
    Ok(0)
}

/// The median of `v` (the mean of the middle two for an even count).
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

pub(crate) fn bench_liggghts(grains: usize, steps: u64, rounds: usize) -> Result<i32, Error> {
    if rounds == 0 {
        return Err(Error::invalid("--rounds", 0, "an integer >= 1"));
    }
    let (mut ours, mut ligs, mut lams, mut r_lig, mut r_lam) = (vec![], vec![], vec![], vec![], vec![]);
    let mut rows = String::new();
    let mut lammps_version = None;
    let mut version = String::new();
    for round in 1..=rounds {
        let t = crate::bench::liggghts_throughput(grains, steps, Path::new("validation/scratch/bench"))?;
        let lammps = crate::bench::lammps_throughput(grains, steps, Path::new("validation/scratch/bench-lammps"));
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

/// `sablier bench liggghts-hopper`: LIGGGHTS and sablier on the same hopper ([`crate::bench::throughput_hopper`]),
/// `time` s of its settling from the same grains, on one process then on `processes` MPI processes,
/// one thread each, `rounds` times in turn; the ratio of the throughputs at each count. With
/// `rank_side`, this process is one of sablier's ranks under `mpirun` (started by the bench itself).
pub(crate) fn bench_liggghts_hopper(
    processes: usize,
    time: f64,
    d_over_r: f64,
    rounds: usize,
    rank_side: bool,
) -> Result<i32, Error> {
    let c = crate::bench::throughput_hopper(d_over_r)?;
    let inputs = crate::validate::hopper::hopper_inputs(&c)?;
    let steps = crate::bench::throughput_steps(&inputs, time)?;
    if rank_side {
        return rank_side_loop(&inputs, steps);
    }
    if rounds == 0 {
        return Err(Error::invalid("--rounds", 0, "an integer >= 1"));
    }
    if processes < 2 {
        return Err(Error::invalid("--processes", processes, "at least 2 (the first measurement is one process)"));
    }
    if !cfg!(feature = "mpi") {
        return Err(Error::invalid(
            "--processes",
            processes,
            "a sablier built with MPI for sablier's ranks: apt-get install -y libopenmpi-dev openmpi-bin libclang-dev; \
             cargo build --release --features mpi",
        ));
    }
    let exe = std::env::current_exe().map_err(|e| Error::Io { path: "current executable".into(), source: e })?;
    let grains = inputs.initial.len();
    let work = grains as f64 * steps as f64;
    println!(
        "bench liggghts-hopper: {} ({grains} grains, Θ = 60°, D = {d_over_r}R, hertz tangential history, Verlet), \
         {steps} steps of {:.4e} s ({time} s of settling from the fill), one thread a process; {}",
        c.name,
        inputs.dt,
        machine()
    );
    println!(
        "| round | processes | LIGGGHTS loop (s) | LIGGGHTS grain-steps/s | sablier loop (s) | sablier grain-steps/s | sablier/LIGGGHTS | sablier bits |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let mut times: Vec<[f64; 4]> = Vec::new(); // LIGGGHTS 1, sablier 1, LIGGGHTS P, sablier P
    let mut version = String::new();
    let mut all_same = true;
    let mut splits = Vec::new();
    for round in 1..=rounds {
        let mut t = [0.0; 4];
        let mut reference = 0;
        for (k, p) in [1, processes].into_iter().enumerate() {
            let work_dir = Path::new("validation/scratch/bench-hopper").join(format!("p{p}"));
            let (lig, v) = crate::bench::liggghts_hopper_loop(&c, &inputs, steps, p, &work_dir)?;
            version = v;
            let (ours, hash) = if p == 1 {
                let (s, h) = crate::bench::sablier_hopper_single(&inputs, steps)?;
                reference = h;
                (s, h)
            } else {
                rank_side_child(&exe, p, time, d_over_r, round, &mut splits)?
            };
            let same = hash == reference;
            all_same &= same;
            t[2 * k] = lig;
            t[2 * k + 1] = ours;
            println!(
                "| {round} | {p} | {lig:.3} | {:.3e} | {ours:.3} | {:.3e} | {:.2} | {} |",
                work / lig,
                work / ours,
                lig / ours,
                if p == 1 {
                    "reference"
                } else if same {
                    "the same as one process"
                } else {
                    "DIFFERENT"
                }
            );
        }
        times.push(t);
    }
    let col = |k: usize| times.iter().map(|t| t[k]).collect::<Vec<f64>>();
    let ratio = |a: usize, b: usize| times.iter().map(|t| t[a] / t[b]).collect::<Vec<f64>>();
    println!("{version}");
    println!("sablier's ranks (s; `sablier ranks`' split):");
    for l in &splits {
        println!("  {l}");
    }
    println!(
        "medians over {rounds} rounds: sablier/LIGGGHTS {:.2} on 1 process, **{:.2} on {processes}**; speed-up from 1 to \
         {processes} processes: LIGGGHTS {:.2}, sablier {:.2} (loop times {:.3}/{:.3} s and {:.3}/{:.3} s)",
        median(ratio(0, 1)),
        median(ratio(2, 3)),
        median(ratio(0, 2)),
        median(ratio(1, 3)),
        median(col(0)),
        median(col(2)),
        median(col(1)),
        median(col(3)),
    );
    Ok(if all_same { 0 } else { 1 })
}

/// The line a rank-side child prints on rank 0: its wall time (s) and its grains' hash.
const RANK_SIDE: &str = "rank-side loop";

/// sablier's side on `processes` MPI processes: this binary under `mpirun`, its time and hash.
/// Its ranks' time split lines (`sablier ranks`' form, with the round) go to `splits`.
fn rank_side_child(
    exe: &Path,
    processes: usize,
    time: f64,
    d_over_r: f64,
    round: usize,
    splits: &mut Vec<String>,
) -> Result<(f64, u64), Error> {
    let out = crate::validate::liggghts::mpirun(processes, exe)
        .args([
            "bench",
            "liggghts-hopper",
            "--rank-side",
            "--time",
            &time.to_string(),
            "--d-over-r",
            &d_over_r.to_string(),
        ])
        .output()
        .map_err(|e| Error::Io {
            path: "mpirun".into(),
            source: std::io::Error::new(e.kind(), format!("{e} (apt-get install -y openmpi-bin)")),
        })?;
    let text = String::from_utf8_lossy(&out.stdout);
    let mut lines: Vec<String> =
        text.lines().filter(|l| l.starts_with("rank ")).map(|l| format!("round {round}, {l}")).collect();
    lines.sort();
    splits.extend(lines);
    let parsed = text.lines().find_map(|l| {
        let rest = l.strip_prefix(RANK_SIDE)?;
        let mut w = rest.split_whitespace();
        Some((w.next()?.parse::<f64>().ok()?, w.next()?.parse::<u64>().ok()?))
    });
    parsed.ok_or_else(|| Error::Io {
        path: "mpirun".into(),
        source: std::io::Error::other(format!(
            "sablier's ranks printed no `{RANK_SIDE}` line (exit {:?}): {} {}",
            out.status.code(),
            text.lines().rev().take(3).collect::<Vec<_>>().join(" | "),
            String::from_utf8_lossy(&out.stderr).lines().rev().take(3).collect::<Vec<_>>().join(" | ")
        )),
    })
}

/// One of sablier's ranks under `mpirun`: the steps, then (rank 0) its time to the end of the
/// gathering and the hash.
fn rank_side_loop(inputs: &crate::validate::hopper::HopperInputs, steps: u64) -> Result<i32, Error> {
    #[cfg(feature = "mpi")]
    if let Some(mpi) = sablier::distributed::mpi::Mpi::start().filter(|m| sablier::distributed::Comm::size(m) > 1) {
        use sablier::distributed::Comm;
        let me = mpi.rank();
        rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build_global()
            .map_err(|e| Error::invalid("threads", 1, &format!("a thread count the system accepts ({e})")))?;
        let (wall, hash, cost, owned) = crate::bench::sablier_hopper_loop(inputs, steps, mpi)?;
        println!("{}", super::ranks::cost_line(me, owned, &cost, wall));
        if me == 0 {
            println!("{RANK_SIDE} {wall:.6} {hash}");
        }
        return Ok(0);
    }
    let _ = (inputs, steps);
    Err(Error::invalid("--rank-side", true, "a process of several under `mpirun`, in a build with `--features mpi`"))
}
