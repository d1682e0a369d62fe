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
//! Over 800 lines: the world API, the step passes, the contact sweep and the SIMD dispatch are still
//! one file; splitting them along the step (without changing a bit) is issue 21, item 3, not yet done.

use crate::clump::Clumps;
use crate::contact::lanes::{F4, Lane, LaneGeometry, LaneHistory, V3, Wide};
use crate::contact::{ContactGeometry, ContactLaw, TangentialHistory, relative_kinematics};
use crate::integrate::{Integrator, gear5, verlet};
use crate::neighbour::{NeighbourList, Tracker};
use crate::walls::{PreparedShape, Wall};
use crate::{Error, Particles, ParticlesChunk, Vec3, sched};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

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

    /// One time step whose first pass was done by the step before when `pre` (what it found),
    /// doing the first pass of the next step too when `ahead` (and then saying what it found):
    /// see [`World::fused_step`]. Clumps step one step at a time.
    fn advance(&mut self, pre: Option<Finished>, ahead: bool) -> Result<Option<Finished>, Error> {
        if !self.initialised {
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
        let (dt, gravity) = (self.dt, self.gravity);
        match (self.integrator, self.clumps.is_some()) {
            (Integrator::Gear5(c), false) => {
                self.fused_step(&GearHalves { dt, m: c.multipliers(dt), gravity }, pre, ahead)
            }
            (Integrator::VelocityVerlet, false) => self.fused_step(&VerletHalves { dt, gravity }, pre, ahead),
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
    fn fused_step<H: Halves>(&mut self, h: &H, pre: Option<Finished>, ahead: bool) -> Result<Option<Finished>, Error> {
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
        let mut scratch = Scratch {
            pair_out: &mut self.pair_out,
            wall_out: &mut self.wall_out,
            views: &mut self.views,
            shapes: &mut self.shapes,
        };
        let found = contact_forces(
            &self.law,
            &self.wall_law,
            self.dt,
            &mut self.particles,
            &self.walls,
            &mut self.neighbours,
            &mut scratch,
            Prepared { sort: self.sort_grains, keep_pair_forces: self.keep_pair_forces, moved: Some(moved) },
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

    /// Total force (N) that the grains exert on the wall with index `w`, summed over contacts at
    /// the last force evaluation.
    pub fn wall_force(&self, w: usize) -> Vec3 {
        self.neighbours
            .wall_pairs
            .iter()
            .zip(&self.wall_out)
            .filter(|(p, _)| p[1] as usize == w)
            .map(|(_, o)| -o.force)
            .sum()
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

    /// Every grain-wall contact at the last force evaluation: grain id, wall index, contact point
    /// (m) and the force the grain exerts on the wall (N).
    pub fn wall_contacts(&self) -> Vec<ContactRecord> {
        let p = self.contact_spheres();
        self.neighbours
            .wall_pairs
            .iter()
            .zip(&self.wall_out)
            .filter(|(_, o)| o.force != Vec3::zeros())
            .filter_map(|(pair, o)| {
                let (i, w) = (pair[0] as usize, pair[1] as usize);
                let c = self.walls[w].shape.contact(&p.position[i], p.radius[i])?;
                Some(ContactRecord {
                    a: self.grain_id_of(i),
                    b: w as u32,
                    point: p.position[i] + c.normal * (p.radius[i] - 0.5 * c.overlap),
                    force: -o.force,
                })
            })
            .collect()
    }

    /// Every grain-grain contact at the last force evaluation: the two grain ids, the contact
    /// point (m) and the force on the first grain (N). Needs [`World::keep_pair_forces`] (otherwise
    /// the pair forces were added to the grains and not kept, and this is empty).
    pub fn grain_contacts(&self) -> Vec<ContactRecord> {
        let p = self.contact_spheres();
        self.neighbours
            .pairs
            .iter()
            .zip(&self.pair_out)
            .filter(|(_, o)| o.force != Vec3::zeros())
            .map(|(pair, o)| {
                let (i, j) = (pair[0] as usize, pair[1] as usize);
                let d = p.position[j] - p.position[i];
                let dist = d.norm();
                let overlap = p.radius[i] + p.radius[j] - dist;
                ContactRecord {
                    a: self.grain_id_of(i),
                    b: self.grain_id_of(j),
                    point: p.position[i] + d / dist * (p.radius[i] - 0.5 * overlap),
                    force: o.force,
                }
            })
            .collect()
    }

    /// Number of sphere pairs in contact at the last force evaluation (for clumps, member pairs:
    /// two clumps may touch at two places).
    pub fn contact_count(&self) -> usize {
        let p = self.contact_spheres();
        self.neighbours
            .pairs
            .iter()
            .filter(|pr| {
                let (i, j) = (pr[0] as usize, pr[1] as usize);
                let s = p.radius[i] + p.radius[j];
                (p.position[j] - p.position[i]).norm_squared() < s * s
            })
            .count()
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

/// Grains per task of the per-grain passes of a step.
const CHUNK: usize = 512;

/// Pair slots sorted at a time by the contact sweep into those that touch and those that do not
/// ([`Ctx::grains`]): a multiple of four, small enough for the two index buffers to stay in the
/// first-level cache.
const SWEEP_BLOCK: usize = 64;

/// The contact views, to cut the chunks of a per-grain pass from, or to read one by one while
/// other grains' views are being written.
#[derive(Clone, Copy)]
struct ViewChunks(*mut GrainView, usize);

// SAFETY: `chunk` hands out ranges the caller keeps disjoint, of a buffer borrowed for the pass.
unsafe impl Send for ViewChunks {}
unsafe impl Sync for ViewChunks {}

impl ViewChunks {
    /// Views `start .. start + len`.
    ///
    /// # Safety
    /// No other live chunk overlaps it, and it lies within the buffer.
    #[allow(clippy::mut_from_ref)]
    unsafe fn chunk(&self, start: usize, len: usize) -> &mut [GrainView] {
        assert!(start + len <= self.1);
        unsafe { std::slice::from_raw_parts_mut(self.0.add(start), len) }
    }

    /// View `i`.
    ///
    /// # Safety
    /// `i` is below the number of views (the sweeps check their slab's indices once, in bulk:
    /// [`Ctx::grains`]), and nothing writes view `i` while the reference lives (views of other
    /// grains may be written).
    #[inline(always)]
    unsafe fn at(&self, i: usize) -> &GrainView {
        debug_assert!(i < self.1);
        unsafe { &*self.0.add(i) }
    }
}

/// Fill the contact views of the grains of chunk `g`.
fn fill_views(g: &ParticlesChunk, views: &mut [GrainView]) {
    for (i, view) in views.iter_mut().enumerate() {
        *view = GrainView::of(g, i);
    }
}

/// The two halves of an integrator's step on a chunk of spheres. A trait rather than closures: its
/// methods inline into the AVX2 copies of the passes ([`first_pass`], [`second_pass`]), which a
/// closure, compiled apart without the target feature, would not.
trait Halves: Sync {
    /// The first half (Gear predictor, Verlet kick-drift).
    fn first(&self, c: &mut ParticlesChunk);
    /// The second half (Gear corrector, Verlet kick) from the forces and torques.
    fn second(&self, c: &mut ParticlesChunk);
}

/// Velocity Verlet's halves ([`verlet`]) at time step `dt` (s) under `gravity` (m/s²).
struct VerletHalves {
    dt: f64,
    gravity: Vec3,
}

impl Halves for VerletHalves {
    #[inline(always)]
    fn first(&self, c: &mut ParticlesChunk) {
        verlet::first_half_chunk(c, self.dt);
    }
    #[inline(always)]
    fn second(&self, c: &mut ParticlesChunk) {
        verlet::second_half_chunk(c, self.gravity, self.dt);
    }
}

/// The Gear predictor-corrector's halves ([`gear5`]) at time step `dt` (s), with the corrector's
/// multipliers `m` at that step, under `gravity` (m/s²).
struct GearHalves {
    dt: f64,
    m: [f64; 5],
    gravity: Vec3,
}

impl Halves for GearHalves {
    #[inline(always)]
    fn first(&self, c: &mut ParticlesChunk) {
        gear5::predict_chunk(c, self.dt);
    }
    #[inline(always)]
    fn second(&self, c: &mut ParticlesChunk) {
        gear5::correct_chunk(c, &self.m, self.gravity);
    }
}

/// Pass (1) of a step on the grains of chunk `g` ([`World::fused_step`]): the integrator's
/// first half, the neighbour-list check (against `tracker`; none: the list is stale, a rebuild
/// is due), the contact views (`views`, the chunk's), the force and torque sums zeroed, the
/// positions checked for finiteness; what it finds folded into `found`. In its AVX2 copy when
/// [`uses_avx2`] (the same operations, so the same bits).
fn first_pass<H: Halves>(
    h: &H,
    g: &mut ParticlesChunk,
    views: &mut [GrainView],
    tracker: Option<Tracker>,
    found: &mut Finished,
) {
    #[cfg(target_arch = "x86_64")]
    if uses_avx2() {
        // SAFETY: the processor supports AVX2 (checked just above).
        unsafe { first_pass_avx2(h, g, views, tracker, found) };
        return;
    }
    first_pass_body(h, g, views, tracker, found)
}

/// [`first_pass`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn first_pass_avx2<H: Halves>(
    h: &H,
    g: &mut ParticlesChunk,
    views: &mut [GrainView],
    tracker: Option<Tracker>,
    found: &mut Finished,
) {
    first_pass_body(h, g, views, tracker, found)
}

#[inline(always)]
fn first_pass_body<H: Halves>(
    h: &H,
    g: &mut ParticlesChunk,
    views: &mut [GrainView],
    tracker: Option<Tracker>,
    found: &mut Finished,
) {
    h.first(g);
    // One loop for the rest (the chunk's arrays read once, not once per task), each task as its
    // own pass would do it: the same results.
    let (mut bad, mut moved) = (0, false);
    for (i, view) in views[..g.len()].iter_mut().enumerate() {
        let x = g.position[i];
        bad |= non_finite(&x);
        moved |= tracker.is_none_or(|t| t.beyond(g.start + i, &x));
        *view = GrainView::of(g, i);
        g.force[i] = Vec3::zeros();
        g.torque[i] = Vec3::zeros();
    }
    found.moved |= moved;
    found.placed &= bad == 0;
}

/// The integrator's second half on chunk `g` and the finiteness check of the state it leaves
/// (positions, velocities, angular velocities): true when finite. In its AVX2 copy when
/// [`uses_avx2`], as [`first_pass`].
fn second_pass<H: Halves>(h: &H, g: &mut ParticlesChunk) -> bool {
    #[cfg(target_arch = "x86_64")]
    if uses_avx2() {
        // SAFETY: the processor supports AVX2 (checked just above).
        return unsafe { second_pass_avx2(h, g) };
    }
    second_pass_body(h, g)
}

/// [`second_pass`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn second_pass_avx2<H: Halves>(h: &H, g: &mut ParticlesChunk) -> bool {
    second_pass_body(h, g)
}

#[inline(always)]
fn second_pass_body<H: Halves>(h: &H, g: &mut ParticlesChunk) -> bool {
    h.second(g);
    finite(g.position) && finite(g.velocity) && finite(g.omega)
}

/// [`first_pass`] with the integrator chosen.
type FirstPass<'a> = dyn Fn(&mut ParticlesChunk, &mut [GrainView], Option<Tracker>, &mut Finished) + Sync + 'a;

/// [`second_pass`] with the integrator chosen.
type SecondPass<'a> = dyn Fn(&mut ParticlesChunk) -> bool + Sync + 'a;

/// What the finishing of the grains does once their forces are complete ([`contact_forces`]).
struct Finish<'f> {
    /// The integrator's second half and the finiteness check of the state ([`second_pass`]).
    second: &'f SecondPass<'f>,
    /// Pass (1) of the next step ([`first_pass`]), if it is to follow.
    next: Option<&'f FirstPass<'f>>,
}

/// What the passes over the grains found, folded over chunks or slabs.
#[derive(Clone, Copy, Debug)]
struct Finished {
    /// The state after a second half is finite.
    sound: bool,
    /// The positions after a first half are finite.
    placed: bool,
    /// Some grain moved beyond its reach since the last build (or the list is stale).
    moved: bool,
}

impl Finished {
    fn new() -> Self {
        Self { sound: true, placed: true, moved: false }
    }

    fn and(self, o: Self) -> Self {
        Self { sound: self.sound && o.sound, placed: self.placed && o.placed, moved: self.moved || o.moved }
    }
}

/// How a force evaluation is to be done.
struct Prepared {
    /// Sort the grains by cell when the list is rebuilt.
    sort: bool,
    /// Keep each pair's force ([`World::keep_pair_forces`]).
    keep_pair_forces: bool,
    /// `None`: check the list, fill the views and zero the sums here. `Some(moved)`: the views are
    /// filled and the sums zeroed at these positions already, and `moved` says whether the list
    /// needs a rebuild ([`NeighbourList::needs_rebuild`] at these positions).
    moved: Option<bool>,
}

/// The other grains of a group of pair slots, in lanes.
#[derive(Clone, Copy, Default)]
struct LaneInput<T> {
    x: V3<T>,
    r: T,
    v: V3<T>,
    m: T,
    w: V3<T>,
}

/// What a group of pair slots gives: force on `i` (N), torques on `i` and `j` (N m), per lane.
struct LaneOutput<T> {
    force: V3<T>,
    torque_i: V3<T>,
    torque_j: V3<T>,
}

/// Whether grains whose centres are `dist2` (m²) apart and whose radii sum to `sum` (m) touch,
/// per lane: closer than the sum of the radii and not at the same point. One formula for the
/// sweep's sorting of slots and the kernel, so that both decide alike.
#[inline(always)]
fn touching_lanes<T: Lane>(dist2: T, sum: T) -> T::Mask {
    dist2.lt(sum * sum) & !dist2.eq(T::splat(0.0))
}

/// Whether the grains of views `a` and `b` touch: [`touching_lanes`] on one lane, computed with
/// the operations of [`pair_lanes`] (the same bits, so the same decision).
#[inline(always)]
fn touching(a: &GrainView, b: &GrainView) -> bool {
    let v = |x: &Vec3| V3::new(x.x, x.y, x.z);
    touching_lanes((v(&b.x) - v(&a.x)).norm_squared(), a.r + b.r)
}

/// The contacts between the grains `a` and `b` (one pair per lane): the contact
/// geometry (normal from a reciprocal of the distance, the contact point at `R − ξ/2` from
/// each centre), the law's [`ContactLaw::force_lanes`], and per lane a zero result and a fresh
/// history where the grains are apart (or coincide). No branches, so four lanes make vector code.
#[inline(always)]
fn pair_lanes<T: Lane, L: ContactLaw>(
    law: &L,
    a: &LaneInput<T>,
    b: &LaneInput<T>,
    h: &mut LaneHistory<T>,
    dt: f64,
) -> LaneOutput<T> {
    let d = b.x - a.x;
    let ri = a.r;
    let sum = ri + b.r;
    let dist2 = d.norm_squared();
    let touching = touching_lanes(dist2, sum);
    let dist = dist2.sqrt();
    let normal = d.scale(T::splat(1.0) / dist);
    let overlap = sum - dist;
    let half = T::splat(0.5) * overlap;
    let (lever_i, lever_j) = (ri - half, b.r - half);
    let (vi, wi) = (a.v, a.w);
    let v_rel = (vi - b.v) + (wi.scale(lever_i) + b.w.scale(lever_j)).cross(&normal);
    let rate = v_rel.dot(&normal);
    let vt = v_rel - normal.scale(rate);
    let mi = a.m;
    let g = LaneGeometry {
        normal,
        overlap,
        overlap_rate: rate,
        tangential_velocity: vt,
        r_eff: ri * b.r / sum,
        m_eff: mi * b.m / (mi + b.m),
    };
    let mut hist = *h;
    let (fn_, ft) = law.force_lanes(&g, &mut hist, dt);
    let force = ft - normal.scale(fn_);
    let arm = normal.cross(&ft);
    let z = V3::zero();
    if L::HAS_HISTORY {
        h.spring = V3::select(touching, &hist.spring, &z);
        h.sliding = touching & hist.sliding;
    }
    LaneOutput {
        force: V3::select(touching, &force, &z),
        torque_i: V3::select(touching, &arm.scale(lever_i), &z),
        torque_j: V3::select(touching, &arm.scale(lever_j), &z),
    }
}

/// The contact between a grain (its packed view) and a static wall, if any; resets the history
/// when apart.
#[inline]
fn wall_contact<L: ContactLaw>(
    law: &L,
    a: &GrainView,
    wall: &Option<PreparedShape>,
    hist: &mut TangentialHistory,
    dt: f64,
) -> SlotOut {
    let Some((shape, c)) = wall.and_then(|w| w.contact(&a.x, a.r).map(|c| (w, c))) else {
        if L::HAS_HISTORY {
            *hist = TangentialHistory::NEW;
        }
        return SlotOut::default();
    };
    let lever = a.r - 0.5 * c.overlap;
    let zero = Vec3::zeros();
    let (rate, vt) = relative_kinematics(&c.normal, lever, 0.0, &a.v, &zero, &a.w, &zero);
    // The grain's material point at the contact relative to the contact point (thesis Fig. 9):
    // its spin about the centre, less the turning of the normal. Only read under that reading.
    let contact_point_velocity = if law.reads_contact_point_velocity() {
        let u = (a.w.cross(&c.normal) - shape.normal_rate(&a.x, &a.v, &c.normal)) * lever;
        u - c.normal * c.normal.dot(&u)
    } else {
        zero
    };
    let g = ContactGeometry {
        normal: c.normal,
        overlap: c.overlap,
        overlap_rate: rate,
        tangential_velocity: vt,
        contact_point_velocity,
        r_eff: c.r_eff,
        m_eff: a.m,
    };
    let cf = law.force(&g, hist, dt);
    SlotOut { force: cf.on_i(&c.normal), torque_i: c.normal.cross(&cf.tangential) * lever, torque_j: zero }
}

/// The per-slot buffers of a force evaluation.
struct Scratch<'a> {
    pair_out: &'a mut Vec<PairOut>,
    wall_out: &'a mut Vec<SlotOut>,
    views: &'a mut Vec<GrainView>,
    shapes: &'a mut Vec<Option<PreparedShape>>,
}

/// What the per-grain pass reads.
struct Ctx<'a, L> {
    law: &'a L,
    wall_law: &'a L,
    dt: f64,
    /// Read-only during the sweeps; a slab's views are rewritten by its finishing, which runs when
    /// no sweep reads them any more ([`contact_forces`]).
    views: ViewChunks,
    walls: &'a [Option<PreparedShape>],
    pairs: &'a [[u32; 2]],
    pair_start: &'a [u32],
    wall_pairs: &'a [[u32; 2]],
    wall_start: &'a [u32],
}

/// The slots and grains of a range of grains `a..b`: their pair slots (those with the grain as
/// `i`), their wall slots, and their force and torque.
struct Slots<'a> {
    pair_history: &'a mut [TangentialHistory],
    pair_out: &'a mut [PairOut],
    wall_history: &'a mut [TangentialHistory],
    wall_out: &'a mut [SlotOut],
    force: &'a mut [Vec3],
    torque: &'a mut [Vec3],
}

/// One slab's task of [`contact_forces`], grains `a..b` through [`Ctx::grains`]: `s.force` and
/// `s.torque` cover the grains from `a` to the end of the next slab, the other slices this slab's
/// slots (`pair_out` empty unless `keep`). The `j` part of each pair goes straight into `j` (in
/// this slab or the next), each grain's own sum into it when it is done; with `keep`, every pair's
/// result is also kept in its slot.
#[inline(always)]
fn slab_sweep<W: Wide, L: ContactLaw>(c: &Ctx<L>, a: usize, b: usize, keep: bool, s: Slots) {
    struct Slab<'s> {
        pair_out: &'s mut [PairOut],
        p0: usize,
        force: &'s mut [Vec3],
        torque: &'s mut [Vec3],
        a: usize,
        keep: bool,
    }
    impl Sink for Slab<'_> {
        #[inline(always)]
        fn pair(&mut self, slot: usize, j: usize, o: &SlotOut) {
            self.force[j - self.a] -= o.force;
            self.torque[j - self.a] += o.torque_j;
            if self.keep {
                self.pair_out[slot - self.p0] = PairOut { force: o.force };
            }
        }
        #[inline(always)]
        fn apart(&mut self, slot: usize) {
            if self.keep {
                self.pair_out[slot - self.p0] = PairOut::default();
            }
        }
        #[inline(always)]
        fn done(&mut self, g: usize, f: Vec3, t: Vec3) {
            self.force[g - self.a] += f;
            self.torque[g - self.a] += t;
        }
    }
    let (p0, w0) = (c.pair_start[a] as usize, c.wall_start[a] as usize);
    let Slots { pair_history, pair_out, wall_history, wall_out, force, torque } = s;
    let mut sink = Slab { pair_out, p0, force, torque, a, keep };
    c.grains::<W>(a, b, pair_history, p0, wall_history, wall_out, w0, &mut sink);
}

/// [`slab_sweep`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn slab_sweep_avx2<L: ContactLaw>(c: &Ctx<L>, a: usize, b: usize, keep: bool, s: Slots) {
    slab_sweep::<crate::contact::lanes::F4x, L>(c, a, b, keep, s)
}

/// Whether the contact sweeps and the per-grain passes of a step may use their AVX2 copies (when
/// the processor has AVX2); on by default. See [`set_avx2`].
static AVX2_ALLOWED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(true);

/// Allow (the default) or forbid the AVX2 copies of the contact sweeps and of the per-grain passes
/// (integrator halves, checks, views), for the whole process.
/// The copies perform the same IEEE operations as the SSE2 baseline (Rust fuses no multiply-add
/// unless asked), so results are the same bits either way: the switch exists for the test that
/// checks this and for `sablier bench skip`, which shows what the copies save.
pub fn set_avx2(allowed: bool) {
    AVX2_ALLOWED.store(allowed, std::sync::atomic::Ordering::Relaxed);
}

/// Whether this process runs the AVX2 copies: allowed and supported by the processor.
pub fn uses_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        AVX2_ALLOWED.load(std::sync::atomic::Ordering::Relaxed) && std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// [`slab_sweep`], in its AVX2 copy when [`uses_avx2`]: the lanes in AVX registers instead of
/// arrays (`sablier bench skip` shows the saving); the same operations, so the same bits.
fn slab<L: ContactLaw>(c: &Ctx<L>, a: usize, b: usize, keep: bool, s: Slots) {
    #[cfg(target_arch = "x86_64")]
    if uses_avx2() {
        // SAFETY: the processor supports AVX2 (checked just above).
        unsafe { slab_sweep_avx2(c, a, b, keep, s) };
        return;
    }
    slab_sweep::<F4, L>(c, a, b, keep, s)
}

/// Where [`Ctx::grains`] hands its results.
trait Sink {
    /// The result of pair slot `slot`, whose second grain is `j`.
    fn pair(&mut self, slot: usize, j: usize, o: &SlotOut);
    /// Pair slot `slot` does not touch: its result is zero.
    fn apart(&mut self, slot: usize);
    /// Grain `g`'s own sum (its pair slots, then its wall slots): force (N), torque (N m).
    fn done(&mut self, g: usize, f: Vec3, t: Vec3);
}

/// The views of the grains `idx` in lanes (three rows each, transposed).
///
/// # Safety
/// Nothing writes these views meanwhile.
#[inline(always)]
unsafe fn gather<W: Wide>(views: &ViewChunks, idx: [usize; 4]) -> LaneInput<W> {
    // Written out, not with `array::map`: the hot loop outgrows the inliner's budget otherwise.
    let v = |k: usize| unsafe { views.at(idx[k]).rows() };
    let rows = [v(0), v(1), v(2), v(3)];
    let [xx, xy, xz, r] = W::transpose([&rows[0][0], &rows[1][0], &rows[2][0], &rows[3][0]]);
    let [vx, vy, vz, m] = W::transpose([&rows[0][1], &rows[1][1], &rows[2][1], &rows[3][1]]);
    let [wx, wy, wz, _] = W::transpose([&rows[0][2], &rows[1][2], &rows[2][2], &rows[3][2]]);
    LaneInput { x: V3::new(xx, xy, xz), r, v: V3::new(vx, vy, vz), m, w: V3::new(wx, wy, wz) }
}

impl<L: ContactLaw> Ctx<'_, L> {
    /// The own contacts of grains `a..b`: their pair slots (those where the grain is `i`) in slot
    /// order, those whose grains touch four at a time in lanes across grain boundaries (a last
    /// group of 1-3 padded with copies of its last slot), those whose grains are apart reset
    /// without the kernel, each grain's wall slots after its pair slots. Hands every pair result
    /// to `sink.pair` and every grain's sum, started from zero and added in slot order, to
    /// `sink.done`. Each lane performs the operations of the one-slot
    /// kernel, so how the slots fall into groups does not change any bit. The history and
    /// wall-output slices start at slots `p0` and `w0`.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn grains<W: Wide>(
        &self,
        a: usize,
        b: usize,
        pair_history: &mut [TangentialHistory],
        p0: usize,
        wall_history: &mut [TangentialHistory],
        wall_out: &mut [SlotOut],
        w0: usize,
        sink: &mut impl Sink,
    ) {
        // Every view this slab reads lies within the views: its grains, and both grains of each of
        // its pair slots (checked here at once, in vector code, instead of at every read).
        let own = &self.pairs[self.pair_start[a] as usize..self.pair_start[b] as usize];
        let top = own.iter().fold(0, |m, p| m.max(p[0]).max(p[1])) as usize;
        assert!(b <= self.views.1 && (own.is_empty() || top < self.views.1), "pair indices within the grains");
        let mut f = Vec3::zeros();
        let mut t = Vec3::zeros();
        // A law without history gets a scratch slot (never read): its history arrays are empty.
        let mut none = TangentialHistory::NEW;
        let mut g = a;
        // Close grain `g`: add its wall slots, hand its sum on, start the next from zero.
        macro_rules! finish {
            () => {{
                for slot in self.wall_start[g] as usize..self.wall_start[g + 1] as usize {
                    let wall = &self.walls[self.wall_pairs[slot][1] as usize];
                    let h = if L::HAS_HISTORY { &mut wall_history[slot - w0] } else { &mut none };
                    // SAFETY: a slab's sweep reads views no finishing writes meanwhile (`contact_forces`).
                    let o = wall_contact(self.wall_law, unsafe { self.views.at(g) }, wall, h, self.dt);
                    f += o.force;
                    t += o.torque_i;
                    wall_out[slot - w0] = o;
                }
                sink.done(g, f, t);
                f = Vec3::zeros();
                t = Vec3::zeros();
                g += 1;
            }};
        }
        // The slots are taken in blocks: their grains' centres tell which touch; the slots of
        // those that do not get a fresh history (and a zero force when kept) and nothing else, as
        // the kernel would give them (a zero result added leaves every sum as it is: a sum that
        // starts from +0 is never −0); the others go through the kernel four at a time, in slot
        // order.
        let end = self.pair_start[b] as usize;
        let mut slot = self.pair_start[a] as usize;
        // The queues: `touch` with room for three copies that pad the last group to four lanes.
        let mut touch = [0usize; SWEEP_BLOCK + 3];
        let mut apart = [0usize; SWEEP_BLOCK];
        let mut queued = 0;
        // SAFETY (the unchecked pair reads below): the slots lie in `slot..end`, within the pairs
        // (`own` above is that range, sliced with a check).
        let pair = |s: usize| unsafe { *self.pairs.get_unchecked(s) };
        while slot < end || queued > 0 {
            let stop = (slot + SWEEP_BLOCK - queued).min(end);
            let mut n_apart = 0;
            // Queue slot `s` as touching (`t`) or apart. SAFETY: at most `SWEEP_BLOCK − queued`
            // slots are sorted in a pass, so both queues stay below `SWEEP_BLOCK` entries.
            let mut sort = |s: usize, t: bool| unsafe {
                debug_assert!(queued < SWEEP_BLOCK && n_apart < SWEEP_BLOCK);
                *touch.get_unchecked_mut(queued) = s;
                *apart.get_unchecked_mut(n_apart) = s;
                queued += t as usize;
                n_apart += !t as usize;
            };
            // Four slots at a time in lanes (the operations of `touching` per lane: the same
            // decisions), the last 0-3 one by one.
            let mut s = slot;
            while s + 4 <= stop {
                let p = [pair(s), pair(s + 1), pair(s + 2), pair(s + 3)];
                // SAFETY: as for the wall slots.
                let row = |g: u32| unsafe { &self.views.at(g as usize).rows()[0] };
                let [ix, iy, iz, ir] = W::transpose([row(p[0][0]), row(p[1][0]), row(p[2][0]), row(p[3][0])]);
                let [jx, jy, jz, jr] = W::transpose([row(p[0][1]), row(p[1][1]), row(p[2][1]), row(p[3][1])]);
                let d = V3::new(jx, jy, jz) - V3::new(ix, iy, iz);
                let m = W::mask_store(touching_lanes(d.norm_squared(), ir + jr));
                for (k, &t) in m.iter().enumerate() {
                    sort(s + k, t);
                }
                s += 4;
            }
            for s in s..stop {
                let [i, j] = pair(s);
                // SAFETY: as for the wall slots.
                sort(s, unsafe { touching(self.views.at(i as usize), self.views.at(j as usize)) });
            }
            slot = stop;
            for &s in &apart[..n_apart] {
                if L::HAS_HISTORY {
                    pair_history[s - p0] = TangentialHistory::NEW;
                }
                sink.apart(s);
            }
            // Whole groups of four while slots remain to be sorted; the rest at the end, its last
            // group padded with copies of its last slot (they compute what it does).
            let ready = if slot < end { queued / 4 * 4 } else { queued };
            if ready % 4 != 0 {
                let last = touch[ready - 1];
                touch[ready..ready.next_multiple_of(4)].fill(last);
            }
            let mut q = 0;
            while q < ready {
                let n = (ready - q).min(4);
                let ls: [usize; 4] = touch[q..q + 4].try_into().expect("four queued slots");
                let p = [pair(ls[0]), pair(ls[1]), pair(ls[2]), pair(ls[3])];
                let is = [p[0][0] as usize, p[1][0] as usize, p[2][0] as usize, p[3][0] as usize];
                let js = [p[0][1] as usize, p[1][1] as usize, p[2][1] as usize, p[3][1] as usize];
                // SAFETY: as for the wall slots.
                let (ai, bj) = unsafe { (gather::<W>(&self.views, is), gather::<W>(&self.views, js)) };
                let mut h = LaneHistory::<W>::new();
                if L::HAS_HISTORY {
                    // The four histories as rows [ζx, ζy, ζz, flag]: one transpose.
                    let w = |k: usize| pair_history[ls[k] - p0].words();
                    let [sx, sy, sz, flag] = W::transpose([w(0), w(1), w(2), w(3)]);
                    h = LaneHistory { spring: V3::new(sx, sy, sz), sliding: flag.mask_of_word() };
                }
                let o = pair_lanes(self.law, &ai, &bj, &mut h, self.dt);
                if L::HAS_HISTORY {
                    // Back the same way; a padding lane rewrites its slot with the same value.
                    let rows = W::rows([h.spring.x, h.spring.y, h.spring.z, W::word_of_mask(h.sliding)]);
                    for (k, row) in rows.into_iter().enumerate() {
                        // SAFETY: the flag word is `word_of_mask`'s: 0 or 1.
                        unsafe { pair_history[ls[k] - p0].set_words(row) };
                    }
                }
                let out = [
                    [o.force.x.store(), o.force.y.store(), o.force.z.store()],
                    [o.torque_i.x.store(), o.torque_i.y.store(), o.torque_i.z.store()],
                    [o.torque_j.x.store(), o.torque_j.y.store(), o.torque_j.z.store()],
                ];
                let get = |q: usize, k: usize| Vec3::new(out[q][0][k], out[q][1][k], out[q][2][k]);
                for k in 0..n {
                    while g < is[k] {
                        finish!();
                    }
                    let o = SlotOut { force: get(0, k), torque_i: get(1, k), torque_j: get(2, k) };
                    f += o.force;
                    t += o.torque_i;
                    sink.pair(ls[k], js[k], &o);
                }
                q += n;
            }
            touch.copy_within(ready..queued, 0);
            queued -= ready;
        }
        while g < b {
            finish!();
        }
    }
}

/// The arrays of a force evaluation as raw parts, so that the tasks of one colour can each take
/// their disjoint pieces ([`contact_forces`]).
struct Shared {
    force: *mut Vec3,
    torque: *mut Vec3,
    pair_history: *mut TangentialHistory,
    pair_out: *mut PairOut,
    wall_history: *mut TangentialHistory,
    wall_out: *mut SlotOut,
    /// Whether the history and pair-output arrays are there (not empty).
    history: bool,
    keep: bool,
}

// SAFETY: the tasks that share a `Shared` touch disjoint index ranges of its arrays (see
// `contact_forces`), and the arrays outlive the tasks (they are borrowed for the whole call).
unsafe impl Send for Shared {}
unsafe impl Sync for Shared {}

impl Shared {
    /// The pieces of slab `a..b` whose grain window ends at `e`: forces and torques of grains
    /// `a..e`, the slots of grains `a..b`.
    ///
    /// # Safety
    /// No other live piece overlaps these ranges, and they lie inside the arrays.
    unsafe fn slab<L>(&self, c: &Ctx<L>, a: usize, b: usize, e: usize) -> Slots<'_> {
        let (p0, p1) = (c.pair_start[a] as usize, c.pair_start[b] as usize);
        let (w0, w1) = (c.wall_start[a] as usize, c.wall_start[b] as usize);
        let piece = |ptr: *mut TangentialHistory, lo: usize, hi: usize, there: bool| {
            if there { unsafe { std::slice::from_raw_parts_mut(ptr.add(lo), hi - lo) } } else { &mut [][..] }
        };
        unsafe {
            Slots {
                pair_history: piece(self.pair_history, p0, p1, self.history),
                pair_out: if self.keep {
                    std::slice::from_raw_parts_mut(self.pair_out.add(p0), p1 - p0)
                } else {
                    &mut [][..]
                },
                wall_history: piece(self.wall_history, w0, w1, self.history),
                wall_out: std::slice::from_raw_parts_mut(self.wall_out.add(w0), w1 - w0),
                force: std::slice::from_raw_parts_mut(self.force.add(a), e - a),
                torque: std::slice::from_raw_parts_mut(self.torque.add(a), e - a),
            }
        }
    }
}

/// Rebuild the neighbour list of the spheres `p` if needed (sorting them by cell when `sort`),
/// evaluate every contact, and sum forces and torques per sphere into `p.force` and `p.torque`.
///
/// The grains are cut into slabs of consecutive indices ([`NeighbourList::slabs`]) such that the
/// pairs of slab `k` reach only slabs `k` and `k + 1`. Each slab adds the `j` part of every pair
/// straight into `j` and each grain's own sum (its pair slots, then its wall slots, in slot order,
/// four pair slots at a time in lanes) into the grain when it is done. An odd slab runs after the
/// even slabs on either side of it ([`sched::slabs`]; the even slabs run at once). A sphere's total
/// is therefore, in this order of floating-point additions starting from zero, each group in slot
/// order: in an odd slab, the `j` parts from the slab before, then those from lower grains of its
/// own slab, then its own sum; in an even slab, the `j` parts from lower grains of its own slab,
/// its own sum, then the `j` parts from the slab before (which is odd and runs after it). A fixed
/// order set by the slabs, which depend on the pair list alone: the same bits on any number of
/// threads.
///
/// With `finish`, slab `k`'s grains are handed to it once their forces are complete (slabs `k - 1`
/// and `k` done: no other slab adds into them), on whichever thread is free, without waiting for
/// the other slabs: the second half of the integrator, the finiteness check of the state, and with
/// `finish.next` pass (1) of the next step ([`first_pass`]), which rewrites their views (no slab
/// reads them any more: the pairs of slab `k − 1` and `k` are the only ones that reach slab `k`'s
/// grains). Returns what the finishing found (all sound, placed and unmoved without it).
#[allow(clippy::too_many_arguments)]
fn contact_forces<L: ContactLaw>(
    law: &L,
    wall_law: &L,
    dt: f64,
    p: &mut Particles,
    walls: &[Wall],
    nl: &mut NeighbourList,
    scratch: &mut Scratch,
    how: Prepared,
    finish: Option<Finish>,
) -> Finished {
    let rebuild = how.moved.unwrap_or_else(|| nl.needs_rebuild(p));
    if rebuild {
        if how.sort {
            nl.rebuild_sorted(p, walls);
        } else {
            nl.rebuild(p, walls);
        }
    }
    let n = p.len();
    nl.ensure_pair_start(n);
    nl.ensure_slabs(n);
    let Scratch { pair_out, wall_out, views, shapes } = scratch;
    shapes.clear();
    shapes.extend(PreparedShape::of(walls));
    wall_out.resize(nl.wall_pairs.len(), SlotOut::default());
    // A rebuild may have sorted the grains: the views filled before are then out of order.
    if how.moved.is_none() || rebuild {
        views.resize(n, GrainView::default());
        p.chunks_mut(CHUNK).zip(views.par_chunks_mut(CHUNK)).for_each(|(g, views)| {
            fill_views(&g, views);
            g.force.fill(Vec3::zeros());
            g.torque.fill(Vec3::zeros());
        });
    }
    let tracks = nl.tracks(n);
    let views = ViewChunks(views.as_mut_ptr(), views.len());
    let NeighbourList {
        pairs,
        pair_history,
        wall_pairs,
        wall_history,
        pair_start,
        wall_start,
        slabs,
        reference,
        reach,
        skin,
        ..
    } = &mut *nl;
    let tracker = tracks.then_some(Tracker { reference, reach, skin: *skin });
    let Particles { force, torque, .. } = &mut *p;
    let ctx = Ctx { law, wall_law, dt, views, walls: shapes, pairs, pair_start, wall_pairs, wall_start };
    let keep_pair_forces = how.keep_pair_forces;
    if keep_pair_forces {
        pair_out.resize(ctx.pairs.len(), PairOut::default());
    } else {
        pair_out.clear();
    }
    let slabs = &*slabs;
    let m = slabs.len() - 1;
    let shared = Shared {
        force: force.as_mut_ptr(),
        torque: torque.as_mut_ptr(),
        pair_history: pair_history.as_mut_ptr(),
        pair_out: pair_out.as_mut_ptr(),
        wall_history: wall_history.as_mut_ptr(),
        wall_out: wall_out.as_mut_ptr(),
        history: L::HAS_HISTORY,
        keep: keep_pair_forces,
    };
    debug_assert!(
        !L::HAS_HISTORY || (pair_history.len() == ctx.pairs.len() && wall_history.len() == ctx.wall_pairs.len())
    );
    // Slab k adds into its own grains and those of slab k + 1 (every j of its pairs lies there, by
    // construction of the slabs), so the slabs of one colour write disjoint grain windows
    // [b_k, b_{k+2}) and run in parallel, and an odd slab waits only for its two neighbours: no
    // barrier between the colours, nor before the finishing of the grains.
    //
    // Each thread has a home range of slabs (contiguous, balanced by slots and grains) that it runs
    // step after step, so that it finds in its cache the grains it wrote in the pass before, and then
    // takes what is ready of the others' ([`sched::slabs`]). Which thread runs a slab changes no bit.
    let mut bounds = Vec::new();
    let work = |k: usize| {
        let (a, b) = (slabs[k] as usize, slabs[k + 1] as usize);
        (pair_start[b] - pair_start[a]) as usize + (wall_start[b] - wall_start[a]) as usize + (b - a)
    };
    sched::balanced((0..m).map(work), rayon::current_num_threads(), &mut bounds);
    let source = p.chunk_source(CHUNK);
    let finish_slab = finish.map(|f| {
        move |found: &mut Finished, k: usize| {
            // SAFETY: the scheduler runs F_k once, after the only slabs that write these grains'
            // forces (k - 1 and k), and no slab reads the grain arrays (they read the views).
            let mut g = unsafe { source.range(slabs[k] as usize, slabs[k + 1] as usize) };
            let sound = (f.second)(&mut g);
            found.sound &= sound;
            // A slab whose state diverged stays as the step left it, for the error to show.
            if let (Some(first), true) = (f.next, sound) {
                // SAFETY: the only sweeps that read these views (k - 1 and k) are done.
                let views = unsafe { views.chunk(g.start, g.len()) };
                first(&mut g, views, tracker, found);
            }
        }
    });
    sched::slabs(
        &bounds,
        |k| {
            let (a, b, e) = (slabs[k] as usize, slabs[k + 1] as usize, slabs[(k + 2).min(m)] as usize);
            // SAFETY: the scheduler runs each slab once, and never two slabs whose grain windows
            // a..e overlap at once (k and k + 1; slab k's window ends where slab k + 2's begins),
            // nor a slab with the finishing of grains in its window; the slot ranges are their
            // own slabs'.
            let s = unsafe { shared.slab(&ctx, a, b, e) };
            slab(&ctx, a, b, keep_pair_forces, s);
        },
        finish_slab.as_ref().map(|f| f as &(dyn Fn(&mut Finished, usize) + Sync)),
        Finished::new,
    )
    .into_iter()
    .fold(Finished::new(), Finished::and)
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
