//! The world and its time step: particles, walls, one contact law, the neighbour list.
//!
//! One step (DESIGN.md, "the data flow"):
//! 1. integrator first half (Gear predictor, eq. 4.1; or Verlet kick-drift);
//! 2. neighbour list rebuilt if some grain moved more than half the skin;
//! 3. contact forces, in parallel over slabs of grains (even slabs, then odd ones), pair slots four
//!    at a time in vector lanes, one slot per pair and per grain-wall candidate;
//! 4. per-grain sums in a fixed order set by the slabs (same bits on any number of threads);
//! 5. integrator second half (Gear corrector, eq. 4.2; or Verlet kick);
//! 6. a finiteness check that names the grain if the state diverged.
//!
//! Within [`World::run_steps`], steps 1-2 of the next step are done on each slab's grains right
//! after their step 5, while they are in cache.
//!
//! The world is generic over the contact law `L`, so the law is inlined in the contact loop.
//!
//! Files along the step: this one holds the world and its API; [`passes`](self) the per-grain
//! passes (integrator halves, checks, views), `kernel` the per-contact kernels, `sweep` the
//! contact sweep over slabs, `simd` the AVX2 switch, `contacts` what an evaluation leaves for the
//! outputs; [`ledger`] books the energy of a step.

use crate::clump::Clumps;
use crate::contact::lanes::{F4, Lane, LaneHistory, V3, Wide};
use crate::contact::{ContactGeometry, ContactLaw, TangentialHistory, relative_kinematics};
use crate::integrate::{Integrator, gear5, verlet};
use crate::neighbour::{NeighbourList, Tracker};
use crate::walls::{PreparedShape, Wall};
use crate::{Error, Particles, ParticlesChunk, Vec3, sched};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

mod contacts;
mod kernel;
pub mod ledger;
mod passes;
mod simd;
mod sweep;

pub(crate) use contacts::overlapping_pairs;
use passes::*;
pub use simd::{set_avx2, uses_avx2};
use sweep::*;

/// What a pair slot keeps of a force evaluation when the grain contacts are asked for: the force
/// on `i` (N; `j` receives its opposite).
#[derive(Clone, Copy, Debug, Default)]
struct PairOut {
    force: Vec3,
}

/// What one contact slot contributes: force on `i` and the torques on `i` and `j` (world frame).
#[derive(Clone, Copy, Debug, Default)]
struct SlotOut {
    /// Force on `i` (N); `j` receives its opposite.
    force: Vec3,
    /// Torque on `i` (N m).
    torque_i: Vec3,
    /// Torque on `j` (N m).
    torque_j: Vec3,
}

/// What the pair loop reads of a grain, packed together (position, radius; velocity, mass; angular
/// velocity): one or two cache lines per neighbour instead of one per array. Refilled from the
/// particle arrays at every force evaluation.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(32))]
struct GrainView {
    /// Centre (m).
    x: Vec3,
    /// Radius (m).
    r: f64,
    /// Velocity (m/s).
    v: Vec3,
    /// Mass (kg).
    m: f64,
    /// Angular velocity, world frame (rad/s).
    w: Vec3,
    /// Zero: makes the view three rows of four `f64` ([`GrainView::rows`]).
    pad: f64,
}

// The view is three rows of four f64 (x, r | v, m | w, pad): repr(C), Vec3 is repr(C) [f64; 3].
const _: () = assert!(std::mem::size_of::<GrainView>() == 96 && std::mem::align_of::<GrainView>() == 32);

impl GrainView {
    /// The view of grain `i` of chunk `g`.
    #[inline(always)]
    fn of(g: &ParticlesChunk, i: usize) -> Self {
        GrainView { x: g.position[i], r: g.radius[i], v: g.velocity[i], m: g.mass[i], w: g.omega[i], pad: 0.0 }
    }

    /// The view as three rows of four values: `[x, y, z, r]`, `[vx, vy, vz, m]`, `[wx, wy, wz, 0]`.
    #[inline(always)]
    fn rows(&self) -> &[[f64; 4]; 3] {
        // SAFETY: repr(C) of twelve initialised f64 (nalgebra's Vector3<f64> is repr(C) over
        // [f64; 3]), size and alignment checked above.
        unsafe { &*(self as *const GrainView as *const [[f64; 4]; 3]) }
    }
}

/// What a rank of a distributed run does between the first half of a step and its contact forces
/// ([`World::step_with`]): given the world and whether some of its grains moved beyond their
/// reach, rebuild the list if any rank needs it, and say whether it did.
pub type RebuildHook<'a, L> = dyn FnMut(&mut World<L>, bool) -> Result<bool, Error> + 'a;

/// One contact for output: the two parties, the contact point (m) and a force (N).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactRecord {
    /// First party: a grain id.
    pub a: u32,
    /// Second party: a grain id, or a wall index for grain-wall contacts.
    pub b: u32,
    /// Contact point (m).
    pub point: Vec3,
    /// Force (N), see the producing method for which party it acts on.
    pub force: Vec3,
}

/// A simulation: grains, walls, the contact law, gravity, the integrator and its time step.
///
/// It serialises completely (for checkpoints), except its two laws, which come back as
/// `L::default()` (a [`crate::run::Run`] sets them again from its scene), and the per-slot scratch
/// of the last force evaluation; call [`World::restore_scratch`] after deserialising.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(bound(serialize = "L: ContactLaw", deserialize = "L: ContactLaw + Default"))]
pub struct World<L: ContactLaw> {
    /// The grains.
    pub particles: Particles,
    /// The walls.
    pub walls: Vec<Wall>,
    /// The contact law of grain-grain contacts (not serialised).
    #[serde(skip)]
    pub law: L,
    /// The contact law of grain-wall contacts: `law` unless set apart ([`World::with_wall_law`],
    /// e.g. a wall friction other than the grains'); not serialised.
    #[serde(skip)]
    pub wall_law: L,
    /// The rolling resistance of grain-grain and grain-wall contacts ([`World::with_rolling`]);
    /// none unless set. Not serialised: a run sets it from its scene, as the laws.
    #[serde(skip)]
    pub rolling: crate::contact::Rolling,
    /// Gravitational acceleration (m/s²); the thesis uses `(0, 0, −10)`.
    pub gravity: Vec3,
    /// Time step Δt (s).
    pub dt: f64,
    /// Simulated time (s).
    pub time: f64,
    /// Steps done.
    pub step_count: u64,
    /// The integrator.
    pub integrator: Integrator,
    /// Verlet list, wall candidates and contact history.
    pub neighbours: NeighbourList,
    /// Reorder the grains by cell at each neighbour-list rebuild (faster for large systems; the
    /// grain indices then change, the ids do not). Off by default; scene runs turn it on.
    pub sort_grains: bool,
    #[serde(skip)]
    pair_out: Vec<PairOut>,
    #[serde(skip)]
    wall_out: Vec<SlotOut>,
    #[serde(skip)]
    views: Vec<GrainView>,
    /// The walls prepared for the force evaluation (`None`: disabled), refilled at each.
    #[serde(skip)]
    shapes: Vec<Option<PreparedShape>>,
    /// Keep every pair's force of the last evaluation for [`World::grain_contacts`]. Without it the
    /// evaluation adds the pair forces straight into the grains and keeps none; with it, they are
    /// also stored (the same additions: the same bits). Not serialised: the run sets it from its
    /// scene.
    #[serde(skip)]
    pub keep_pair_forces: bool,
    /// The member spheres of clump bodies, when the grains are clumps (see [`crate::clump`]): the
    /// contacts are then between members, and the neighbour list indexes members, not grains.
    pub clumps: Option<Clumps>,
    initialised: bool,
}

impl<L: ContactLaw> World<L> {
    /// A world with the given grains, walls, law, gravity (m/s²), time step (s), integrator and
    /// neighbour skin (m). Checks the inputs it can check alone.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        particles: Particles,
        walls: Vec<Wall>,
        law: L,
        gravity: Vec3,
        dt: f64,
        integrator: Integrator,
        skin: f64,
    ) -> Result<Self, Error> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(Error::invalid("dt", dt, "a finite time step > 0 s"));
        }
        if !(skin > 0.0 && skin.is_finite()) {
            return Err(Error::invalid("skin", skin, "a finite distance > 0 m"));
        }
        if integrator == Integrator::VelocityVerlet && particles.orientation.is_some() {
            let anisotropic = particles.inertia.iter().any(|i| i.x != i.y || i.y != i.z);
            if anisotropic {
                return Err(Error::invalid(
                    "integrator",
                    "velocity-verlet",
                    "gear5 for bodies with unequal principal moments (Verlet rotation is for spheres)",
                ));
            }
        }
        let mut neighbours = NeighbourList::new(skin);
        neighbours.keep_history = L::HAS_HISTORY;
        Ok(Self {
            particles,
            walls,
            law,
            wall_law: law,
            rolling: crate::contact::Rolling::NONE,
            gravity,
            dt,
            time: 0.0,
            step_count: 0,
            integrator,
            neighbours,
            sort_grains: false,
            pair_out: Vec::new(),
            wall_out: Vec::new(),
            views: Vec::new(),
            shapes: Vec::new(),
            keep_pair_forces: false,
            clumps: None,
            initialised: false,
        })
    }

    /// Use `wall_law` for the grain-wall contacts.
    pub fn with_wall_law(mut self, wall_law: L) -> Self {
        self.wall_law = wall_law;
        self
    }

    /// Add the rolling resistance `rolling` ([`crate::contact::rolling`]) to every contact.
    pub fn with_rolling(mut self, rolling: crate::contact::Rolling) -> Self {
        self.set_rolling(rolling);
        self
    }

    /// Set the rolling resistance (a restored run sets it again from its scene): the EPSD springs
    /// are kept from then on, zero where the list has none yet.
    pub fn set_rolling(&mut self, rolling: crate::contact::Rolling) {
        self.rolling = rolling;
        self.neighbours.ensure_rolling(rolling.has_spring());
    }

    /// Make the grains clump bodies with the members in `clumps` (one entry per grain, in grain
    /// order). Needs tracked orientation (the members follow the quaternions) and the Gear-5
    /// integrator when the principal moments differ; grain sorting is off (members stay grouped).
    pub fn with_clumps(mut self, clumps: Clumps) -> Result<Self, Error> {
        if self.particles.orientation.is_none() {
            return Err(Error::invalid(
                "clumps",
                "orientation not tracked",
                "grains created with orientation tracking",
            ));
        }
        if clumps.bodies() != self.particles.len() {
            return Err(Error::invalid(
                "clumps",
                format!("{} bodies", clumps.bodies()),
                &format!("one clump per grain ({} grains)", self.particles.len()),
            ));
        }
        self.neighbours.group = clumps.body_id.clone();
        self.neighbours.stale = true;
        self.sort_grains = false;
        self.clumps = Some(clumps);
        self.initialised = false;
        Ok(self)
    }

    /// Enable or disable the wall called `name` (the orifice plate); the neighbour list is rebuilt.
    pub fn set_wall_enabled(&mut self, name: &str, enabled: bool) -> Result<(), Error> {
        let wall = self
            .walls
            .iter_mut()
            .find(|w| w.name == name)
            .ok_or_else(|| Error::invalid("wall", name, "the name of a wall of this scene"))?;
        wall.enabled = enabled;
        self.neighbours.stale = true;
        Ok(())
    }

    /// Advance by `steps` steps. The loop runs inside the thread pool: the parallel loops of a step
    /// too small to split then run inline on that worker instead of waking one for each (for a few
    /// grains, 0.5 µs a step instead of 50 µs); the results are the same bits either way.
    ///
    /// Between two steps of the call, the first half of the next step is done on each slab's
    /// grains by the step before, as soon as its second half is: the
    /// grains are then in cache, and a pass over the whole state is saved. Per-grain work in the
    /// same order, so the bits of as many calls to [`World::step`].
    pub fn run_steps(&mut self, steps: u64) -> Result<(), Error> {
        rayon::scope(|_| {
            let mut ahead = None;
            for s in 0..steps {
                ahead = self.advance(ahead, s + 1 < steps)?;
            }
            Ok(())
        })
    }

    /// One time step.
    pub fn step(&mut self) -> Result<(), Error> {
        self.advance(None, false).map(|_| ())
    }

    /// The forces of the initial state and the accelerations the integrator starts from (Gear-5:
    /// eq. 4.1's derivatives from them; Verlet: `a = F/m + g`, `ω̇ = T/I`), once: the first step
    /// does it when it has not been done.
    pub fn initialise(&mut self) {
        if self.initialised {
            return;
        }
        self.compute_forces();
        if let Integrator::Gear5(_) = self.integrator {
            gear5::initialise_accelerations(&mut self.particles, self.gravity);
        } else {
            for i in 0..self.particles.len() {
                self.particles.acceleration[i] = self.particles.force[i] / self.particles.mass[i] + self.gravity;
                self.particles.omega_d1[i] = self.particles.torque[i] / self.particles.inertia[i].x;
            }
        }
        self.initialised = true;
    }

    /// One time step of a rank of a distributed run ([`crate::distributed`]): as [`World::step`],
    /// but between the integrator's first half and the contact forces, `hook(world, moved)` is
    /// called with whether some grain of this world moved beyond its reach (or the list is
    /// stale); it rebuilds the list itself when any rank needs it (the ranks must rebuild at the
    /// same steps as the single process) and says whether it did. The list is never rebuilt
    /// here. Spheres only (clump bodies: an error).
    pub fn step_with(&mut self, hook: &mut RebuildHook<'_, L>) -> Result<(), Error> {
        if self.clumps.is_some() {
            return Err(Error::invalid("clumps", "clump bodies", "spheres in a distributed run"));
        }
        self.initialise();
        let (dt, gravity) = (self.dt, self.gravity);
        match self.integrator {
            Integrator::Gear5(c) => {
                self.fused_step(&GearHalves { dt, m: c.multipliers(dt), gravity }, None, false, Some(hook))
            }
            Integrator::VelocityVerlet => self.fused_step(&VerletHalves { dt, gravity }, None, false, Some(hook)),
        }
        .map(|_| ())
    }

    /// One time step whose first pass was done by the step before when `pre` (what it found),
    /// doing the first pass of the next step too when `ahead` (and then saying what it found):
    /// see [`World::fused_step`]. Clumps step one step at a time.
    fn advance(&mut self, pre: Option<Finished>, ahead: bool) -> Result<Option<Finished>, Error> {
        self.initialise();
        let (dt, gravity) = (self.dt, self.gravity);
        match (self.integrator, self.clumps.is_some()) {
            (Integrator::Gear5(c), false) => {
                self.fused_step(&GearHalves { dt, m: c.multipliers(dt), gravity }, pre, ahead, None)
            }
            (Integrator::VelocityVerlet, false) => self.fused_step(&VerletHalves { dt, gravity }, pre, ahead, None),
            // Clumps: the contacts are between members, placed from the bodies after the first half.
            (Integrator::Gear5(c), true) => {
                gear5::predict(&mut self.particles, dt);
                self.check_positions()?;
                self.compute_forces();
                gear5::correct(&mut self.particles, &c, gravity, dt);
                self.end_step().map(|_| None)
            }
            (Integrator::VelocityVerlet, true) => {
                verlet::first_half(&mut self.particles, dt);
                self.check_positions()?;
                self.compute_forces();
                verlet::second_half(&mut self.particles, gravity, dt);
                self.end_step().map(|_| None)
            }
        }
    }

    /// A step of grains that are the contact spheres, in two parallel passes (each a fork and a
    /// join, which cost a tenth of a two-thread step when there were a dozen), a neighbour rebuild
    /// between them when one is due: (1) the integrator's `first` half per chunk of grains with, on
    /// the same chunk, the divergence check of the positions, the neighbour-list check, the fill of
    /// the contact views and the zeroing of the force sums; (2) the slabs of the contact forces and,
    /// on each slab's grains as soon as their forces are complete, the `second` half with the
    /// divergence check of the state ([`contact_forces`]). Per-grain work only, so the same bits as
    /// one pass each.
    ///
    /// With `pre`, pass (1) was done by the step before, at the end of its pass (2), and `pre` is
    /// what it found; with `ahead`, each slab's grains go on to pass (1) of the next step right
    /// after their second half (in cache: the next step then starts at its pass (2)), and what it
    /// found is returned.
    ///
    /// With `hook` ([`World::step_with`]), the hook decides on the rebuild after pass (1).
    fn fused_step<H: Halves>(
        &mut self,
        h: &H,
        pre: Option<Finished>,
        ahead: bool,
        hook: Option<&mut RebuildHook<'_, L>>,
    ) -> Result<Option<Finished>, Error> {
        let first: &FirstPass<'_> = &|g, views, tracker, found| first_pass(h, g, views, tracker, found);
        let second: &SecondPass<'_> = &|g| second_pass(h, g);
        let n = self.particles.len();
        let Finished { placed, moved, .. } = match pre {
            Some(found) => found,
            None => {
                self.views.resize(n, GrainView::default());
                let nl = &self.neighbours;
                let tracks = nl.tracks(n);
                let mut bounds = Vec::new();
                sched::even(n.div_ceil(CHUNK), rayon::current_num_threads(), &mut bounds);
                let views = ViewChunks(self.views.as_mut_ptr(), n);
                let source = self.particles.chunk_source(CHUNK);
                sched::affine(&bounds, Finished::new, |acc, k| {
                    // SAFETY: each chunk index is handed out once.
                    let mut g = unsafe { source.chunk(k) };
                    let views = unsafe { views.chunk(g.start, g.len()) };
                    first(&mut g, views, tracks.then_some(nl.tracker()), acc);
                })
                .into_iter()
                .fold(Finished::new(), Finished::and)
            }
        };
        if !placed {
            self.check_positions()?;
        }
        // Some(moved): the views are filled and `moved` says whether to rebuild; None: the hook
        // rebuilt the list (and may have reordered the grains), so the views are filled again.
        let moved = match hook {
            None => Some(moved),
            Some(hook) => (!hook(self, moved)?).then_some(false),
        };
        let mut scratch = Scratch {
            pair_out: &mut self.pair_out,
            wall_out: &mut self.wall_out,
            views: &mut self.views,
            shapes: &mut self.shapes,
        };
        let found = contact_forces(
            &self.law,
            &self.wall_law,
            &self.rolling,
            self.dt,
            &mut self.particles,
            &self.walls,
            &mut self.neighbours,
            &mut scratch,
            Prepared { sort: self.sort_grains, keep_pair_forces: self.keep_pair_forces, moved },
            Some(Finish { second, next: ahead.then_some(first) }),
        );
        self.step_count += 1;
        self.time = self.step_count as f64 * self.dt;
        if !found.sound {
            self.check_finite()?;
        }
        Ok(ahead.then_some(found))
    }

    /// Count the step done and check the state.
    fn end_step(&mut self) -> Result<(), Error> {
        self.step_count += 1;
        self.time = self.step_count as f64 * self.dt;
        self.check_finite()
    }

    /// Before the forces: a grain whose predicted position is not finite would spread NaN to its
    /// neighbours through the contacts; stopping here names the grain where it started.
    fn check_positions(&self) -> Result<(), Error> {
        let p = &self.particles;
        if all_finite(&p.position) {
            return Ok(());
        }
        match (0..p.len()).into_par_iter().find_first(|&i| !p.position[i].iter().all(|x| x.is_finite())) {
            None => Ok(()),
            Some(i) => Err(Error::Diverged {
                id: p.id[i],
                step: self.step_count + 1,
                time: self.time + self.dt,
                what: format!("non-finite predicted position {:?} (velocity {:?})", p.position[i], p.velocity[i]),
                cause: "a time step beyond the stability limit, or overlapping grains at start".into(),
            }),
        }
    }

    fn check_finite(&self) -> Result<(), Error> {
        let p = &self.particles;
        if all_finite(&p.position) && all_finite(&p.velocity) && all_finite(&p.omega) {
            return Ok(());
        }
        let bad = (0..p.len()).into_par_iter().find_first(|&i| {
            !(p.position[i].iter().all(|x| x.is_finite())
                && p.velocity[i].iter().all(|x| x.is_finite())
                && p.omega[i].iter().all(|x| x.is_finite()))
        });
        match bad {
            None => Ok(()),
            Some(i) => Err(Error::Diverged {
                id: p.id[i],
                step: self.step_count,
                time: self.time,
                what: format!("non-finite state (position {:?}, velocity {:?})", p.position[i], p.velocity[i]),
                cause: "a time step beyond the stability limit, or overlapping grains at start".into(),
            }),
        }
    }

    /// Rebuild the neighbour list if needed, evaluate every contact, and sum forces and torques
    /// per grain into `particles.force` and `particles.torque`. With clumps the members are placed
    /// from their bodies first and their forces summed into the bodies after.
    pub fn compute_forces(&mut self) {
        let sort = self.sort_grains && self.clumps.is_none();
        let spheres = match &mut self.clumps {
            Some(c) => {
                c.update(&self.particles);
                &mut c.spheres
            }
            None => &mut self.particles,
        };
        let mut scratch = Scratch {
            pair_out: &mut self.pair_out,
            wall_out: &mut self.wall_out,
            views: &mut self.views,
            shapes: &mut self.shapes,
        };
        contact_forces(
            &self.law,
            &self.wall_law,
            &self.rolling,
            self.dt,
            spheres,
            &self.walls,
            &mut self.neighbours,
            &mut scratch,
            Prepared { sort, keep_pair_forces: self.keep_pair_forces, moved: None },
            None,
        );
        if let Some(c) = &self.clumps {
            c.reduce(&mut self.particles);
        }
    }

    /// The spheres the contacts are between: the grains, or the clump members.
    pub fn contact_spheres(&self) -> &Particles {
        match &self.clumps {
            Some(c) => &c.spheres,
            None => &self.particles,
        }
    }

    /// Grain id of contact sphere `k` (its body's id for a clump member).
    fn grain_id_of(&self, k: usize) -> u32 {
        match &self.clumps {
            Some(c) => c.body_id[k],
            None => self.particles.id[k],
        }
    }

    /// Remove the grains flagged in `remove` (one flag per grain, e.g. those that left through the
    /// orifice), keeping the contact history of the others.
    pub fn remove_grains(&mut self, remove: &[bool]) {
        match &mut self.clumps {
            None => self.neighbours.rebuild_removing(&mut self.particles, &self.walls, remove),
            Some(c) => {
                let (flags, start) = c.removal(remove);
                self.neighbours.rebuild_removing(&mut c.spheres, &self.walls, &flags);
                c.finish_removal(&flags, start);
                self.particles.remove(remove);
            }
        }
    }

    /// Forget the contact history of grain index `g` (it was moved, e.g. reinserted): of its
    /// members, for a clump.
    pub fn forget_grain(&mut self, g: usize) {
        match &self.clumps {
            None => self.neighbours.forget_grain(g),
            Some(c) => {
                for k in c.members_of(g) {
                    self.neighbours.forget_grain(k);
                }
            }
        }
    }

    /// This world without its grains, their list and the scratch of the last force evaluation:
    /// its walls, laws, clock and settings (what a world gathered from the ranks of a distributed
    /// run starts from, and what a rank keeps of its run's world between two outputs).
    pub(crate) fn without_grains(&self) -> World<L> {
        World {
            particles: Particles::new(self.particles.orientation.is_some()),
            walls: self.walls.clone(),
            law: self.law,
            wall_law: self.wall_law,
            rolling: self.rolling,
            gravity: self.gravity,
            dt: self.dt,
            time: self.time,
            step_count: self.step_count,
            integrator: self.integrator,
            neighbours: self.neighbours.settings(),
            sort_grains: self.sort_grains,
            pair_out: Vec::new(),
            wall_out: Vec::new(),
            views: Vec::new(),
            shapes: Vec::new(),
            keep_pair_forces: self.keep_pair_forces,
            clumps: self.clumps.clone(),
            initialised: self.initialised,
        }
    }

    /// Heap memory held by the state and its scratch arrays (bytes): the per-grain arrays, the
    /// neighbour and wall lists with their history, and the per-slot force buffers (capacities).
    pub fn heap_bytes(&self) -> usize {
        fn b<T>(v: &Vec<T>) -> usize {
            v.capacity() * std::mem::size_of::<T>()
        }
        let p = &self.particles;
        let n = &self.neighbours;
        let orientation = p.orientation.as_ref().map_or(0, |o| b(&o.q) + b(&o.q1) + b(&o.q2) + b(&o.q3) + b(&o.q4));
        b(&p.id)
            + [&p.position, &p.velocity, &p.acceleration, &p.jerk, &p.snap, &p.omega, &p.omega_d1, &p.omega_d2]
                .iter()
                .map(|v| b(v))
                .sum::<usize>()
            + b(&p.omega_d3)
            + b(&p.inertia)
            + b(&p.force)
            + b(&p.torque)
            + b(&p.radius)
            + b(&p.mass)
            + orientation
            + b(&n.pairs)
            + b(&n.pair_history)
            + b(&n.wall_pairs)
            + b(&n.wall_history)
            + b(&n.incidence_start)
            + b(&n.incidence)
            + b(&n.wall_start)
            + b(&n.slabs)
            + n.reference_len() * std::mem::size_of::<Vec3>()
            + std::mem::size_of_val(n.reach())
            + b(&self.pair_out)
            + b(&self.wall_out)
            + b(&self.views)
            + self.clumps.as_ref().map_or(0, |c| {
                let s = &c.spheres;
                b(&c.start)
                    + b(&c.offset)
                    + b(&c.body_id)
                    + b(&n.group)
                    + [&s.position, &s.velocity, &s.omega, &s.force, &s.torque].iter().map(|v| b(v)).sum::<usize>()
                    + b(&s.radius)
                    + b(&s.mass)
                    + b(&s.id)
            })
    }

    /// Re-create the scratch arrays after deserialisation (the next step refills them) and the
    /// derived flags of the neighbour list.
    pub fn restore_scratch(&mut self) {
        self.neighbours.keep_history = L::HAS_HISTORY;
        self.particles.restore_scratch();
        if let Some(c) = &mut self.clumps {
            c.spheres.restore_scratch();
        }
    }
}

/// Whether every component of `v` is finite. The fast path of the divergence checks: an integer
/// reduction over the exponent bits in chunks (no per-element early exit: rayon's `find_first`
/// checks a shared flag per item, which cost a tenth of a one-thread step); the search for the
/// grain to name runs only when this fails.
fn all_finite(v: &[Vec3]) -> bool {
    v.par_chunks(4096).with_min_len(4).all(finite)
}

/// The exponent bits of an `f64`: a value is infinite or NaN exactly when all are set.
const EXPONENT: u64 = 0x7ff0_0000_0000_0000;

/// Non-zero when a component of `x` is infinite or NaN: the test of [`finite`], to fold into a
/// loop that does more.
#[inline(always)]
fn non_finite(x: &Vec3) -> u64 {
    [x.x, x.y, x.z].iter().fold(0, |bad, c| bad | ((c.to_bits() & EXPONENT == EXPONENT) as u64))
}

/// Whether every component of `v` is finite, in one thread, without an early exit.
#[inline(always)]
fn finite(v: &[Vec3]) -> bool {
    v.iter().flat_map(|x| [x.x, x.y, x.z]).fold(0u64, |bad, x| bad | ((x.to_bits() & EXPONENT == EXPONENT) as u64)) == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sweep gives every listed pair that does not touch a fresh history and a zero force, and
    /// runs the law on every pair that does: on a loose random packing (about half
    /// the listed pairs apart) whose histories were all set to a stale sliding spring, each slot's
    /// history afterwards is fresh, and its kept force zero, exactly where the grains are apart
    /// (a distance test of the test's own decides), and every touching slot's spring has moved on
    /// from the stale one. Fails when the sweep skips the reset or drops touching slots.
    #[test]
    fn apart_slots_get_a_fresh_history_and_touching_ones_the_law() {
        let p = crate::testing::random_packing(343, 10.1e-3, 0.2, 7);
        let law = crate::contact::ThesisContact::THESIS;
        let mut w = World::new(p, vec![], law, Vec3::zeros(), 1e-6, Integrator::VelocityVerlet, 1e-3).unwrap();
        w.keep_pair_forces = true;
        w.compute_forces();
        let stale = TangentialHistory::new(Vec3::new(1e-7, -2e-7, 3e-7), true);
        w.neighbours.pair_history.fill(stale);
        w.compute_forces();
        let p = &w.particles;
        let (mut apart, mut touching) = (0, 0);
        for (slot, pr) in w.neighbours.pairs.iter().enumerate() {
            let (i, j) = (pr[0] as usize, pr[1] as usize);
            let sum = p.radius[i] + p.radius[j];
            let h = w.neighbours.pair_history[slot];
            if (p.position[j] - p.position[i]).norm() < sum {
                touching += 1;
                // The law moved the spring on (a touching pair's is never left as it was).
                assert!(h != TangentialHistory::NEW && h != stale, "touching slot {slot}: {h:?}");
            } else {
                apart += 1;
                assert_eq!(h, TangentialHistory::NEW, "apart slot {slot} kept a stale history");
                assert_eq!(w.pair_out[slot].force, Vec3::zeros());
            }
        }
        // Both kinds, in numbers that make groups of four mix them.
        assert!(apart > 100 && touching > 100, "{apart} apart, {touching} touching");
    }

    /// The divergence check finds any infinite or NaN component, wherever it is in the slice, and
    /// passes every finite value, the largest and the subnormal too.
    #[test]
    fn finite_finds_every_non_finite_component() {
        let good = [0.0, -0.0, 1.5, -3e-310, f64::MAX, f64::MIN, f64::MIN_POSITIVE];
        for n in [1, 4, 7, 9] {
            let v: Vec<Vec3> = (0..n).map(|k| Vec3::new(good[k % 7], good[(k + 3) % 7], good[(k + 5) % 7])).collect();
            assert!(finite(&v), "{n} finite grains");
            for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
                for i in 0..n {
                    for c in 0..3 {
                        let mut w = v.clone();
                        w[i][c] = bad;
                        assert!(!finite(&w), "{bad} at grain {i} component {c} of {n}");
                    }
                }
            }
        }
        assert!(finite(&[]));
    }
}
