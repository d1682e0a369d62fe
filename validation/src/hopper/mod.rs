//! Case families 3-5 of the LIGGGHTS harness: **a hopper packing settling** with the orifice
//! closed, then **its discharge**, in both codes from the same initial grains, and the **run time**
//! of both.
//!
//! Protocol, identical in both codes: our random sequential fill of `grains` grains (positions,
//! radii, small random velocities) in the conical hopper (Θ = 60°, orifice D, the LIGGGHTS
//! `hertz tangential history` law with Y = 1.485e8 Pa, ν = 0.1, e = 0.5, μ = 0.6, our time step
//! advice, velocity Verlet); settle for a fixed time `settle` with the orifice closed; open it
//! (LIGGGHTS: `unfix` the plate wall) and discharge for `discharge` without reinsertion. Every
//! `FRAME` seconds both write the grains (LIGGGHTS: `dump custom`); every quantity is then computed
//! by the same code here from those frames:
//!
//! - settling (case 3): the kinetic energy (translation and rotation) every frame, the packing
//!   fraction at the end (the bulk between 4R above the orifice and 4R below the surface), the
//!   normal force of the cone on the grains in `BANDS` height bands (the wall pressure profile),
//!   and the weight carried by the plate (Janssen);
//! - discharge (case 4): the grains above the counting plane (2R below the orifice) at every
//!   frame, from which the steady rate and its block-averaged error; v_c(ρ), v_w(ρ), I_LMF(ρ)
//!   from [`Profiles`] over the frames after the transient, and their power-law exponents;
//! - run time (case 5): LIGGGHTS' loop time and ours, one thread each.
//!
//! Walls: in LIGGGHTS the cone is an STL mesh that we write ([`MESH_SEGMENTS`] azimuthal segments:
//! the chord sag r (1 − cos(π/n)) is 0.24 µm at r = 0.1 m), the plate a `primitive zplane`
//! and the guard above the rim a `primitive zcylinder` (LIGGGHTS takes one mesh wall fix; its
//! cylinder is infinite where ours starts at the rim, which the settled packing never reaches). In
//! sablier they are analytic walls, and the orifice edge is our virtual grain of radius R/2 where
//! LIGGGHTS has the mesh's edge. That edge and the faceting are the model differences here.
//!
//! Over 800 lines, and in the library: issue 21 (items 3 and 4) splits the harness and moves it above
//! the engine; not yet done.

use sablier::contact::LiggghtsHertzHistory;
use sablier::measure::fit;
use sablier::measure::profiles::{ProfilePoint, Profiles};
use sablier::measure::wallpath::WallPath;
use sablier::run::Run;
use sablier::scene::{Container, Scene};
use sablier::{Error, Particles, Vec3, World};
use std::fmt::Write as _;
use std::path::Path;

/// Interval between frames (s) in both codes: the thesis' sampling interval.
pub const FRAME: f64 = 0.005;
/// Height bands of the wall pressure profile.
pub const BANDS: usize = 5;
/// Azimuthal segments of the cone mesh. With 720 the facets' sag (1 µm at r = 0.1 m, against wall
/// overlaps of tens of µm in the first impacts) lowered LIGGGHTS' kinetic energy at t = 0.05 s by
/// 1.8e-3 relative to ours; with 1440 the two agree to 1.5e-5 (measured on the D = 8R case,
/// 2026-12-12). 2880 segments make LIGGGHTS 3.8 abort while setting up the mesh.
pub const MESH_SEGMENTS: usize = 1440;

/// The faceting error left with [`MESH_SEGMENTS`], relative: the sag scales as n⁻², so a quarter of
/// the 1.8e-3 measured at 720 segments, rounded up. Added to the tolerance of the settling rows.
pub const FACETING: f64 = 5e-4;

/// Our settling realisations per case (the main run and 4 shifted ones).
pub const REALISATIONS: usize = 5;

/// The two-sided 99 % quantile of Student's t with `REALISATIONS − 1` = 4 degrees of freedom: the
/// scatter of 5 realisations is itself uncertain, so 3σ would be a 90 % bound.
pub const T99_4DOF: f64 = 4.604;

/// The same quantile with a Bonferroni correction for the 13 settling rows of a case tested
/// jointly (two-sided α = 0.01/13 per row): t = 9.219 with 4 degrees of freedom. A test that asserts
/// every row of a case at once uses this bound; the table's per-row verdicts use [`T99_4DOF`]
/// (so about 1 row in 100 is expected outside by chance).
#[cfg_attr(not(test), allow(dead_code))] // the tests assert the rows jointly, the CLI row by row
pub const T99_4DOF_FAMILY13: f64 = 9.219;
/// Discharge time after the opening excluded from the rate and the profiles (s).
pub const TRANSIENT: f64 = 0.3;

/// One hopper case.
#[derive(Clone, Debug, PartialEq)]
pub struct HopperCase {
    /// Case name (the row key in the reference table).
    pub name: String,
    /// Orifice diameter over the mean grain radius, D/R.
    pub d_over_r: f64,
    /// Number of grains.
    pub grains: usize,
    /// Settling time with the orifice closed (s).
    pub settle: f64,
    /// Discharge time (s).
    pub discharge: f64,
}

/// The hopper cases of the issue: Θ = 60°, D = 8R and 12R with 3,000 grains, D = 16R with 6,000
/// (3,000 empty that hopper in 1.35 s, and the last part of a shorter window is not stationary);
/// 0.5 s of settling and 1.5 s of discharge (1.2 s steady) each.
pub fn hopper_cases() -> Vec<HopperCase> {
    [(8.0, 3000), (12.0, 3000), (16.0, 6000)]
        .iter()
        .map(|&(d, grains)| HopperCase {
            name: format!("hopper_d{d}r"),
            d_over_r: d,
            grains,
            settle: 0.5,
            discharge: 1.5,
        })
        .collect()
}

/// The scene of a case (the LIGGGHTS law, velocity Verlet, random fill; the fixed settling time is
/// imposed by [`run_sablier_hopper`], not by the scene's energy criterion).
pub fn scene(c: &HopperCase) -> Result<Scene, Error> {
    let text = format!(
        "name = \"{}\"\nseed = 1\ngravity = 10.0\n\
         [grains]\ncount = {}\nradius = 5e-3\nradius_tolerance = 0.05\ndensity = 8000.0\n\
         [geometry]\nkind = \"hopper\"\ntheta_deg = 60.0\norifice_diameter = {:e}\n\
         [model]\nkind = \"liggghts\"\nyoung = 1.485e8\npoisson = 0.1\nrestitution = 0.5\nfriction = 0.6\n\
         [integration]\nintegrator = \"verlet\"\nsort_grains = true\n\
         [fill]\nmethod = \"random\"\n",
        c.name,
        c.grains,
        c.d_over_r * 5e-3
    );
    Scene::from_toml_str(&text, &format!("hopper case {}", c.name))
}

/// One frame: time (s) and, per grain, id, radius (m), position (m), velocity (m/s), angular
/// velocity (rad/s).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Frame {
    /// Time since the start (s).
    pub time: f64,
    /// Grain ids.
    pub id: Vec<u32>,
    /// Radii (m).
    pub radius: Vec<f64>,
    /// Centres (m).
    pub position: Vec<Vec3>,
    /// Velocities (m/s).
    pub velocity: Vec<Vec3>,
    /// Angular velocities (rad/s).
    pub omega: Vec<Vec3>,
}

impl Frame {
    fn of(p: &Particles, time: f64) -> Self {
        Self {
            time,
            id: p.id.clone(),
            radius: p.radius.clone(),
            position: p.position.clone(),
            velocity: p.velocity.clone(),
            omega: p.omega.clone(),
        }
    }

    /// Kinetic energy, translation and rotation, of solid spheres of density `density` (J).
    pub fn kinetic_energy(&self, density: f64) -> f64 {
        (0..self.id.len())
            .map(|i| {
                let m = density * 4.0 / 3.0 * std::f64::consts::PI * self.radius[i].powi(3);
                0.5 * m * self.velocity[i].norm_squared()
                    + 0.5 * 0.4 * m * self.radius[i].powi(2) * self.omega[i].norm_squared()
            })
            .sum()
    }
}

/// What the end of the settling yields besides the frames: per grain (same order as the last
/// settling frame) the force of the cone (with its edge) and of the plate on it (N).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WallLoad {
    /// Cone force on each grain (N).
    pub cone: Vec<Vec3>,
    /// Plate force on each grain (N).
    pub plate: Vec<Vec3>,
}

/// Everything one code produced for a case.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HopperRecord {
    /// Frames of the settling, every [`FRAME`] from the start (the first at t = FRAME).
    pub settling: Vec<Frame>,
    /// Wall forces on the grains of the last settling frame.
    pub load: WallLoad,
    /// Frames of the discharge, every [`FRAME`] after the opening.
    pub discharge: Vec<Frame>,
    /// Wall time of the time loop (s).
    pub loop_time: f64,
    /// Grain-steps done.
    pub grain_steps: f64,
}

/// Steps of `dt` (s) in `t` (s), rounded.
fn steps(t: f64, dt: f64) -> u64 {
    (t / dt).round() as u64
}

/// The time step of a case (s): the scene's advice rounded down to a whole fraction of [`FRAME`],
/// so that frames, the end of the settling and the end of the discharge fall on steps.
pub fn case_dt(scene: &Scene) -> Result<f64, Error> {
    Ok(FRAME / (FRAME / scene.time_step()?).ceil())
}

/// Run a case in sablier, as [`run_liggghts_hopper`] runs it in LIGGGHTS.
pub fn run_sablier_hopper(c: &HopperCase) -> Result<HopperRecord, Error> {
    let scene = scene(c)?;
    let dt = case_dt(&scene)?;
    let container = scene.container();
    let plane = container.z_orifice - scene.reinsert_below();
    let mut world: World<LiggghtsHertzHistory> = Run::new(scene.clone(), dt)?.world;
    let every = steps(FRAME, dt);
    let start = std::time::Instant::now();
    let mut rec = settle(&mut world, c, dt)?;
    let mut grain_steps = steps(c.settle, dt) as f64 * world.particles.len() as f64;
    world.set_wall_enabled("plate", false)?;
    for k in 1..=steps(c.discharge, dt) {
        world.step()?;
        grain_steps += world.particles.len() as f64;
        if k % every == 0 {
            rec.discharge.push(Frame::of(&world.particles, world.time));
            // As LIGGGHTS loses the grains that leave its box (2R below the orifice plus a margin).
            let gone: Vec<bool> =
                world.particles.position.iter().map(|x| x.z < plane - 4.0 * scene.grains.radius).collect();
            if gone.iter().any(|&g| g) {
                world.remove_grains(&gone);
            }
        }
    }
    rec.loop_time = start.elapsed().as_secs_f64();
    rec.grain_steps = grain_steps;
    Ok(rec)
}

/// The settling phase of a case (the orifice closed): a frame every [`FRAME`], and the wall loads at
/// its end.
fn settle(world: &mut World<LiggghtsHertzHistory>, c: &HopperCase, dt: f64) -> Result<HopperRecord, Error> {
    let every = steps(FRAME, dt);
    let mut rec = HopperRecord::default();
    for k in 1..=steps(c.settle, dt) {
        world.step()?;
        if k % every == 0 {
            rec.settling.push(Frame::of(&world.particles, world.time));
        }
    }
    rec.load = sablier_load(world);
    Ok(rec)
}

/// The cone (with edge) and plate forces on each grain at the last force evaluation.
fn sablier_load(world: &World<LiggghtsHertzHistory>) -> WallLoad {
    let n = world.particles.len();
    let mut load = WallLoad { cone: vec![Vec3::zeros(); n], plate: vec![Vec3::zeros(); n] };
    let index: std::collections::HashMap<u32, usize> =
        world.particles.id.iter().enumerate().map(|(k, &id)| (id, k)).collect();
    for c in world.wall_contacts() {
        let k = index[&c.a];
        match world.walls[c.b as usize].name.as_str() {
            "cone" | "edge" => load.cone[k] -= c.force,
            "plate" => load.plate[k] -= c.force,
            _ => {}
        }
    }
    load
}

/// An ASCII STL of the surface of revolution through the rings `(r, z)` (m), `segments` azimuthal
/// segments, normals towards the axis and up (into a hopper's interior).
pub fn revolution_stl(name: &str, rings: &[(f64, f64)], segments: usize) -> String {
    let mut s = format!("solid {name}\n");
    let point = |(r, z): (f64, f64), k: usize| {
        let a = std::f64::consts::TAU * k as f64 / segments as f64;
        Vec3::new(r * a.cos(), r * a.sin(), z)
    };
    let mut facet = |a: Vec3, b: Vec3, c: Vec3| {
        let n = (b - a).cross(&(c - a)).normalize();
        let _ = writeln!(s, "facet normal {:e} {:e} {:e}\n outer loop", n.x, n.y, n.z);
        for v in [a, b, c] {
            let _ = writeln!(s, "  vertex {:.12e} {:.12e} {:.12e}", v.x, v.y, v.z);
        }
        s += " endloop\nendfacet\n";
    };
    for w in rings.windows(2) {
        for k in 0..segments {
            let (a, b) = (point(w[0], k), point(w[0], k + 1));
            let (c, d) = (point(w[1], k), point(w[1], k + 1));
            // Counter-clockwise seen from the axis: the normal points inwards.
            facet(a, c, b);
            facet(b, c, d);
        }
    }
    let _ = writeln!(s, "endsolid {name}");
    s
}

/// Rings of the cone from the orifice to the rim, about 2 cm apart along the wall.
fn cone_rings(c: &Container) -> Vec<(f64, f64)> {
    let length = (c.top_radius - c.orifice_radius) / c.theta.cos();
    let n = (length / 0.02).ceil().max(1.0) as usize;
    (0..=n)
        .map(|k| {
            let r = c.orifice_radius + (c.top_radius - c.orifice_radius) * k as f64 / n as f64;
            (r, r * c.theta.tan())
        })
        .collect()
}

/// The LIGGGHTS data file: the grains of `p` (atom style granular), in a box `[lo, hi]` (m).
pub fn hopper_data(name: &str, p: &Particles, density: f64, lo: Vec3, hi: Vec3) -> String {
    let mut s = format!(
        "sablier harness, case {name}\n\n{} atoms\n1 atom types\n\n{:e} {:e} xlo xhi\n{:e} {:e} ylo yhi\n{:e} {:e} zlo zhi\n\nAtoms\n\n",
        p.len(),
        lo.x,
        hi.x,
        lo.y,
        hi.y,
        lo.z,
        hi.z
    );
    for i in 0..p.len() {
        let x = p.position[i];
        let _ = writeln!(
            s,
            "{} 1 {:.17e} {density:e} {:.17e} {:.17e} {:.17e}",
            p.id[i] + 1,
            2.0 * p.radius[i],
            x.x,
            x.y,
            x.z
        );
    }
    s += "\nVelocities\n\n";
    for i in 0..p.len() {
        let (v, w) = (p.velocity[i], p.omega[i]);
        let _ = writeln!(
            s,
            "{} {:.17e} {:.17e} {:.17e} {:.17e} {:.17e} {:.17e}",
            p.id[i] + 1,
            v.x,
            v.y,
            v.z,
            w.x,
            w.y,
            w.z
        );
    }
    s
}

/// The LIGGGHTS deck of a hopper case (reads `data.case` and `cone.stl`).
pub fn hopper_input(c: &HopperCase, scene: &Scene, dt: f64) -> String {
    let k = scene.container();
    let every = steps(FRAME, dt);
    let mut x = String::new();
    let _ = writeln!(x, "# sablier LIGGGHTS harness, case {} (written by crate::validate::hopper)", c.name);
    x += "atom_style granular\natom_modify map array\nboundary f f f\nnewton off\ncommunicate single vel yes\nunits si\n";
    x += "read_data data.case\n";
    let _ = writeln!(x, "neighbor {:e} bin\nneigh_modify delay 0", scene.skin());
    x += "fix m1 all property/global youngsModulus peratomtype 1.485e8\n";
    x += "fix m2 all property/global poissonsRatio peratomtype 0.1\n";
    x += "fix m3 all property/global coefficientRestitution peratomtypepair 1 0.5\n";
    x += "fix m4 all property/global coefficientFriction peratomtypepair 1 0.6\n";
    x += "pair_style gran model hertz tangential history\npair_coeff * *\n";
    let _ = writeln!(x, "timestep {dt:.17e}");
    x += "fix cone all mesh/surface file cone.stl type 1\n";
    x += "fix wcone all wall/gran model hertz tangential history mesh n_meshes 1 meshes cone store_force yes\n";
    // LIGGGHTS allows one mesh wall fix: the guard above the rim is a primitive cylinder (it
    // starts at the rim in sablier; the settled packing never reaches the rim).
    let _ = writeln!(
        x,
        "fix wguard all wall/gran model hertz tangential history primitive type 1 zcylinder {:.17e} 0 0",
        k.top_radius
    );
    let _ = writeln!(
        x,
        "fix wplate all wall/gran model hertz tangential history primitive type 1 zplane {:.17e} store_force yes",
        k.z_orifice
    );
    let _ = writeln!(x, "fix gravi all gravity {:e} vector 0 0 -1", scene.gravity);
    x += "fix integr all nve/sphere\n";
    x += "thermo_style custom step atoms ke\nthermo_modify lost ignore norm no\nthermo 2000\n";
    let _ = writeln!(
        x,
        "dump settle all custom {every} settle_*.txt id radius x y z vx vy vz omegax omegay omegaz \
         f_force_wcone[1] f_force_wcone[2] f_force_wcone[3] f_force_wplate[1] f_force_wplate[2] f_force_wplate[3]"
    );
    let _ = writeln!(x, "run {}", steps(c.settle, dt));
    x += "undump settle\nunfix wplate\n";
    let _ = writeln!(x, "dump flow all custom {every} discharge_*.txt id radius x y z vx vy vz omegax omegay omegaz");
    let _ = writeln!(x, "run {}", steps(c.discharge, dt));
    x
}

/// A LIGGGHTS `dump custom` file of one frame: its time step and its rows (numbers).
fn read_dump(path: &Path) -> Result<(u64, Vec<Vec<f64>>), Error> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Io { path: path.display().to_string(), source: e })?;
    Ok(super::liggghts::dump_frames(&text).pop().unwrap_or_default())
}

fn frame_of_rows(time: f64, rows: &[Vec<f64>]) -> Frame {
    let v3 = |r: &Vec<f64>, k: usize| Vec3::new(r[k], r[k + 1], r[k + 2]);
    let mut rows: Vec<&Vec<f64>> = rows.iter().filter(|r| r.len() >= 11).collect();
    rows.sort_by_key(|r| r[0] as u32);
    Frame {
        time,
        id: rows.iter().map(|r| r[0] as u32 - 1).collect(),
        radius: rows.iter().map(|r| r[1]).collect(),
        position: rows.iter().map(|r| v3(r, 2)).collect(),
        velocity: rows.iter().map(|r| v3(r, 5)).collect(),
        omega: rows.iter().map(|r| v3(r, 8)).collect(),
    }
}

/// Run a case in LIGGGHTS in `workdir` (created); the record and the LIGGGHTS version line. With
/// `reuse`, a finished LIGGGHTS run of the very same deck and data already in `workdir` is read
/// again instead of re-run (to re-analyse after a change of the analysis).
pub fn run_liggghts_hopper(c: &HopperCase, workdir: &Path, reuse: bool) -> Result<(HopperRecord, String), Error> {
    let io = |e: std::io::Error| Error::Io { path: workdir.display().to_string(), source: e };
    let scene = scene(c)?;
    let dt = case_dt(&scene)?;
    let k = scene.container();
    let initial = Run::<LiggghtsHertzHistory>::new(scene.clone(), dt)?.world.particles;
    let r = scene.grains.radius;
    let top = initial.position.iter().map(|x| x.z).fold(k.z_cone_top, f64::max) + 20.0 * r;
    let half = k.top_radius + 4.0 * r;
    let lo = Vec3::new(-half, -half, k.z_orifice - scene.reinsert_below() - 4.0 * r);
    let hi = Vec3::new(half, half, top);
    let data = hopper_data(&c.name, &initial, scene.grains.density, lo, hi);
    let deck = hopper_input(c, &scene, dt);
    let same = |f: &str, text: &str| std::fs::read_to_string(workdir.join(f)).is_ok_and(|t| t == text);
    let log = std::fs::read_to_string(workdir.join("log.liggghts")).unwrap_or_default();
    let (text, version) = if reuse
        && same("in.case", &deck)
        && same("data.case", &data)
        && log.matches("Loop time of").count() == 2
    {
        let version =
            log.lines().find(|l| l.contains("LIGGGHTS")).unwrap_or("LIGGGHTS (version not printed)").trim().to_string();
        (log, version)
    } else {
        if workdir.exists() {
            std::fs::remove_dir_all(workdir).map_err(io)?;
        }
        std::fs::create_dir_all(workdir).map_err(io)?;
        std::fs::write(workdir.join("data.case"), &data).map_err(io)?;
        std::fs::write(workdir.join("cone.stl"), revolution_stl("cone", &cone_rings(&k), MESH_SEGMENTS)).map_err(io)?;
        std::fs::write(workdir.join("in.case"), &deck).map_err(io)?;
        super::liggghts::invoke_liggghts(workdir)?
    };
    let fail = |what: String| Error::Io {
        path: workdir.join("log.liggghts").display().to_string(),
        source: std::io::Error::other(format!(
            "{what}; LIGGGHTS said: {}",
            text.lines().rev().take(5).collect::<Vec<_>>().join(" | ")
        )),
    };
    let mut rec = HopperRecord::default();
    let n_settle = steps(c.settle, dt);
    let every = steps(FRAME, dt);
    for s in (every..=n_settle).step_by(every as usize) {
        let path = workdir.join(format!("settle_{s}.txt"));
        let (_, rows) = read_dump(&path).map_err(|e| fail(format!("{e}")))?;
        rec.settling.push(frame_of_rows(s as f64 * dt, &rows));
        if s + every > n_settle {
            let mut rows: Vec<&Vec<f64>> = rows.iter().filter(|r| r.len() >= 17).collect();
            rows.sort_by_key(|r| r[0] as u32);
            rec.load = WallLoad {
                cone: rows.iter().map(|r| Vec3::new(r[11], r[12], r[13])).collect(),
                plate: rows.iter().map(|r| Vec3::new(r[14], r[15], r[16])).collect(),
            };
        }
    }
    let n_dis = steps(c.discharge, dt);
    for s in (every..=n_dis).step_by(every as usize) {
        let step = n_settle + s;
        let (_, rows) = read_dump(&workdir.join(format!("discharge_{step}.txt"))).map_err(|e| fail(format!("{e}")))?;
        rec.discharge.push(frame_of_rows(step as f64 * dt, &rows));
    }
    // "Loop time of X on 1 procs for N steps with M atoms", once per run command.
    rec.loop_time = text
        .lines()
        .filter(|l| l.starts_with("Loop time of"))
        .filter_map(|l| l.split_whitespace().nth(3)?.parse::<f64>().ok())
        .sum();
    rec.grain_steps = (n_settle as f64) * initial.len() as f64
        + rec.discharge.iter().map(|f| f.id.len() as f64 * every as f64).sum::<f64>();
    Ok((rec, version))
}

/// A mean and its standard error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// Value.
    pub value: f64,
    /// Standard error (NaN where none is defined).
    pub error: f64,
}

/// The quantities of a case computed from a record, named as in the reference table.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HopperQuantities {
    /// Kinetic energy (J) at the settling times listed in [`KE_TIMES`].
    pub kinetic_energy: Vec<f64>,
    /// Packing fraction at the end of settling, with the scatter of four height slices.
    pub packing_fraction: Option<Estimate>,
    /// Cone normal force on the grains per height band (N), bottom band first, at the end of the
    /// settling.
    pub band_force: Vec<f64>,
    /// Vertical force on the plate (N) at the end of the settling, and the total weight (N).
    pub plate_force: f64,
    /// Total weight of the grains (N).
    pub weight: f64,
    /// Discharge rate (grains/s) over the steady window with its block-averaged error.
    pub rate: Option<Estimate>,
    /// Profile points after the transient.
    pub profile: Vec<ProfilePoint>,
    /// Power-law exponents of v_c and v_w over the fitted range, with their block-averaged errors.
    pub exponent_c: Option<Estimate>,
    /// See `exponent_c`.
    pub exponent_w: Option<Estimate>,
    /// Kinetic energy at every settling frame: (time (s), energy (J)).
    pub ke_series: Vec<(f64, f64)>,
    /// Grains above the counting plane at every discharge frame: (time since the opening (s), count).
    pub remaining: Vec<(f64, f64)>,
    /// Loop wall time (s) and grain-steps per second.
    pub loop_time: f64,
    /// See `loop_time`.
    pub grain_steps_per_s: f64,
}

/// Settling times (s) at which the kinetic energy is compared.
pub const KE_TIMES: [f64; 6] = [0.05, 0.1, 0.2, 0.3, 0.4, 0.5];

/// Rate (grains/s) from a series (time (s), grains remaining) over `[t0, t1]` (s): the mean slope,
/// with the standard error of the slopes of 6 equal consecutive blocks (block averaging; the blocks
/// of 0.05-0.2 s are longer than the correlation time of the outflow, a few grain passages).
pub fn rate_of_series(series: &[(f64, f64)], t0: f64, t1: f64) -> Option<Estimate> {
    let series: Vec<(f64, f64)> = series.iter().copied().filter(|s| s.0 >= t0 - 1e-9 && s.0 <= t1 + 1e-9).collect();
    let blocks = 6;
    if series.len() < 2 * blocks {
        return None;
    }
    let per = (series.len() - 1) / blocks;
    let slopes: Vec<f64> = (0..blocks)
        .map(|b| {
            let (a, z) = (series[b * per], series[(b + 1) * per]);
            (a.1 - z.1) / (z.0 - a.0)
        })
        .collect();
    let m = slopes.iter().sum::<f64>() / blocks as f64;
    let var = slopes.iter().map(|s| (s - m).powi(2)).sum::<f64>() / (blocks as f64 - 1.0);
    let total = (series[0].1 - series[blocks * per].1) / (series[blocks * per].0 - series[0].0);
    Some(Estimate { value: total, error: (var / blocks as f64).sqrt() })
}

/// The series `prefix@x` of case `name` in the reference, sorted by x.
pub fn reference_series_of(name: &str, reference: &[(String, String, f64)], prefix: &str) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = reference
        .iter()
        .filter(|(cn, _, _)| cn == name)
        .filter_map(|(_, q, y)| Some((q.strip_prefix(prefix)?.strip_prefix('@')?.parse::<f64>().ok()?, *y)))
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v
}

/// Compute the quantities of a record.
pub fn quantities(c: &HopperCase, rec: &HopperRecord) -> Result<HopperQuantities, Error> {
    let scene = scene(c)?;
    let k = scene.container();
    let r = scene.grains.radius;
    let density = scene.grains.density;
    let mut q = HopperQuantities::default();
    for &t in &KE_TIMES {
        let f = rec.settling.iter().min_by(|a, b| (a.time - t).abs().total_cmp(&(b.time - t).abs()));
        q.kinetic_energy.push(f.map_or(f64::NAN, |f| f.kinetic_energy(density)));
    }
    if let Some(last) = rec.settling.last() {
        let top = band_top(&k, last, r);
        let (z0, z1) = (k.z_orifice + 4.0 * r, top - 4.0 * r);
        let mut p = Particles::new(false);
        for i in 0..last.id.len() {
            p.push_sphere(last.position[i], Vec3::zeros(), Vec3::zeros(), last.radius[i], density)?;
        }
        let whole = sablier::measure::discharge::packing_fraction(&p, density, z0, z1, |z| k.radius_at(z));
        let slices: Vec<f64> = (0..4)
            .filter_map(|s| {
                let h = (z1 - z0) / 4.0;
                sablier::measure::discharge::packing_fraction(
                    &p,
                    density,
                    z0 + s as f64 * h,
                    z0 + (s + 1) as f64 * h,
                    |z| k.radius_at(z),
                )
            })
            .collect();
        if let Some(w) = whole {
            let m = slices.iter().sum::<f64>() / slices.len() as f64;
            let sd = (slices.iter().map(|x| (x - m).powi(2)).sum::<f64>() / 3.0).sqrt();
            q.packing_fraction = Some(Estimate { value: w, error: sd / 2.0 });
        }
        let (sin, cos) = k.theta.sin_cos();
        q.band_force = vec![0.0; BANDS];
        let (zb0, zb1) = (k.z_orifice, top);
        for (i, f) in rec.load.cone.iter().enumerate() {
            let x = last.position[i];
            let rh = (x.x * x.x + x.y * x.y).sqrt().max(1e-12);
            let inward = Vec3::new(-sin * x.x / rh, -sin * x.y / rh, cos);
            let b = ((x.z - zb0) / (zb1 - zb0) * BANDS as f64).floor().clamp(0.0, BANDS as f64 - 1.0) as usize;
            q.band_force[b] += f.dot(&inward);
        }
        q.plate_force = rec.load.plate.iter().map(|f| f.z).sum();
        q.weight = (0..last.id.len())
            .map(|i| density * 4.0 / 3.0 * std::f64::consts::PI * last.radius[i].powi(3) * scene.gravity)
            .sum();
    }
    let plane = k.z_orifice - scene.reinsert_below();
    let t_open = c.settle;
    q.ke_series = rec.settling.iter().map(|f| (f.time, f.kinetic_energy(density))).collect();
    q.remaining = rec
        .discharge
        .iter()
        .map(|f| (f.time - t_open, f.position.iter().filter(|x| x.z > plane).count() as f64))
        .collect();
    q.rate = rate_of_series(&q.remaining, TRANSIENT, c.discharge);
    let rho_top = k.z_cone_top;
    let steady: Vec<&Frame> = rec.discharge.iter().filter(|f| f.time >= t_open + TRANSIENT - 1e-9).collect();
    let profiles_of = |frames: &[&Frame]| {
        let mut prof = Profiles::new(WallPath::of(&k), 6e-3, 2e-3, rho_top);
        for f in frames {
            let keep: Vec<usize> = (0..f.id.len()).filter(|&i| f.position[i].z > k.z_orifice).collect();
            let pos: Vec<Vec3> = keep.iter().map(|&i| f.position[i]).collect();
            let vel: Vec<Vec3> = keep.iter().map(|&i| f.velocity[i]).collect();
            prof.add(&pos, &vel);
        }
        prof.points()
    };
    q.profile = profiles_of(&steady);
    let (lo, hi) = fit_range(&k);
    let exponents = |points: &[ProfilePoint]| {
        let fitted: Vec<&ProfilePoint> =
            points.iter().filter(|p| p.rho >= lo && p.rho <= hi && p.v_c.is_finite() && p.v_w.is_finite()).collect();
        let rho: Vec<f64> = fitted.iter().map(|p| p.rho).collect();
        let n = |v: Vec<f64>| fit::power_law(&rho, &v).map(|f| f.exponent);
        (n(fitted.iter().map(|p| p.v_c).collect()), n(fitted.iter().map(|p| p.v_w).collect()))
    };
    // The exponents' errors from 6 blocks of consecutive frames (block averaging): the regression's
    // own standard error assumes independent points, but neighbouring windows share grains.
    let (n_c, n_w) = exponents(&q.profile);
    let blocks = 6;
    let per = steady.len() / blocks;
    let block_n: Vec<Pair> =
        (0..blocks).filter(|_| per >= 2).map(|b| exponents(&profiles_of(&steady[b * per..(b + 1) * per]))).collect();
    type Pair = (Option<f64>, Option<f64>);
    let with_error = |value: Option<f64>, pick: fn(&Pair) -> Option<f64>| {
        let xs: Vec<f64> = block_n.iter().filter_map(pick).collect();
        let value = value?;
        let error = if xs.len() >= 3 {
            let m = xs.iter().sum::<f64>() / xs.len() as f64;
            (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (xs.len() as f64 - 1.0) / xs.len() as f64).sqrt()
        } else {
            f64::NAN
        };
        Some(Estimate { value, error })
    };
    q.exponent_c = with_error(n_c, |b| b.0);
    q.exponent_w = with_error(n_w, |b| b.1);
    q.loop_time = rec.loop_time;
    q.grain_steps_per_s = rec.grain_steps / rec.loop_time;
    Ok(q)
}

/// The surface height of a frame: the lowest of the highest grain per 2R ring about the axis, as
/// in the analysis (`analyze`), but at least the orifice.
fn band_top(k: &Container, f: &Frame, r: f64) -> f64 {
    let rings = (k.top_radius / (2.0 * r)).ceil() as usize;
    let mut high = vec![f64::NEG_INFINITY; rings.max(1)];
    for x in &f.position {
        let ring = (((x.x * x.x + x.y * x.y).sqrt() / (2.0 * r)) as usize).min(high.len() - 1);
        high[ring] = high[ring].max(x.z);
    }
    high.iter().copied().filter(|h| h.is_finite()).fold(f64::INFINITY, f64::min).max(k.z_orifice + 8.0 * r)
}

/// The ρ range of the power-law fits (m): from 1.5 times the orifice height (above the arch
/// region) to half way up the cone. Without reinsertion the surface falls during the discharge;
/// the lower half of the cone stays inside the packing in every case here.
fn fit_range(k: &Container) -> (f64, f64) {
    let lo = 1.5 * k.z_orifice;
    (lo, lo.max(0.5 * (k.z_orifice + k.z_cone_top)))
}

/// The quantities as reference rows `(case, quantity, value)`.
pub fn reference_rows(c: &HopperCase, q: &HopperQuantities) -> Vec<(String, String, f64)> {
    let mut v = Vec::new();
    let mut push = |name: String, x: f64| v.push((c.name.clone(), name, x));
    for (t, e) in KE_TIMES.iter().zip(&q.kinetic_energy) {
        push(format!("ke@{t}"), *e);
    }
    if let Some(p) = q.packing_fraction {
        push("packing_fraction".into(), p.value);
        push("packing_fraction_err".into(), p.error);
    }
    for (b, f) in q.band_force.iter().enumerate() {
        push(format!("cone_force_band{b}"), *f);
    }
    push("plate_force".into(), q.plate_force);
    push("weight".into(), q.weight);
    if let Some(r) = q.rate {
        push("rate".into(), r.value);
        push("rate_err".into(), r.error);
    }
    if let Some(e) = q.exponent_c {
        push("n_c".into(), e.value);
        push("n_c_err".into(), e.error);
    }
    if let Some(e) = q.exponent_w {
        push("n_w".into(), e.value);
        push("n_w_err".into(), e.error);
    }
    for p in &q.profile {
        if p.n_c > 0 && p.n_w > 0 {
            let at = format!("{:.3}", p.rho);
            push(format!("v_c@{at}"), p.v_c);
            push(format!("v_c_err@{at}"), p.v_c_err);
            push(format!("v_w@{at}"), p.v_w);
            push(format!("v_w_err@{at}"), p.v_w_err);
        }
    }
    for (t, e) in &q.ke_series {
        push(format!("ke_series@{t:.3}"), *e);
    }
    for (t, n) in &q.remaining {
        push(format!("remaining@{t:.3}"), *n);
    }
    push("walltime_loop".into(), q.loop_time);
    push("walltime_grain_steps_per_s".into(), q.grain_steps_per_s);
    v
}

/// Run a case in sablier with every initial position shifted by a random vector of components up
/// to `shift` (m, seeded by its value; 0: no shift): another realisation of the same settling (the
/// packing is chaotic, so 1e-9 m grows to grain-size differences once the grains collide), to
/// measure how far two runs of one code scatter. Settling only.
pub fn run_sablier_settling_realisation(c: &HopperCase, shift: f64) -> Result<HopperRecord, Error> {
    let scene = scene(c)?;
    let dt = case_dt(&scene)?;
    let mut world = Run::<LiggghtsHertzHistory>::new(scene, dt)?.world;
    if shift != 0.0 {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(shift.to_bits());
        for x in world.particles.position.iter_mut() {
            *x += Vec3::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)) * shift;
        }
    }
    settle(&mut world, c, dt)
}

/// The settling quantities by name (case 3).
fn settling_values(q: &HopperQuantities) -> Vec<(String, f64)> {
    let mut v: Vec<(String, f64)> =
        KE_TIMES.iter().zip(&q.kinetic_energy).map(|(t, e)| (format!("ke@{t}"), *e)).collect();
    if let Some(p) = q.packing_fraction {
        v.push(("packing_fraction".into(), p.value));
    }
    for (b, f) in q.band_force.iter().enumerate() {
        v.push((format!("cone_force_band{b}"), *f));
    }
    v.push(("plate_force".into(), q.plate_force));
    v
}

/// The 99 % quantile of χ²/dof with `dof` degrees of freedom (Wilson-Hilferty approximation,
/// good to 1 % for dof ≥ 3).
pub fn chi2_99_per_dof(dof: usize) -> f64 {
    let k = dof as f64;
    let z = 2.326_347_874; // the standard normal 99 % quantile
    (1.0 - 2.0 / (9.0 * k) + z * (2.0 / (9.0 * k)).sqrt()).powi(3)
}

/// Settling rows: each quantity of our main run against LIGGGHTS, relative to the LIGGGHTS value.
/// The settling is chaotic once grains collide, so the two codes can only agree as two realisations
/// do: σ is the standard deviation of our [`REALISATIONS`] realisations, the difference of two
/// independent realisations has σ√2, and the row agrees within `T99_4DOF · σ√2` (99 %) plus the
/// mesh's [`FACETING`] error. Before the grains collide (t ≤ 0.05 s) σ is tiny and the faceting
/// term is the tolerance.
pub fn compare_settling(
    c: &HopperCase,
    realisations: &[HopperQuantities],
    reference: &[(String, String, f64)],
) -> Vec<super::liggghts::Row> {
    let lig = |n: &str| reference.iter().find(|(cn, q, _)| cn == &c.name && q == n).map(|r| r.2);
    let values: Vec<Vec<(String, f64)>> = realisations.iter().map(settling_values).collect();
    let Some(main) = values.first() else { return Vec::new() };
    main.iter()
        .enumerate()
        .filter_map(|(k, (name, ours))| {
            let l = lig(name)?;
            let xs: Vec<f64> = values.iter().filter_map(|v| v.get(k).map(|x| x.1)).collect();
            let m = xs.iter().sum::<f64>() / xs.len() as f64;
            let sd = (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (xs.len() as f64 - 1.0)).sqrt();
            let scale = l.abs().max(1e-300);
            Some(super::liggghts::Row {
                case: c.name.clone(),
                quantity: name.clone(),
                liggghts: l,
                sablier: *ours,
                difference: (ours - l).abs() / scale,
                tolerance: T99_4DOF * sd * std::f64::consts::SQRT_2 / scale + FACETING,
                basis: super::liggghts::Basis::Relative,
            })
        })
        .collect()
}

/// Discharge rows (case 4): the rate and the exponents within the combined 2σ (block-averaged
/// errors of both codes), the profiles v_c, v_w and I_LMF by χ²/dof over non-overlapping windows
/// against its 99 % quantile.
pub fn compare_discharge(
    c: &HopperCase,
    ours: &HopperQuantities,
    reference: &[(String, String, f64)],
) -> Vec<super::liggghts::Row> {
    use super::liggghts::{Basis, Row};
    let lig = |n: &str| reference.iter().find(|(cn, q, _)| cn == &c.name && q == n).map(|r| r.2);
    let mut rows = Vec::new();
    let mut sigma = |name: &str, ours: Option<Estimate>| {
        if let (Some(o), Some(l), Some(le)) = (ours, lig(name), lig(&format!("{name}_err"))) {
            rows.push(Row {
                case: c.name.clone(),
                quantity: name.to_string(),
                liggghts: l,
                sablier: o.value,
                difference: (o.value - l).abs() / (o.error.powi(2) + le.powi(2)).sqrt(),
                tolerance: 2.0,
                basis: Basis::Sigma,
            });
        }
    };
    sigma("rate", ours.rate);
    sigma("n_c", ours.exponent_c);
    sigma("n_w", ours.exponent_w);
    let k = scene(c).map(|s| s.container());
    let (lo, hi) = k.as_ref().map_or((0.0, 0.0), fit_range);
    // Profiles over the fitted range, where both codes have a finite value and error at a point.
    type Pick = fn(&ProfilePoint) -> (f64, f64);
    let picks: [(&str, Pick); 3] =
        [("v_c", |p| (p.v_c, p.v_c_err)), ("v_w", |p| (p.v_w, p.v_w_err)), ("i_lmf", |p| (p.i_lmf, p.i_lmf_err))];
    for (name, pick) in picks {
        let mut chi2 = 0.0;
        let mut dof = 0;
        let (mut lsum, mut osum) = (0.0, 0.0);
        // Every third point: windows of 6 mm every 2 mm overlap, and χ² needs independent points.
        for p in ours.profile.iter().filter(|p| p.rho >= lo && p.rho <= hi).step_by(3) {
            let at = format!("{:.3}", p.rho);
            let l = match name {
                "i_lmf" => match (
                    lig(&format!("v_c@{at}")),
                    lig(&format!("v_c_err@{at}")),
                    lig(&format!("v_w@{at}")),
                    lig(&format!("v_w_err@{at}")),
                ) {
                    (Some(c), Some(ce), Some(w), Some(we)) => {
                        let i = w / c;
                        Some((i, i * ((we / w).powi(2) + (ce / c).powi(2)).sqrt()))
                    }
                    _ => None,
                },
                _ => lig(&format!("{name}@{at}")).zip(lig(&format!("{name}_err@{at}"))),
            };
            let (o, oe) = pick(p);
            if let Some((l, le)) = l {
                let var = oe * oe + le * le;
                if o.is_finite() && l.is_finite() && var.is_finite() && var > 0.0 {
                    chi2 += (o - l).powi(2) / var;
                    dof += 1;
                    lsum += l;
                    osum += o;
                }
            }
        }
        if dof >= 3 {
            rows.push(Row {
                case: c.name.clone(),
                quantity: format!("{name} profile, mean over {dof} points (ρ {lo:.3}-{hi:.3} m)"),
                liggghts: lsum / dof as f64,
                sablier: osum / dof as f64,
                difference: chi2 / dof as f64,
                tolerance: chi2_99_per_dof(dof),
                basis: Basis::ChiSquare,
            });
        }
    }
    rows
}

/// The run time row (case 5): grain-steps per second of both codes, one thread each, on the whole
/// case (settling and discharge, frames included: LIGGGHTS writes its dumps, we copy the frames).
pub fn compare_run_time(
    c: &HopperCase,
    ours: &HopperQuantities,
    reference: &[(String, String, f64)],
) -> Option<super::liggghts::Row> {
    let l = reference.iter().find(|(cn, q, _)| cn == &c.name && q == "walltime_grain_steps_per_s")?.2;
    Some(super::liggghts::Row {
        case: c.name.clone(),
        quantity: "grain-steps per second, 1 thread (run time)".into(),
        liggghts: l,
        sablier: ours.grain_steps_per_s,
        difference: ours.grain_steps_per_s / l,
        tolerance: f64::NAN,
        basis: super::liggghts::Basis::Info,
    })
}

/// Our side of a case for the comparison: the main run and the shifted settling realisations, on
/// one thread (as LIGGGHTS runs); the main run's quantities first.
pub fn sablier_side(c: &HopperCase, with_discharge: bool) -> Result<Vec<HopperQuantities>, Error> {
    sablier::sched::pool(1)?.install(|| {
        let main = if with_discharge { run_sablier_hopper(c)? } else { run_sablier_settling_realisation(c, 0.0)? };
        let mut out = vec![quantities(c, &main)?];
        for k in 1..REALISATIONS {
            let shift = 1e-9 * k as f64;
            out.push(quantities(c, &run_sablier_settling_realisation(c, shift)?)?);
        }
        Ok(out)
    })
}

/// Overlay plots of a case in `dir`: kinetic energy of the settling, grains remaining during the
/// discharge, v_c(ρ) and v_w(ρ) with their error bars, I_LMF(ρ); both codes on each. Returns the
/// files written (PNG and SVG); none without a font.
pub fn plots(
    c: &HopperCase,
    ours: &HopperQuantities,
    reference: &[(String, String, f64)],
    dir: &Path,
) -> Result<Vec<std::path::PathBuf>, Error> {
    use crate::analyze::plots::{Series, font_available, palette, xy};
    if !font_available() {
        return Ok(Vec::new());
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::Io { path: dir.display().to_string(), source: e })?;
    let err = |e: String| Error::Io { path: dir.display().to_string(), source: std::io::Error::other(e) };
    let line = |name: &str, k: usize, points: Vec<(f64, f64)>, errors: Vec<f64>| Series {
        name: name.to_string(),
        points,
        color: palette(k),
        markers: !errors.is_empty(),
        errors,
    };
    let log = |v: &[(f64, f64)]| v.iter().map(|&(t, e)| (t, e.log10())).collect::<Vec<_>>();
    let mut files = Vec::new();
    let lig_ke = reference_series_of(&c.name, reference, "ke_series");
    files.extend(
        xy(
            &dir.join(format!("{}_settling_energy", c.name)),
            &format!("{}: settling, orifice closed", c.name),
            "t (s)",
            "log10 kinetic energy (J)",
            &[line("LIGGGHTS", 1, log(&lig_ke), vec![]), line("sablier", 0, log(&ours.ke_series), vec![])],
        )
        .map_err(err)?,
    );
    let lig_n = reference_series_of(&c.name, reference, "remaining");
    files.extend(
        xy(
            &dir.join(format!("{}_remaining", c.name)),
            &format!("{}: discharge without reinsertion", c.name),
            "t since opening (s)",
            "grains above the counting plane",
            &[line("LIGGGHTS", 1, lig_n, vec![]), line("sablier", 0, ours.remaining.clone(), vec![])],
        )
        .map_err(err)?,
    );
    let lig = |n: &str| reference_series_of(&c.name, reference, n);
    let (lvc, lvce, lvw, lvwe) = (lig("v_c"), lig("v_c_err"), lig("v_w"), lig("v_w_err"));
    let ours_pts = |f: fn(&ProfilePoint) -> (f64, f64)| -> (Vec<(f64, f64)>, Vec<f64>) {
        ours.profile.iter().filter(|p| p.n_c > 0 && p.n_w > 0).map(|p| ((p.rho, f(p).0), f(p).1)).unzip()
    };
    let (ovc, ovce) = ours_pts(|p| (p.v_c, p.v_c_err));
    let (ovw, ovwe) = ours_pts(|p| (p.v_w, p.v_w_err));
    let (oil, oile) = ours_pts(|p| (p.i_lmf, p.i_lmf_err));
    let errs = |v: &[(f64, f64)]| v.iter().map(|x| x.1).collect::<Vec<_>>();
    files.extend(
        xy(
            &dir.join(format!("{}_profiles", c.name)),
            &format!("{}: v_c and v_w after the transient", c.name),
            "ρ (m)",
            "speed (m/s)",
            &[
                line("LIGGGHTS v_c", 1, lvc.clone(), errs(&lvce)),
                line("sablier v_c", 0, ovc, ovce),
                line("LIGGGHTS v_w", 3, lvw.clone(), errs(&lvwe)),
                line("sablier v_w", 2, ovw, ovwe),
            ],
        )
        .map_err(err)?,
    );
    let lil: (Vec<(f64, f64)>, Vec<f64>) = lvc
        .iter()
        .zip(&lvce)
        .zip(lvw.iter().zip(&lvwe))
        .filter(|((c, _), (w, _))| (c.0 - w.0).abs() < 1e-9)
        .map(|((c, ce), (w, we))| {
            let i = w.1 / c.1;
            ((c.0, i), i * ((we.1 / w.1).powi(2) + (ce.1 / c.1).powi(2)).sqrt())
        })
        .unzip();
    files.extend(
        xy(
            &dir.join(format!("{}_i_lmf", c.name)),
            &format!("{}: local mass flow index", c.name),
            "ρ (m)",
            "I_LMF = v_w / v_c",
            &[line("LIGGGHTS", 1, lil.0, lil.1), line("sablier", 0, oil, oile)],
        )
        .map_err(err)?,
    );
    Ok(files)
}
