//! The measurements behind `sablier bench`: threads, sizes, numerical stability and run time
//! against error. Each returns its table; the command prints it. Timings are ratios measured in
//! one process (variants alternated on the same state), never asserted in tests.
//!
//! Files by table: `scaling` (threads, sizes), `stability`, `accuracy` (run time against error,
//! hopper), `peers` (LIGGGHTS and LAMMPS throughput), `skip` (what each skipped piece saves). Part of
//! the application (the `sablier` binary), above the engine it measures.

use sablier::contact::{ContactLaw, LiggghtsHertzHistory, ThesisContact};
use sablier::integrate::Integrator;
use sablier::scene::{LawVisitor, Scene, SceneLaw};
use sablier::testing::{head_on, packed_box};
use sablier::{Error, Vec3, World};
use std::time::Instant;

use sablier::sched::pool;

mod accuracy;
mod peers;
mod scaling;
mod skip;
mod stability;

pub use accuracy::*;
pub use peers::*;
pub use scaling::*;
pub use skip::*;
pub use stability::*;

/// A packed box of `n` grains with the thesis law at dt = 1e-6 s, Gear-5, sorted by cell.
pub fn packed_world(n: usize) -> Result<World<ThesisContact>, Error> {
    let (p, walls) = packed_box(n, 1);
    let mut w =
        World::new(p, walls, ThesisContact::THESIS, Vec3::new(0.0, 0.0, -10.0), 1e-6, Integrator::default(), 1e-3)?;
    w.sort_grains = true;
    w.step()?;
    Ok(w)
}
