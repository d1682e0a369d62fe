//! Exact restart files. A checkpoint is the whole [`Run`] (world, contact history, neighbour list,
//! random generator, counters, time series), serialised with bincode behind a header:
//!
//! ```text
//! magic "SABLIER\0" (8 bytes) | format version u32 | law u8 (SceneLaw::TAG: 0 thesis, 1 liggghts)
//! | payload length u64 | CRC-32 of the payload u32 | payload
//! ```
//!
//! The payload of version 6 is the run, its scene as TOML text (so that a scene key added later
//! reads back with its default), followed by the neighbour list's per-grain reach
//! ([`crate::neighbour::NeighbourList::reach`]), which decides when the next rebuild comes and so
//! must be restored for the same bits. Version 7 adds after them the EPSD rolling springs of the
//! pair and wall slots ([`crate::contact::rolling`]; empty without that model); a version-6 file,
//! written before rolling resistance, reads as one without springs. The contact laws are not in it: a restored run takes them
//! from its scene ([`crate::scene::Scene::laws`]), as [`Run::new`] does, so a law key added later
//! does not change the format either. Older versions are refused with a message naming the last
//! sablier that reads them: 1 (commit bb2ba8c, 2026-12-12) before grains were sorted by cell, 2
//! (37c6a08, 2026-12-12) before clumps, 3 and 4 stored the scene field by field (commit e59b15b,
//! 2026-12-15), 5 stored the laws field by field (commit 7f881da, 2026-12-18). A file of each is
//! kept in tests/data/checkpoints/.
//!
//! A truncated or corrupt file is an [`Error::Checkpoint`] naming what is wrong, never a panic.
//! Restoring gives the same bits as running on: a run of 2N steps and a run of N steps, checkpoint,
//! restore and N steps end identical (tested).

use crate::Error;
use crate::run::Run;
use crate::scene::{LawVisitor, SceneLaw, visit_tag};
use std::path::Path;

const MAGIC: &[u8; 8] = b"SABLIER\0";
const VERSION: u32 = 7;
/// The oldest format version this sablier reads.
const OLDEST: u32 = 6;
/// The last sablier commit that reads each older format, and what changed after it.
const LAST_READERS: [(u32, &str, &str); 5] = [
    (1, "bb2ba8c (2026-12-12)", "before grains were sorted by cell"),
    (2, "37c6a08 (2026-12-12)", "before clumps"),
    (3, "e59b15b (2026-12-15)", "before scenes were stored as text"),
    (4, "e59b15b (2026-12-15)", "before scenes were stored as text"),
    (5, "7f881da (2026-12-18)", "with its contact laws stored field by field"),
];
const HEADER: usize = 8 + 4 + 1 + 8 + 4;

/// What to do with a restored run, whatever its law: [`visit_bytes`] and [`visit`] call it with
/// the run of the law the checkpoint names.
pub trait RunVisitor {
    /// What it returns.
    type Output;
    /// Use the restored run.
    fn visit<L: SceneLaw>(self, run: Run<L>) -> Self::Output;
}

/// The checkpoint bytes of a run.
pub fn to_bytes<L: SceneLaw>(run: &Run<L>) -> Vec<u8> {
    let nl = &run.world.neighbours;
    let payload =
        bincode::serialize(&(run, nl.reach(), &nl.pair_rolling, &nl.wall_rolling)).expect("a run always serialises");
    let mut out = Vec::with_capacity(HEADER + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.push(L::TAG);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
    out.extend_from_slice(&payload);
    out
}

/// The payload and format version of checkpoint bytes, checked, and the law tag of its header;
/// `path` names the source in errors.
fn open<'a>(bytes: &'a [u8], path: &str) -> Result<(u8, &'a [u8], u32), Error> {
    let bad = |what: String| Error::Checkpoint { path: path.to_string(), what };
    if bytes.len() < HEADER || &bytes[..8] != MAGIC {
        return Err(bad("not a sablier checkpoint (bad magic or shorter than its header)".into()));
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if let Some((_, commit, what)) = LAST_READERS.iter().find(|r| r.0 == version) {
        let hash = commit.split(' ').next().unwrap_or(commit);
        return Err(bad(format!(
            "format version {version}, written {what}; this sablier reads version {VERSION}: resume the run \
             with sablier {commit} (`git checkout {hash}`) or start it again"
        )));
    }
    if !(OLDEST..=VERSION).contains(&version) {
        return Err(bad(format!("format version {version}, this sablier reads versions {OLDEST} to {VERSION}")));
    }
    let tag = bytes[12];
    let len = u64::from_le_bytes(bytes[13..21].try_into().expect("8 bytes")) as usize;
    let crc = u32::from_le_bytes(bytes[21..25].try_into().expect("4 bytes"));
    let payload = &bytes[HEADER..];
    if payload.len() != len {
        return Err(bad(format!("truncated: {} payload bytes of {len}", payload.len())));
    }
    if crc32fast::hash(payload) != crc {
        return Err(bad("corrupt: the CRC-32 of its payload does not match".into()));
    }
    Ok((tag, payload, version))
}

/// Restore the run of checkpoint bytes and hand it to `visitor`, with the law its header names;
/// `path` names the source in errors.
pub fn visit_bytes<V: RunVisitor>(bytes: &[u8], path: &str, visitor: V) -> Result<V::Output, Error> {
    struct Restore<'a, V> {
        payload: &'a [u8],
        version: u32,
        path: &'a str,
        visitor: V,
    }
    impl<V: RunVisitor> LawVisitor for Restore<'_, V> {
        type Output = Result<V::Output, Error>;
        fn visit<L: SceneLaw>(self) -> Self::Output {
            Ok(self.visitor.visit(restore::<L>(self.payload, self.version, self.path)?))
        }
    }
    let (tag, payload, version) = open(bytes, path)?;
    visit_tag(tag, Restore { payload, version, path, visitor }).unwrap_or_else(|| {
        Err(Error::Checkpoint { path: path.to_string(), what: format!("unknown contact law tag {tag}") })
    })
}

/// Restore the run of checkpoint bytes as a run of law `L`; an error if the checkpoint holds
/// another law. `path` names the source in errors.
pub fn from_bytes<L: SceneLaw>(bytes: &[u8], path: &str) -> Result<Run<L>, Error> {
    let (tag, payload, version) = open(bytes, path)?;
    if tag != L::TAG {
        return Err(Error::Checkpoint {
            path: path.to_string(),
            what: format!("holds a run of law tag {tag}, not of model.kind = \"{}\"", L::KIND),
        });
    }
    restore(payload, version, path)
}

/// The run of a payload of format `version` read from `path`: its scratch restored, its laws and
/// rolling resistance taken from its scene.
fn restore<L: SceneLaw>(payload: &[u8], version: u32, path: &str) -> Result<Run<L>, Error> {
    debug_assert!((OLDEST..=VERSION).contains(&version));
    let bad = |what: String| Error::Checkpoint { path: path.to_string(), what };
    let decode = |e: bincode::Error| bad(format!("cannot decode the run ({e})"));
    type Springs = Vec<crate::Vec3>;
    let (mut r, reach, pair_rolling, wall_rolling): (Run<L>, Vec<f64>, Springs, Springs) = if version == 6 {
        let (r, reach) = bincode::deserialize(payload).map_err(decode)?;
        (r, reach, Vec::new(), Vec::new())
    } else {
        bincode::deserialize(payload).map_err(decode)?
    };
    r.world.neighbours.pair_rolling = pair_rolling;
    r.world.neighbours.wall_rolling = wall_rolling;
    // A payload whose CRC holds may still disagree with itself (written by hand, or a bug): refuse
    // it here rather than index out of bounds in the first step.
    let n = r.world.particles.len();
    let inconsistent = |what: String| bad(format!("inconsistent: {what}"));
    r.world.particles.check_lengths().map_err(inconsistent)?;
    r.world.neighbours.check_restored(n, r.world.walls.len()).map_err(inconsistent)?;
    if !reach.is_empty() && reach.len() != n {
        return Err(inconsistent(format!("{} reach entries for {n} grains", reach.len())));
    }
    let (law, wall_law) = r.scene.laws::<L>().map_err(|e| bad(format!("its scene does not give its law ({e})")))?;
    r.world.law = law;
    r.world.wall_law = wall_law;
    let rolling = r.scene.rolling.rolling();
    let nl = &r.world.neighbours;
    for (what, springs, slots) in
        [("pair", nl.pair_rolling.len(), nl.pairs.len()), ("wall", nl.wall_rolling.len(), nl.wall_pairs.len())]
    {
        if rolling.has_spring() && version > 6 && springs != slots {
            return Err(inconsistent(format!("{springs} rolling springs for {slots} {what} slots")));
        }
    }
    r.world.set_rolling(rolling);
    r.world.neighbours.set_reach(reach);
    r.world.restore_scratch();
    r.world.keep_pair_forces = r.scene.output.grain_contacts;
    Ok(r)
}

/// Write a checkpoint file atomically.
pub fn write<L: SceneLaw>(path: &Path, run: &Run<L>) -> Result<(), Error> {
    super::write_atomic(path, &to_bytes(run))
}

/// Read a checkpoint file and hand its run to `visitor` ([`visit_bytes`]).
pub fn visit<V: RunVisitor>(path: &Path, visitor: V) -> Result<V::Output, Error> {
    let bytes = std::fs::read(path).map_err(|e| super::io_err(path, e))?;
    visit_bytes(&bytes, &path.display().to_string(), visitor)
}

/// Read a checkpoint file of a run of law `L` ([`from_bytes`]).
pub fn read<L: SceneLaw>(path: &Path) -> Result<Run<L>, Error> {
    let bytes = std::fs::read(path).map_err(|e| super::io_err(path, e))?;
    from_bytes(&bytes, &path.display().to_string())
}
