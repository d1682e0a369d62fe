//! The energy ledger: where the work of gravity goes, contact law by contact law.
//!
//! The mechanical energy of the grains and their contacts is
//! `E = K + V + U_n + U_t`: kinetic energy `K = Σ ½ m v² + ½ I ω²`, the potential of gravity
//! `V = −Σ m g·x`, the elastic energy of the normal forces `U_n = Σ ∫₀^ξ F_el` and that of the
//! tangential springs `U_t = Σ ½ k_t |ζ|²` ([`StoredEnergy`]). With no energy source but gravity,
//! `E(t) + D(t) = E(0)` where `D` is the energy the contact laws dissipate. The ledger books `D`
//! per law (grain-grain and grain-wall) and per part, each from the law's own terms at each force
//! evaluation of step length `Δt`:
//!
//! - normal: the power of the non-conservative part of the normal force on the approach,
//!   `(F_n − F_el(ξ)) ξ̇ Δt`: the damping of eq. 4.14 (LIGGGHTS: `γ_n ξ̇² Δt`), and the clip of eq. 4.15,
//!   which drops the elastic force where the damping would pull (`F_n = 0`, `ξ̇ < 0`); never negative
//!   for either law;
//! - tangential: the work the tangential force takes out of the grains, `−F_t·v_t Δt`, less what
//!   the spring stored, `½ k_t |ζ|²` after the step minus before it: the tangential damping and the
//!   Coulomb slip (the spring reset to the sliding force), the length a projected spring loses,
//!   and a spring's energy when its contact opens (the history is dropped). Over a contact's life
//!   this is the friction work, never negative; within it, it can be: a sliding spring is reset
//!   to `μ_d F_n / k_t` (Luding 2008, eq. 21), so while `F_n` grows the spring lengthens without
//!   tangential work (the LIGGGHTS spring likewise, its `k_t ∝ √δ` stiffening at a fixed ζ), energy
//!   it gives back when `F_n` falls or the contact opens.
//!
//! - rolling ([`crate::contact::rolling`]): the work the rolling couple `M_r` takes out of the
//!   relative rotation, `−M_r·(ω_i − ω_j) Δt`, less what the EPSD spring stored, `|M_k|²/(2 k_r)`
//!   after the step minus before it (with `U_r` among the stored energies): the dashpot, the slip of
//!   the spring at its cap, and under CDT the whole couple's work.
//!
//! The balance `E(t) + D(t) − E(0)` is then a test of everything else: that the elastic forces are
//! the gradients of the stored energies, that the integrator's kicks do the work the forces do (to
//! its order in `Δt`), and that no law gains energy where it should dissipate it. Measured in
//! tests/energy.rs and docs/validation.md §7.
//!
//! The booking is exact for velocity Verlet's kinetic energy (`EnergyLedger::step`); under
//! Gear-5 the same booking holds to the corrector's order only, and the positions the contact
//! energies are read at are the predicted ones.
//!
//! The ledger re-evaluates every contact of the step, from the inputs of its force evaluation
//! (the contact views) and the contact histories before it, on one thread: a diagnostic for tests
//! and small scenes, about as costly as the step itself, which it leaves untouched (the same bits
//! with or without it). It needs sphere grains (no clumps) in their original order (no sorting).

use super::kernel::{self, LaneBody};
use super::{GrainView, World};
use crate::Error;
use crate::Vec3;
use crate::contact::lanes::{LaneHistory, V3};
use crate::contact::rolling::{ConstantTorque, ElasticPlastic, RollingKind, RollingModel, TangentialElasticPlastic};
use crate::contact::{ContactLaw, StoredEnergy, TangentialHistory, tangential};
use std::collections::HashMap;

/// Energy dissipated by one contact law (J), by part.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Dissipated {
    /// By the normal force: damping and the clip at zero (J).
    pub normal: f64,
    /// By the tangential force: damping, Coulomb slip, springs dropped (J).
    pub tangential: f64,
    /// By the rolling resistance: its couple's work less its spring's energy (J).
    pub rolling: f64,
}

impl Dissipated {
    /// All parts (J).
    pub fn total(&self) -> f64 {
        self.normal + self.tangential + self.rolling
    }
}

/// The mechanical energy of a world, by part (J).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MechanicalEnergy {
    /// Translational and rotational kinetic energy (J).
    pub kinetic: f64,
    /// Potential energy of gravity, `−Σ m g·x` (J; zero at the origin).
    pub gravity: f64,
    /// Elastic energy of the normal forces of the touching contacts (J).
    pub normal_elastic: f64,
    /// Energy of the tangential springs (J).
    pub springs: f64,
    /// Energy of the EPSD rolling springs (J).
    pub rolling_springs: f64,
}

impl MechanicalEnergy {
    /// The sum of the parts (J).
    pub fn total(&self) -> f64 {
        self.kinetic + self.gravity + self.normal_elastic + self.springs + self.rolling_springs
    }
}

/// The energy ledger of one world, from the step it was opened on ([`EnergyLedger::open`]):
/// advance the world with [`EnergyLedger::step`].
#[derive(Clone, Debug)]
pub struct EnergyLedger {
    /// Dissipated by the grain-grain law (J).
    pub pairs: Dissipated,
    /// Dissipated by the grain-wall law (J).
    pub walls: Dissipated,
    /// Smallest amount booked to one part of one law in one step (J): negative where sliding
    /// springs lengthen with a growing normal force (module docs), and where the rates after the
    /// kick and the law's (before it) differ in sign in an over-damped contact.
    pub least_increment: f64,
    /// The mechanical energy when the ledger was opened (J).
    pub start: MechanicalEnergy,
    /// Steps booked.
    pub steps: u64,
    pair_springs: Vec<f64>,
    wall_springs: Vec<f64>,
    pairs_before: Vec<[u32; 2]>,
    walls_before: Vec<[u32; 2]>,
    pair_history: Vec<TangentialHistory>,
    wall_history: Vec<TangentialHistory>,
    /// The rolling springs' energies (J) and the springs before the step (N m), per slot.
    pair_rolling_energy: Vec<f64>,
    wall_rolling_energy: Vec<f64>,
    pair_rolling: Vec<Vec3>,
    wall_rolling: Vec<Vec3>,
}

/// A grain's contact view as one `f64` lane.
fn lane(v: &GrainView) -> LaneBody<f64> {
    LaneBody { x: V3::splat(&v.x), r: v.r, v: V3::splat(&v.v), m: v.m, w: V3::splat(&v.w) }
}

/// The contact of pair slot `pr` at the last force evaluation (its views; no contact-point rate).
fn pair_at<L: ContactLaw>(world: &World<L>, pr: &[u32; 2]) -> kernel::geometry::PairContact<f64> {
    kernel::geometry::sphere_sphere(&lane(&world.views[pr[0] as usize]), &lane(&world.views[pr[1] as usize]), false)
}

/// The contact geometry of grain-wall slot `pr` at the last force evaluation, if touching.
fn wall_at<L: ContactLaw>(world: &World<L>, pr: &[u32; 2]) -> Option<(crate::contact::ContactGeometry, f64)> {
    kernel::wall_geometry(&world.wall_law, &world.views[pr[0] as usize], &world.shapes[pr[1] as usize])
}

/// Values per slot before a neighbour rebuild, moved to the slots after it: the same pair (or
/// grain-wall pair) keeps its value, a new one gets `fresh`.
fn remap<T: Copy>(before: &[[u32; 2]], values: &[T], after: &[[u32; 2]], fresh: T) -> Vec<T> {
    let by_pair: HashMap<[u32; 2], T> = before.iter().copied().zip(values.iter().copied()).collect();
    after.iter().map(|p| by_pair.get(p).copied().unwrap_or(fresh)).collect()
}

impl EnergyLedger {
    /// Open a ledger on `world`, which has taken at least one step (its first step evaluates the
    /// forces twice, the first time to initialise the integrator, and moves the springs on twice).
    /// Refused for clumps and sorted grains.
    pub fn open<L: ContactLaw + StoredEnergy>(world: &World<L>) -> Result<Self, Error> {
        if world.clumps.is_some() || world.sort_grains {
            return Err(Error::invalid(
                "energy ledger",
                if world.clumps.is_some() { "clumps" } else { "sorted grains" },
                "sphere grains in their original order (sort_grains off)",
            ));
        }
        if !world.initialised || world.views.len() != world.particles.len() {
            return Err(Error::invalid("energy ledger", "a world not yet stepped", "a world after its first step"));
        }
        let mut ledger = Self {
            pairs: Dissipated::default(),
            walls: Dissipated::default(),
            least_increment: 0.0,
            start: MechanicalEnergy::default(),
            steps: 0,
            pair_springs: Vec::new(),
            wall_springs: Vec::new(),
            pairs_before: Vec::new(),
            walls_before: Vec::new(),
            pair_history: Vec::new(),
            wall_history: Vec::new(),
            pair_rolling_energy: Vec::new(),
            wall_rolling_energy: Vec::new(),
            pair_rolling: Vec::new(),
            wall_rolling: Vec::new(),
        };
        let nl = &world.neighbours;
        let fresh = TangentialHistory::NEW;
        let history = |list: &[TangentialHistory], s: usize| *list.get(s).unwrap_or(&fresh);
        ledger.pair_springs = nl
            .pairs
            .iter()
            .enumerate()
            .map(|(s, p)| {
                let h = history(&nl.pair_history, s);
                let c = pair_at(world, p);
                if c.touching { world.law.spring_energy(c.geometry.r_eff, c.geometry.overlap, &h.spring) } else { 0.0 }
            })
            .collect();
        ledger.wall_springs = nl
            .wall_pairs
            .iter()
            .enumerate()
            .map(|(s, p)| {
                let h = history(&nl.wall_history, s);
                match wall_at(world, p) {
                    Some((g, _)) => world.wall_law.spring_energy(g.r_eff, g.overlap, &h.spring),
                    None => 0.0,
                }
            })
            .collect();
        (ledger.pair_rolling_energy, ledger.wall_rolling_energy) = rolling_energies(world);
        ledger.start = ledger.energy(world);
        Ok(ledger)
    }

    /// The mechanical energy of `world` now (J): its grains' kinetic and gravitational energy, the
    /// normal elastic energy of the contacts of its last force evaluation (at the positions it was
    /// evaluated at: under Gear-5 the predicted ones), and the springs' energy.
    pub fn energy<L: ContactLaw + StoredEnergy>(&self, world: &World<L>) -> MechanicalEnergy {
        let p = &world.particles;
        let mut e = MechanicalEnergy::default();
        for i in 0..p.len() {
            let w = p.omega[i];
            let inertia = p.inertia[i];
            e.kinetic += 0.5 * p.mass[i] * p.velocity[i].norm_squared()
                + 0.5 * (inertia.x * w.x * w.x + inertia.y * w.y * w.y + inertia.z * w.z * w.z);
            e.gravity -= p.mass[i] * world.gravity.dot(&p.position[i]);
        }
        let nl = &world.neighbours;
        for pr in &nl.pairs {
            let c = pair_at(world, pr);
            if c.touching {
                e.normal_elastic += world.law.normal_potential(c.geometry.r_eff, c.geometry.overlap);
            }
        }
        for pr in &nl.wall_pairs {
            if let Some((g, _)) = wall_at(world, pr) {
                e.normal_elastic += world.wall_law.normal_potential(g.r_eff, g.overlap);
            }
        }
        e.springs = self.pair_springs.iter().sum::<f64>() + self.wall_springs.iter().sum::<f64>();
        e.rolling_springs = self.pair_rolling_energy.iter().sum::<f64>() + self.wall_rolling_energy.iter().sum::<f64>();
        e
    }

    /// The balance `E(t) + D(t) − E(0)` (J): zero for an exact integration of laws that store and
    /// dissipate what the ledger says.
    pub fn imbalance<L: ContactLaw + StoredEnergy>(&self, world: &World<L>) -> f64 {
        self.energy(world).total() + self.pairs.total() + self.walls.total() - self.start.total()
    }

    /// One step of `world` ([`World::step`], its bits untouched), then the booking of every
    /// contact of its force evaluation.
    pub fn step<L: ContactLaw + StoredEnergy>(&mut self, world: &mut World<L>) -> Result<(), Error> {
        let nl = &world.neighbours;
        let builds = nl.builds;
        for (to, from) in [(&mut self.pairs_before, &nl.pairs), (&mut self.walls_before, &nl.wall_pairs)] {
            to.clear();
            to.extend_from_slice(from);
        }
        for (to, from) in [(&mut self.pair_history, &nl.pair_history), (&mut self.wall_history, &nl.wall_history)] {
            to.clear();
            to.extend_from_slice(from);
        }
        for (to, from) in [(&mut self.pair_rolling, &nl.pair_rolling), (&mut self.wall_rolling, &nl.wall_rolling)] {
            to.clear();
            to.extend_from_slice(from);
        }
        world.step()?;
        let nl = &world.neighbours;
        // A law without history keeps none: its springs are all fresh.
        self.pair_history.resize(self.pairs_before.len(), TangentialHistory::NEW);
        self.wall_history.resize(self.walls_before.len(), TangentialHistory::NEW);
        self.pair_rolling.resize(self.pairs_before.len(), Vec3::zeros());
        self.wall_rolling.resize(self.walls_before.len(), Vec3::zeros());
        let fresh = TangentialHistory::NEW;
        let after = |list: &[TangentialHistory], s: usize| list.get(s).unwrap_or(&fresh).spring;
        // The rates the work is booked with: the velocities after the step's second kick. Under
        // velocity Verlet the kinetic energy the force F of one evaluation gives the grains,
        // spread over the half kicks before and after, is exactly `F·v Δt` with `v` those
        // velocities (the two half-step velocities around them average to it); the law itself
        // ran on the half-step velocities of the views, which reproduce its force.
        let p = &world.particles;
        let full = |v: &GrainView, i: usize| GrainView { v: p.velocity[i], w: p.omega[i], ..*v };
        if nl.builds != builds {
            // Slots renumbered: carry each contact's history and spring energy to its new slot
            // (a spring whose pair left the list is dropped, and booked as dissipated below).
            let dropped = |before: &[[u32; 2]], springs: &[f64], after: &[[u32; 2]]| -> f64 {
                let kept: std::collections::HashSet<[u32; 2]> = after.iter().copied().collect();
                before.iter().zip(springs).filter(|(p, _)| !kept.contains(*p)).map(|(_, u)| u).sum()
            };
            let lost_pairs = dropped(&self.pairs_before, &self.pair_springs, &nl.pairs);
            let lost_walls = dropped(&self.walls_before, &self.wall_springs, &nl.wall_pairs);
            self.pairs.tangential += lost_pairs;
            self.walls.tangential += lost_walls;
            self.pair_history = remap(&self.pairs_before, &self.pair_history, &nl.pairs, TangentialHistory::NEW);
            self.pair_springs = remap(&self.pairs_before, &self.pair_springs, &nl.pairs, 0.0);
            self.wall_history = remap(&self.walls_before, &self.wall_history, &nl.wall_pairs, TangentialHistory::NEW);
            self.wall_springs = remap(&self.walls_before, &self.wall_springs, &nl.wall_pairs, 0.0);
            self.pairs.rolling += dropped(&self.pairs_before, &self.pair_rolling_energy, &nl.pairs);
            self.walls.rolling += dropped(&self.walls_before, &self.wall_rolling_energy, &nl.wall_pairs);
            self.pair_rolling = remap(&self.pairs_before, &self.pair_rolling, &nl.pairs, Vec3::zeros());
            self.pair_rolling_energy = remap(&self.pairs_before, &self.pair_rolling_energy, &nl.pairs, 0.0);
            self.wall_rolling = remap(&self.walls_before, &self.wall_rolling, &nl.wall_pairs, Vec3::zeros());
            self.wall_rolling_energy = remap(&self.walls_before, &self.wall_rolling_energy, &nl.wall_pairs, 0.0);
        }
        let dt = world.dt;
        let (mut pairs, mut walls) = (Dissipated::default(), Dissipated::default());
        for (s, pr) in nl.pairs.iter().enumerate() {
            let (i, j) = (pr[0] as usize, pr[1] as usize);
            let (vi, vj) = (&world.views[i], &world.views[j]);
            let c = kernel::geometry::sphere_sphere(&lane(vi), &lane(vj), world.law.reads_contact_point_velocity());
            let (normal, tang) = if c.touching {
                let g = &c.geometry;
                let mut h: LaneHistory<f64> = tangential::one_lane(&self.pair_history[s]);
                let (fn_, ft) = world.law.force_lanes(g, &mut h, dt);
                let k = kernel::geometry::sphere_sphere(&lane(&full(vi, i)), &lane(&full(vj, j)), false).geometry;
                let normal = (fn_ - world.law.elastic_normal(g.r_eff, g.overlap)) * k.overlap_rate * dt;
                let spring = world.law.spring_energy(g.r_eff, g.overlap, &after(&nl.pair_history, s));
                let tang = -ft.get(0).dot(&k.tangential_velocity.get(0)) * dt - (spring - self.pair_springs[s]);
                self.pair_springs[s] = spring;
                (normal, tang)
            } else {
                (0.0, std::mem::take(&mut self.pair_springs[s]))
            };
            pairs.normal += normal;
            pairs.tangential += tang;
        }
        for (s, pr) in nl.wall_pairs.iter().enumerate() {
            let (i, shape) = (pr[0] as usize, &world.shapes[pr[1] as usize]);
            let view = &world.views[i];
            let (normal, tang) = match kernel::wall_geometry(&world.wall_law, view, shape) {
                Some((g, _)) => {
                    let mut h = self.wall_history[s];
                    let f = world.wall_law.force(&g, &mut h, dt);
                    let (k, _) = kernel::wall_geometry(&world.wall_law, &full(view, i), shape).unwrap_or((g, 0.0));
                    let normal = (f.normal - world.wall_law.elastic_normal(g.r_eff, g.overlap)) * k.overlap_rate * dt;
                    let spring = world.wall_law.spring_energy(g.r_eff, g.overlap, &after(&nl.wall_history, s));
                    let tang = -f.tangential.dot(&k.tangential_velocity) * dt - (spring - self.wall_springs[s]);
                    self.wall_springs[s] = spring;
                    (normal, tang)
                }
                None => (0.0, std::mem::take(&mut self.wall_springs[s])),
            };
            walls.normal += normal;
            walls.tangential += tang;
        }
        let (roll_pairs, roll_walls) = match world.rolling.model {
            RollingModel::None => (0.0, 0.0),
            RollingModel::Cdt => self.book_rolling::<L, ConstantTorque>(world),
            RollingModel::Epsd => self.book_rolling::<L, ElasticPlastic>(world),
            RollingModel::Epsd2 => self.book_rolling::<L, TangentialElasticPlastic>(world),
        };
        pairs.rolling = roll_pairs;
        walls.rolling = roll_walls;
        for (total, step) in [(&mut self.pairs, pairs), (&mut self.walls, walls)] {
            total.normal += step.normal;
            total.tangential += step.tangential;
            total.rolling += step.rolling;
        }
        let least = [pairs.normal, pairs.tangential, pairs.rolling, walls.normal, walls.tangential, walls.rolling]
            .into_iter()
            .fold(f64::INFINITY, f64::min);
        self.least_increment = self.least_increment.min(least);
        self.steps += 1;
        Ok(())
    }

    /// The rolling dissipation of the step just taken (pairs, walls; J), each contact's couple
    /// re-evaluated from the views and the springs before the step, its work taken at the angular
    /// velocities after the second kick; the springs' energies updated.
    fn book_rolling<L: ContactLaw, R: RollingKind>(&mut self, world: &World<L>) -> (f64, f64) {
        let (nl, p, dt) = (&world.neighbours, &world.particles, world.dt);
        let rolling = &world.rolling;
        let spring_after = |list: &[Vec3], s: usize| list.get(s).copied().unwrap_or_else(Vec3::zeros);
        let mut pairs = 0.0;
        for (s, pr) in nl.pairs.iter().enumerate() {
            let (i, j) = (pr[0] as usize, pr[1] as usize);
            let (a, b) = (lane(&world.views[i]), lane(&world.views[j]));
            let c = kernel::geometry::sphere_sphere(&a, &b, world.law.reads_contact_point_velocity());
            if !c.touching {
                pairs += std::mem::take(&mut self.pair_rolling_energy[s]);
                continue;
            }
            let g = &c.geometry;
            let mut h: LaneHistory<f64> = tangential::one_lane(&self.pair_history[s]);
            let (fn_, _) = world.law.force_lanes(g, &mut h, dt);
            let mut spring = V3::splat(&self.pair_rolling[s]);
            let m =
                kernel::pair_rolling::<f64, L, R>(&world.law, &rolling.pair, &a, &b, g, fn_, &mut spring, dt).get(0);
            let k = stiffnesses(&world.law, g.r_eff, g.overlap);
            let after = spring_after(&nl.pair_rolling, s);
            let u = crate::contact::rolling::spring_energy(rolling.model, &rolling.pair, k, g.r_eff, &after);
            pairs += -m.dot(&(p.omega[i] - p.omega[j])) * dt - (u - self.pair_rolling_energy[s]);
            self.pair_rolling_energy[s] = u;
        }
        let mut walls = 0.0;
        for (s, pr) in nl.wall_pairs.iter().enumerate() {
            let (i, shape) = (pr[0] as usize, &world.shapes[pr[1] as usize]);
            let view = &world.views[i];
            let Some((g, _)) = kernel::wall_geometry(&world.wall_law, view, shape) else {
                walls += std::mem::take(&mut self.wall_rolling_energy[s]);
                continue;
            };
            let mut h = self.wall_history[s];
            let f = world.wall_law.force(&g, &mut h, dt);
            let mut spring = self.wall_rolling[s];
            let m = kernel::wall_rolling::<L, R>(&world.wall_law, &rolling.wall, view, &g, f.normal, &mut spring, dt);
            let k = stiffnesses(&world.wall_law, g.r_eff, g.overlap);
            let after = spring_after(&nl.wall_rolling, s);
            let u = crate::contact::rolling::spring_energy(rolling.model, &rolling.wall, k, g.r_eff, &after);
            walls += -m.dot(&p.omega[i]) * dt - (u - self.wall_rolling_energy[s]);
            self.wall_rolling_energy[s] = u;
        }
        (pairs, walls)
    }
}

/// A law's normal and tangential stiffnesses (N/m) at `R*` `r_eff` (m) and overlap `overlap` (m):
/// what a rolling spring's stiffness reads.
fn stiffnesses<L: ContactLaw>(law: &L, r_eff: f64, overlap: f64) -> (f64, f64) {
    (law.normal_stiffness_lanes(r_eff, overlap), law.tangential_stiffness_lanes(r_eff, overlap))
}

/// The energy of every EPSD rolling spring of `world` (pair slots, wall slots; J): zero without
/// that model.
fn rolling_energies<L: ContactLaw>(world: &World<L>) -> (Vec<f64>, Vec<f64>) {
    let nl = &world.neighbours;
    if !world.rolling.has_spring() {
        return (vec![0.0; nl.pairs.len()], vec![0.0; nl.wall_pairs.len()]);
    }
    let pairs = nl
        .pairs
        .iter()
        .enumerate()
        .map(|(s, pr)| {
            let c = pair_at(world, pr);
            if !c.touching {
                return 0.0;
            }
            let (r_eff, k) = (c.geometry.r_eff, stiffnesses(&world.law, c.geometry.r_eff, c.geometry.overlap));
            crate::contact::rolling::spring_energy(
                world.rolling.model,
                &world.rolling.pair,
                k,
                r_eff,
                &nl.pair_rolling[s],
            )
        })
        .collect();
    let walls = nl
        .wall_pairs
        .iter()
        .enumerate()
        .map(|(s, pr)| match wall_at(world, pr) {
            Some((g, _)) => {
                let k = stiffnesses(&world.wall_law, g.r_eff, g.overlap);
                crate::contact::rolling::spring_energy(
                    world.rolling.model,
                    &world.rolling.wall,
                    k,
                    g.r_eff,
                    &nl.wall_rolling[s],
                )
            }
            None => 0.0,
        })
        .collect();
    (pairs, walls)
}
