//! A run of a scene, phase by phase (thesis 4.4): fill the closed container, settle until the
//! kinetic energy is low, open the orifice, discharge with reinsertion of the fallen grains.
//!
//! [`Run`] owns the world and every piece of state the run needs (random generator, counters,
//! time series), and serialises completely, so a checkpoint restores it bit for bit. It does no
//! I/O: [`Run::step`] says which outputs are due and the caller ([`crate::io::RunWriter`]) writes them.
//! Every interval is a whole number of steps, so the schedule does not drift and is the same after
//! a restart.

use crate::contact::ContactLaw;
use crate::measure::discharge::{self, OutflowCounter, SteadyRate};
use crate::particles::uniform_radii;
use crate::scene::{Container, Scene, SceneLaw, fill, reinsert};
use crate::{Error, Particles, Vec3, World};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Where a run stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Phase {
    /// Orifice closed, grains settling.
    Settling,
    /// Orifice open.
    Discharging,
    /// The discharge duration is over.
    Done,
}

/// One row of the energy time series.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnergyRow {
    /// Time (s).
    pub time: f64,
    /// Total kinetic energy (J).
    pub kinetic_energy: f64,
    /// Grain-grain contacts.
    pub contacts: usize,
    /// Neighbour-list builds so far.
    pub builds: u64,
    /// Grains in the world.
    pub grains: usize,
    /// Phase.
    pub phase: Phase,
}

/// One analysis snapshot, as listed in `snapshots/index.csv`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SnapshotEntry {
    /// Its number, in the file names.
    pub index: u64,
    /// Step.
    pub step: u64,
    /// Time (s).
    pub time: f64,
    /// Phase.
    pub phase: Phase,
}

/// The outputs due after a step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Due {
    /// An analysis snapshot.
    pub snapshot: bool,
    /// A ParaView frame.
    pub vtk: bool,
    /// A checkpoint.
    pub checkpoint: bool,
    /// The orifice opened at this step.
    pub opened: bool,
}

/// What a step's bookkeeping reads of the grains ([`Run::book_reads`]): nothing but the clock when
/// every flag is false.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Reads {
    /// The whole world, for an output or the end (a checkpoint): grains, list and the forces of
    /// its slots, as they are after the bookkeeping.
    pub world: bool,
    /// The outflow count's grains: those that crossed its plane.
    pub crossings: bool,
    /// An energy row's sums over the grains ([`Tally`]), and what the opening reads if the row
    /// opens the orifice ([`Run::opens_with`], [`Opening`]).
    pub energy: bool,
    /// A reinsertion's grains: the fallen ones and the top of the packing ([`Run::plan_reinsertion`]).
    pub reinsert: bool,
}

/// What an energy row reads of the grains, summed over some of them (a rank's own grains, in the
/// single process's order): what a distributed run gathers at an energy row instead of the world.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub(crate) struct Tally {
    /// Each grain's two kinetic-energy terms (J, [`Particles::kinetic_terms`]), in the order.
    pub kinetic: Vec<[f64; 2]>,
    /// Whether a grain is out of the container (the row then reads the world, whose check names it).
    pub escaped: bool,
    /// Grain-grain contacts of these grains' pair slots.
    pub contacts: usize,
    /// The highest centre of these grains (m; −∞: none), for a row that opens the orifice.
    pub top: f64,
    /// One more than their largest id (0: none).
    pub ids: usize,
}

/// What the opening reads of the grains ([`Run::open`]): the highest centre (m), one more than the
/// largest id, and the volumes (m³) of the grains in the slab of the packing fraction
/// ([`Run::opening_slab`]), in the order. A distributed run gathers it instead of the world.
#[derive(Clone, Debug, Default)]
pub(crate) struct Opening {
    /// The highest centre, and at least the orifice's height (m).
    pub top: f64,
    /// One more than the largest grain id.
    pub ids: usize,
    /// The volumes of the grains in the slab (m³), in the order.
    pub volumes: Vec<f64>,
}

impl Tally {
    /// The tallies of several parts of the grains, in their order, as one.
    pub fn join(parts: Vec<Tally>) -> Tally {
        let mut all = Tally { top: f64::NEG_INFINITY, ..Tally::default() };
        for t in parts {
            all.kinetic.extend(t.kinetic);
            all.escaped |= t.escaped;
            all.contacts += t.contacts;
            all.top = all.top.max(t.top);
            all.ids = all.ids.max(t.ids);
        }
        all
    }

    /// The total kinetic energy (J), added as [`Particles::kinetic_energy`] adds it.
    pub fn kinetic_energy(&self) -> f64 {
        crate::particles::sum_kinetic_terms(self.kinetic.iter().copied())
    }
}

/// A reinsertion of the fallen grains, planned from what it reads of the grains
/// ([`Run::plan_reinsertion`]) and committed by the step's bookkeeping ([`Run::book_tallied`]).
#[derive(Clone, Debug)]
pub(crate) struct Reinsertion {
    /// Each fallen grain's id, in the order, and where it goes (m; none: it waits for the next
    /// reinsertion).
    pub places: Vec<(u32, Option<Vec3>)>,
    /// The run's random generator after the draws.
    rng: ChaCha8Rng,
}

/// What a distributed run gathers of the grains for a step's bookkeeping instead of the world
/// ([`Run::book_tallied`]); what is none is read from the world.
#[derive(Debug, Default)]
pub(crate) struct Gathered {
    /// The outflow count's grains (id, mass in kg), in the order: [`OutflowCounter::crossings`] of
    /// every rank ([`Reads::crossings`]).
    pub crossed: Option<Vec<(u32, f64)>>,
    /// An energy row's sums: every rank's tally, joined ([`Tally::join`]), and the list's build
    /// count ([`Reads::energy`]).
    pub measured: Option<Measured>,
    /// The reinsertion ([`Run::plan_reinsertion`]; the caller moves its grains: [`Reads::reinsert`]).
    pub planned: Option<Reinsertion>,
    /// What the opening reads, when a tallied row opens the orifice ([`Run::opens_with`]).
    pub opening: Option<Opening>,
}

/// Intervals in steps (0: never).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct Every {
    energy: u64,
    snapshot: u64,
    vtk: u64,
    checkpoint: u64,
    observe: u64,
    reinsert: u64,
}

/// What the fill placed: a sphere of a radius (m), or a clump at its drawn size.
enum Grain {
    Sphere(f64),
    Clump(crate::clump::RigidBody),
}

fn steps_of(interval: f64, dt: f64) -> u64 {
    if interval <= 0.0 { 0 } else { (interval / dt).round().max(1.0) as u64 }
}

/// A run in progress.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(bound(serialize = "L: ContactLaw", deserialize = "L: ContactLaw + Default"))]
pub struct Run<L: ContactLaw> {
    /// The scene, as validated (serialised as its TOML text, [`crate::scene::as_toml`]).
    #[serde(with = "crate::scene::as_toml")]
    pub scene: Scene,
    /// Its container.
    pub container: Container,
    /// The simulation.
    pub world: World<L>,
    /// The phase.
    pub phase: Phase,
    /// Step at which the orifice opened.
    pub open_step: Option<u64>,
    /// Outflow counter, from the opening on.
    pub outflow: Option<OutflowCounter>,
    /// Energy time series.
    pub energy: Vec<EnergyRow>,
    /// Snapshots taken.
    pub snapshots: Vec<SnapshotEntry>,
    /// Grains reinserted (or removed, without reinsertion) so far.
    pub reinserted: u64,
    /// Grains that found no place at their reinsertion (they wait for the next one).
    pub reinsert_failures: u64,
    /// Packing fraction measured when the orifice opened.
    pub packing_fraction: Option<f64>,
    rng: ChaCha8Rng,
    every: Every,
}

impl<L: ContactLaw> Run<L> {
    /// Steps between two VTK frames (0: none).
    pub fn vtk_every_steps(&self) -> u64 {
        self.every.vtk
    }
}

impl<L: SceneLaw> Run<L> {
    /// Validate the scene, place the grains with the orifice closed and build the world with the
    /// time step `dt` (s) and the scene's laws ([`Scene::laws`]; an error if the scene's law is not
    /// an `L`).
    pub fn new(scene: Scene, dt: f64) -> Result<Self, Error> {
        scene.validate()?;
        let (law, wall_law) = scene.laws::<L>()?;
        let container = scene.container();
        let mut rng = ChaCha8Rng::seed_from_u64(scene.seed);
        let g = &scene.grains;
        let clump = match scene.clump_template() {
            Some(t) => Some(t.rigid_body(g.density)?),
            None => None,
        };
        // Spheres: radii uniform in R (1 ± tol). Clumps: size factors uniform in 1 ± tol, placed
        // whole with random orientations.
        let mut p = Particles::new(clump.is_some());
        let mut clumps = None;
        let (sites, bodies, orientations) = match &clump {
            None => {
                let radii = uniform_radii(&mut rng, g.count, g.radius, g.radius_tolerance);
                let sites = fill::positions(&scene, &container, &radii, &mut rng)?;
                (sites, radii.into_iter().map(Grain::Sphere).collect::<Vec<_>>(), Vec::new())
            }
            Some(b) => {
                let bodies: Vec<_> = uniform_radii(&mut rng, g.count, 1.0, g.radius_tolerance)
                    .into_iter()
                    .map(|s| b.scaled(s))
                    .collect();
                let (sites, q) = fill::clump_positions(&scene, &container, &bodies, &mut rng)?;
                (sites, bodies.into_iter().map(Grain::Clump).collect(), q)
            }
        };
        let v0 = scene.fill.initial_speed;
        for (k, site) in sites.iter().enumerate() {
            use rand::Rng;
            let v = if v0 > 0.0 {
                Vec3::new(rng.gen_range(-v0..v0), rng.gen_range(-v0..v0), rng.gen_range(-v0..v0))
            } else {
                Vec3::zeros()
            };
            match &bodies[k] {
                Grain::Clump(body) => {
                    let c = clumps.get_or_insert_with(crate::clump::Clumps::new);
                    c.add(&mut p, body, *site, v, Vec3::zeros(), orientations[k]);
                }
                Grain::Sphere(radius) => {
                    p.push_sphere(*site, v, Vec3::zeros(), *radius, g.density)?;
                }
            }
        }
        let mut world = World::new(
            p,
            container.walls(scene.base_radius(&container)),
            law,
            Vec3::new(0.0, 0.0, -scene.gravity),
            dt,
            scene.integrator(),
            scene.skin(),
        )?;
        world = world.with_wall_law(wall_law).with_rolling(scene.rolling.rolling());
        if let Some(c) = clumps {
            world = world.with_clumps(c)?;
        }
        // Grains sorted by cell at each rebuild: 1.03-1.05× at 10,000 loosely packed grains
        // (`sablier bench`, docs/performance.md); more where the arrays outgrow the caches.
        world.sort_grains = scene.integration.sort_grains && world.clumps.is_none();
        world.keep_pair_forces = scene.output.grain_contacts;
        let o = &scene.output;
        let every = Every {
            energy: steps_of(o.energy_interval, dt),
            snapshot: steps_of(o.snapshot_interval, dt),
            vtk: steps_of(o.vtk_interval, dt),
            checkpoint: steps_of(o.checkpoint_interval, dt),
            // Grains leave the orifice at ~1 m/s: 1e-4 s resolves their crossing to 0.1 mm.
            observe: steps_of(1e-4, dt),
            reinsert: steps_of(scene.discharge.reinsert_interval, dt),
        };
        Ok(Self {
            scene,
            container,
            world,
            phase: Phase::Settling,
            open_step: None,
            outflow: None,
            energy: Vec::new(),
            snapshots: Vec::new(),
            reinserted: 0,
            reinsert_failures: 0,
            packing_fraction: None,
            rng,
            every,
        })
    }

    /// True once the discharge is over.
    pub fn finished(&self) -> bool {
        self.phase == Phase::Done
    }

    /// Simulated time at which the run will end at the latest (s): the longest settling plus the
    /// discharge, or the opening plus the discharge once it is known.
    pub fn end_time(&self) -> f64 {
        let d = self.scene.discharge.duration;
        match self.open_step {
            Some(s) => s as f64 * self.world.dt + d,
            None => self.scene.fill.settle_max_time + d,
        }
    }

    /// One time step and the bookkeeping that follows it.
    pub fn step(&mut self) -> Result<Due, Error> {
        self.steps(1)
    }

    /// Up to `max` time steps (at least one), as far as the next step with bookkeeping to do
    /// (a measurement, a reinsertion, an output, the opening or the end), that one included, and
    /// that bookkeeping: the same as as many calls to [`Run::step`] (the steps before it have none),
    /// in one call to [`World::run_steps`](crate::World::run_steps), which saves a pass over the
    /// grains per step.
    pub fn steps(&mut self, max: u64) -> Result<Due, Error> {
        if self.finished() {
            return Ok(Due::default());
        }
        self.world.run_steps(self.quiet_steps().min(max.max(1)))?;
        self.book()
    }

    /// The bookkeeping after the steps of [`Run::steps`]: measurements, the opening, the outflow,
    /// the reinsertion, the end and the outputs due at this step (nothing at a quiet step). A
    /// distributed run ([`crate::distributed::RankRun`]) does it on the world its ranks gather.
    pub(crate) fn book(&mut self) -> Result<Due, Error> {
        self.book_tallied(&Gathered::default())
    }

    /// Whether an energy row of kinetic energy `ke` (J) over `grains` grains at this step opens
    /// the orifice (the settling is over): a distributed run then gathers the world for the
    /// opening ([`Reads::Energy`]).
    pub(crate) fn opens_with(&self, ke: f64, grains: usize) -> bool {
        let f = &self.scene.fill;
        let t = self.world.time;
        let settled = ke / (grains as f64) < f.settle_energy;
        self.phase == Phase::Settling && t >= f.settle_min_time - 1e-12 && (settled || t >= f.settle_max_time - 1e-12)
    }

    /// The tally of grains `range` of `p` (the world's grains, or a rank's own among its ghosts),
    /// their pair slots in `pairs` (each pair once, by its first grain), for an energy row
    /// ([`Reads::Energy`]); whether one is out of the container as [`Run::check_contained`] tests it.
    pub(crate) fn tally(&self, p: &crate::Particles, range: std::ops::Range<usize>, pairs: &[[u32; 2]]) -> Tally {
        let base = self.scene.base_radius(&self.container);
        let escaped = range.clone().any(|i| self.container.escaped(&p.position[i], p.radius[i], base).is_some());
        let contacts = crate::world::overlapping_pairs(p, pairs);
        let top = range.clone().map(|i| p.position[i].z).fold(f64::NEG_INFINITY, f64::max);
        let ids = range.clone().map(|i| p.id[i] as usize + 1).max().unwrap_or(0);
        Tally { kinetic: range.map(|i| p.kinetic_terms(i)).collect(), escaped, contacts, top, ids }
    }

    /// [`Run::book`], given what a distributed run gathered of the grains instead of the world
    /// ([`Gathered`]; what is none is read from the world).
    pub(crate) fn book_tallied(&mut self, gathered: &Gathered) -> Result<Due, Error> {
        let Gathered { crossed, measured, planned, opening } = gathered;
        let mut due = Due::default();
        let s = self.world.step_count;
        let t = self.world.time;
        let hits = |every: u64| every > 0 && s.is_multiple_of(every);
        if hits(self.every.energy) {
            let (ke, contacts, builds, grains) = match measured {
                Some(Measured { tally, builds }) => {
                    debug_assert!(!tally.escaped, "a row with an escaped grain reads the world");
                    (tally.kinetic_energy(), tally.contacts, *builds, tally.kinetic.len())
                }
                None => {
                    self.check_contained()?;
                    let w = &self.world;
                    (w.particles.kinetic_energy(), w.contact_count(), w.neighbours.builds, w.particles.len())
                }
            };
            self.energy.push(EnergyRow { time: t, kinetic_energy: ke, contacts, builds, grains, phase: self.phase });
            if self.opens_with(ke, grains) {
                debug_assert!(measured.is_none() || opening.is_some(), "a tallied row that opens reads the opening");
                match opening {
                    Some(o) => self.open_with(o)?,
                    None => self.open()?,
                }
                due.opened = true;
            }
        }
        if self.phase == Phase::Discharging {
            let open = self.open_step.expect("open step is set when discharging");
            let since = s - open;
            if hits(self.every.observe) || since.is_multiple_of(self.every.reinsert) {
                let counter = self.outflow.as_mut().expect("counter");
                match crossed {
                    Some(c) => counter.record(c, t),
                    None => counter.observe(&self.world.particles, t),
                }
            }
            if self.reinserts_at(s) {
                match planned {
                    Some(plan) => self.commit(plan),
                    None => self.reinsert(),
                }
            } else {
                debug_assert!(planned.is_none(), "a reinsertion planned at a step without one");
            }
            if since as f64 * self.world.dt >= self.scene.discharge.duration - 1e-12 {
                self.phase = Phase::Done;
                due.checkpoint = true;
            }
        }
        due.snapshot =
            hits(self.every.snapshot) && (self.scene.output.snapshot_settling || self.phase != Phase::Settling);
        due.vtk = hits(self.every.vtk);
        due.checkpoint |= hits(self.every.checkpoint);
        if due.snapshot {
            let index = self.snapshots.len() as u64;
            self.snapshots.push(SnapshotEntry { index, step: s, time: t, phase: self.phase });
        }
        Ok(due)
    }

    /// What [`Run::book`] at step `s` (the world's step count once the steps are done) reads of
    /// the grains ([`Reads`]): the outflow count's grains, an energy row's sums, a reinsertion's
    /// grains (the fallen ones and the packing's top), and whether an output or the end writes the
    /// whole world. A distributed run gathers no more than this ([`crate::distributed::RankRun`]).
    pub(crate) fn book_reads(&self, s: u64) -> Reads {
        let hits = |every: u64| every > 0 && s.is_multiple_of(every);
        let e = &self.every;
        let mut reads = Reads { world: hits(e.snapshot) || hits(e.vtk) || hits(e.checkpoint), ..Reads::default() };
        if self.phase == Phase::Discharging {
            let since = s - self.open_step.expect("open step is set when discharging");
            reads.world |= since as f64 * self.world.dt >= self.scene.discharge.duration - 1e-12;
            reads.reinsert = self.reinserts_at(s);
            reads.crossings = hits(e.observe) || since.is_multiple_of(e.reinsert);
        }
        reads.energy = hits(e.energy);
        reads
    }

    /// Whether the bookkeeping of step `s` reinserts the fallen grains (every
    /// `discharge.reinsert_interval` from the opening).
    fn reinserts_at(&self, s: u64) -> bool {
        match (self.phase, self.open_step) {
            (Phase::Discharging, Some(open)) => {
                let since = s - open;
                since > 0 && since.is_multiple_of(self.every.reinsert)
            }
            _ => false,
        }
    }

    /// How many steps from now to the next one whose bookkeeping may do something, that one
    /// included (the steps before it do none: see [`Run::step`]).
    pub(crate) fn quiet_steps(&self) -> u64 {
        let s = self.world.step_count;
        // The first step after `s` that is `from` plus a multiple of `every` (0: never).
        let next = |every: u64, from: u64| match every {
            0 => u64::MAX,
            _ if s < from => from,
            _ => from + ((s - from) / every + 1) * every,
        };
        let e = &self.every;
        let mut at =
            [e.energy, e.snapshot, e.vtk, e.checkpoint].into_iter().map(|k| next(k, 0)).min().unwrap_or(u64::MAX);
        if self.phase == Phase::Discharging {
            let open = self.open_step.expect("open step is set when discharging");
            // The first step since the opening at which the discharge is over (as `step` decides).
            let (dt, end) = (self.world.dt, self.scene.discharge.duration - 1e-12);
            let mut last = (end / dt).ceil().max(0.0) as u64;
            while last > 0 && (last - 1) as f64 * dt >= end {
                last -= 1;
            }
            while (last as f64 * dt) < end {
                last += 1;
            }
            at = at.min(next(e.observe, 0)).min(next(e.reinsert, open)).min(open + last.max(1));
        }
        at.saturating_sub(s).max(1)
    }

    /// Open the orifice: measure the packing, start counting.
    fn open(&mut self) -> Result<(), Error> {
        let p = &self.world.particles;
        let top = p.position.iter().map(|x| x.z).fold(self.container.z_orifice, f64::max);
        let ids = p.id.iter().map(|&i| i as usize + 1).max().unwrap_or(0);
        let (low, high) = self.opening_slab(top);
        let volumes = discharge::slab_volumes(p, 0..p.len(), self.scene.grains.density, low, high).collect();
        self.open_with(&Opening { top, ids, volumes })
    }

    /// The heights (m) between which the opening measures the packing fraction, the highest
    /// grain's centre at `top` (m): from four radii above the orifice to four below `top`.
    pub(crate) fn opening_slab(&self, top: f64) -> (f64, f64) {
        let r = self.scene.grains.radius;
        (self.container.z_orifice + 4.0 * r, top - 4.0 * r)
    }

    /// [`Run::open`] from what it reads of the grains (`opening`): the packing fraction, the
    /// outflow count, the wall that held the grains taken away ([`Run::held_by`]).
    fn open_with(&mut self, opening: &Opening) -> Result<(), Error> {
        let c = &self.container;
        let (low, high) = self.opening_slab(opening.top);
        self.packing_fraction =
            discharge::packing_fraction_of(opening.volumes.iter().copied(), low, high, |z| c.radius_at(z));
        self.outflow = Some(self.outflow_counter(opening.ids));
        self.world.set_wall_enabled(self.held_by(), false)?;
        self.open_step = Some(self.world.step_count);
        self.phase = if self.scene.discharge.duration > 0.0 { Phase::Discharging } else { Phase::Done };
        Ok(())
    }

    /// The outflow counter the opening starts, for grain ids below `ids`: its plane
    /// [`Scene::reinsert_below`] under the orifice, its bins from now.
    pub(crate) fn outflow_counter(&self, ids: usize) -> OutflowCounter {
        let c = &self.container;
        OutflowCounter::new(
            c.z_orifice - self.scene.reinsert_below(),
            self.world.time,
            self.scene.discharge.rate_bin,
            ids,
        )
    }

    /// The wall the opening takes away: a hopper or silo opens its orifice (the plate); a pile
    /// lifts its cylinder off the column.
    pub(crate) fn held_by(&self) -> &'static str {
        if self.container.kind == crate::scene::GeometryKind::Pile { "cylinder" } else { "plate" }
    }

    /// Reinsert (or, without reinsertion, remove) the grains below the counting plane.
    fn reinsert(&mut self) {
        let plane = self.container.z_orifice - self.scene.reinsert_below();
        let p = &self.world.particles;
        let fallen: Vec<usize> = (0..p.len()).filter(|&i| p.position[i].z < plane).collect();
        if fallen.is_empty() {
            return;
        }
        if self.scene.discharge.reinsert {
            // The fallen grains lie below the orifice (the plane is below it), so the grains at
            // or above it are the others.
            let tops = reinsert::tops(p, 0..p.len(), self.container.z_orifice);
            let r_max = p.radius.iter().cloned().fold(0.0, f64::max);
            let ids: Vec<(u32, f64)> = fallen.iter().map(|&k| (p.id[k], p.radius[k])).collect();
            let plan = self.plan_reinsertion(&ids, &tops, r_max, f64::NEG_INFINITY).expect("all the grains are read");
            self.commit(&plan);
            let gravity = self.world.gravity;
            for (&k, &(_, place)) in fallen.iter().zip(&plan.places) {
                if let Some(pos) = place {
                    reinsert::reset(&mut self.world.particles, k, pos, gravity);
                    self.world.forget_grain(k);
                }
            }
        } else {
            let mut remove = vec![false; p.len()];
            for &k in &fallen {
                remove[k] = true;
            }
            self.world.remove_grains(&remove);
            self.reinserted += fallen.len() as u64;
        }
    }

    /// Where the reinsertion puts the fallen grains `fallen` (id and radius in m, in the order),
    /// resting on the packing's grains `tops`, which hold every grain at or above
    /// `complete_above` (m; −∞: all those at or above the orifice), `r_max` (m) the largest radius
    /// of all grains: [`reinsert::place`] with the run's random draws. None when `tops` is too
    /// shallow to be sure of a column's height: the caller reads more of the packing.
    pub(crate) fn plan_reinsertion(
        &self,
        fallen: &[(u32, f64)],
        tops: &[(Vec3, f64)],
        r_max: f64,
        complete_above: f64,
    ) -> Option<Reinsertion> {
        let mut rng = self.rng.clone();
        let radii: Vec<f64> = fallen.iter().map(|&(_, r)| r).collect();
        let gap = 0.05 * self.scene.grains.radius;
        let at = self.scene.discharge.reinsert_at;
        let places = reinsert::place(tops, &radii, r_max, complete_above, &self.container, gap, at, &mut rng)?;
        Some(Reinsertion { places: fallen.iter().map(|&(id, _)| id).zip(places).collect(), rng })
    }

    /// The bookkeeping of a planned reinsertion: the draws, the placed grains forgotten by the
    /// outflow count, the counts of placed and waiting grains. The caller moves the grains.
    fn commit(&mut self, plan: &Reinsertion) {
        self.rng = plan.rng.clone();
        let counter = self.outflow.as_mut().expect("counter");
        let placed: Vec<u32> = plan.places.iter().filter_map(|&(id, at)| at.map(|_| id)).collect();
        for &id in &placed {
            counter.forget(id);
        }
        self.reinserted += placed.len() as u64;
        self.reinsert_failures += (plan.places.len() - placed.len()) as u64;
    }

    /// Stop with an error naming the grain if one has left the container through a wall.
    fn check_contained(&self) -> Result<(), Error> {
        let p = &self.world.particles;
        let base = self.scene.base_radius(&self.container);
        for i in 0..p.len() {
            if let Some(how) = self.container.escaped(&p.position[i], p.radius[i], base) {
                return Err(Error::Diverged {
                    id: p.id[i],
                    step: self.world.step_count,
                    time: self.world.time,
                    what: format!(
                        "left the container {how} at {:?} m with velocity {:?} m/s",
                        p.position[i], p.velocity[i]
                    ),
                    cause: "a time step too large for the contact stiffness, or grains overlapping at the start \
                            (the last good checkpoint is kept)"
                        .into(),
                });
            }
        }
        Ok(())
    }

    /// The steady-state discharge rate so far, if enough of the discharge has passed.
    pub fn steady_rate(&self) -> Option<SteadyRate> {
        self.outflow.as_ref()?.steady(self.world.time, self.scene.discharge.transient)
    }

    /// Beverloo's mass rate for this scene (kg/s) with the bulk density measured at the opening
    /// (or packing fraction 0.6 before it), C = 0.58, k = 1.5.
    pub fn beverloo(&self) -> f64 {
        let phi = self.packing_fraction.unwrap_or(0.6);
        discharge::beverloo(
            phi * self.scene.grains.density,
            self.scene.gravity,
            self.scene.geometry.orifice_diameter,
            2.0 * self.scene.grains.radius,
            discharge::BEVERLOO_C,
            discharge::BEVERLOO_K,
        )
    }

    /// Mass rate over the last `window` (s) of complete bins (kg/s), for the progress line.
    pub fn recent_rate(&self, window: f64) -> Option<f64> {
        let c = self.outflow.as_ref()?;
        let n = (window / c.bin).round().max(1.0) as usize;
        let complete = (((self.world.time - c.t_open) / c.bin) + 1e-9).floor() as usize;
        if complete == 0 {
            return None;
        }
        let from = complete.saturating_sub(n);
        let m: f64 = (from..complete).map(|k| c.mass.get(k).copied().unwrap_or(0.0)).sum();
        Some(m / ((complete - from) as f64 * c.bin))
    }
}

/// An energy row's sums over the grains of every rank and the list's build count, given to
/// [`Run::book_tallied`] instead of the world.
#[derive(Clone, Debug)]
pub(crate) struct Measured {
    /// Every rank's tally, joined.
    pub tally: Tally,
    /// Neighbour-list builds so far.
    pub builds: u64,
}
