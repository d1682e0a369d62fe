//! The LIGGGHTS side of the hopper cases: the STL cone, the data file of the initial grains, the
//! input script, and the dumps read back as frames.

use super::*;
use sablier::contact::LiggghtsHertzHistory;
use sablier::run::Run;
use sablier::scene::{Container, Scene};
use sablier::{Error, Particles, Vec3};
use std::path::Path;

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

/// The LIGGGHTS deck of a hopper case (reads `data.case` and `cone.stl`): [`hopper_setup`], the
/// settling with a dump every [`FRAME`], the opening, and the discharge with its dumps.
pub fn hopper_input(c: &HopperCase, scene: &Scene, dt: f64) -> String {
    let every = steps(FRAME, dt);
    let mut x = hopper_setup(c, scene, dt);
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

/// The throughput deck of a hopper case: [`hopper_setup`] and `steps` steps of the settling with
/// the orifice closed, no dump (what `sablier bench liggghts-hopper` times).
pub fn hopper_throughput_input(c: &HopperCase, scene: &Scene, dt: f64, steps: u64) -> String {
    let mut x = hopper_setup(c, scene, dt);
    let _ = writeln!(x, "run {steps}");
    x
}

/// The part of a hopper case's deck before its runs: the grains, the law, the walls (cone mesh,
/// guard cylinder, plate), gravity, the integrator and the thermo output every 2000 steps.
fn hopper_setup(c: &HopperCase, scene: &Scene, dt: f64) -> String {
    let k = scene.container();
    let mut x = super::super::liggghts::deck_preamble(&c.name, "hopper");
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
    x
}

/// A LIGGGHTS `dump custom` file of one frame: its time step and its rows (numbers).
fn read_dump(path: &Path) -> Result<(u64, Vec<Vec<f64>>), Error> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Io { path: path.display().to_string(), source: e })?;
    Ok(crate::validate::liggghts::dump_frames(&text).pop().unwrap_or_default())
}

pub(crate) fn frame_of_rows(time: f64, rows: &[Vec<f64>]) -> Frame {
    let v3 = |r: &Vec<f64>, k: usize| Vec3::new(r[k], r[k + 1], r[k + 2]);
    // LIGGGHTS ids start at 1; a row without the 11 columns or with an id that is not one (0, NaN, a
    // damaged line) is left out instead of wrapping to a huge grain index.
    let mut rows: Vec<&Vec<f64>> =
        rows.iter().filter(|r| r.len() >= 11 && r[0] >= 1.0 && r[0] <= u32::MAX as f64).collect();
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

/// The wall time of a LIGGGHTS log's runs (s): the sum of its "Loop time of X on 1 procs for N
/// steps with M atoms" lines, one per run command (a damaged time, not a finite X ≥ 0, left out).
pub(crate) fn loop_time(log: &str) -> f64 {
    log.lines()
        .filter(|l| l.starts_with("Loop time of"))
        .filter_map(|l| l.split_whitespace().nth(3)?.parse::<f64>().ok())
        .filter(|t| t.is_finite() && *t >= 0.0)
        .sum()
}

/// What both codes start a hopper case from: its scene, time step (s) and initial grains (our
/// random fill), and the LIGGGHTS data file of those grains (in a box from 4R below the counting
/// plane to 20R above the highest grain) and the STL of the cone.
pub struct HopperInputs {
    /// The case's scene ([`scene`]).
    pub scene: Scene,
    /// The time step (s): [`case_dt`].
    pub dt: f64,
    /// The grains at the start.
    pub initial: Particles,
    /// The LIGGGHTS data file `data.case`.
    pub data: String,
    /// The cone mesh `cone.stl`, [`MESH_SEGMENTS`] azimuthal segments.
    pub stl: String,
}

/// The inputs of a case ([`HopperInputs`]).
pub fn hopper_inputs(c: &HopperCase) -> Result<HopperInputs, Error> {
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
    let stl = revolution_stl("cone", &cone_rings(&k), MESH_SEGMENTS);
    Ok(HopperInputs { scene, dt, initial, data, stl })
}

/// Run a case in LIGGGHTS in `workdir` (created); the record and the LIGGGHTS version line. With
/// `reuse`, a finished LIGGGHTS run of the very same deck and data already in `workdir` is read
/// again instead of re-run (to re-analyse after a change of the analysis).
pub fn run_liggghts_hopper(c: &HopperCase, workdir: &Path, reuse: bool) -> Result<(HopperRecord, String), Error> {
    let io = |e: std::io::Error| Error::Io { path: workdir.display().to_string(), source: e };
    let HopperInputs { scene, dt, initial, data, stl } = hopper_inputs(c)?;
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
        std::fs::write(workdir.join("cone.stl"), &stl).map_err(io)?;
        std::fs::write(workdir.join("in.case"), &deck).map_err(io)?;
        crate::validate::liggghts::invoke_liggghts(workdir)?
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
    rec.loop_time = loop_time(&text);
    rec.grain_steps = (n_settle as f64) * initial.len() as f64
        + rec.discharge.iter().map(|f| f.id.len() as f64 * every as f64).sum::<f64>();
    Ok((rec, version))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The decks written today are the decks stored beside the LIGGGHTS reference data (which
    /// those data came from), byte for byte after their first line (a comment naming the module
    /// that wrote it, which has moved since); the throughput deck is the same set-up with one run.
    #[test]
    fn the_decks_are_the_stored_ones() {
        let body = |deck: &str| deck.split_once('\n').map(|(_, rest)| rest.to_string()).unwrap_or_default();
        for c in hopper_cases() {
            let scene = scene(&c).unwrap();
            let dt = case_dt(&scene).unwrap();
            let stored = std::fs::read_to_string(format!("reference-data/liggghts/hopper/{}.in", c.name)).unwrap();
            assert_eq!(body(&hopper_input(&c, &scene, dt)), body(&stored), "{}", c.name);
            let bench = body(&hopper_throughput_input(&c, &scene, dt, 123));
            let setup = body(&stored).split("dump settle").next().unwrap().to_string();
            assert_eq!(bench, format!("{setup}run 123\n"), "{}", c.name);
        }
    }

    /// Rows of a damaged dump (too short, an id of 0, NaN or -1) are left out; the others keep
    /// their order by id, ids counted from 0.
    #[test]
    fn frames_leave_out_rows_without_a_valid_id() {
        let row = |id: f64| {
            let mut r = vec![id, 0.005];
            r.extend((0..9).map(f64::from));
            r
        };
        let rows = vec![row(2.0), row(0.0), row(f64::NAN), row(-1.0), vec![1.0, 2.0], row(1.0)];
        let f = frame_of_rows(0.1, &rows);
        assert_eq!(f.id, [0, 1]);
        assert_eq!(f.radius.len(), 2);
    }
}
