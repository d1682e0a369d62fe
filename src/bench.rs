//! The measurements behind `sablier bench`: threads, sizes, numerical stability and run time
//! against error. Each returns its table; the command prints it. Timings are ratios measured in
//! one process (variants alternated on the same state), never asserted in tests.
//!
//! Over 800 lines, and in the library: issue 21 (items 3 and 4) moves the benchmarks above the engine;
//! not yet done.

use crate::contact::{ContactLaw, LiggghtsHertzHistory, ThesisContact};
use crate::integrate::Integrator;
use crate::scene::{LawVisitor, Scene, SceneLaw};
use crate::testing::{head_on, packed_box};
use crate::{Error, Vec3, World};
use std::time::Instant;

use crate::sched::pool;

/// A packed box of `n` grains with the thesis law at dt = 1e-6 s, Gear-5, sorted by cell.
pub fn packed_world(n: usize) -> Result<World<ThesisContact>, Error> {
    let (p, walls) = packed_box(n, 1);
    let mut w =
        World::new(p, walls, ThesisContact::THESIS, Vec3::new(0.0, 0.0, -10.0), 1e-6, Integrator::default(), 1e-3)?;
    w.sort_grains = true;
    w.step()?;
    Ok(w)
}

/// One row of the threads table.
#[derive(Clone, Debug, PartialEq)]
pub struct ThreadsRow {
    /// Threads.
    pub threads: usize,
    /// Grain-steps per second.
    pub grain_steps_per_s: f64,
    /// Speed-up over one thread.
    pub speedup: f64,
    /// Parallel efficiency, speed-up over threads.
    pub efficiency: f64,
    /// Grain-steps per second of as many independent one-thread copies of the world, stepped at
    /// once (their sum): what the machine gives work that shares nothing, the ceiling of any
    /// scheme's speed-up (`None` for one thread).
    pub independent: Option<f64>,
    /// Final positions bitwise equal to the one-thread run's.
    pub identical: bool,
}

/// Throughput with 1, 2, ... `max_threads` threads on a packed box of `grains` (thesis law,
/// Gear-5): see [`threads_on`].
pub fn threads(grains: usize, steps: u64, rounds: usize, max_threads: usize) -> Result<Vec<ThreadsRow>, Error> {
    threads_on(&packed_world(grains)?, steps, rounds, max_threads)
}

/// Throughput with 1, 2, ... `max_threads` threads from the state `base`: `rounds` rounds of
/// `steps` steps per thread count, the counts alternating round by round so that a slow spell of
/// the machine falls on all of them; each count's rate is that of its median round (a round that a
/// neighbour's burst slowed does not move it). And whether every count ends with the same bits.
///
/// For each count `t > 1` the same rounds also step `t` independent copies of the world at once,
/// one thread each: on a machine whose cores share caches, memory or a host's time, their summed
/// rate is below `t` times the one-thread rate, and that shortfall is the machine's, not the
/// scheme's ([`ThreadsRow::independent`]).
pub fn threads_on<L: ContactLaw>(
    base: &World<L>,
    steps: u64,
    rounds: usize,
    max_threads: usize,
) -> Result<Vec<ThreadsRow>, Error> {
    let counts: Vec<usize> = (1..=max_threads.max(1)).collect();
    let pools: Vec<rayon::ThreadPool> = counts.iter().map(|&t| pool(t)).collect::<Result<_, _>>()?;
    let mut worlds: Vec<World<L>> = counts.iter().map(|_| base.clone()).collect();
    let singles: Vec<rayon::ThreadPool> = (0..max_threads.max(1)).map(|_| pool(1)).collect::<Result<_, _>>()?;
    let mut copies: Vec<World<L>> = singles.iter().map(|_| base.clone()).collect();
    let mut times = vec![Vec::new(); counts.len()];
    let mut together = vec![Vec::new(); counts.len()];
    let work = steps as f64 * base.particles.len() as f64;
    for _ in 0..rounds.max(1) {
        for (k, pool) in pools.iter().enumerate() {
            let w = &mut worlds[k];
            let start = Instant::now();
            pool.install(|| w.run_steps(steps))?;
            times[k].push(start.elapsed().as_secs_f64());
            let t = counts[k];
            if t > 1 {
                let rates = std::thread::scope(|scope| {
                    let runs: Vec<_> = copies[..t]
                        .iter_mut()
                        .zip(&singles)
                        .map(|(c, single)| {
                            scope.spawn(move || -> Result<f64, Error> {
                                let start = Instant::now();
                                single.install(|| c.run_steps(steps))?;
                                Ok(work / start.elapsed().as_secs_f64())
                            })
                        })
                        .collect();
                    runs.into_iter().map(|r| r.join().expect("a copy's thread ends")).collect::<Result<Vec<_>, _>>()
                })?;
                together[k].push(rates.iter().sum::<f64>());
            }
        }
    }
    let median = |t: &mut Vec<f64>| {
        t.sort_by(f64::total_cmp);
        t[t.len() / 2]
    };
    let time: Vec<f64> = times.iter_mut().map(median).collect();
    let reference = worlds[0].particles.clone();
    let same = |w: &World<L>| {
        w.particles.id == reference.id
            && w.particles
                .position
                .iter()
                .zip(&reference.position)
                .all(|(a, b)| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()))
    };
    Ok(counts
        .iter()
        .enumerate()
        .map(|(k, &t)| ThreadsRow {
            threads: t,
            grain_steps_per_s: work / time[k],
            speedup: time[0] / time[k],
            efficiency: time[0] / time[k] / t as f64,
            independent: (!together[k].is_empty()).then(|| median(&mut together[k].clone())),
            identical: same(&worlds[k]),
        })
        .collect())
}

/// One row of the sizes table.
#[derive(Clone, Debug, PartialEq)]
pub struct SizeRow {
    /// Grains.
    pub grains: usize,
    /// Grain-steps per second.
    pub grain_steps_per_s: f64,
    /// Heap bytes per grain.
    pub bytes_per_grain: f64,
    /// Contacts per grain.
    pub contacts_per_grain: f64,
}

/// Throughput and memory per grain on packed boxes of each size in `sizes`, about `grain_steps`
/// grain-steps each, on the current thread pool.
pub fn sizes(sizes: &[usize], grain_steps: f64) -> Result<Vec<SizeRow>, Error> {
    sizes
        .iter()
        .map(|&n| {
            let mut w = packed_world(n)?;
            let steps = ((grain_steps / n as f64).ceil() as u64).max(5);
            let start = Instant::now();
            w.run_steps(steps)?;
            let t = start.elapsed().as_secs_f64();
            Ok(SizeRow {
                grains: n,
                grain_steps_per_s: steps as f64 * n as f64 / t,
                bytes_per_grain: w.heap_bytes() as f64 / n as f64,
                contacts_per_grain: w.contact_count() as f64 / n as f64,
            })
        })
        .collect()
}

/// A contact model of the stability and accuracy sweeps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Model {
    /// The thesis law (E = 1e8 Pa, A = 0.01 s: over-damped).
    Thesis,
    /// LIGGGHTS `hertz tangential history`, Y = 1.485e8 Pa, ν = 0.1, e = 0.5.
    Liggghts,
    /// The thesis law made stiff: E = 1e9 Pa.
    StiffThesis,
}

impl Model {
    /// All three.
    pub const ALL: [Model; 3] = [Model::Thesis, Model::Liggghts, Model::StiffThesis];

    /// Name for the tables.
    pub fn name(self) -> &'static str {
        match self {
            Model::Thesis => "thesis (E 1e8 Pa, A 0.01 s)",
            Model::Liggghts => "LIGGGHTS hertz (Y 1.485e8 Pa, e 0.5)",
            Model::StiffThesis => "thesis stiff (E 1e9 Pa)",
        }
    }

    fn scene(self, integrator: &str) -> Result<Scene, Error> {
        let mut sets = vec![format!("integration.integrator=\"{integrator}\"")];
        match self {
            Model::Thesis => {}
            Model::Liggghts => sets.extend([
                "model.kind=\"liggghts\"".to_string(),
                "model.young=1.485e8".into(),
                "model.poisson=0.1".into(),
                "model.restitution=0.5".into(),
                "model.friction=0.6".into(),
            ]),
            Model::StiffThesis => sets.push("model.e=1e9".into()),
        }
        Scene::default_small().with_overrides(&sets)
    }
}

/// A head-on grain-grain collision of two grains of the scene's mean radius at `speed` (m/s).
fn collide(scene: &Scene, dt: f64, speed: f64) -> Result<crate::testing::Collision, Error> {
    struct HeadOn<'a> {
        scene: &'a Scene,
        dt: f64,
        speed: f64,
        max: u64,
    }
    impl LawVisitor for HeadOn<'_> {
        type Output = Result<crate::testing::Collision, Error>;
        fn visit<L: SceneLaw>(self) -> Self::Output {
            let s = self.scene;
            let (law, _) = s.laws::<L>()?;
            let r = s.grains.radius;
            head_on(law, r, Some(r), s.grains.density, self.speed, self.dt, s.integrator(), self.max)
        }
    }
    let max = (20.0 * 1e-3 / dt) as u64 + 1000;
    scene.model.visit(HeadOn { scene, dt, speed, max })
}

/// One row of the stability table.
#[derive(Clone, Debug, PartialEq)]
pub struct StabilityRow {
    /// Model.
    pub model: Model,
    /// Integrator name.
    pub integrator: &'static str,
    /// Impact speed (m/s).
    pub speed: f64,
    /// The advice's stability limit for this integrator at the nominal impact speed (s).
    pub predicted: f64,
    /// The advice's limit when told this impact speed (`integration.impact_speed`) (s).
    pub predicted_at_speed: f64,
    /// Largest swept dt (s) whose restitution is within 0.01 of the converged one (the rebound
    /// speed within 1 % of the impact speed).
    pub accurate_to: Option<f64>,
    /// Smallest swept dt (s) at which the collision fails (restitution > 1, NaN, no end).
    pub fails_at: Option<f64>,
}

/// Factors of the predicted limit swept by [`stability`].
pub const STABILITY_FACTORS: [f64; 12] = [0.1, 0.25, 0.5, 0.75, 0.9, 1.0, 1.1, 1.25, 1.5, 2.0, 3.0, 5.0];

/// For each model and integrator, head-on collisions at the scene's impact speed and at 10 times
/// it, with dt swept over [`STABILITY_FACTORS`] times the advice's limit: where the restitution
/// leaves 0.01 of its converged value (dt = limit/200) and where the collision fails.
pub fn stability() -> Result<Vec<StabilityRow>, Error> {
    let mut rows = Vec::new();
    for model in Model::ALL {
        for integrator in ["gear5", "verlet"] {
            let scene = model.scene(integrator)?;
            let advice = scene.advice()?;
            let limit = advice.limit;
            for speed in [scene.integration.impact_speed, 10.0 * scene.integration.impact_speed] {
                let mut told = scene.clone();
                told.integration.impact_speed = speed;
                let predicted_at_speed = told.advice()?.limit;
                let converged = collide(&scene, limit / 200.0, speed)?.restitution;
                let mut accurate_to = None;
                let mut fails_at = None;
                for f in STABILITY_FACTORS {
                    let dt = f * limit;
                    match collide(&scene, dt, speed) {
                        Ok(c) if c.restitution.is_finite() && c.restitution <= 1.0 => {
                            if (c.restitution - converged).abs() <= 0.01 && fails_at.is_none() {
                                accurate_to = Some(dt);
                            }
                        }
                        _ => {
                            fails_at.get_or_insert(dt);
                        }
                    }
                }
                rows.push(StabilityRow {
                    model,
                    integrator,
                    speed,
                    predicted: limit,
                    predicted_at_speed,
                    accurate_to,
                    fails_at,
                });
            }
        }
    }
    Ok(rows)
}

/// One point of the work-precision diagram.
#[derive(Clone, Debug, PartialEq)]
pub struct AccuracyPoint {
    /// Model.
    pub model: Model,
    /// Integrator name.
    pub integrator: &'static str,
    /// Time step (s).
    pub dt: f64,
    /// Error of the restitution against the converged value, absolute: the error of the rebound
    /// speed over the impact speed (relative errors mean little for the thesis law's e ≈ 0.001).
    pub restitution_error: f64,
    /// Relative error of the contact duration against the converged value.
    pub duration_error: f64,
    /// Wall time to simulate 1 s of the 2,000-grain packed box with this integrator and dt (s):
    /// the measured cost of one step times 1/dt.
    pub cost_per_simulated_second: f64,
}

/// Time per step (s) of each integrator on the 2,000-grain packed box (thesis law), alternating.
pub fn step_costs() -> Result<[f64; 2], Error> {
    let g = packed_world(2000)?;
    let mut v = g.clone();
    v.integrator = Integrator::VelocityVerlet;
    let mut worlds = [g, v];
    let mut t = [0.0; 2];
    for _ in 0..3 {
        for (k, w) in worlds.iter_mut().enumerate() {
            let start = Instant::now();
            w.run_steps(300)?;
            t[k] += start.elapsed().as_secs_f64();
        }
    }
    Ok([t[0] / 900.0, t[1] / 900.0])
}

/// The work-precision sweep: for each model and integrator, dt = its own advised limit × 2^-k
/// (k = 0..10), the restitution and duration errors of a head-on collision at the impact speed
/// against Gear-5 at 1/1024 of its limit, and the cost per simulated second from [`step_costs`].
pub fn accuracy() -> Result<Vec<AccuracyPoint>, Error> {
    let costs = step_costs()?;
    let mut points = Vec::new();
    for model in Model::ALL {
        let reference_scene = model.scene("gear5")?;
        let limit = reference_scene.advice()?.limit;
        let speed = reference_scene.integration.impact_speed;
        let exact = collide(&reference_scene, limit / 1024.0, speed)?;
        for (k, integrator) in ["gear5", "verlet"].into_iter().enumerate() {
            let scene = model.scene(integrator)?;
            let own_limit = scene.advice()?.limit;
            for e in 0..11 {
                let dt = own_limit / f64::from(1u32 << e);
                if k == 0 && e == 10 {
                    continue; // Gear-5 at limit/1024 is the reference itself
                }
                let Ok(c) = collide(&scene, dt, speed) else { continue };
                points.push(AccuracyPoint {
                    model,
                    integrator,
                    dt,
                    restitution_error: (c.restitution - exact.restitution).abs(),
                    duration_error: ((c.duration - exact.duration) / exact.duration).abs(),
                    cost_per_simulated_second: costs[k] / dt,
                });
            }
        }
    }
    Ok(points)
}

/// For each model, the cheapest (integrator, dt) of `points` whose restitution and duration errors
/// are both within `target`.
pub fn cheapest(points: &[AccuracyPoint], model: Model, target: f64) -> Option<&AccuracyPoint> {
    points
        .iter()
        .filter(|p| p.model == model && p.restitution_error <= target && p.duration_error <= target)
        .min_by(|a, b| a.cost_per_simulated_second.total_cmp(&b.cost_per_simulated_second))
}

/// The LIGGGHTS deck of the throughput case: the packed box of [`packed_box`] with its six walls
/// as `primitive` planes, the `hertz tangential history` law of [`Model::Liggghts`], `fix
/// nve/sphere`, `steps` steps of `dt` (s), no gravity (the state stays packed), no output but the
/// loop time.
pub fn liggghts_box_input(top: f64, dt: f64, steps: u64, skin: f64) -> String {
    let mut x = String::from("# sablier bench liggghts: the packed box (written by sablier::bench)\n");
    x += "atom_style granular\natom_modify map array\nboundary f f f\nnewton off\ncommunicate single vel yes\nunits si\n";
    x += "read_data data.case\n";
    x += &format!("neighbor {skin:e} bin\nneigh_modify delay 0\n");
    x += "fix m1 all property/global youngsModulus peratomtype 1.485e8\n";
    x += "fix m2 all property/global poissonsRatio peratomtype 0.1\n";
    x += "fix m3 all property/global coefficientRestitution peratomtypepair 1 0.5\n";
    x += "fix m4 all property/global coefficientFriction peratomtypepair 1 0.6\n";
    x += "pair_style gran model hertz tangential history\npair_coeff * *\n";
    x += &format!("timestep {dt:e}\n");
    for (k, (axis, pos)) in [("x", 0.0), ("y", 0.0), ("z", 0.0), ("x", top), ("y", top), ("z", top)].iter().enumerate()
    {
        x += &format!("fix w{k} all wall/gran model hertz tangential history primitive type 1 {axis}plane {pos:e}\n");
    }
    x += "fix integr all nve/sphere\nthermo 100000\n";
    x += &format!("run {steps}\n");
    x
}

/// What the LIGGGHTS throughput comparison measured.
#[derive(Clone, Debug, PartialEq)]
pub struct PeerThroughput {
    /// Grains.
    pub grains: usize,
    /// Steps.
    pub steps: u64,
    /// LIGGGHTS grain-steps per second (its loop time, one process).
    pub liggghts: f64,
    /// Fraction of the LIGGGHTS loop time spent in its pair computation.
    pub liggghts_pair_fraction: f64,
    /// sablier grain-steps per second (one thread).
    pub sablier: f64,
    /// LIGGGHTS version line.
    pub version: String,
}

/// The packed box of the peer throughput cases in `workdir` (created): its grains, walls and the
/// position of its upper walls (m), with the data file `data.case` written for LIGGGHTS or LAMMPS.
fn peer_box(
    grains: usize,
    workdir: &std::path::Path,
) -> Result<(crate::Particles, Vec<crate::walls::Wall>, f64), Error> {
    let io = |e: std::io::Error| Error::Io { path: workdir.display().to_string(), source: e };
    std::fs::create_dir_all(workdir).map_err(io)?;
    let (p, walls) = packed_box(grains, 1);
    let top = match walls[3].shape {
        crate::walls::WallShape::Plane { point, .. } => point.x,
        _ => unreachable!("packed_box's fourth wall is the plane x = top"),
    };
    let data = crate::validate::hopper::hopper_data("bench", &p, 8000.0, Vec3::repeat(-0.01), Vec3::repeat(top + 0.01));
    std::fs::write(workdir.join("data.case"), data).map_err(io)?;
    Ok((p, walls, top))
}

/// Throughput of LIGGGHTS and of sablier on the same packed box of `grains` (same law, grains,
/// walls, time step 1e-5 s, velocity Verlet), one thread each, `steps` steps. Needs `liggghts`.
pub fn liggghts_throughput(grains: usize, steps: u64, workdir: &std::path::Path) -> Result<PeerThroughput, Error> {
    let io = |e: std::io::Error| Error::Io { path: workdir.display().to_string(), source: e };
    let (p, walls, top) = peer_box(grains, workdir)?;
    let dt = 1e-5;
    let skin = 1e-3;
    std::fs::write(workdir.join("in.case"), liggghts_box_input(top, dt, steps, skin)).map_err(io)?;
    let (text, version) = crate::validate::liggghts::invoke_liggghts(workdir)?;
    let loop_line = text.lines().find(|l| l.starts_with("Loop time of")).ok_or_else(|| Error::Io {
        path: workdir.join("log.liggghts").display().to_string(),
        source: std::io::Error::other(format!(
            "no loop time; LIGGGHTS said: {}",
            text.lines().rev().take(5).collect::<Vec<_>>().join(" | ")
        )),
    })?;
    let loop_time: f64 = loop_line.split_whitespace().nth(3).and_then(|v| v.parse().ok()).unwrap_or(f64::NAN);
    let pair: f64 = text
        .lines()
        .find(|l| l.starts_with("Pair  time"))
        .and_then(|l| l.split('=').nth(1)?.split_whitespace().next()?.parse().ok())
        .unwrap_or(f64::NAN);
    let law = LiggghtsHertzHistory::from_material(1.485e8, 0.1, 0.5, 0.6);
    let mut w = World::new(p, walls, law, Vec3::zeros(), dt, Integrator::VelocityVerlet, skin)?;
    w.sort_grains = true;
    let ours = pool(1)?.install(|| -> Result<f64, Error> {
        w.step()?;
        let start = Instant::now();
        w.run_steps(steps)?;
        Ok(start.elapsed().as_secs_f64())
    })?;
    let work = grains as f64 * steps as f64;
    Ok(PeerThroughput {
        grains,
        steps,
        liggghts: work / loop_time,
        liggghts_pair_fraction: pair / loop_time,
        sablier: work / ours,
        version,
    })
}

/// What skipping the orientation of spheres saves.
#[derive(Clone, Debug, PartialEq)]
pub struct SkipOrientation {
    /// Grain-steps per second without orientation (spheres, the default).
    pub without: f64,
    /// Grain-steps per second with quaternions integrated (as clumps or orientation output need).
    pub with: f64,
    /// Largest position difference between the two runs over the largest distance travelled.
    pub position_difference: f64,
    /// Largest angular-velocity difference over the largest angular velocity.
    pub spin_difference: f64,
}

/// The packed box of `grains` with and without orientation tracking, `steps` steps per round, 3
/// alternating rounds, on the current thread pool. With orientation, Gear-5 takes the predicted
/// angular velocity from the predicted quaternion (eq. 4.9) instead of its own Taylor series, so
/// the two agree to the integration error, not to the bit.
pub fn skip_orientation(grains: usize, steps: u64) -> Result<SkipOrientation, Error> {
    let plain = packed_world(grains)?;
    // The tracked world starts from the same grains with identity quaternions, initialised by its
    // own first step (a clone of the stepped world would carry uninitialised quaternion derivatives).
    let (mut p, walls) = packed_box(grains, 1);
    let n = p.len();
    let zero = crate::Quat::new(0.0, 0.0, 0.0, 0.0);
    p.orientation = Some(crate::particles::Orientation {
        q: vec![crate::Quat::identity(); n],
        q1: vec![zero; n],
        q2: vec![zero; n],
        q3: vec![zero; n],
        q4: vec![zero; n],
    });
    let mut tracked =
        World::new(p, walls, ThesisContact::THESIS, Vec3::new(0.0, 0.0, -10.0), 1e-6, Integrator::default(), 1e-3)?;
    tracked.sort_grains = true;
    tracked.step()?;
    let mut worlds = [plain, tracked];
    let mut t = [0.0; 2];
    for _ in 0..3 {
        for (k, w) in worlds.iter_mut().enumerate() {
            let start = Instant::now();
            w.run_steps(steps)?;
            t[k] += start.elapsed().as_secs_f64();
        }
    }
    let [a, b] = &worlds;
    let index: std::collections::HashMap<u32, usize> =
        b.particles.id.iter().enumerate().map(|(k, &i)| (i, k)).collect();
    let (mut dx, mut dw, mut wmax) = (0.0f64, 0.0f64, 0.0f64);
    for (k, id) in a.particles.id.iter().enumerate() {
        let j = index[id];
        dx = dx.max((a.particles.position[k] - b.particles.position[j]).norm());
        dw = dw.max((a.particles.omega[k] - b.particles.omega[j]).norm());
        wmax = wmax.max(a.particles.omega[k].norm());
    }
    let travel = a.particles.velocity.iter().map(|v| v.norm()).fold(0.0, f64::max) * a.time;
    let work = 3.0 * steps as f64 * grains as f64;
    Ok(SkipOrientation {
        without: work / t[0],
        with: work / t[1],
        position_difference: dx / travel.max(1e-300),
        spin_difference: dw / wmax.max(1e-300),
    })
}

/// The LAMMPS deck of the throughput case: the same packed box and walls with the classic
/// `pair_style gran/hertz/history` (Hertz with shear history; Kn = 4/3 Y* = 1e8 Pa gives the same
/// elastic force as our law, its damping and tangential constants are of the same cost but not the
/// same values: a throughput comparison, not a validation), `fix nve/sphere`, no gravity.
pub fn lammps_box_input(top: f64, dt: f64, steps: u64, skin: f64) -> String {
    let mut x = String::from("# sablier bench liggghts: the packed box for LAMMPS (written by sablier::bench)\n");
    x += "atom_style sphere\natom_modify map array\nboundary f f f\nnewton off\ncomm_modify vel yes\nunits si\n";
    x += "read_data data.case\n";
    x += &format!("neighbor {skin:e} bin\nneigh_modify delay 0\n");
    let coeffs = "1e8 NULL 5e4 NULL 0.6 1";
    x += &format!("pair_style gran/hertz/history {coeffs}\npair_coeff * *\n");
    x += &format!("timestep {dt:e}\n");
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        x += &format!("fix w{k} all wall/gran hertz/history {coeffs} {axis}plane 0.0 {top:e}\n");
    }
    x += "fix integr all nve/sphere\nthermo 100000\n";
    x += &format!("run {steps}\n");
    x
}

/// LAMMPS' grain-steps per second on the packed box (one process), if `lmp` runs; its version line.
pub fn lammps_throughput(grains: usize, steps: u64, workdir: &std::path::Path) -> Result<(f64, String), Error> {
    let io = |e: std::io::Error| Error::Io { path: workdir.display().to_string(), source: e };
    let (_, _, top) = peer_box(grains, workdir)?;
    std::fs::write(workdir.join("in.case"), lammps_box_input(top, 1e-5, steps, 1e-3)).map_err(io)?;
    let text = crate::validate::liggghts::invoke_peer("lmp", "log.lammps", "apt-get install -y lammps", workdir)?;
    let version =
        text.lines().find(|l| l.starts_with("LAMMPS (")).unwrap_or("LAMMPS (version not printed)").trim().to_string();
    let loop_time: f64 = text
        .lines()
        .find(|l| l.starts_with("Loop time of"))
        .and_then(|l| l.split_whitespace().nth(3)?.parse().ok())
        .ok_or_else(|| Error::Io {
            path: workdir.join("log.lammps").display().to_string(),
            source: std::io::Error::other(format!(
                "no loop time; LAMMPS said: {}",
                text.lines().rev().take(5).collect::<Vec<_>>().join(" | ")
            )),
        })?;
    Ok((grains as f64 * steps as f64 / loop_time, version))
}

/// What a long torque-free run of a rigid body keeps.
#[derive(Clone, Debug, PartialEq)]
pub struct LongRun {
    /// Steps.
    pub steps: u64,
    /// Relative change of the kinetic energy.
    pub energy_drift: f64,
    /// Relative change of the world-frame angular momentum.
    pub momentum_drift: f64,
    /// Largest | |q| − 1 | seen.
    pub norm_error: f64,
}

/// `steps` steps of Gear-5 (dt = 1e-4 s) of the asymmetric L-shaped three-sphere clump of the
/// analytic tests, torque-free, spun near its intermediate axis at 10 rad/s (it flips every 3.2 s):
/// drift of energy and angular momentum, and the quaternion norm (renormalised each step).
pub fn long_rigid_body(steps: u64) -> Result<LongRun, Error> {
    use crate::integrate::{GearCoefficients, gear5};
    let r = 5e-3;
    let t = crate::clump::ClumpTemplate::new(
        vec![Vec3::zeros(), Vec3::new(2.0 * r, 0.0, 0.0), Vec3::new(0.0, 3.0 * r, 0.0)],
        vec![r, 0.8 * r, 0.6 * r],
    )?;
    let b = t.rigid_body(8000.0)?;
    let mut p = crate::Particles::new(true);
    p.push_body(
        Vec3::zeros(),
        Vec3::zeros(),
        Vec3::new(0.02, 10.0, 0.05),
        2.0 * r,
        b.mass,
        b.principal_moments,
        crate::Quat::identity(),
    );
    gear5::initialise_accelerations(&mut p, Vec3::zeros());
    let c = GearCoefficients::VELOCITY_DEPENDENT;
    let (l0, e0) = (p.spin_angular_momentum(0), p.kinetic_energy());
    let mut norm_error: f64 = 0.0;
    for _ in 0..steps {
        gear5::predict(&mut p, 1e-4);
        gear5::correct(&mut p, &c, Vec3::zeros(), 1e-4);
        let q = p.orientation.as_ref().map_or(1.0, |o| o.q[0].norm());
        norm_error = norm_error.max((q - 1.0).abs());
    }
    Ok(LongRun {
        steps,
        energy_drift: (p.kinetic_energy() - e0).abs() / e0,
        momentum_drift: (p.spin_angular_momentum(0) - l0).norm() / l0.norm(),
        norm_error,
    })
}

/// One run of the hopper work-precision sweep ([`hopper_accuracy`]).
#[derive(Clone, Debug, PartialEq)]
pub struct HopperPoint {
    /// `"gear5"` or `"verlet"`.
    pub integrator: &'static str,
    /// Time step (s).
    pub dt: f64,
    /// `dt` over the integrator's own stability limit (the advice, [`crate::stability`]).
    pub dt_over_limit: f64,
    /// Steps run (fill, settling and discharge).
    pub steps: u64,
    /// Wall time of the run (s).
    pub wall_seconds: f64,
    /// Steady discharge rate and its block-averaged standard error (kg/s); NaN if it diverged.
    pub rate: f64,
    /// See `rate`.
    pub rate_error: f64,
    /// (ρ (m), centre speed v_c (m/s), its standard error) per profile window (thesis 5.2);
    /// windows with fewer than 20 grain samples are NaN (the centre windows hold about one grain
    /// per snapshot in this small hopper).
    pub v_c: Vec<(f64, f64, f64)>,
    /// The same for the wall speed v_w.
    pub v_w: Vec<(f64, f64, f64)>,
    /// Why the run stopped early, if it did (a divergence).
    pub failure: Option<String>,
}

/// The hopper work-precision sweep: the built-in scene (2,000 grains, Θ = 60°, D = 8R, thesis law;
/// 0.3 s settling at most, `discharge` s of discharge after a 0.15 s transient, reinsertion) run in
/// full for each (integrator, dt / its own limit) of `cases`, the same seed each time. Returns the
/// discharge rate, v_c(ρ) every 2 mm (6 mm windows, every 5 ms of the steady discharge) and the wall
/// time of each run. `progress` is called after each run.
pub fn hopper_accuracy(
    cases: &[(crate::scene::IntegratorKind, f64)],
    discharge: f64,
    mut progress: impl FnMut(&HopperPoint),
) -> Result<Vec<HopperPoint>, Error> {
    use crate::measure::profiles::Profiles;
    use crate::measure::wallpath::WallPath;
    use crate::run::{Phase, Run};
    let mut out = Vec::new();
    for &(kind, factor) in cases {
        let mut scene = Scene::default_small();
        scene.discharge.duration = discharge;
        scene.integration.integrator = kind;
        scene.output.snapshot_interval = 0.0;
        scene.output.vtk_interval = 0.0;
        scene.output.checkpoint_interval = 0.0;
        let limit = scene.advice()?.limit;
        let dt = factor * limit;
        let start = Instant::now();
        let mut run = Run::<ThesisContact>::new(scene, dt)?;
        let c = run.container.clone();
        let r = run.scene.grains.radius;
        let mut prof = Profiles::new(WallPath::of(&c), 6e-3, 2e-3, c.z_cone_top);
        let every = (0.005 / dt).round().max(1.0) as u64;
        let mut failure = None;
        while !run.finished() {
            if let Err(e) = run.step() {
                failure = Some(e.to_string());
                break;
            }
            let steady = run
                .open_step
                .is_some_and(|s| (run.world.step_count - s) as f64 * dt >= run.scene.discharge.transient - 1e-12);
            if run.phase == Phase::Discharging && steady && run.world.step_count % every == 0 {
                let p = &run.world.particles;
                let keep: Vec<usize> = (0..p.len()).filter(|&i| p.position[i].z > c.z_orifice).collect();
                prof.add(
                    &keep.iter().map(|&i| p.position[i]).collect::<Vec<_>>(),
                    &keep.iter().map(|&i| p.velocity[i]).collect::<Vec<_>>(),
                );
            }
        }
        let wall_seconds = start.elapsed().as_secs_f64();
        let (rate, rate_error) = match (failure.is_none(), run.steady_rate()) {
            (true, Some(s)) => (s.mass_rate, s.mass_rate_error),
            _ => (f64::NAN, f64::NAN),
        };
        let lo = c.orifice_radius / c.theta.cos() + 2.0 * r;
        let points: Vec<_> = prof.points().into_iter().filter(|q| q.rho >= lo).collect();
        let v_c = points
            .iter()
            .map(|q| if q.n_c >= 20 { (q.rho, q.v_c, q.v_c_err) } else { (q.rho, f64::NAN, f64::NAN) })
            .collect();
        let v_w = points
            .iter()
            .map(|q| if q.n_w >= 20 { (q.rho, q.v_w, q.v_w_err) } else { (q.rho, f64::NAN, f64::NAN) })
            .collect();
        let point = HopperPoint {
            integrator: match kind {
                crate::scene::IntegratorKind::Verlet => "verlet",
                _ => "gear5",
            },
            dt,
            dt_over_limit: factor,
            steps: run.world.step_count,
            wall_seconds,
            rate,
            rate_error,
            v_c,
            v_w,
            failure,
        };
        progress(&point);
        out.push(point);
    }
    Ok(out)
}

/// The difference of profile `a` (ρ, v, error per window, as [`HopperPoint::v_c`]) from
/// `reference` over the windows both have: the mean of |v − v_ref| / v_ref, the mean of the combined
/// standard error over v_ref (the noise that difference is to be read against), and the number of
/// windows.
pub fn profile_difference(a: &[(f64, f64, f64)], reference: &[(f64, f64, f64)]) -> (f64, f64, usize) {
    let (mut dev, mut noise, mut n) = (0.0, 0.0, 0usize);
    for (p, q) in a.iter().zip(reference) {
        if p.1.is_finite() && q.1.is_finite() && q.1 > 0.0 && (p.0 - q.0).abs() < 1e-9 {
            dev += (p.1 - q.1).abs() / q.1;
            noise += p.2.hypot(q.2) / q.1;
            n += 1;
        }
    }
    if n == 0 { (f64::NAN, f64::NAN, 0) } else { (dev / n as f64, noise / n as f64, n) }
}

/// Rebuilding the neighbour list only when the skin is used up against rebuilding it at every
/// step ([`skip_rebuild`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SkipRebuild {
    /// Grain-steps per second rebuilding every step.
    pub every_step: f64,
    /// Grain-steps per second rebuilding when a grain has moved half the skin.
    pub when_needed: f64,
    /// Rebuilds in the second variant over its steps.
    pub rebuilds: u64,
    /// Steps run per variant.
    pub steps: u64,
    /// Whether the final positions and velocities are bitwise equal.
    pub identical: bool,
}

/// The packed box of `grains` (unsorted, so the grain order is the same in both) run `steps` steps
/// per round, 3 alternating rounds, rebuilding the neighbour list at every step and only when
/// needed. Candidates that do not touch add zero force, so the results are the same bits.
pub fn skip_rebuild(grains: usize, steps: u64) -> Result<SkipRebuild, Error> {
    let mut base = packed_world(grains)?;
    base.sort_grains = false;
    base.neighbours.stale = true;
    base.step()?;
    let mut worlds = [base.clone(), base];
    let builds0 = worlds[1].neighbours.builds;
    let mut t = [0.0; 2];
    for _ in 0..3 {
        for (k, w) in worlds.iter_mut().enumerate() {
            let start = Instant::now();
            rayon::scope(|_| -> Result<(), Error> {
                for _ in 0..steps {
                    if k == 0 {
                        w.neighbours.stale = true;
                    }
                    w.step()?;
                }
                Ok(())
            })?;
            t[k] += start.elapsed().as_secs_f64();
        }
    }
    let bits = |w: &World<ThesisContact>| -> Vec<u64> {
        let p = &w.particles;
        p.position.iter().chain(&p.velocity).flat_map(|v| [v.x, v.y, v.z]).map(f64::to_bits).collect()
    };
    let work = 3.0 * steps as f64 * grains as f64;
    Ok(SkipRebuild {
        every_step: work / t[0],
        when_needed: work / t[1],
        rebuilds: worlds[1].neighbours.builds - builds0,
        steps: 3 * steps,
        identical: bits(&worlds[0]) == bits(&worlds[1]),
    })
}

/// A saving measured by [`skip_pair`]: two worlds from one state, one doing the work a scene may
/// skip and one skipping it.
#[derive(Clone, Debug, PartialEq)]
pub struct Skip {
    /// Grain-steps per second doing the work.
    pub doing: f64,
    /// Grain-steps per second skipping it.
    pub skipping: f64,
    /// Steps run per variant.
    pub steps: u64,
    /// Whether the final positions, velocities and angular velocities are equal (`==`, which
    /// takes −0 for +0: adding a zero force can only turn one into the other).
    pub identical: bool,
}

/// Run `doing` and `skipping` (two copies of one state) `steps` steps per round, 3 alternating
/// rounds, on the current thread pool; their throughput and whether they end equal.
pub fn skip_pair<L: crate::contact::ContactLaw>(
    mut doing: World<L>,
    mut skipping: World<L>,
    steps: u64,
) -> Result<Skip, Error> {
    let grains = doing.particles.len();
    let mut t = [0.0; 2];
    for _ in 0..3 {
        for (k, w) in [&mut doing, &mut skipping].into_iter().enumerate() {
            let start = Instant::now();
            w.run_steps(steps)?;
            t[k] += start.elapsed().as_secs_f64();
        }
    }
    let state = |w: &World<L>| -> Vec<f64> {
        let p = &w.particles;
        p.position.iter().chain(&p.velocity).chain(&p.omega).flat_map(|v| [v.x, v.y, v.z]).collect()
    };
    let work = 3.0 * steps as f64 * grains as f64;
    Ok(Skip {
        doing: work / t[0],
        skipping: work / t[1],
        steps: 3 * steps,
        identical: state(&doing) == state(&skipping),
    })
}

/// Grains far from every wall test no wall: the wall candidate list (gap below the skin) against
/// testing every grain against every wall, on the packed box of `grains` (six plane walls).
pub fn skip_walls(grains: usize, steps: u64) -> Result<Skip, Error> {
    let skipping = packed_world(grains)?;
    let mut doing = skipping.clone();
    doing.neighbours.all_wall_candidates = true;
    doing.neighbours.stale = true;
    skip_pair(doing, skipping, steps)
}

/// Frictionless contacts carry no history: Hertz without friction on the packed box of `grains`,
/// its history arrays empty (the default for a law without history) against kept and carried
/// through every rebuild as a law with friction would. The packed box is loosened (grains at 1
/// m/s) so that the neighbour list is rebuilt often, which is where a history costs.
pub fn skip_history(grains: usize, steps: u64) -> Result<(Skip, f64), Error> {
    let (mut p, walls) = packed_box(grains, 1);
    for v in &mut p.velocity {
        *v *= 10.0;
    }
    let law = crate::contact::HertzFrictionless { e: crate::contact::HertzCoefficient(1e8) };
    let mut skipping = World::new(p, walls, law, Vec3::zeros(), 1e-6, Integrator::VelocityVerlet, 1e-4)?;
    skipping.sort_grains = true;
    skipping.step()?;
    let mut doing = skipping.clone();
    doing.neighbours.keep_history = true;
    doing.neighbours.stale = true;
    doing.step()?;
    skipping.neighbours.stale = true;
    skipping.step()?;
    let bytes = (doing.heap_bytes() as f64 - skipping.heap_bytes() as f64) / grains as f64;
    Ok((skip_pair(doing, skipping, steps)?, bytes))
}

/// Observers not asked for cost nothing: the per-contact forces kept at every step for a
/// grain-contact output (`output.grain_contacts`) against not kept, on one thread.
pub fn skip_pair_forces(grains: usize, steps: u64) -> Result<Skip, Error> {
    let skipping = packed_world(grains)?;
    let mut doing = skipping.clone();
    doing.keep_pair_forces = true;
    pool(1)?.install(|| skip_pair(doing, skipping, steps))
}

/// The AVX2 copies of the contact sweeps (same bits) against the SSE2 baseline, on the packed box
/// of `grains`: `doing` is the baseline, `skipping` the AVX2 copy. `None` without AVX2.
pub fn skip_avx2(grains: usize, steps: u64) -> Result<Option<Skip>, Error> {
    crate::world::set_avx2(true);
    if !crate::world::uses_avx2() {
        return Ok(None);
    }
    let mut worlds = [packed_world(grains)?, packed_world(grains)?];
    let mut t = [0.0; 2];
    for _ in 0..3 {
        for (k, w) in worlds.iter_mut().enumerate() {
            crate::world::set_avx2(k == 1);
            let start = Instant::now();
            w.run_steps(steps)?;
            t[k] += start.elapsed().as_secs_f64();
        }
    }
    crate::world::set_avx2(true);
    let bits = |w: &World<ThesisContact>| -> Vec<u64> {
        let p = &w.particles;
        p.position.iter().chain(&p.velocity).flat_map(|v| [v.x, v.y, v.z]).map(f64::to_bits).collect()
    };
    let work = 3.0 * steps as f64 * grains as f64;
    Ok(Some(Skip {
        doing: work / t[0],
        skipping: work / t[1],
        steps: 3 * steps,
        identical: bits(&worlds[0]) == bits(&worlds[1]),
    }))
}
