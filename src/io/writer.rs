//! The run folder, written as a run goes:
//!
//! ```text
//! scene.toml          the complete scene, every default filled in (rerun it with `sablier run`)
//! walls.csv           index, name and kind of each wall (the `wall` column of the wall tables)
//! energy.csv          time, kinetic energy, contacts, neighbour builds, grains, phase
//! discharge.csv       outflow per time bin: grains, mass, rates
//! summary.csv         steady-state rate ± error, Beverloo estimate, packing fraction, performance
//! snapshots/          index.csv and the Parquet tables (see [`super::snapshot`])
//! vtk/                grains.pvd and its .vtp frames, for ParaView
//! checkpoint.bin      the latest restart point (`sablier run --resume DIR`)
//! run.log             what was printed
//! ```

use super::table::CsvTable;
use super::{checkpoint, snapshot, vtk, write_atomic};
use crate::Error;
use crate::contact::ContactLaw;
use crate::run::{Due, Phase, Run};
use crate::walls::WallShape;
use std::path::{Path, PathBuf};

/// Writes the outputs of one run into its folder.
pub struct RunWriter {
    /// The run folder.
    pub dir: PathBuf,
    frames: Vec<(f64, String)>,
}

fn phase_name(p: Phase) -> &'static str {
    match p {
        Phase::Settling => "settling",
        Phase::Discharging => "discharging",
        Phase::Done => "done",
    }
}

impl RunWriter {
    /// Create the folder (it must not exist, unless `resume`) and write the static files.
    pub fn create<L: ContactLaw>(dir: &Path, run: &Run<L>, resume: bool) -> Result<Self, Error> {
        if !resume {
            if dir.exists() {
                return Err(Error::invalid(
                    "out",
                    dir.display(),
                    "a folder that does not exist yet (outputs are never overwritten; use --overwrite)",
                ));
            }
            for sub in ["snapshots", "vtk"] {
                std::fs::create_dir_all(dir.join(sub)).map_err(|e| super::io_err(dir, e))?;
            }
            write_atomic(&dir.join("scene.toml"), run.scene.to_toml().as_bytes())?;
            let mut walls = CsvTable::new(&["index", "name", "kind"]);
            for (k, w) in run.world.walls.iter().enumerate() {
                let kind = match w.shape {
                    WallShape::Plane { .. } => "plane",
                    WallShape::Disc { .. } => "disc",
                    WallShape::Cone { .. } => "cone",
                    WallShape::OrificeEdge { .. } => "orifice_edge",
                    WallShape::Cylinder { .. } => "cylinder",
                };
                walls.row([k.to_string().as_str(), &w.name, kind]);
            }
            write_atomic(&dir.join("walls.csv"), walls.finish().as_bytes())?;
        }
        // The ParaView collection lists the frames on disk up to the run's time.
        let vtk_every = run.scene.output.vtk_interval;
        let mut frames = Vec::new();
        if resume && vtk_every > 0.0 {
            // Frame m was written at step m N, at the time (m N) dt, as `write` names and lists it:
            // the same collection as the run that did not stop.
            let n = run.vtk_every_steps();
            for m in 1..=run.world.step_count / n.max(1) {
                let t = (m * n) as f64 * run.world.dt;
                let name = format!("grains_{:06}.vtp", (t / vtk_every).round() as u64);
                if dir.join("vtk").join(&name).exists() {
                    frames.push((t, name));
                }
            }
        }
        Ok(Self { dir: dir.to_path_buf(), frames })
    }

    /// Write what `due` asks for.
    pub fn write<L: crate::scene::SceneLaw>(&mut self, run: &Run<L>, due: &Due) -> Result<(), Error> {
        let w = &run.world;
        if due.snapshot {
            let entry = run.snapshots.last().expect("a snapshot entry for a due snapshot");
            let meta = [("time_s", format!("{:.9}", entry.time)), ("step", entry.step.to_string())];
            let dir = self.dir.join("snapshots");
            snapshot::write_table(
                &dir.join(format!("grains_{:06}.parquet", entry.index)),
                &snapshot::grains(
                    &w.particles,
                    run.scene.output.snapshot_columns == crate::scene::SnapshotColumns::All,
                ),
                &meta,
            )?;
            let walls = snapshot::contacts(&w.wall_contacts(), ["grain", "wall"], ["fx_N", "fy_N", "fz_N"]);
            snapshot::write_table(&dir.join(format!("walls_{:06}.parquet", entry.index)), &walls, &meta)?;
            if run.scene.output.grain_contacts {
                let c = snapshot::contacts(&w.grain_contacts(), ["grain_a", "grain_b"], ["fx_N", "fy_N", "fz_N"]);
                snapshot::write_table(&dir.join(format!("contacts_{:06}.parquet", entry.index)), &c, &meta)?;
            }
        }
        if due.vtk {
            let k = (w.time / run.scene.output.vtk_interval).round() as u64;
            let name = format!("grains_{k:06}.vtp");
            write_atomic(
                &self.dir.join("vtk").join(&name),
                match &w.clumps {
                    Some(c) => vtk::members_vtp(c),
                    None => vtk::grains_vtp(&w.particles),
                }
                .as_bytes(),
            )?;
            self.frames.push((w.time, name));
            write_atomic(&self.dir.join("vtk").join("grains.pvd"), vtk::collection(&self.frames).as_bytes())?;
        }
        if due.checkpoint {
            self.tables(run)?;
            checkpoint::write(&self.dir.join("checkpoint.bin"), run)?;
        }
        Ok(())
    }

    /// Write the time series and the snapshot index.
    pub fn tables<L: ContactLaw>(&self, run: &Run<L>) -> Result<(), Error> {
        let mut e = CsvTable::new(&["time_s", "kinetic_energy_J", "contacts", "neighbour_builds", "grains", "phase"]);
        for r in &run.energy {
            e.row([
                format!("{:.6}", r.time),
                format!("{:e}", r.kinetic_energy),
                r.contacts.to_string(),
                r.builds.to_string(),
                r.grains.to_string(),
                phase_name(r.phase).to_string(),
            ]);
        }
        write_atomic(&self.dir.join("energy.csv"), e.finish().as_bytes())?;
        let mut s = CsvTable::new(&["index", "step", "time_s", "phase"]);
        for x in &run.snapshots {
            s.row([x.index.to_string(), x.step.to_string(), format!("{:.9}", x.time), phase_name(x.phase).to_string()]);
        }
        write_atomic(&self.dir.join("snapshots").join("index.csv"), s.finish().as_bytes())?;
        if let Some(c) = &run.outflow {
            write_atomic(&self.dir.join("discharge.csv"), c.csv(run.world.time).as_bytes())?;
        }
        Ok(())
    }

    /// Write `summary.csv` (quantity, value, unit) from `rows`.
    pub fn summary(&self, rows: &[(&str, f64, &str)]) -> Result<(), Error> {
        let mut s = CsvTable::new(&["quantity", "value", "unit"]);
        for (q, v, u) in rows {
            s.row([q, format!("{v:e}").as_str(), u]);
        }
        write_atomic(&self.dir.join("summary.csv"), s.finish().as_bytes())
    }
}
