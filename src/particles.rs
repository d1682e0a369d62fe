//! The particle state as structure-of-arrays.
//!
//! One index per grain; every array has the same length. Translation keeps the position and its
//! time derivatives up to the fourth (the fifth-order Gear scheme, thesis eq. 4.1); rotation keeps
//! the world-frame angular velocity and its derivatives and, when orientation is tracked, the unit
//! quaternion and its four derivatives (thesis eq. 4.7-4.12). Velocity Verlet uses only the first
//! two of each.
//!
//! This module owns the storage and the construction of grains; it knows nothing of forces.

use crate::{Error, Quat, Vec3};
use rand::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Orientation state, present only when the scene needs orientations (clumps, orientation
/// output, the rigid-body tests). Spheres without it integrate no quaternions.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Orientation {
    /// Unit quaternion `q` mapping body-frame vectors to the world frame.
    pub q: Vec<Quat>,
    /// `dq/dt` (1/s).
    pub q1: Vec<Quat>,
    /// `d²q/dt²` (1/s²).
    pub q2: Vec<Quat>,
    /// `d³q/dt³` (1/s³).
    pub q3: Vec<Quat>,
    /// `d⁴q/dt⁴` (1/s⁴).
    pub q4: Vec<Quat>,
}

/// The grains of a world, structure-of-arrays.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Particles {
    /// Stable identifier of each grain (kept through reordering and reinsertion).
    pub id: Vec<u32>,
    /// Centre of mass `r` (m).
    pub position: Vec<Vec3>,
    /// `dr/dt` (m/s).
    pub velocity: Vec<Vec3>,
    /// `d²r/dt²` (m/s²).
    pub acceleration: Vec<Vec3>,
    /// `d³r/dt³` (m/s³), Gear only.
    pub jerk: Vec<Vec3>,
    /// `d⁴r/dt⁴` (m/s⁴), Gear only.
    pub snap: Vec<Vec3>,
    /// Angular velocity `ω` in the world frame (rad/s).
    pub omega: Vec<Vec3>,
    /// `dω/dt` (rad/s²).
    pub omega_d1: Vec<Vec3>,
    /// `d²ω/dt²` (rad/s³), Gear only.
    pub omega_d2: Vec<Vec3>,
    /// `d³ω/dt³` (rad/s⁴), Gear only.
    pub omega_d3: Vec<Vec3>,
    /// Radius (m).
    pub radius: Vec<f64>,
    /// Mass (kg).
    pub mass: Vec<f64>,
    /// Principal moments of inertia in the body frame (kg m²); `(2/5) m R²` thrice for a sphere.
    pub inertia: Vec<Vec3>,
    /// Orientation, when tracked.
    pub orientation: Option<Orientation>,
    /// Scratch: total contact force on each grain (N), filled every step.
    #[serde(skip)]
    pub force: Vec<Vec3>,
    /// Scratch: total contact torque on each grain, world frame (N m), filled every step.
    #[serde(skip)]
    pub torque: Vec<Vec3>,
}

/// Radii drawn uniformly in `[R (1 − tol), R (1 + tol)]` (thesis 4.3: R = 5 mm, tol = 5 %).
pub fn uniform_radii<G: Rng>(rng: &mut G, count: usize, mean: f64, tolerance: f64) -> Vec<f64> {
    (0..count).map(|_| mean * (1.0 + tolerance * (2.0 * rng.r#gen::<f64>() - 1.0))).collect()
}

/// The sum of grains' kinetic-energy terms ([`Particles::kinetic_terms`]) in their order, each
/// grain's translation then its rotation (J): the one sum of [`Particles::kinetic_energy`] and of a
/// distributed run's energy rows, so both give the same bits.
pub(crate) fn sum_kinetic_terms(terms: impl Iterator<Item = [f64; 2]>) -> f64 {
    let mut e = 0.0;
    for [translation, rotation] in terms {
        e += translation;
        e += rotation;
    }
    e
}

/// Apply the generic function `$f(&mut Vec<T>, $arg)` to every per-grain array of `$p`, the
/// orientation arrays included: one list of the arrays for every operation that reshapes them.
macro_rules! for_each_array {
    ($p:expr, $f:ident, $arg:expr) => {{
        $f(&mut $p.id, $arg);
        $f(&mut $p.position, $arg);
        $f(&mut $p.velocity, $arg);
        $f(&mut $p.acceleration, $arg);
        $f(&mut $p.jerk, $arg);
        $f(&mut $p.snap, $arg);
        $f(&mut $p.omega, $arg);
        $f(&mut $p.omega_d1, $arg);
        $f(&mut $p.omega_d2, $arg);
        $f(&mut $p.omega_d3, $arg);
        $f(&mut $p.radius, $arg);
        $f(&mut $p.mass, $arg);
        $f(&mut $p.inertia, $arg);
        $f(&mut $p.force, $arg);
        $f(&mut $p.torque, $arg);
        if let Some(o) = &mut $p.orientation {
            $f(&mut o.q, $arg);
            $f(&mut o.q1, $arg);
            $f(&mut o.q2, $arg);
            $f(&mut o.q3, $arg);
            $f(&mut o.q4, $arg);
        }
    }};
}

/// Apply `$f(&mut Vec<T>, &[T], $arg)` to every per-grain array of `$a` beside the same array
/// of `$b` (the orientation arrays when both track it): [`for_each_array`] for two sets.
macro_rules! for_each_array_pair {
    ($a:expr, $b:expr, $f:ident, $arg:expr) => {{
        $f(&mut $a.id, &$b.id, $arg);
        $f(&mut $a.position, &$b.position, $arg);
        $f(&mut $a.velocity, &$b.velocity, $arg);
        $f(&mut $a.acceleration, &$b.acceleration, $arg);
        $f(&mut $a.jerk, &$b.jerk, $arg);
        $f(&mut $a.snap, &$b.snap, $arg);
        $f(&mut $a.omega, &$b.omega, $arg);
        $f(&mut $a.omega_d1, &$b.omega_d1, $arg);
        $f(&mut $a.omega_d2, &$b.omega_d2, $arg);
        $f(&mut $a.omega_d3, &$b.omega_d3, $arg);
        $f(&mut $a.radius, &$b.radius, $arg);
        $f(&mut $a.mass, &$b.mass, $arg);
        $f(&mut $a.inertia, &$b.inertia, $arg);
        $f(&mut $a.force, &$b.force, $arg);
        $f(&mut $a.torque, &$b.torque, $arg);
        if let (Some(o), Some(s)) = (&mut $a.orientation, &$b.orientation) {
            $f(&mut o.q, &s.q, $arg);
            $f(&mut o.q1, &s.q1, $arg);
            $f(&mut o.q2, &s.q2, $arg);
            $f(&mut o.q3, &s.q3, $arg);
            $f(&mut o.q4, &s.q4, $arg);
        }
    }};
}

impl Particles {
    /// An empty set; `track_orientation` allocates the quaternion arrays.
    pub fn new(track_orientation: bool) -> Self {
        Self { orientation: track_orientation.then(Orientation::default), ..Default::default() }
    }

    /// Number of grains.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether every per-grain array of the state has [`Self::len`] entries (the force and torque
    /// scratch, not serialised, are left out). A checkpoint read back is checked: a file whose
    /// CRC holds but whose arrays do not agree is refused instead of indexed.
    pub fn check_lengths(&self) -> Result<(), String> {
        let n = self.len();
        let lens = [
            ("id", self.id.len()),
            ("velocity", self.velocity.len()),
            ("acceleration", self.acceleration.len()),
            ("jerk", self.jerk.len()),
            ("snap", self.snap.len()),
            ("omega", self.omega.len()),
            ("radius", self.radius.len()),
            ("mass", self.mass.len()),
            ("inertia", self.inertia.len()),
        ];
        let q = self.orientation.as_ref().map_or(Vec::new(), |o| {
            vec![("q", o.q.len()), ("q1", o.q1.len()), ("q2", o.q2.len()), ("q3", o.q3.len()), ("q4", o.q4.len())]
        });
        match lens.iter().chain(&q).find(|(_, l)| *l != n) {
            Some((name, l)) => Err(format!("{l} entries of `{name}` for {n} grains")),
            None => Ok(()),
        }
    }

    /// True when there are no grains.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Add a solid sphere of `radius` (m) and `density` (kg/m³) at `position` (m) with `velocity`
    /// (m/s) and angular velocity `omega` (rad/s). Returns its index.
    pub fn push_sphere(
        &mut self,
        position: Vec3,
        velocity: Vec3,
        omega: Vec3,
        radius: f64,
        density: f64,
    ) -> Result<usize, Error> {
        if !(radius > 0.0 && radius.is_finite()) {
            return Err(Error::invalid("radius", radius, "a finite value > 0 m"));
        }
        if !(density > 0.0 && density.is_finite()) {
            return Err(Error::invalid("density", density, "a finite value > 0 kg/m³"));
        }
        let mass = 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3) * density;
        let i = 0.4 * mass * radius * radius;
        Ok(self.push_body(position, velocity, omega, radius, mass, Vec3::new(i, i, i), Quat::identity()))
    }

    /// Add a rigid body with contact radius `radius` (m), `mass` (kg), principal moments `inertia`
    /// (kg m²) and orientation `q` (body to world). Returns its index.
    #[allow(clippy::too_many_arguments)]
    pub fn push_body(
        &mut self,
        position: Vec3,
        velocity: Vec3,
        omega: Vec3,
        radius: f64,
        mass: f64,
        inertia: Vec3,
        q: Quat,
    ) -> usize {
        let index = self.len();
        self.id.push(index as u32);
        self.position.push(position);
        self.velocity.push(velocity);
        self.acceleration.push(Vec3::zeros());
        self.jerk.push(Vec3::zeros());
        self.snap.push(Vec3::zeros());
        self.omega.push(omega);
        self.omega_d1.push(Vec3::zeros());
        self.omega_d2.push(Vec3::zeros());
        self.omega_d3.push(Vec3::zeros());
        self.radius.push(radius);
        self.mass.push(mass);
        self.inertia.push(inertia);
        self.force.push(Vec3::zeros());
        self.torque.push(Vec3::zeros());
        if let Some(o) = &mut self.orientation {
            let q = q.normalize();
            // ω_body = R(q)^T ω; dq/dt = ½ q ⊗ (0, ω_body) (thesis eq. 4.8).
            let omega_body = nalgebra::UnitQuaternion::new_unchecked(q).inverse_transform_vector(&omega);
            o.q.push(q);
            o.q1.push(q * Quat::from_imag(omega_body) * 0.5);
            o.q2.push(Quat::identity() * 0.0);
            o.q3.push(Quat::identity() * 0.0);
            o.q4.push(Quat::identity() * 0.0);
        }
        index
    }

    /// Remove the grains whose `remove[i]` is true, keeping the order of the others (ids stay).
    pub fn remove(&mut self, remove: &[bool]) {
        fn keep<T: Copy>(v: &mut Vec<T>, remove: &[bool]) {
            let mut k = 0;
            v.retain(|_| {
                k += 1;
                !remove[k - 1]
            });
        }
        for_each_array!(self, keep, remove);
    }

    /// Reorder the grains: new grain k is old grain `order[k]` (a permutation of `0..len`).
    pub fn permute(&mut self, order: &[usize]) {
        fn apply<T: Copy + Send + Sync>(v: &mut Vec<T>, order: &[usize]) {
            if v.len() == order.len() {
                *v = order.par_iter().with_min_len(512).map(|&i| v[i]).collect();
            }
        }
        for_each_array!(self, apply, order);
    }

    /// The grains `idx` (indices into this set, in that order), every array copied (the force
    /// and torque scratch too, where this set has them).
    pub fn subset(&self, idx: &[usize]) -> Particles {
        fn pick<T: Copy>(dst: &mut Vec<T>, src: &[T], idx: &[usize]) {
            if !src.is_empty() {
                dst.extend(idx.iter().map(|&i| src[i]));
            }
        }
        let mut out = Particles::new(self.orientation.is_some());
        for_each_array_pair!(out, self, pick, idx);
        out
    }

    /// Add the grains of `other` after these (orientation kept only if both track it); the force
    /// and torque scratch are sized again ([`Self::restore_scratch`]).
    pub fn append(&mut self, other: &Particles) {
        fn extend<T: Copy>(dst: &mut Vec<T>, src: &[T], n: usize) {
            if src.len() == n {
                dst.extend_from_slice(src);
            }
        }
        self.force.truncate(self.len());
        self.torque.truncate(self.len());
        let n = other.len();
        for_each_array_pair!(self, other, extend, n);
        self.restore_scratch();
    }

    /// Re-create the scratch force and torque arrays (after deserialisation, which skips them).
    pub fn restore_scratch(&mut self) {
        self.force.resize(self.len(), Vec3::zeros());
        self.torque.resize(self.len(), Vec3::zeros());
    }

    /// Total kinetic energy, translational plus rotational (J).
    pub fn kinetic_energy(&self) -> f64 {
        sum_kinetic_terms((0..self.len()).map(|i| self.kinetic_terms(i)))
    }

    /// The two terms of grain `i` that [`Self::kinetic_energy`] adds, in its order: translation
    /// ½ m v² and rotation ½ ω_b · I ω_b (J). Added in the same order over the grains of several
    /// ranks, they give its sum bit for bit.
    pub fn kinetic_terms(&self, i: usize) -> [f64; 2] {
        [0.5 * self.mass[i] * self.velocity[i].norm_squared(), 0.5 * self.rotational_energy_of(i)]
    }

    /// Twice the rotational kinetic energy of grain `i`, `ω_b · I ω_b` (J).
    fn rotational_energy_of(&self, i: usize) -> f64 {
        let wb = self.omega_body(i);
        wb.component_mul(&self.inertia[i]).dot(&wb)
    }

    /// Angular velocity of grain `i` in its body frame (rad/s); the world value when orientation
    /// is not tracked (spheres, isotropic inertia).
    pub fn omega_body(&self, i: usize) -> Vec3 {
        match &self.orientation {
            Some(o) => nalgebra::UnitQuaternion::new_unchecked(o.q[i]).inverse_transform_vector(&self.omega[i]),
            None => self.omega[i],
        }
    }

    /// Angular momentum of grain `i` about its centre, world frame (kg m²/s).
    pub fn spin_angular_momentum(&self, i: usize) -> Vec3 {
        let wb = self.omega_body(i);
        let lb = wb.component_mul(&self.inertia[i]);
        match &self.orientation {
            Some(o) => nalgebra::UnitQuaternion::new_unchecked(o.q[i]).transform_vector(&lb),
            None => lb,
        }
    }

    /// Total linear momentum (kg m/s).
    pub fn momentum(&self) -> Vec3 {
        (0..self.len()).map(|i| self.velocity[i] * self.mass[i]).sum()
    }

    /// Total angular momentum about the origin, orbital plus spin (kg m²/s).
    pub fn angular_momentum(&self) -> Vec3 {
        (0..self.len())
            .map(|i| self.position[i].cross(&(self.velocity[i] * self.mass[i])) + self.spin_angular_momentum(i))
            .sum()
    }
}

/// The orientation arrays of a [`ParticlesChunk`].
pub struct OrientationChunk<'a> {
    /// Unit quaternions, body to world.
    pub q: &'a mut [Quat],
    /// `dq/dt` (1/s).
    pub q1: &'a mut [Quat],
    /// `d²q/dt²` (1/s²).
    pub q2: &'a mut [Quat],
    /// `d³q/dt³` (1/s³).
    pub q3: &'a mut [Quat],
    /// `d⁴q/dt⁴` (1/s⁴).
    pub q4: &'a mut [Quat],
}

/// Grains `start .. start + len` of a [`Particles`], every array cut to that range (the units are
/// those of the [`Particles`] fields): what one task of a per-grain parallel pass works on, so that
/// the integrator's half step, the divergence check and the contact-view fill run in one pass
/// instead of one each ([`Particles::chunks_mut`]).
pub struct ParticlesChunk<'a> {
    /// Index of the first grain of the chunk.
    pub start: usize,
    /// Positions (m).
    pub position: &'a mut [Vec3],
    /// Velocities (m/s).
    pub velocity: &'a mut [Vec3],
    /// Accelerations (m/s²).
    pub acceleration: &'a mut [Vec3],
    /// Jerks (m/s³).
    pub jerk: &'a mut [Vec3],
    /// Snaps (m/s⁴).
    pub snap: &'a mut [Vec3],
    /// Angular velocities, world frame (rad/s).
    pub omega: &'a mut [Vec3],
    /// `dω/dt` (rad/s²).
    pub omega_d1: &'a mut [Vec3],
    /// `d²ω/dt²` (rad/s³).
    pub omega_d2: &'a mut [Vec3],
    /// `d³ω/dt³` (rad/s⁴).
    pub omega_d3: &'a mut [Vec3],
    /// Orientations, when tracked.
    pub orientation: Option<OrientationChunk<'a>>,
    /// Radii (m).
    pub radius: &'a [f64],
    /// Masses (kg).
    pub mass: &'a [f64],
    /// Principal moments of inertia (kg m²).
    pub inertia: &'a [Vec3],
    /// Contact forces (N).
    pub force: &'a mut [Vec3],
    /// Contact torques, world frame (N m).
    pub torque: &'a mut [Vec3],
}

impl ParticlesChunk<'_> {
    /// Number of grains in the chunk.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True for a chunk without grains.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }
}

/// Base pointers of every per-grain array, to cut disjoint chunks from in parallel.
pub(crate) struct ChunkSource<'a> {
    n: usize,
    size: usize,
    mutable: [*mut Vec3; 11],
    orientation: Option<[*mut Quat; 5]>,
    radius: *const f64,
    mass: *const f64,
    inertia: *const Vec3,
    _borrow: std::marker::PhantomData<&'a mut Particles>,
}

// SAFETY: the pointers come from one exclusive borrow of the particles (held by `_borrow`), and
// `chunk` hands out disjoint index ranges only.
unsafe impl Send for ChunkSource<'_> {}
unsafe impl Sync for ChunkSource<'_> {}

impl<'a> ChunkSource<'a> {
    /// Number of chunks.
    pub(crate) fn count(&self) -> usize {
        self.n.div_ceil(self.size)
    }

    /// Chunk `k`: grains `k size .. min((k + 1) size, n)`.
    ///
    /// # Safety
    /// No two live chunks may have the same `k`.
    pub(crate) unsafe fn chunk(&self, k: usize) -> ParticlesChunk<'a> {
        let start = k * self.size;
        // SAFETY: the caller hands out each `k` once, so the ranges of live chunks are disjoint.
        unsafe { self.range(start, (start + self.size).min(self.n)) }
    }

    /// Grains `start..end`.
    ///
    /// # Safety
    /// No other live chunk overlaps the range.
    pub(crate) unsafe fn range(&self, start: usize, end: usize) -> ParticlesChunk<'a> {
        assert!(start <= end && end <= self.n, "grains {start}..{end} of {}", self.n);
        let len = end - start;
        // SAFETY: every array holds `n` elements (checked in `chunk_source`), `end <= n`, and the
        // caller keeps the ranges of live chunks disjoint.
        unsafe {
            let m = |a: usize| std::slice::from_raw_parts_mut(self.mutable[a].add(start), len);
            let q = |p: *mut Quat| std::slice::from_raw_parts_mut(p.add(start), len);
            ParticlesChunk {
                start,
                position: m(0),
                velocity: m(1),
                acceleration: m(2),
                jerk: m(3),
                snap: m(4),
                omega: m(5),
                omega_d1: m(6),
                omega_d2: m(7),
                omega_d3: m(8),
                force: m(9),
                torque: m(10),
                orientation: self.orientation.map(|o| OrientationChunk {
                    q: q(o[0]),
                    q1: q(o[1]),
                    q2: q(o[2]),
                    q3: q(o[3]),
                    q4: q(o[4]),
                }),
                radius: std::slice::from_raw_parts(self.radius.add(start), len),
                mass: std::slice::from_raw_parts(self.mass.add(start), len),
                inertia: std::slice::from_raw_parts(self.inertia.add(start), len),
            }
        }
    }
}

impl Particles {
    /// The grains cut into consecutive chunks of `size` (the last one shorter), in parallel: one
    /// pass over every array for per-grain work. Panics if the arrays differ in length (the scratch
    /// force arrays must be there: [`Particles::restore_scratch`]) or `size` is 0.
    pub fn chunks_mut(&mut self, size: usize) -> impl IndexedParallelIterator<Item = ParticlesChunk<'_>> {
        let source = self.chunk_source(size);
        // SAFETY: the range yields each chunk index once.
        (0..source.count()).into_par_iter().map(move |k| unsafe { source.chunk(k) })
    }

    /// The base pointers to cut chunks of `size` from (see [`Self::chunks_mut`]).
    pub(crate) fn chunk_source(&mut self, size: usize) -> ChunkSource<'_> {
        assert!(size > 0, "chunk size 0");
        let n = self.len();
        let lengths = [
            self.velocity.len(),
            self.acceleration.len(),
            self.jerk.len(),
            self.snap.len(),
            self.omega.len(),
            self.omega_d1.len(),
            self.omega_d2.len(),
            self.omega_d3.len(),
            self.force.len(),
            self.torque.len(),
            self.radius.len(),
            self.mass.len(),
            self.inertia.len(),
        ];
        let o_lengths =
            self.orientation.as_ref().map_or([n; 5], |o| [o.q.len(), o.q1.len(), o.q2.len(), o.q3.len(), o.q4.len()]);
        assert!(lengths.iter().chain(&o_lengths).all(|&l| l == n), "per-grain arrays of unequal length");
        ChunkSource {
            n,
            size,
            mutable: [
                self.position.as_mut_ptr(),
                self.velocity.as_mut_ptr(),
                self.acceleration.as_mut_ptr(),
                self.jerk.as_mut_ptr(),
                self.snap.as_mut_ptr(),
                self.omega.as_mut_ptr(),
                self.omega_d1.as_mut_ptr(),
                self.omega_d2.as_mut_ptr(),
                self.omega_d3.as_mut_ptr(),
                self.force.as_mut_ptr(),
                self.torque.as_mut_ptr(),
            ],
            orientation: self.orientation.as_mut().map(|o| {
                [o.q.as_mut_ptr(), o.q1.as_mut_ptr(), o.q2.as_mut_ptr(), o.q3.as_mut_ptr(), o.q4.as_mut_ptr()]
            }),
            radius: self.radius.as_ptr(),
            mass: self.mass.as_ptr(),
            inertia: self.inertia.as_ptr(),
            _borrow: std::marker::PhantomData,
        }
    }
}
