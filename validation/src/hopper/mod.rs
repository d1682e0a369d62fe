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
//! Files: this one holds the cases and the sablier side; [`peer`] writes the LIGGGHTS inputs (mesh,
//! data file, script) and reads its dumps; [`compare`] computes the quantities from the frames of
//! either code and compares them.

use sablier::contact::LiggghtsHertzHistory;
use sablier::run::Run;
use sablier::scene::Scene;
use sablier::{Error, Particles, Vec3, World};
use std::fmt::Write as _;

mod compare;
pub(crate) mod peer;
pub use compare::*;
pub use peer::*;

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
