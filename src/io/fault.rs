//! Fault injection for the crash tests (`tests/crash.rs`). The environment variable
//! `SABLIER_FAULT_WRITE` makes the Nth file write of a process ([`super::write_atomic`], through
//! which every table, snapshot, VTK frame and checkpoint goes; counted from 1) go wrong half-way:
//!
//! - `N:abort`: the first half of the file's bytes reach its temporary file, then the process
//!   aborts, with no unwinding and no cleanup (what SIGKILL or a power cut leaves behind);
//! - `N:full`: the Nth write and every later one fail as on a full disk (`ENOSPC`, os error 28)
//!   after half of their bytes.
//!
//! Unset (the default, and for every user), a write costs one atomic increment. A value that does
//! not parse is ignored.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

/// What a planned fault does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// Abort the process half-way through the write.
    Abort,
    /// Fail the write as a full disk would.
    Full,
}

/// The fault planned by `SABLIER_FAULT_WRITE`: (the write it hits, what it does).
fn plan() -> Option<(u64, Fault)> {
    static PLAN: OnceLock<Option<(u64, Fault)>> = OnceLock::new();
    *PLAN.get_or_init(|| {
        let v = std::env::var("SABLIER_FAULT_WRITE").ok()?;
        let (n, what) = v.split_once(':')?;
        let fault = match what {
            "abort" => Fault::Abort,
            "full" => Fault::Full,
            _ => return None,
        };
        Some((n.trim().parse().ok().filter(|&n| n >= 1)?, fault))
    })
}

static WRITES: AtomicU64 = AtomicU64::new(0);

/// Count a file write starting now and say which fault, if any, hits it.
pub(super) fn next_write() -> Option<Fault> {
    let k = WRITES.fetch_add(1, Ordering::Relaxed) + 1;
    match plan()? {
        (n, Fault::Abort) if k == n => Some(Fault::Abort),
        (n, Fault::Full) if k >= n => Some(Fault::Full),
        _ => None,
    }
}
