//! Case family 2 of the LIGGGHTS harness ([`super::liggghts`]), **a sphere on an inclined mesh
//! plane**, with and without rolling resistance: the cases, the LIGGGHTS input (our writer, from
//! its documentation), both runs and their comparison.

use super::liggghts::{Basis, Row, invoke_liggghts};
use sablier::contact::{LiggghtsHertzHistory, Rolling, RollingModel, RollingParams};
use sablier::integrate::Integrator;
use sablier::walls::{Wall, WallShape};
use sablier::{Error, Particles, Vec3, World};
use std::fmt::Write as _;
use std::path::Path;

/// Case family 2, **a sphere on an inclined mesh plane**: the plane is z = 0 (in LIGGGHTS an STL
/// mesh of two triangles that we write, `fix mesh/surface` + `fix wall/gran ... mesh`; in sablier a
/// plane wall) and gravity is tilted by `theta_deg`, g (sin θ, 0, −cos θ). The sphere is released
/// just above the plane, lands, and rolls (tan θ < 7/2 μ) or slides. Compared: position, velocity
/// and angular velocity at 10 times along the way.
#[derive(Clone, Debug, PartialEq)]
pub struct InclineCase {
    /// Case name.
    pub name: String,
    /// Incline angle θ (degrees).
    pub theta_deg: f64,
    /// Friction coefficient.
    pub friction: f64,
    /// Sphere radius (m).
    pub radius: f64,
    /// Rolling resistance: the model (LIGGGHTS `rolling_friction cdt`, `epsd` or `epsd2`), μ_r and
    /// the EPSD damping ratio η_r (not read by EPSD2) (`coefficientRollingViscousDamping`); `None`: none.
    pub rolling: Option<(RollingModel, f64, f64)>,
    /// Time step (s).
    pub dt: f64,
    /// Steps; the state is compared every `steps / 10`.
    pub steps: u64,
}

impl InclineCase {
    /// The tolerance of its comparison: [`crate::validate::INCLINE_TOLERANCE`], and
    /// [`crate::validate::INCLINE_EPSD_TOLERANCE`] with EPSD rolling resistance.
    pub fn tolerance(&self) -> f64 {
        match self.rolling {
            Some((RollingModel::Epsd | RollingModel::Epsd2, _, _)) => crate::validate::INCLINE_EPSD_TOLERANCE,
            _ => crate::validate::INCLINE_TOLERANCE,
        }
    }
}

/// The incline cases: rolling (θ = 20°, μ = 0.6) and sliding (θ = 30°, μ = 0.1), and with rolling
/// resistance μ_r = 0.1: rolling at 20° under CDT and under EPSD (η_r = 0.3), and held at rest by
/// EPSD at 4° (tan 4° = 0.07 < μ_r), and the same two under EPSD2; dt = 1e-6 s, 0.1 s.
pub fn incline_cases() -> Vec<InclineCase> {
    let base = InclineCase {
        name: "incline_rolling".into(),
        theta_deg: 20.0,
        friction: 0.6,
        radius: 5e-3,
        rolling: None,
        dt: 1e-6,
        steps: 100_000,
    };
    vec![
        base.clone(),
        InclineCase { name: "incline_sliding".into(), theta_deg: 30.0, friction: 0.1, ..base.clone() },
        InclineCase {
            name: "incline_rolling_cdt".into(),
            rolling: Some((RollingModel::Cdt, 0.1, 0.0)),
            ..base.clone()
        },
        InclineCase {
            name: "incline_rolling_epsd".into(),
            rolling: Some((RollingModel::Epsd, 0.1, 0.3)),
            ..base.clone()
        },
        InclineCase {
            name: "incline_resting_epsd".into(),
            theta_deg: 4.0,
            rolling: Some((RollingModel::Epsd, 0.1, 0.3)),
            ..base.clone()
        },
        InclineCase {
            name: "incline_rolling_epsd2".into(),
            rolling: Some((RollingModel::Epsd2, 0.1, 0.0)),
            ..base.clone()
        },
        InclineCase {
            name: "incline_resting_epsd2".into(),
            theta_deg: 4.0,
            rolling: Some((RollingModel::Epsd2, 0.1, 0.0)),
            ..base
        },
    ]
}

const INCLINE_G: f64 = 9.81;
const INCLINE_START: [f64; 2] = [0.0, 0.2];

fn incline_start(c: &InclineCase) -> Vec3 {
    Vec3::new(INCLINE_START[0], INCLINE_START[1], c.radius + 1e-5)
}

/// An ASCII STL of the square [−0.5, 0.5]² in the plane z = 0, normal +z, split along y = −x so
/// that the sphere's path (near y = 0.2, x ≥ 0) stays inside one triangle.
pub fn plane_stl() -> String {
    let tri = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        format!(
            "facet normal 0 0 1\n outer loop\n  vertex {} {} 0\n  vertex {} {} 0\n  vertex {} {} 0\n endloop\nendfacet\n",
            a[0], a[1], b[0], b[1], c[0], c[1]
        )
    };
    format!(
        "solid plane\n{}{}endsolid plane\n",
        tri([-0.5, -0.5], [0.5, -0.5], [-0.5, 0.5]),
        tri([0.5, -0.5], [0.5, 0.5], [-0.5, 0.5])
    )
}

/// The LIGGGHTS deck of an incline case (reads `data.case` and `plane.stl`).
pub fn incline_input(c: &InclineCase) -> String {
    let (s, co) = c.theta_deg.to_radians().sin_cos();
    let mut x = super::liggghts::deck_preamble(&c.name, "liggghts");
    x += "read_data data.case\nneighbor 0.002 bin\nneigh_modify delay 0\n";
    x += "fix m1 all property/global youngsModulus peratomtype 1.485e8\n";
    x += "fix m2 all property/global poissonsRatio peratomtype 0.1\n";
    x += "fix m3 all property/global coefficientRestitution peratomtypepair 1 0.5\n";
    let _ = writeln!(x, "fix m4 all property/global coefficientFriction peratomtypepair 1 {:e}", c.friction);
    let rolling = match c.rolling {
        Some((model, mu_r, damping)) => {
            let _ = writeln!(x, "fix m5 all property/global coefficientRollingFriction peratomtypepair 1 {mu_r:e}");
            let name = match model {
                RollingModel::Epsd => {
                    let _ = writeln!(
                        x,
                        "fix m6 all property/global coefficientRollingViscousDamping peratomtypepair 1 {damping:e}"
                    );
                    "epsd"
                }
                RollingModel::Epsd2 => "epsd2",
                _ => "cdt",
            };
            format!(" rolling_friction {name}")
        }
        None => String::new(),
    };
    let _ = writeln!(x, "pair_style gran model hertz tangential history{rolling}\npair_coeff * *");
    let _ = writeln!(x, "timestep {:e}", c.dt);
    x += "fix plane all mesh/surface file plane.stl type 1\n";
    let _ = writeln!(x, "fix wall all wall/gran model hertz tangential history{rolling} mesh n_meshes 1 meshes plane");
    let _ = writeln!(x, "fix gravi all gravity {INCLINE_G} vector {s:.17e} 0 {:.17e}", -co);
    x += "fix integr all nve/sphere\n";
    let names = ["x", "y", "z", "vx", "vy", "vz", "omegax", "omegay", "omegaz"];
    for q in names {
        let _ = writeln!(x, "variable p{q} equal {q}[1]");
    }
    let fields: Vec<String> = names.iter().map(|q| format!("${{p{q}}}")).collect();
    let _ = writeln!(x, "fix traj all print {} \"{}\" file traj.txt screen no", c.steps / 10, fields.join(" "));
    x += "thermo 1000000\n";
    let _ = writeln!(x, "run {}", c.steps);
    x
}

fn incline_quantities(states: &[[f64; 9]]) -> Vec<(String, f64)> {
    let names = ["x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz"];
    let mut q = Vec::new();
    for (k, s) in states.iter().enumerate() {
        for (n, v) in names.iter().zip(s) {
            q.push((format!("{n}@{}", k + 1), *v));
        }
    }
    q
}

/// Run an incline case in LIGGGHTS in `workdir`; the quantities and the LIGGGHTS version line.
pub fn run_liggghts_incline(c: &InclineCase, workdir: &Path) -> Result<(Vec<(String, f64)>, String), Error> {
    let io = |e: std::io::Error| Error::Io { path: workdir.display().to_string(), source: e };
    std::fs::create_dir_all(workdir).map_err(io)?;
    let x0 = incline_start(c);
    let data = format!(
        "sablier harness, case {}\n\n1 atoms\n1 atom types\n\n-0.5 0.5 xlo xhi\n-0.5 0.5 ylo yhi\n-0.05 0.1 zlo zhi\n\nAtoms\n\n\
         1 1 {:.17e} 8000 {:.17e} {:.17e} {:.17e}\n\nVelocities\n\n1 0 0 0 0 0 0\n",
        c.name,
        2.0 * c.radius,
        x0.x,
        x0.y,
        x0.z
    );
    std::fs::write(workdir.join("data.case"), data).map_err(io)?;
    std::fs::write(workdir.join("plane.stl"), plane_stl()).map_err(io)?;
    std::fs::write(workdir.join("in.case"), incline_input(c)).map_err(io)?;
    let (text, version) = invoke_liggghts(workdir)?;
    let traj = std::fs::read_to_string(workdir.join("traj.txt")).map_err(io)?;
    let states: Vec<[f64; 9]> = traj
        .lines()
        .filter(|l| !l.starts_with('#'))
        .filter_map(|l| {
            let v: Vec<f64> = l.split_whitespace().filter_map(|x| x.parse().ok()).collect();
            (v.len() == 9).then(|| std::array::from_fn(|k| v[k]))
        })
        .collect();
    // `fix print N` may print at step 0 too: keep the last 10 samples (steps N, 2N, ... 10N).
    let skip = states.len().saturating_sub(10);
    let states: Vec<[f64; 9]> = states.into_iter().skip(skip).collect();
    if states.len() != 10 {
        return Err(Error::Io {
            path: workdir.join("traj.txt").display().to_string(),
            source: std::io::Error::other(format!(
                "expected 10 samples; LIGGGHTS said: {}",
                text.lines().rev().take(3).collect::<Vec<_>>().join(" | ")
            )),
        });
    }
    Ok((incline_quantities(&states), version))
}

/// Run an incline case in sablier: the LIGGGHTS law, velocity Verlet, a plane wall z = 0.
pub fn run_sablier_incline(c: &InclineCase) -> Result<Vec<(String, f64)>, Error> {
    let law = LiggghtsHertzHistory::from_material(1.485e8, 0.1, 0.5, c.friction);
    let mut p = Particles::new(false);
    p.push_sphere(incline_start(c), Vec3::zeros(), Vec3::zeros(), c.radius, 8000.0)?;
    let walls = vec![Wall::new("plane", WallShape::Plane { point: Vec3::zeros(), normal: Vec3::z() })];
    let (s, co) = c.theta_deg.to_radians().sin_cos();
    let g = Vec3::new(s, 0.0, -co) * INCLINE_G;
    let mut w = World::new(p, walls, law, g, c.dt, Integrator::VelocityVerlet, 2e-3)?;
    if let Some((model, mu, damping)) = c.rolling {
        let params = RollingParams { mu, damping, stiffness: 2.25 };
        w = w.with_rolling(Rolling { model, pair: params, wall: params });
    }
    let mut states = Vec::new();
    rayon::scope(|_| -> Result<(), Error> {
        for k in 1..=c.steps {
            w.step()?;
            if k % (c.steps / 10) == 0 {
                let p = &w.particles;
                let (x, v, o) = (p.position[0], p.velocity[0], p.omega[0]);
                states.push([x.x, x.y, x.z, v.x, v.y, v.z, o.x, o.y, o.z]);
            }
        }
        Ok(())
    })?;
    Ok(incline_quantities(&states))
}

/// Compare incline quantities: positions relative to the distance travelled, velocities to the
/// largest speed, angular velocities to that speed over R.
pub fn compare_incline(
    c: &InclineCase,
    ours: &[(String, f64)],
    reference: &[(String, String, f64)],
    tolerance: f64,
) -> Vec<Row> {
    let x0 = incline_start(c);
    let last = |n: &str| ours.iter().find(|(q, _)| q == n).map_or(0.0, |v| v.1);
    let travel = (last("x@10") - x0.x).abs().max(c.radius);
    let speed = (1..=10).map(|k| last(&format!("vx@{k}")).abs()).fold(1e-3, f64::max);
    ours.iter()
        .filter_map(|(q, value)| {
            let lig = reference.iter().find(|(cn, n, _)| cn == &c.name && n == q)?.2;
            let scale = match q.chars().next() {
                Some('v') => speed,
                Some('w') => speed / c.radius,
                _ => travel,
            };
            let offset = match q.split('@').next() {
                Some("x") => x0.x,
                Some("y") => x0.y,
                _ => 0.0,
            };
            Some(Row {
                case: c.name.clone(),
                quantity: q.clone(),
                liggghts: lig,
                sablier: *value,
                difference: ((value - offset) - (lig - offset)).abs() / scale,
                tolerance,
                basis: Basis::Relative,
            })
        })
        .collect()
}
