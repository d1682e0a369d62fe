//! The LIGGGHTS 3.8 harness. For each case it writes the equivalent LIGGGHTS input (our own
//! writer, from the LIGGGHTS documentation of its input language; no LIGGGHTS code), runs
//! `liggghts` when asked, parses what it prints, runs the same case in sablier with the
//! `hertz tangential history` law (Hertz-Mindlin with the case's materials) and velocity Verlet, and compares.
//!
//! The LIGGGHTS results are stored in `reference-data/liggghts/` with their provenance, so
//! `cargo test` compares our engine with them without LIGGGHTS installed.
//!
//! Case family 1, **binary collisions**: sphere-sphere and sphere-plane (a LIGGGHTS `primitive`
//! `zplane` wall), head-on and oblique, with spin; compared: the velocities and angular velocities
//! after the collision and the contact duration.

use sablier::contact::{HertzMindlin, Material};
use sablier::integrate::Integrator;
use sablier::walls::{Wall, WallShape};
use sablier::{Error, Particles, Vec3, World};
use std::fmt::Write as _;
use std::path::Path;

/// One binary collision, in SI units. Sphere 1 starts at `x1` with `v1`, `w1`; sphere 2 (or the
/// plane z = 0 when `r2` is `None`) at `x2` with `v2`, `w2`.
#[derive(Clone, Debug, PartialEq)]
pub struct CollisionCase {
    /// Case name (the row key in the reference table).
    pub name: String,
    /// Radius of sphere 1 (m).
    pub r1: f64,
    /// Radius of sphere 2 (m), or `None` for the plane z = 0.
    pub r2: Option<f64>,
    /// Initial centres (m).
    pub x1: Vec3,
    /// See `x1`.
    pub x2: Vec3,
    /// Initial velocities (m/s).
    pub v1: Vec3,
    /// See `v1`.
    pub v2: Vec3,
    /// Initial angular velocities (rad/s).
    pub w1: Vec3,
    /// See `w1`.
    pub w2: Vec3,
    /// Young's modulus (Pa).
    pub young: f64,
    /// Poisson ratio.
    pub poisson: f64,
    /// Coefficient of restitution.
    pub restitution: f64,
    /// Friction coefficient.
    pub friction: f64,
    /// Density of sphere 1 (kg/m³).
    pub density: f64,
    /// Density of sphere 2 (kg/m³).
    pub density2: f64,
    /// The plane's own material, Young's modulus (Pa) and Poisson ratio (LIGGGHTS atom type 2);
    /// `None`: the spheres' material (type 1). A modulus of [`RIGID`] is the rigid plane: in
    /// sablier exactly (`wall_young` unset, [`HertzMindlin::of_pair`]), in LIGGGHTS to rounding
    /// (its share of `1/Y*` is 1e-19 of the sphere's).
    pub wall_material: Option<(f64, f64)>,
    /// Clip the normal force at zero (LIGGGHTS `limitForce on`).
    pub limit_force: bool,
    /// Time step (s).
    pub dt: f64,
    /// Steps to run.
    pub steps: u64,
}

/// The Young's modulus (Pa) that stands for a rigid plane ([`CollisionCase::wall_material`]).
pub const RIGID: f64 = 1e30;

/// What a collision case yields: the state after it and the contact duration.
#[derive(Clone, Debug, PartialEq)]
pub struct CollisionResult {
    /// Final velocity of sphere 1 (m/s).
    pub v1: Vec3,
    /// Final angular velocity of sphere 1 (rad/s).
    pub w1: Vec3,
    /// Final velocity of sphere 2 (m/s); zero for the plane.
    pub v2: Vec3,
    /// Final angular velocity of sphere 2 (rad/s); zero for the plane.
    pub w2: Vec3,
    /// Contact duration (s), from the first to the last step in contact, interpolated.
    pub duration: f64,
    /// Largest overlap (m), the deepest gap of the steps (not among [`Self::quantities`]).
    pub max_overlap: f64,
}

impl CollisionResult {
    /// The result of case `case` in a stored reference table (the rows of [`Self::quantities`]),
    /// if every quantity is there; its `max_overlap` is not stored (NaN).
    pub fn from_reference(case: &str, reference: &[(String, String, f64)]) -> Option<Self> {
        let get = |q: &str| reference.iter().find(|(c, n, _)| c == case && n == q).map(|r| r.2);
        let vec = |name: &str| {
            Some(Vec3::new(get(&format!("{name}x"))?, get(&format!("{name}y"))?, get(&format!("{name}z"))?))
        };
        Some(Self {
            v1: vec("v1")?,
            w1: vec("w1")?,
            v2: vec("v2")?,
            w2: vec("w2")?,
            duration: get("duration")?,
            max_overlap: f64::NAN,
        })
    }

    /// The compared quantities as (name, value) pairs, in a fixed order.
    pub fn quantities(&self) -> Vec<(String, f64)> {
        let mut q = Vec::new();
        for (name, v) in [("v1", self.v1), ("w1", self.w1), ("v2", self.v2), ("w2", self.w2)] {
            for (k, c) in ["x", "y", "z"].iter().enumerate() {
                q.push((format!("{name}{c}"), v[k]));
            }
        }
        q.push(("duration".into(), self.duration));
        q
    }
}

/// The binary collision cases: R = 5 mm, 8000 kg/m³, the thesis-equivalent material (Y = 1.485e8
/// Pa, ν = 0.1), e = 0.5, μ = 0.6 (and 0.1 for a sliding case), dt = 1e-7 s (≈ t_c/5000).
pub fn collision_cases() -> Vec<CollisionCase> {
    let r = 5e-3;
    let base = CollisionCase {
        name: String::new(),
        r1: r,
        r2: Some(r),
        x1: Vec3::new(-r - 1e-4, 0.0, 0.0),
        x2: Vec3::new(r + 1e-4, 0.0, 0.0),
        v1: Vec3::new(0.5, 0.0, 0.0),
        v2: Vec3::new(-0.5, 0.0, 0.0),
        w1: Vec3::zeros(),
        w2: Vec3::zeros(),
        young: 1.485e8,
        poisson: 0.1,
        restitution: 0.5,
        friction: 0.6,
        density: 8000.0,
        density2: 8000.0,
        wall_material: None,
        limit_force: false,
        dt: 1e-7,
        steps: 20_000,
    };
    let mut cases = vec![CollisionCase { name: "ss_head_on".into(), ..base.clone() }];
    cases.push(CollisionCase {
        name: "ss_head_on_unequal_fast".into(),
        r2: Some(0.8 * r),
        x2: Vec3::new(0.8 * r + 1e-4, 0.0, 0.0),
        v1: Vec3::new(2.0, 0.0, 0.0),
        v2: Vec3::new(-2.0, 0.0, 0.0),
        ..base.clone()
    });
    for deg in [15.0f64, 45.0, 75.0] {
        // Impact at `deg` from the line of centres: the tangential part along y.
        let (s, c) = deg.to_radians().sin_cos();
        cases.push(CollisionCase {
            name: format!("ss_oblique_{deg:.0}"),
            v1: Vec3::new(c, s, 0.0),
            v2: Vec3::zeros(),
            w1: Vec3::new(0.0, 0.0, 20.0),
            w2: Vec3::new(5.0, -10.0, 0.0),
            ..base.clone()
        });
    }
    cases.push(CollisionCase {
        name: "ss_oblique_45_sliding".into(),
        v1: Vec3::new(std::f64::consts::FRAC_1_SQRT_2, std::f64::consts::FRAC_1_SQRT_2, 0.0),
        v2: Vec3::zeros(),
        friction: 0.1,
        ..base.clone()
    });
    let wall =
        CollisionCase { r2: None, x1: Vec3::new(0.0, 0.0, r + 1e-4), x2: Vec3::zeros(), v2: Vec3::zeros(), ..base };
    cases.push(CollisionCase { name: "sw_head_on".into(), v1: Vec3::new(0.0, 0.0, -1.0), ..wall.clone() });
    for deg in [30.0f64, 60.0] {
        let (s, c) = deg.to_radians().sin_cos();
        cases.push(CollisionCase {
            name: format!("sw_oblique_{deg:.0}"),
            v1: Vec3::new(s, 0.0, -c),
            w1: Vec3::new(0.0, -30.0, 10.0),
            ..wall.clone()
        });
    }
    cases
}

/// The LIGGGHTS data file of a collision case (`read_data`, atom style granular): the spheres
/// with their diameters, densities, positions, velocities and angular velocities.
pub fn collision_data(c: &CollisionCase) -> String {
    let mut atoms = vec![(c.x1, c.r1, c.v1, c.w1, c.density)];
    if let Some(r2) = c.r2 {
        atoms.push((c.x2, r2, c.v2, c.w2, c.density2));
    }
    // A box of ±5 cm, or three times the spheres' size for larger spheres (fixed boundaries).
    let half = 0.05f64.max(3.0 * (c.r1 + c.r2.unwrap_or(c.r1)));
    let types = if c.wall_material.is_some() { 2 } else { 1 };
    let mut s = format!(
        "sablier harness, case {}\n\n{} atoms\n{types} atom types\n\n{} {half} xlo xhi\n{} {half} ylo yhi\n{} {half} zlo zhi\n\nAtoms\n\n",
        c.name,
        atoms.len(),
        -half,
        -half,
        -half,
    );
    for (k, (x, r, _, _, density)) in atoms.iter().enumerate() {
        let _ = writeln!(s, "{} 1 {:.17e} {:.17e} {:.17e} {:.17e} {:.17e}", k + 1, 2.0 * r, density, x.x, x.y, x.z);
    }
    s += "\nVelocities\n\n";
    for (k, (_, _, v, w, _)) in atoms.iter().enumerate() {
        let _ = writeln!(s, "{} {:.17e} {:.17e} {:.17e} {:.17e} {:.17e} {:.17e}", k + 1, v.x, v.y, v.z, w.x, w.y, w.z);
    }
    s
}

/// The first lines of every LIGGGHTS deck of the harness: a comment naming the case `name` and the
/// module `module` that wrote it, then the granular atom style, fixed boundaries and SI units.
pub(crate) fn deck_preamble(name: &str, module: &str) -> String {
    format!(
        "# sablier LIGGGHTS harness, case {name} (written by crate::validate::{module})\n\
         atom_style granular\natom_modify map array\nboundary f f f\nnewton off\ncommunicate single vel yes\nunits si\n"
    )
}

/// The LIGGGHTS input deck of a collision case (it reads `data.case`, see [`collision_data`]). It
/// prints one line `RESULT v1x v1y v1z w1x ...` at the end, and writes the gap between the surfaces
/// after every step to `gap.txt` (for the duration).
pub fn collision_input(c: &CollisionCase) -> String {
    let mut s = deck_preamble(&c.name, "liggghts");
    let (young, poisson, types) = match c.wall_material {
        Some((y, nu)) => (format!("{:e} {y:e}", c.young), format!("{:e} {nu:e}", c.poisson), 2),
        None => (format!("{:e}", c.young), format!("{:e}", c.poisson), 1),
    };
    if c.young.max(c.wall_material.map_or(0.0, |m| m.0)) > 1e9 {
        // LIGGGHTS refuses moduli above 1 GPa in SI units unless told the particles are hard.
        s += "hard_particles yes\n";
    }
    s += "read_data data.case\n";
    s += "neighbor 0.002 bin\nneigh_modify delay 0\n";
    let pairs = |x: f64| vec![format!("{x:e}"); types * types].join(" ");
    let _ = writeln!(s, "fix m1 all property/global youngsModulus peratomtype {young}");
    let _ = writeln!(s, "fix m2 all property/global poissonsRatio peratomtype {poisson}");
    let _ = writeln!(
        s,
        "fix m3 all property/global coefficientRestitution peratomtypepair {types} {}",
        pairs(c.restitution)
    );
    let _ = writeln!(s, "fix m4 all property/global coefficientFriction peratomtypepair {types} {}", pairs(c.friction));
    let model =
        if c.limit_force { "model hertz tangential history limitForce on" } else { "model hertz tangential history" };
    let _ = writeln!(s, "pair_style gran {model}\npair_coeff * *");
    let _ = writeln!(s, "timestep {:e}", c.dt);
    match c.r2 {
        Some(r2) => {
            let _ = writeln!(s, "variable gap equal sqrt((x[2]-x[1])^2+(y[2]-y[1])^2+(z[2]-z[1])^2)-{:e}", c.r1 + r2);
        }
        None => {
            // The wall takes its model keywords after the primitive.
            let limit = if c.limit_force { " limitForce on" } else { "" };
            let _ = writeln!(
                s,
                "fix wall all wall/gran model hertz tangential history primitive type {types} zplane 0.0{limit}"
            );
            let _ = writeln!(s, "variable gap equal z[1]-{:e}", c.r1);
        }
    }
    s += "fix integr all nve/sphere\n";
    s += "fix gapout all print 1 \"${gap}\" file gap.txt screen no\n";
    s += "thermo 100000\n";
    let _ = writeln!(s, "run {}", c.steps);
    let mut vars = Vec::new();
    let atoms: &[usize] = if c.r2.is_some() { &[1, 2] } else { &[1] };
    for &k in atoms {
        for q in ["vx", "vy", "vz", "omegax", "omegay", "omegaz"] {
            let name = format!("r{k}{q}");
            let _ = writeln!(s, "variable {name} equal {q}[{k}]");
            vars.push(format!("${{{name}}}"));
        }
    }
    let _ = writeln!(s, "print \"RESULT {}\"", vars.join(" "));
    s
}

/// Contact duration (s) from a gap series (m) sampled every `dt` (s), with the first sample at the
/// end of step 1: first and last crossing of zero, linearly interpolated.
pub fn duration_from_gaps(gaps: &[f64], dt: f64) -> f64 {
    let mut start = None;
    let mut end = None;
    for k in 1..gaps.len() {
        let (a, b) = (gaps[k - 1], gaps[k]);
        if a > 0.0 && b <= 0.0 && start.is_none() {
            start = Some((k - 1) as f64 + a / (a - b));
        }
        if a <= 0.0 && b > 0.0 {
            end = Some((k - 1) as f64 + a / (a - b));
        }
    }
    match (start, end) {
        (Some(s), Some(e)) => (e - s) * dt,
        _ => f64::NAN,
    }
}

/// Run `program -in in.case -echo none -log LOG` in `workdir` (the inputs already written), for
/// LIGGGHTS or LAMMPS (their command lines agree); its standard output. `install` says how to get
/// the program when it is missing.
pub(crate) fn invoke_peer(program: &str, log: &str, install: &str, workdir: &Path) -> Result<String, Error> {
    invoke_peer_on(1, program, log, install, workdir)
}

/// [`invoke_peer`] on `processes` MPI processes: `mpirun --oversubscribe -n P program …` when P > 1
/// (Open MPI's `mpirun`, allowed to run as root as in this project's containers).
pub(crate) fn invoke_peer_on(
    processes: usize,
    program: &str,
    log: &str,
    install: &str,
    workdir: &Path,
) -> Result<String, Error> {
    let args = ["-in", "in.case", "-echo", "none", "-log", log];
    let mut cmd = if processes > 1 { mpirun(processes, program) } else { std::process::Command::new(program) };
    let out = cmd.args(args).current_dir(workdir).output().map_err(|e| Error::Io {
        path: if processes > 1 { "mpirun".into() } else { program.into() },
        source: std::io::Error::new(e.kind(), format!("{e} ({install})")),
    })?;
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// `mpirun --oversubscribe -n processes program` (Open MPI), allowed to run as root as in this
/// project's containers; its arguments to add.
pub(crate) fn mpirun(processes: usize, program: impl AsRef<std::ffi::OsStr>) -> std::process::Command {
    let mut m = std::process::Command::new("mpirun");
    m.args(["--oversubscribe", "-n", &processes.to_string()]).arg(program);
    m.env("OMPI_ALLOW_RUN_AS_ROOT", "1").env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1");
    m
}

/// Run `liggghts -in in.case` in `workdir` (the inputs already written); its standard output and
/// the version line it printed.
pub(crate) fn invoke_liggghts(workdir: &Path) -> Result<(String, String), Error> {
    invoke_liggghts_on(1, workdir)
}

/// [`invoke_liggghts`] on `processes` MPI processes ([`invoke_peer_on`]).
pub(crate) fn invoke_liggghts_on(processes: usize, workdir: &Path) -> Result<(String, String), Error> {
    let install = "install LIGGGHTS 3.8: apt-get install -y liggghts (and for P > 1 processes openmpi-bin)";
    let text = invoke_peer_on(processes, "liggghts", "log.liggghts", install, workdir)?;
    let version =
        text.lines().find(|l| l.contains("LIGGGHTS")).unwrap_or("LIGGGHTS (version not printed)").trim().to_string();
    Ok((text, version))
}

/// The frames of a LIGGGHTS `dump custom` text: each frame's time step and its atom rows (the
/// numbers of each line).
pub(crate) fn dump_frames(text: &str) -> Vec<(u64, Vec<Vec<f64>>)> {
    let mut frames: Vec<(u64, Vec<Vec<f64>>)> = Vec::new();
    let mut lines = text.lines().peekable();
    while let Some(l) = lines.next() {
        if l.starts_with("ITEM: TIMESTEP") {
            let step = lines.next().and_then(|s| s.trim().parse().ok()).unwrap_or(0);
            frames.push((step, Vec::new()));
        } else if l.starts_with("ITEM: ATOMS") {
            while let Some(row) = lines.next_if(|r| !r.starts_with("ITEM:")) {
                if let Some(f) = frames.last_mut() {
                    f.1.push(row.split_whitespace().filter_map(|x| x.parse().ok()).collect());
                }
            }
        }
    }
    frames
}

/// Run a collision case in LIGGGHTS in `workdir` (created); needs `liggghts` on the PATH. Returns
/// the result and the LIGGGHTS version line.
pub fn run_liggghts(c: &CollisionCase, workdir: &Path) -> Result<(CollisionResult, String), Error> {
    let io = |e: std::io::Error| Error::Io { path: workdir.display().to_string(), source: e };
    std::fs::create_dir_all(workdir).map_err(io)?;
    std::fs::write(workdir.join("in.case"), collision_input(c)).map_err(io)?;
    std::fs::write(workdir.join("data.case"), collision_data(c)).map_err(io)?;
    let (text, version) = invoke_liggghts(workdir)?;
    let fail = |what: &str| Error::Io {
        path: workdir.join("log.liggghts").display().to_string(),
        source: std::io::Error::other(format!(
            "{what}; LIGGGHTS said: {}",
            text.lines().rev().take(5).collect::<Vec<_>>().join(" | ")
        )),
    };
    let gaps = std::fs::read_to_string(workdir.join("gap.txt")).map_err(io)?;
    let result = collision_result(&text, &gaps, c.dt).map_err(|what| fail(&what))?;
    Ok((result, version))
}

/// The collision result of a LIGGGHTS run: its log's `RESULT v1 w1 [v2 w2]` line (6 or 12
/// numbers) and the gap series of `gap.txt` (one number a line, `#` lines skipped) written every
/// step of `dt` (s). An error says what is missing or malformed.
pub(crate) fn collision_result(log: &str, gaps: &str, dt: f64) -> Result<CollisionResult, String> {
    let line = log.lines().find(|l| l.starts_with("RESULT")).ok_or("no RESULT line")?;
    let v: Vec<f64> = line.split_whitespace().skip(1).map(|x| x.parse().unwrap_or(f64::NAN)).collect();
    if v.len() < 6 || v.iter().any(|x| !x.is_finite()) {
        return Err("a malformed RESULT line".into());
    }
    let gaps: Vec<f64> = gaps.lines().filter(|l| !l.starts_with('#')).filter_map(|l| l.trim().parse().ok()).collect();
    let vec = |k: usize| Vec3::new(v[k], v[k + 1], v[k + 2]);
    let (v2, w2) = if v.len() >= 12 { (vec(6), vec(9)) } else { (Vec3::zeros(), Vec3::zeros()) };
    let max_overlap = -gaps.iter().copied().fold(f64::INFINITY, f64::min);
    Ok(CollisionResult { v1: vec(0), w1: vec(3), v2, w2, duration: duration_from_gaps(&gaps, dt), max_overlap })
}

/// Run a collision case in sablier: the LIGGGHTS law with the case's materials (Hertz-Mindlin,
/// [`HertzMindlin::of_pair`]: the one-material LIGGGHTS law to rounding, and the plane's own
/// material, [`RIGID`] exactly rigid), velocity Verlet, no gravity.
pub fn run_sablier(c: &CollisionCase) -> Result<CollisionResult, Error> {
    let grain = Material { young: c.young, poisson: c.poisson };
    let wall = match c.wall_material {
        Some((young, _)) if young >= RIGID => None,
        Some((young, poisson)) => Some(Material { young, poisson }),
        None => Some(grain),
    };
    let law = HertzMindlin::of_pair(grain, Some(grain), c.restitution, c.friction, c.limit_force);
    let wall_law = HertzMindlin::of_pair(grain, wall, c.restitution, c.friction, c.limit_force);
    let mut p = Particles::new(false);
    p.push_sphere(c.x1, c.v1, c.w1, c.r1, c.density)?;
    let mut walls = Vec::new();
    match c.r2 {
        Some(r2) => {
            p.push_sphere(c.x2, c.v2, c.w2, r2, c.density2)?;
        }
        None => walls.push(Wall::new("plane", WallShape::Plane { point: Vec3::zeros(), normal: Vec3::z() })),
    }
    let skin = 0.4 * c.r1.min(c.r2.unwrap_or(c.r1));
    let mut w =
        World::new(p, walls, law, Vec3::zeros(), c.dt, Integrator::VelocityVerlet, skin)?.with_wall_law(wall_law);
    let gap = |w: &World<HertzMindlin>| match c.r2 {
        Some(r2) => (w.particles.position[1] - w.particles.position[0]).norm() - c.r1 - r2,
        None => w.particles.position[0].z - c.r1,
    };
    let mut gaps = Vec::with_capacity(c.steps as usize);
    // Inside the pool, the two-grain steps run inline (see `World::run_steps`).
    rayon::scope(|_| -> Result<(), Error> {
        for _ in 0..c.steps {
            w.step()?;
            gaps.push(gap(&w));
        }
        Ok(())
    })?;
    let p = &w.particles;
    let (v2, w2) = if c.r2.is_some() { (p.velocity[1], p.omega[1]) } else { (Vec3::zeros(), Vec3::zeros()) };
    let max_overlap = -gaps.iter().copied().fold(f64::INFINITY, f64::min);
    Ok(CollisionResult {
        v1: p.velocity[0],
        w1: p.omega[0],
        v2,
        w2,
        duration: duration_from_gaps(&gaps, c.dt),
        max_overlap,
    })
}

/// The stored LIGGGHTS results: `case,quantity,value` rows after `#` provenance lines (rows
/// without a number in their third field are left out).
pub fn read_reference(text: &str) -> Vec<(String, String, f64)> {
    let Ok(table) = sablier::io::table::Table::parse(text, "the LIGGGHTS reference") else { return Vec::new() };
    table
        .rows
        .iter()
        .filter_map(|r| Some((r.first()?.clone(), r.get(1)?.clone(), sablier::io::table::Table::number(r, 2)?)))
        .collect()
}

/// One row of a comparison table.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Case.
    pub case: String,
    /// Quantity.
    pub quantity: String,
    /// LIGGGHTS value.
    pub liggghts: f64,
    /// Our value.
    pub sablier: f64,
    /// Difference, relative to the scale of the quantity.
    pub difference: f64,
    /// Tolerance on `difference`.
    pub tolerance: f64,
    /// What `difference` and `tolerance` measure.
    pub basis: Basis,
}

/// The measure of a row's difference.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Basis {
    /// Relative to the scale of the quantity (deterministic cases).
    Relative,
    /// In units of the combined standard error of the two values, `|a − b| / sqrt(σa² + σb²)`.
    Sigma,
    /// χ² per degree of freedom of a profile against the other code's, with the combined errors.
    ChiSquare,
    /// Information, no verdict (run times): `difference` is the ratio sablier / LIGGGHTS.
    Info,
}

impl Row {
    /// Whether the row agrees within its tolerance.
    pub fn agrees(&self) -> bool {
        self.basis == Basis::Info || self.difference <= self.tolerance
    }
}

/// Compare our result for `case` with the LIGGGHTS values. Velocity components are compared
/// relative to the largest initial speed of the case, angular velocities relative to that speed
/// over R, the duration relative to itself.
pub fn compare(
    case: &CollisionCase,
    ours: &CollisionResult,
    reference: &[(String, String, f64)],
    tolerance: f64,
) -> Vec<Row> {
    let speed = [case.v1, case.v2].iter().map(|v| v.norm()).fold(0.0, f64::max);
    let spin = [case.w1, case.w2].iter().map(|v| v.norm()).fold(speed / case.r1, f64::max);
    ours.quantities()
        .into_iter()
        .filter_map(|(q, value)| {
            let lig = reference.iter().find(|(c, n, _)| c == &case.name && n == &q)?.2;
            let scale = if q.starts_with('v') {
                speed
            } else if q.starts_with('w') {
                spin
            } else {
                lig.abs()
            };
            Some(Row {
                case: case.name.clone(),
                quantity: q,
                liggghts: lig,
                sablier: value,
                difference: (value - lig).abs() / scale,
                tolerance,
                basis: Basis::Relative,
            })
        })
        .collect()
}

/// The table as Markdown.
pub fn markdown(rows: &[Row]) -> String {
    let mut s = String::from(
        "| case | quantity | LIGGGHTS | sablier | difference | tolerance | verdict |\n|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let (d, t) = match r.basis {
            Basis::Relative => (format!("{:.2e} (relative)", r.difference), format!("{:.0e}", r.tolerance)),
            Basis::Sigma => (format!("{:.2} σ", r.difference), format!("{:.1} σ", r.tolerance)),
            Basis::ChiSquare => (format!("χ²/dof {:.2}", r.difference), format!("{:.2}", r.tolerance)),
            Basis::Info => (format!("ratio {:.2}", r.difference), "—".to_string()),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {:.9e} | {:.9e} | {d} | {t} | {} |",
            r.case,
            r.quantity,
            r.liggghts,
            r.sablier,
            match (r.basis, r.agrees()) {
                (Basis::Info, _) => "(information)",
                (_, true) => "agrees",
                (_, false) => "DIFFERS",
            }
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two frames of a `dump custom` text: their steps and rows come back in order, a frame with no
    /// atoms is empty, the header lines are not rows.
    #[test]
    fn dump_frames_reads_every_frame() {
        let text = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n0\nITEM: BOX BOUNDS ff ff ff\n-1 1\n-1 1\n0 1\n\
                    ITEM: ATOMS id x y z\nITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff ff\n\
                    -1 1\n-1 1\n0 1\nITEM: ATOMS id x y z\n2 0.5 -0.25 1e-3\n1 1 2 3\n";
        let frames = dump_frames(text);
        assert_eq!(frames.len(), 2);
        assert_eq!((frames[0].0, frames[0].1.len()), (0, 0));
        assert_eq!(frames[1].0, 5);
        assert_eq!(frames[1].1, vec![vec![2.0, 0.5, -0.25, 1e-3], vec![1.0, 1.0, 2.0, 3.0]]);
    }
}
