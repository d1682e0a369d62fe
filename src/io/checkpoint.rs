//! Exact restart files. A checkpoint is the whole [`Run`] (world, contact history, neighbour list,
//! random generator, counters, time series), serialised with bincode behind a header:
//!
//! ```text
//! magic "SABLIER\0" (8 bytes) | format version u32 | law u8 (0 thesis, 1 liggghts)
//! | payload length u64 | CRC-32 of the payload u32 | payload
//! ```
//!
//! The payload of version 5 is the run, its scene as TOML text (so that a scene key added later
//! reads back with its default), followed by the neighbour list's per-grain reach
//! ([`crate::neighbour::NeighbourList::reach`]), which decides when the next rebuild comes and so
//! must be restored for the same bits. Versions 3 and 4 stored the scene field by field and the
//! thesis law without its friction-rule keys ([`crate::contact::SlipRule`]); they are refused with
//! a message naming the last sablier that reads them (commit e59b15b, 2026-12-15).
//!
//! A truncated or corrupt file is an [`Error::Checkpoint`] naming what is wrong, never a panic.
//! Restoring gives the same bits as running on: a run of 2N steps and a run of N steps, checkpoint,
//! restore and N steps end identical (tested).

use crate::Error;
use crate::contact::{ContactLaw, LiggghtsHertzHistory, ThesisContact};
use crate::run::Run;
use std::path::Path;

const MAGIC: &[u8; 8] = b"SABLIER\0";
const VERSION: u32 = 5;
/// The oldest format version this sablier reads.
const OLDEST: u32 = 5;
/// The last sablier commit that reads formats 3 and 4.
const LAST_READER_OF_4: &str = "e59b15b (2026-12-15)";
const HEADER: usize = 8 + 4 + 1 + 8 + 4;

/// A restored run, with its law.
pub enum AnyRun {
    /// The thesis law.
    Thesis(Box<Run<ThesisContact>>),
    /// The LIGGGHTS law.
    Liggghts(Box<Run<LiggghtsHertzHistory>>),
}

/// Which law a run uses, for the header.
pub trait LawTag {
    /// The header byte.
    const TAG: u8;
}
impl LawTag for ThesisContact {
    const TAG: u8 = 0;
}
impl LawTag for LiggghtsHertzHistory {
    const TAG: u8 = 1;
}

/// The checkpoint bytes of a run.
pub fn to_bytes<L: ContactLaw + LawTag>(run: &Run<L>) -> Vec<u8> {
    let payload = bincode::serialize(&(run, run.world.neighbours.reach())).expect("a run always serialises");
    let mut out = Vec::with_capacity(HEADER + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.push(L::TAG);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
    out.extend_from_slice(&payload);
    out
}

/// Restore a run from checkpoint bytes; `path` names the source in errors.
pub fn from_bytes(bytes: &[u8], path: &str) -> Result<AnyRun, Error> {
    let bad = |what: String| Error::Checkpoint { path: path.to_string(), what };
    if bytes.len() < HEADER || &bytes[..8] != MAGIC {
        return Err(bad("not a sablier checkpoint (bad magic or shorter than its header)".into()));
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if (3..OLDEST).contains(&version) {
        return Err(bad(format!(
            "format version {version}, written before scenes were stored as text; this sablier reads version \
             {VERSION}: resume the run with sablier {LAST_READER_OF_4} (`git checkout e59b15b`) or start it again"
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
    let decode = |e: bincode::Error| bad(format!("cannot decode the run ({e})"));
    Ok(match tag {
        0 => AnyRun::Thesis(Box::new(restore(payload, version).map_err(decode)?)),
        1 => AnyRun::Liggghts(Box::new(restore(payload, version).map_err(decode)?)),
        t => return Err(bad(format!("unknown contact law tag {t}"))),
    })
}

/// The run of a payload of format `version`, its scratch restored.
fn restore<L: ContactLaw>(payload: &[u8], version: u32) -> Result<Run<L>, bincode::Error> {
    debug_assert_eq!(version, VERSION);
    let (mut r, reach): (Run<L>, Vec<f64>) = bincode::deserialize(payload)?;
    r.world.neighbours.set_reach(reach);
    r.world.restore_scratch();
    r.world.keep_pair_forces = r.scene.output.grain_contacts;
    Ok(r)
}

/// Write a checkpoint file atomically.
pub fn write<L: ContactLaw + LawTag>(path: &Path, run: &Run<L>) -> Result<(), Error> {
    super::write_atomic(path, &to_bytes(run))
}

/// Read a checkpoint file.
pub fn read(path: &Path) -> Result<AnyRun, Error> {
    let bytes = std::fs::read(path).map_err(|e| super::io_err(path, e))?;
    from_bytes(&bytes, &path.display().to_string())
}
