//! The peer-code throughput benchmarks: the same packed box run by LIGGGHTS and LAMMPS, their
//! input scripts and grain-steps per second.

use super::*;

/// The LIGGGHTS deck of the throughput case: the packed box of [`packed_box`] with its six walls
/// as `primitive` planes, the `hertz tangential history` law of [`Model::Liggghts`], `fix
/// nve/sphere`, `steps` steps of `dt` (s), no gravity (the state stays packed), no output but the
/// loop time.
pub fn liggghts_box_input(top: f64, dt: f64, steps: u64, skin: f64) -> String {
    let mut x = String::from("# sablier bench liggghts: the packed box (written by crate::bench)\n");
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
) -> Result<(sablier::Particles, Vec<sablier::walls::Wall>, f64), Error> {
    let io = |e: std::io::Error| Error::Io { path: workdir.display().to_string(), source: e };
    std::fs::create_dir_all(workdir).map_err(io)?;
    let (p, walls) = packed_box(grains, 1);
    let top = match walls[3].shape {
        sablier::walls::WallShape::Plane { point, .. } => point.x,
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

/// The LAMMPS deck of the throughput case: the same packed box and walls with the classic
/// `pair_style gran/hertz/history` (Hertz with shear history; Kn = 4/3 Y* = 1e8 Pa gives the same
/// elastic force as our law, its damping and tangential constants are of the same cost but not the
/// same values: a throughput comparison, not a validation), `fix nve/sphere`, no gravity.
pub fn lammps_box_input(top: f64, dt: f64, steps: u64, skin: f64) -> String {
    let mut x = String::from("# sablier bench liggghts: the packed box for LAMMPS (written by crate::bench)\n");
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

/// The hopper of the LIGGGHTS cross-validation (`crate::validate::hopper`, Θ = 60°, the LIGGGHTS
/// law, velocity Verlet, our random fill of 3,000 grains) with orifice `d_over_r` R (8, 12 or 16),
/// for the throughput comparison on several processes: its case.
pub fn throughput_hopper(d_over_r: f64) -> Result<crate::validate::hopper::HopperCase, Error> {
    crate::validate::hopper::hopper_cases()
        .into_iter()
        .find(|c| c.d_over_r == d_over_r)
        .ok_or_else(|| Error::invalid("--d-over-r", d_over_r, "8, 12 or 16 (the hopper cases of the LIGGGHTS harness)"))
}

/// The steps of `time` (s) of a hopper case's settling at its time step, and that step (s): what
/// both codes run in the throughput comparison.
pub fn throughput_steps(inputs: &crate::validate::hopper::HopperInputs, time: f64) -> Result<u64, Error> {
    if !(time.is_finite() && time > 0.0 && time <= 1.0) {
        return Err(Error::invalid("--time", time, "a simulated time in (0, 1] s"));
    }
    Ok((time / inputs.dt).round().max(1.0) as u64)
}

/// LIGGGHTS' loop time (s) for `steps` steps of the case's settling (the orifice closed, no dump:
/// [`crate::validate::hopper::hopper_throughput_input`]) on `processes` MPI processes
/// (`mpirun -n P liggghts` when P > 1), run in `workdir` (created); and its version line.
pub fn liggghts_hopper_loop(
    c: &crate::validate::hopper::HopperCase,
    inputs: &crate::validate::hopper::HopperInputs,
    steps: u64,
    processes: usize,
    workdir: &std::path::Path,
) -> Result<(f64, String), Error> {
    let io = |e: std::io::Error| Error::Io { path: workdir.display().to_string(), source: e };
    std::fs::create_dir_all(workdir).map_err(io)?;
    std::fs::write(workdir.join("data.case"), &inputs.data).map_err(io)?;
    std::fs::write(workdir.join("cone.stl"), &inputs.stl).map_err(io)?;
    let deck = crate::validate::hopper::hopper_throughput_input(c, &inputs.scene, inputs.dt, steps);
    std::fs::write(workdir.join("in.case"), deck).map_err(io)?;
    let (text, version) = crate::validate::liggghts::invoke_liggghts_on(processes, workdir)?;
    let fail = |what: &str| Error::Io {
        path: workdir.join("log.liggghts").display().to_string(),
        source: std::io::Error::other(format!(
            "{what}; LIGGGHTS said: {}",
            text.lines().rev().take(5).collect::<Vec<_>>().join(" | ")
        )),
    };
    let line = text.lines().find(|l| l.starts_with("Loop time of")).ok_or_else(|| fail("no loop time"))?;
    // "Loop time of X on P procs for N steps with M atoms": the processes and steps must be ours.
    let words: Vec<&str> = line.split_whitespace().collect();
    let (t, p, n) = (words.get(3), words.get(5), words.get(8));
    match (
        t.and_then(|t| t.parse::<f64>().ok()),
        p.and_then(|p| p.parse::<usize>().ok()),
        n.and_then(|n| n.parse::<u64>().ok()),
    ) {
        (Some(t), Some(p), Some(n)) if p == processes && n == steps && t.is_finite() && t > 0.0 => Ok((t, version)),
        _ => Err(fail(&format!("a loop line that is not {steps} steps on {processes} procs: `{line}`"))),
    }
}

/// Our wall time (s) for the same `steps` steps from the same grains on the ranks of `comm` (one of
/// them; a collective), one thread each, from the start of the steps to the end of the gathering of
/// the grains (so on rank 0 at least the slowest rank's time); a hash of those grains' bits; this
/// rank's time split and the grains it owns at the end.
#[cfg_attr(not(feature = "mpi"), allow(dead_code))] // the MPI build's bench, and the tests
pub fn sablier_hopper_loop<C: sablier::distributed::Comm>(
    inputs: &crate::validate::hopper::HopperInputs,
    steps: u64,
    comm: C,
) -> Result<(f64, u64, sablier::distributed::Cost, usize), Error> {
    let world = sablier::run::Run::<LiggghtsHertzHistory>::new(inputs.scene.clone(), inputs.dt)?.world;
    let mut rank = sablier::distributed::Rank::new(world, comm)?;
    let start = Instant::now();
    rank.run_steps(steps)?;
    let grains = rank.gather_grains();
    Ok((start.elapsed().as_secs_f64(), grains_hash(&grains), rank.cost(), rank.owned_range().len()))
}

/// The same on one process, one thread, without ranks.
pub fn sablier_hopper_single(inputs: &crate::validate::hopper::HopperInputs, steps: u64) -> Result<(f64, u64), Error> {
    let mut world = sablier::run::Run::<LiggghtsHertzHistory>::new(inputs.scene.clone(), inputs.dt)?.world;
    pool(1)?.install(|| -> Result<(f64, u64), Error> {
        let start = Instant::now();
        world.run_steps(steps)?;
        Ok((start.elapsed().as_secs_f64(), grains_hash(&world.particles)))
    })
}

/// A hash of every bit of the grains (their bincode form), to compare runs of this binary.
pub fn grains_hash(p: &sablier::Particles) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    bincode::serialize(p).expect("grains serialise").hash(&mut h);
    h.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The throughput hopper on 2 thread ranks ends in the single process's bits after 40 steps, so
    /// the bench times the same work on both; and the time asked is checked.
    #[test]
    fn the_throughput_hopper_on_ranks_is_the_single_process_run() {
        let c = throughput_hopper(8.0).unwrap();
        let inputs = crate::validate::hopper::hopper_inputs(&c).unwrap();
        let steps = 40;
        let (_, single) = sablier_hopper_single(&inputs, steps).unwrap();
        let ranks = sablier::distributed::Threads::run(2, 1, |comm| sablier_hopper_loop(&inputs, steps, comm).unwrap());
        assert!(ranks.iter().all(|&(_, h, _, _)| h == single), "the ranks' grains differ from the single process's");
        assert!(throughput_steps(&inputs, 0.0).is_err() && throughput_steps(&inputs, f64::NAN).is_err());
        assert_eq!(throughput_steps(&inputs, 10.0 * inputs.dt).unwrap(), 10);
        assert!(throughput_hopper(10.0).is_err());
    }
}
