//! What a run of a scene will need: memory, and disk for its snapshots, VTK frames, checkpoint and
//! tables, estimated before it starts, against what the machine has free. `sablier check` prints
//! the estimate and `sablier run` refuses a scene whose estimate exceeds what is free, with the
//! numbers (`--ignore-resources` overrides).
//!
//! The per-grain sizes are upper estimates from measured runs (2-core AMD EPYC VM, 2026-12-22,
//! `scenes/thesis/d8r_theta60_kt100.toml`, 20,000 grains): a discharging run peaked at 57 MB of
//! resident memory (VmHWM), 2.4 kB per grain above the 9 MB of a 2,000-grain fill; a snapshot file
//! held 75 B per grain with all 11 columns, a VTK frame 120 B, a checkpoint of the dense packing
//! 425 B. Clumps count their member spheres.

use super::{Scene, SnapshotColumns};
use crate::Error;
use std::path::Path;

/// Resident memory of a run besides its grains (bytes): the binary, the thread pools, the buffers.
pub const MEMORY_BASE: f64 = 16e6;
/// Resident memory per contact sphere (bytes): its state, contact histories, neighbour lists and
/// the transient buffers of a checkpoint and a snapshot.
pub const MEMORY_PER_SPHERE: f64 = 3000.0;
/// Bytes per grain of a snapshot with every column (Snappy-compressed Parquet).
pub const SNAPSHOT_PER_GRAIN_ALL: f64 = 92.0;
/// Bytes per grain of a snapshot with the analyses' 8 columns.
pub const SNAPSHOT_PER_GRAIN_ANALYSIS: f64 = 92.0 * 8.0 / 11.0;
/// Bytes per contact sphere of a VTK frame.
pub const VTK_PER_SPHERE: f64 = 150.0;
/// Bytes per contact sphere of a checkpoint.
pub const CHECKPOINT_PER_SPHERE: f64 = 500.0;
/// Bytes of a checkpoint besides its spheres (its scene and time series).
pub const CHECKPOINT_BASE: f64 = 65536.0;
/// Bytes of each snapshot besides its grains (two Parquet files' metadata and the wall contacts of
/// a small run).
pub const SNAPSHOT_BASE: f64 = 4096.0;
/// Bytes of each VTK frame besides its spheres.
pub const VTK_BASE: f64 = 1024.0;
/// Bytes per row of the time series (energy.csv, the snapshot index).
pub const TABLE_ROW: f64 = 100.0;

/// The estimate (bytes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Resources {
    /// Peak resident memory.
    pub memory: f64,
    /// Snapshots (grains and wall contacts), all of them.
    pub snapshots: f64,
    /// VTK frames, all of them.
    pub vtk: f64,
    /// The checkpoint and its temporary copy while it is replaced.
    pub checkpoint: f64,
    /// The CSV tables.
    pub tables: f64,
}

impl Resources {
    /// Disk for the whole run (bytes).
    pub fn disk(&self) -> f64 {
        self.snapshots + self.vtk + self.checkpoint + self.tables
    }

    /// An error naming the numbers when the estimate exceeds what `free` says is free (a quantity
    /// `free` does not know is not checked).
    pub fn check(&self, free: &Free) -> Result<(), Error> {
        let mut short = Vec::new();
        if let Some(m) = free.memory
            && self.memory > m as f64
        {
            short.push(format!("memory: needs about {}, {} available", bytes(self.memory), bytes(m as f64)));
        }
        if let Some(d) = free.disk
            && self.disk() > d as f64
        {
            short.push(format!(
                "disk: needs about {} (snapshots {}, VTK {}, checkpoint {}, tables {}), {} free",
                bytes(self.disk()),
                bytes(self.snapshots),
                bytes(self.vtk),
                bytes(self.checkpoint),
                bytes(self.tables),
                bytes(d as f64)
            ));
        }
        if short.is_empty() {
            Ok(())
        } else {
            Err(Error::Resources {
                what: format!(
                    "{}; reduce grains.count, output.snapshot_interval or output.vtk_interval, free space, \
                     or override with --ignore-resources",
                    short.join("; ")
                ),
            })
        }
    }
}

/// What the machine has free (bytes); None where it cannot tell.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Free {
    /// Memory available to a new process (`MemAvailable` of /proc/meminfo).
    pub memory: Option<u64>,
    /// Free space on the file system of the output folder.
    pub disk: Option<u64>,
}

impl Free {
    /// What is free for a run writing into `dir` (which need not exist yet: its nearest existing
    /// ancestor's file system counts).
    pub fn for_output(dir: &Path) -> Self {
        let mut probe = if dir.as_os_str().is_empty() { Path::new(".") } else { dir };
        while !probe.exists() {
            probe = match probe.parent() {
                Some(p) if !p.as_os_str().is_empty() => p,
                _ => Path::new("."),
            };
        }
        Self { memory: mem_available(), disk: fs4::available_space(probe).ok() }
    }
}

/// `MemAvailable` of /proc/meminfo (bytes); None off Linux or where it is missing.
fn mem_available() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// The peak resident memory of this process so far (`VmHWM` of /proc/self/status, bytes); None
/// off Linux.
pub fn peak_memory() -> Option<u64> {
    status_bytes("VmHWM:")
}

/// The resident memory of this process now (`VmRSS` of /proc/self/status, bytes); None off Linux.
pub fn resident_memory() -> Option<u64> {
    status_bytes("VmRSS:")
}

/// A size in kB of /proc/self/status, in bytes.
fn status_bytes(key: &str) -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = text.lines().find(|l| l.starts_with(key))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// A size in words: "3.2 GB".
pub fn bytes(b: f64) -> String {
    let units = [("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)];
    units.iter().find(|u| b >= u.1).map_or(format!("{b:.0} B"), |(u, s)| format!("{:.1} {u}", b / s))
}

impl Scene {
    /// The estimate of what a run of this scene needs ([`Resources`]).
    pub fn resources(&self) -> Resources {
        let spheres = self.grains.count as f64 * self.clump_template().map_or(1, |t| t.radii.len()) as f64;
        let o = &self.output;
        let time = self.fill.settle_max_time + self.discharge.duration;
        let count = |interval: f64, span: f64| if interval > 0.0 { (span / interval).floor() + 1.0 } else { 0.0 };
        let snapshot_span = if o.snapshot_settling { time } else { self.discharge.duration };
        let per_grain = match o.snapshot_columns {
            SnapshotColumns::All => SNAPSHOT_PER_GRAIN_ALL,
            SnapshotColumns::Analysis => SNAPSHOT_PER_GRAIN_ANALYSIS,
        };
        let snapshots = count(o.snapshot_interval, snapshot_span);
        Resources {
            memory: MEMORY_BASE + MEMORY_PER_SPHERE * spheres,
            snapshots: snapshots * (self.grains.count as f64 * per_grain + SNAPSHOT_BASE),
            vtk: count(o.vtk_interval, time) * (spheres * VTK_PER_SPHERE + VTK_BASE),
            checkpoint: if o.checkpoint_interval > 0.0 {
                2.0 * (CHECKPOINT_PER_SPHERE * spheres + CHECKPOINT_BASE)
            } else {
                0.0
            },
            tables: (count(o.energy_interval, time) + snapshots) * TABLE_ROW,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The estimate grows with the grains as its per-grain sizes say, and a shortfall names the
    /// resource and both numbers; an unknown free amount is not checked.
    #[test]
    fn estimate_and_refusal() {
        let mut s = Scene::default();
        s.grains.count = 1000;
        let a = s.resources();
        s.grains.count = 2000;
        let b = s.resources();
        assert!((b.memory - a.memory - 1000.0 * MEMORY_PER_SPHERE).abs() < 1e-6);
        assert!((b.checkpoint - a.checkpoint - 2000.0 * CHECKPOINT_PER_SPHERE).abs() < 1e-6);
        let tight = Free { memory: Some(1_000), disk: Some(1_000) };
        let msg = b.check(&tight).unwrap_err().to_string();
        assert!(msg.contains("memory: needs about") && msg.contains("1.0 kB available"), "{msg}");
        assert!(msg.contains("disk: needs about") && msg.contains("--ignore-resources"), "{msg}");
        assert!(b.check(&Free::default()).is_ok());
        assert_eq!(bytes(3.25e9), "3.2 GB");
        assert_eq!(bytes(12.0), "12 B");
    }

    /// 10^8 grains need about 300 GB of memory: more than any workstation has free.
    #[test]
    fn a_hundred_million_grains_are_refused_on_a_workstation() {
        let mut s = Scene::default();
        s.grains.count = 100_000_000;
        let r = s.resources();
        assert!(r.memory > 2.9e11, "{r:?}");
        let msg = r.check(&Free { memory: Some(24 << 30), disk: None }).unwrap_err().to_string();
        assert!(msg.starts_with("not enough resources for this run: memory: needs about 300.0 GB"), "{msg}");
    }
}
