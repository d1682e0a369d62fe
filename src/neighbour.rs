//! Neighbour search: cell binning, a Verlet list with a skin, and wall candidate lists.
//!
//! The list holds every pair closer than `R_i + R_j + skin` and every grain-wall pair with a gap
//! below the skin. It stays valid until some grain has moved more than half the skin since the
//! last build (or, for a fast grain far from every grain and wall not in its lists, more: its own
//! margin, [`NeighbourList::reach`]); then [`NeighbourList::needs_rebuild`] says so and
//! [`NeighbourList::rebuild`] bins the grains in cells of side `2 R_max + skin` and rebuilds it.
//!
//! The list also owns the contact history: one [`TangentialHistory`] slot per pair, in the world
//! frame, keyed by the pair of stable grain ids, carried across rebuilds, created fresh on first
//! touch and reset when the contact opens (the reset is done by the step). And it owns the
//! incidence lists (each grain's pair slots) and the slabs of the force evaluation, which fix the
//! order of every grain's sum, so results do not depend on the number of threads.
//!
//! Over 800 lines: binning, the Verlet list, the wall candidates and the contact history are still one
//! file; their split is issue 21, item 3, not yet done.

use crate::contact::TangentialHistory;
use crate::walls::{PreparedShape, Wall};
use crate::{Particles, Vec3};
use rayon::prelude::*;

/// Verlet list, wall candidate list, and the contact history that lives on their slots.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct NeighbourList {
    /// Skin distance (m).
    pub skin: f64,
    /// Candidate pairs `[i, j]`, `i < j` (grain indices), sorted.
    pub pairs: Vec<[u32; 2]>,
    /// Tangential history of each pair slot.
    pub pair_history: Vec<TangentialHistory>,
    /// Grain-wall candidates `[grain, wall]`, sorted by grain.
    pub wall_pairs: Vec<[u32; 2]>,
    /// Tangential history of each grain-wall slot.
    pub wall_history: Vec<TangentialHistory>,
    /// For grain `p`, the pair slots that involve it are `incidence[incidence_start[p]..incidence_start[p+1]]`,
    /// each encoded as `2 * slot + side` (side 0: `p` is `i`, side 1: `p` is `j`), in increasing order.
    /// Only [`Self::forget_grain`] needs them (at a reinsertion), so they are built there, on demand,
    /// and a rebuild empties them: a counting sort over every pair that would otherwise run, serial,
    /// at every rebuild.
    pub incidence_start: Vec<u32>,
    /// See [`Self::incidence_start`].
    pub incidence: Vec<u32>,
    /// For grain `p`, its wall slots are `wall_start[p]..wall_start[p+1]`.
    pub wall_start: Vec<u32>,
    /// For grain `p`, the pair slots with `p` as `i` are `pair_start[p]..pair_start[p+1]` (the
    /// pairs are sorted). Derived from `pairs`, so not serialised: see [`Self::ensure_pair_start`].
    #[serde(skip)]
    pub pair_start: Vec<u32>,
    /// Slab boundaries of the force evaluation, `0 = b_0 < b_1 < … < b_m = n` (grain indices): every
    /// pair whose `i` lies in slab `k` has its `j` in slab `k` or `k + 1`, so that the even slabs
    /// can add to their own and the next slab's grains at the same time, and then the odd ones.
    /// Derived from the pairs (a function of the list alone, not of the thread count), not
    /// serialised: see [`Self::ensure_slabs`].
    #[serde(skip)]
    pub slabs: Vec<u32>,
    /// Positions at the last build (m).
    pub(crate) reference: Vec<Vec3>,
    /// Per grain, the squared distance (m²) it may move from its reference position before the
    /// list can miss a contact of it: `(s_k/2)²` for most grains, more for a fast grain that is
    /// far from every grain and wall not in its lists (`grain_reach`). Empty: `(s_k/2)²` for
    /// every grain (after a format-3 checkpoint is read, for one). Outside the serde form: a
    /// checkpoint writes it after the run ([`crate::io::checkpoint`], format 4).
    #[serde(skip)]
    pub(crate) reach: Vec<f64>,
    /// Number of builds so far.
    pub builds: u64,
    /// Set when something outside the grains changed (a wall switched): forces a rebuild.
    pub stale: bool,
    /// Make every (grain, enabled wall) pair a wall candidate, however far: the baseline of
    /// `sablier bench skip` that shows what the candidate list saves (off by default).
    /// Not serialised.
    #[serde(skip)]
    pub all_wall_candidates: bool,
    /// Keep and carry the tangential history of the slots. [`crate::World::new`] sets it from the
    /// law ([`crate::contact::ContactLaw::HAS_HISTORY`]): without it the history arrays stay
    /// empty and a rebuild carries nothing. Not serialised (the checkpoint format stays as it was):
    /// [`crate::World::restore_scratch`] sets it again from the law.
    #[serde(skip)]
    pub keep_history: bool,
    /// When not empty, a group number per grain: two grains of one group are never a candidate
    /// pair (the members of one clump, whose group is the clump's id). Removal and reordering
    /// keep it aligned with the grains.
    pub group: Vec<u32>,
}

/// The rebuild check of a list ([`NeighbourList::moved`]) borrowed apart from its slots, so that
/// a force evaluation can check the grains of a slab while it writes the slots' history.
#[derive(Clone, Copy)]
pub(crate) struct Tracker<'a> {
    /// [`NeighbourList::reference`].
    pub(crate) reference: &'a [Vec3],
    /// [`NeighbourList::reach`].
    pub(crate) reach: &'a [f64],
    /// [`NeighbourList::skin`] (m).
    pub(crate) skin: f64,
}

impl Tracker<'_> {
    /// [`NeighbourList::moved`].
    pub(crate) fn moved(&self, start: usize, positions: &[Vec3]) -> bool {
        positions.iter().enumerate().fold(false, |moved, (k, x)| moved | self.beyond(start + k, x))
    }

    /// Whether grain `i`, now at `x` (m), moved further than its reach since the build.
    #[inline(always)]
    pub(crate) fn beyond(&self, i: usize, x: &Vec3) -> bool {
        let reach = if self.reach.len() == self.reference.len() { self.reach[i] } else { 0.25 * self.skin * self.skin };
        (x - self.reference[i]).norm_squared() > reach
    }
}

/// Smallest slab of the force evaluation (grains): large enough that a slab holds several cell
/// layers of sorted grains, small enough for tens of slabs per colour at 1e5 grains.
pub const MIN_SLAB: usize = 256;

/// The slots of the list before a rebuild with their contact history, indexed by the grain
/// indices of that build.
struct Carry {
    pairs: Vec<[u32; 2]>,
    pair_start: Vec<u32>,
    pair_history: Vec<TangentialHistory>,
    wall_pairs: Vec<[u32; 2]>,
    wall_start: Vec<u32>,
    wall_history: Vec<TangentialHistory>,
}

impl Carry {
    /// The history of the old pair of grains `a` and `b` (old indices, either order), in the
    /// orientation of `a` relative to `b`; new if they were no pair. A pair's spring is the
    /// displacement of its first grain (the lower index) relative to its second, so a pair whose
    /// order flips gets its spring negated, not reversed in effect.
    fn pair(&self, a: usize, b: usize) -> TangentialHistory {
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        if lo + 1 < self.pair_start.len() {
            for k in self.pair_start[lo] as usize..self.pair_start[lo + 1] as usize {
                if self.pairs[k][1] as usize == hi {
                    let mut h = self.pair_history[k];
                    if a > b {
                        h.spring = -h.spring;
                    }
                    return h;
                }
            }
        }
        TangentialHistory::NEW
    }

    /// The history of the old slot of grain `a` (old index) with wall `w`; new if there was none.
    fn wall(&self, a: usize, w: u32) -> TangentialHistory {
        if a + 1 < self.wall_start.len() {
            for k in self.wall_start[a] as usize..self.wall_start[a + 1] as usize {
                if self.wall_pairs[k][1] == w {
                    return self.wall_history[k];
                }
            }
        }
        TangentialHistory::NEW
    }
}

impl NeighbourList {
    /// An empty list with the given skin (m); the first call to `needs_rebuild` returns true.
    pub fn new(skin: f64) -> Self {
        Self { skin, stale: true, keep_history: true, ..Default::default() }
    }

    /// Length of the stored reference positions (one per grain after a build).
    pub fn reference_len(&self) -> usize {
        self.reference.capacity()
    }

    /// Per grain, the squared distance (m²) it may move from its position at the last build
    /// before the list must be rebuilt (empty until a build: half the skin for every grain).
    pub fn reach(&self) -> &[f64] {
        &self.reach
    }

    /// Restore the reach of a checkpoint (one per grain of the last build, or empty).
    pub(crate) fn set_reach(&mut self, reach: Vec<f64>) {
        self.reach = reach;
    }

    /// True when the list must be rebuilt: some grain moved further than its reach (half the skin,
    /// or more: [`Self::reach`]) since the last build, the grain count changed, or the list was
    /// marked stale.
    pub fn needs_rebuild(&self, particles: &Particles) -> bool {
        if !self.tracks(particles.len()) {
            return true;
        }
        // In chunks without a per-grain early exit: rayon's `any` checks a shared flag per item,
        // which costs more than the test itself.
        particles.position.par_chunks(4096).enumerate().with_min_len(4).any(|(k, c)| self.moved(4096 * k, c))
    }

    /// True when the list is up to date for `n` grains except perhaps for their motion since the
    /// build: then [`Self::moved`] tells whether they moved too far.
    pub fn tracks(&self, n: usize) -> bool {
        !self.stale && self.reference.len() == n
    }

    /// True when one of the grains `start .. start + positions.len()`, now at `positions` (m), moved
    /// further than its reach since the last build (half the skin, or more for a fast grain far
    /// from the grains and walls not in its lists: see [`Self::reach`]). Needs [`Self::tracks`].
    pub fn moved(&self, start: usize, positions: &[Vec3]) -> bool {
        self.tracker().moved(start, positions)
    }

    /// The rebuild check apart from the slots.
    pub(crate) fn tracker(&self) -> Tracker<'_> {
        Tracker { reference: &self.reference, reach: &self.reach, skin: self.skin }
    }

    /// Derive [`Self::pair_start`] for `n` grains from the sorted pairs, unless it is there already
    /// (it is rebuilt with the lists; after a checkpoint is read it is missing).
    pub fn ensure_pair_start(&mut self, n: usize) {
        if self.pair_start.len() == n + 1 {
            return;
        }
        self.pair_start.clear();
        self.pair_start.resize(n + 1, 0);
        for p in &self.pairs {
            self.pair_start[p[0] as usize + 1] += 1;
        }
        for k in 0..n {
            self.pair_start[k + 1] += self.pair_start[k];
        }
    }

    /// Derive [`Self::slabs`] for `n` grains (after [`Self::ensure_pair_start`]), unless there: slabs
    /// of at least [`MIN_SLAB`] grains, each extended until it holds every `j` of the slab before.
    pub fn ensure_slabs(&mut self, n: usize) {
        if self.slabs.len() >= 2 && self.slabs[self.slabs.len() - 1] as usize == n {
            return;
        }
        self.slabs.clear();
        self.slabs.push(0);
        let max_j = |a: usize, b: usize| {
            let (s0, s1) = (self.pair_start[a] as usize, self.pair_start[b] as usize);
            self.pairs[s0..s1].iter().map(|p| p[1] as usize).max().unwrap_or(0)
        };
        while (*self.slabs.last().expect("starts with 0") as usize) < n {
            let k = self.slabs.len() - 1;
            let last = self.slabs[k] as usize;
            let next =
                if k == 0 { MIN_SLAB } else { (last + MIN_SLAB).max(max_j(self.slabs[k - 1] as usize, last) + 1) };
            self.slabs.push(next.min(n) as u32);
        }
        if n == 0 {
            self.slabs.push(0);
        }
    }

    /// The incidence lists ([`Self::incidence_start`]) of the current pairs for `n` grains: a
    /// counting sort by grain, slots in increasing order per grain.
    fn build_incidence(&mut self, n: usize) {
        let mut count = vec![0u32; n + 1];
        for p in &self.pairs {
            count[p[0] as usize + 1] += 1;
            count[p[1] as usize + 1] += 1;
        }
        for k in 0..n {
            count[k + 1] += count[k];
        }
        self.incidence_start = count.clone();
        self.incidence = vec![0; 2 * self.pairs.len()];
        for (slot, p) in self.pairs.iter().enumerate() {
            for (side, &member) in p.iter().enumerate() {
                let g = member as usize;
                self.incidence[count[g] as usize] = 2 * slot as u32 + side as u32;
                count[g] += 1;
            }
        }
    }

    /// Forget the contact history of grain index `g` (it was moved, e.g. reinserted) and mark the
    /// list stale.
    pub fn forget_grain(&mut self, g: usize) {
        let n = self.reference.len();
        if !self.pair_history.is_empty() && self.incidence_start.len() != n + 1 {
            self.build_incidence(n);
        }
        if g + 1 < self.incidence_start.len() && !self.pair_history.is_empty() {
            for k in self.incidence_start[g] as usize..self.incidence_start[g + 1] as usize {
                self.pair_history[(self.incidence[k] >> 1) as usize] = TangentialHistory::NEW;
            }
        }
        if g + 1 < self.wall_start.len() && !self.wall_history.is_empty() {
            for k in self.wall_start[g] as usize..self.wall_start[g + 1] as usize {
                self.wall_history[k] = TangentialHistory::NEW;
            }
        }
        self.stale = true;
    }

    /// Rebuild the pair and wall lists from the current positions, carrying the history of pairs
    /// that persist.
    pub fn rebuild(&mut self, particles: &Particles, walls: &[Wall]) {
        let carry = self.carry(particles.len());
        self.build(particles, walls, carry, None, None);
    }

    /// Like [`Self::rebuild`], but first reorder the grains by cell (z-major order of the cells of
    /// the pair search, side 2 R_max + skin or more; within a cell in their present order), so that
    /// grains close in space are close in memory and the contact loop reads the particle arrays
    /// almost sequentially. Ids, and with them the contact history, follow the grains; the order
    /// is deterministic. The grid that gives the order is the one the pair search then runs on
    /// (renumbered): no sort, and one binning per rebuild.
    pub fn rebuild_sorted(&mut self, particles: &mut Particles, walls: &[Wall]) {
        let Some(grid) = Grid::new(particles, self.skin) else {
            return self.rebuild(particles, walls);
        };
        let order: Vec<usize> = grid.members.iter().map(|&i| i as usize).collect();
        self.reorder_and_build(particles, walls, &order, Some(grid.in_member_order()));
    }

    /// Remove the grains flagged in `remove` (one flag per grain) and rebuild, carrying the history
    /// of the pairs between the grains that stay.
    pub fn rebuild_removing(&mut self, particles: &mut Particles, walls: &[Wall], remove: &[bool]) {
        let carry = self.carry(particles.len());
        particles.remove(remove);
        if !self.group.is_empty() {
            let mut k = 0;
            self.group.retain(|_| {
                k += 1;
                !remove[k - 1]
            });
        }
        let kept: Vec<usize> = (0..remove.len()).filter(|&i| !remove[i]).collect();
        self.build(particles, walls, carry, Some(&kept), None);
    }

    /// Reorder the grains (new grain k is old grain `order[k]`) and rebuild, carrying the history.
    pub fn rebuild_reordered(&mut self, particles: &mut Particles, walls: &[Wall], order: &[usize]) {
        self.reorder_and_build(particles, walls, order, None);
    }

    /// [`Self::rebuild_reordered`], the pair search on `grid` (the grid of the reordered grains)
    /// when given.
    fn reorder_and_build(&mut self, particles: &mut Particles, walls: &[Wall], order: &[usize], grid: Option<Grid>) {
        let carry = self.carry(particles.len());
        particles.permute(order);
        if !self.group.is_empty() {
            self.group = order.iter().map(|&i| self.group[i]).collect();
        }
        self.build(particles, walls, carry, Some(order), grid);
    }

    /// The current slots and their history, for the build that replaces them, `n` being the
    /// number of grains before any removal or reordering. None without history to carry (the law
    /// has none, or it was not kept).
    fn carry(&mut self, n: usize) -> Option<Carry> {
        if !self.keep_history
            || self.pair_history.len() != self.pairs.len()
            || self.wall_history.len() != self.wall_pairs.len()
        {
            return None;
        }
        self.ensure_pair_start(n);
        Some(Carry {
            pairs: std::mem::take(&mut self.pairs),
            pair_start: std::mem::take(&mut self.pair_start),
            pair_history: std::mem::take(&mut self.pair_history),
            wall_pairs: std::mem::take(&mut self.wall_pairs),
            wall_start: std::mem::take(&mut self.wall_start),
            wall_history: std::mem::take(&mut self.wall_history),
        })
    }

    /// Build the lists for the grains `particles`, whose grain `k` was grain `old_of[k]` of the
    /// `carry` (the same index without `old_of`), carrying the history of the slots that persist;
    /// the pair search on `grid` (the grid of these grains) or on a new one.
    fn build(
        &mut self,
        particles: &Particles,
        walls: &[Wall],
        carry: Option<Carry>,
        old_of: Option<&[usize]>,
        grid: Option<Grid>,
    ) {
        let n = particles.len();
        let old = |k: usize| old_of.map_or(k, |o| o[k]);
        debug_assert!(grid.as_ref().is_none_or(|g| {
            let fresh = Grid::new(particles, self.skin).expect("a grid for as many grains");
            g.start == fresh.start && g.members == fresh.members && g.cell == fresh.cell
        }));
        let grid = grid.or_else(|| Grid::new(particles, self.skin));
        let group = &self.group;
        let lists = grid.as_ref().map(|g| match group.is_empty() {
            true => g.lists(particles, self.skin, None::<fn(usize, usize) -> bool>),
            false => g.lists(particles, self.skin, Some(|i: usize, j: usize| group[i] != group[j])),
        });
        (self.pairs, self.pair_start) = lists.unwrap_or_else(|| (Vec::new(), vec![0; n + 1]));
        self.pair_history.clear();
        if self.keep_history {
            self.pair_history = match &carry {
                Some(c) => self
                    .pairs
                    .par_iter()
                    .with_min_len(PAR_MIN)
                    .map(|p| c.pair(old(p[0] as usize), old(p[1] as usize)))
                    .collect(),
                None => vec![TangentialHistory::NEW; self.pairs.len()],
            };
        }

        // Wall candidates, per chunk of grains in parallel, then concatenated in grain order.
        let all = self.all_wall_candidates;
        let skin = self.skin;
        let shapes: Vec<Option<PreparedShape>> = PreparedShape::of(walls).collect();
        let per_chunk: Vec<Vec<[u32; 2]>> = (0..n.div_ceil(PAR_MIN))
            .into_par_iter()
            .map(|c| {
                let mut out = Vec::new();
                for i in c * PAR_MIN..((c + 1) * PAR_MIN).min(n) {
                    for (w, shape) in shapes.iter().enumerate() {
                        let Some(shape) = shape else { continue };
                        if all || shape.gap(&particles.position[i], particles.radius[i]) < skin {
                            out.push([i as u32, w as u32]);
                        }
                    }
                }
                out
            })
            .collect();
        self.wall_pairs.clear();
        self.wall_pairs.reserve(per_chunk.iter().map(Vec::len).sum());
        per_chunk.iter().for_each(|c| self.wall_pairs.extend_from_slice(c));
        self.wall_start.clear();
        self.wall_start.resize(n + 1, 0);
        for p in &self.wall_pairs {
            self.wall_start[p[0] as usize + 1] += 1;
        }
        for k in 0..n {
            self.wall_start[k + 1] += self.wall_start[k];
        }
        self.wall_history.clear();
        if self.keep_history {
            self.wall_history = match &carry {
                Some(c) => {
                    self.wall_pairs.par_iter().with_min_len(PAR_MIN).map(|p| c.wall(old(p[0] as usize), p[1])).collect()
                }
                None => vec![TangentialHistory::NEW; self.wall_pairs.len()],
            };
        }

        // The incidence lists of the old slots are stale: built again when asked for.
        self.incidence_start.clear();
        self.incidence.clear();
        debug_assert!(
            self.pair_start == {
                let mut fresh = NeighbourList::new(self.skin);
                fresh.pairs = self.pairs.clone();
                fresh.ensure_pair_start(n);
                fresh.pair_start
            }
        );
        self.slabs.clear();
        self.ensure_slabs(n);
        self.reference = particles.position.clone();
        self.reach = grain_reach(particles, &shapes, grid.as_ref(), &self.group, self.skin, self.all_wall_candidates);
        self.builds += 1;
        self.stale = false;
    }
}

/// Grains (or pairs) per task of the parallel loops of a build.
const PAR_MIN: usize = 512;

/// All pairs `i < j` with `|r_i − r_j| < R_i + R_j + skin`, sorted, by cell binning.
pub fn build_pairs(particles: &Particles, skin: f64) -> Vec<[u32; 2]> {
    Grid::new(particles, skin).map_or_else(Vec::new, |g| g.lists(particles, skin, None::<fn(usize, usize) -> bool>).0)
}

/// The parts in one vector, in order, copied in parallel.
fn concat<T: Copy + Send + Sync>(parts: &[&[T]]) -> Vec<T> {
    let total = parts.iter().map(|p| p.len()).sum();
    let mut out = Vec::with_capacity(total);
    let mut rest = &mut out.spare_capacity_mut()[..total];
    let mut pieces = Vec::with_capacity(parts.len());
    for p in parts {
        let (piece, tail) = rest.split_at_mut(p.len());
        pieces.push(piece);
        rest = tail;
    }
    pieces.into_par_iter().zip(parts.par_iter()).for_each(|(piece, p)| {
        piece.iter_mut().zip(p.iter()).for_each(|(d, &x)| {
            d.write(x);
        });
    });
    // SAFETY: the pieces cover the first `total` elements, and each was written.
    unsafe { out.set_len(total) };
    out
}

/// The grains binned in cubic cells of side at least `2 R_max + skin` over their bounding box:
/// every pair closer than `R_i + R_j + skin` lies in neighbouring cells.
struct Grid {
    /// Lower corner of the box (m).
    lo: Vec3,
    /// Cell side (m).
    cell: f64,
    /// Cells along x, y, z.
    dims: [usize; 3],
    /// The grains of cell `c` are `members[start[c]..start[c + 1]]`, in increasing order.
    start: Vec<u32>,
    members: Vec<u32>,
    /// Largest radius (m).
    r_max: f64,
}

impl Grid {
    /// The grid of `particles` for a list with this skin (m); None for fewer than two grains.
    fn new(particles: &Particles, skin: f64) -> Option<Self> {
        let n = particles.len();
        if n < 2 {
            return None;
        }
        let r_max = particles.radius.iter().cloned().fold(0.0, f64::max);
        let mut lo = Vec3::repeat(f64::INFINITY);
        let mut hi = Vec3::repeat(f64::NEG_INFINITY);
        for p in &particles.position {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let mut cell = 2.0 * r_max + skin;
        // Keep the grid at most a few cells per grain, even when a few grains are far away.
        let extent = hi - lo;
        let max_cells = (8 * n).max(64) as f64;
        loop {
            let cells = (extent / cell).map(|e| e.floor() + 1.0);
            if cells.x * cells.y * cells.z <= max_cells {
                break;
            }
            cell *= 1.25;
        }
        let d = (extent / cell).map(|e| e.floor() as usize + 1);
        let mut grid = Grid { lo, cell, dims: [d.x, d.y, d.z], start: Vec::new(), members: vec![0u32; n], r_max };
        let ncell = d.x * d.y * d.z;
        let mut start = vec![0u32; ncell + 1];
        let cells: Vec<usize> = particles.position.iter().map(|p| grid.flat(grid.cell_of(p))).collect();
        for &c in &cells {
            start[c + 1] += 1;
        }
        for c in 0..ncell {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        for (i, &c) in cells.iter().enumerate() {
            grid.members[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        grid.start = start;
        Some(grid)
    }

    /// The grid after the grains were put in the order of its members (grain `members[k]` moved to
    /// index `k`): the same cells, each holding the same grains under their new indices.
    fn in_member_order(mut self) -> Self {
        self.members.iter_mut().enumerate().for_each(|(k, m)| *m = k as u32);
        self
    }

    /// The cell of a point of the box.
    fn cell_of(&self, p: &Vec3) -> [usize; 3] {
        let c = (p - self.lo) / self.cell;
        let d = self.dims;
        [(c.x as usize).min(d[0] - 1), (c.y as usize).min(d[1] - 1), (c.z as usize).min(d[2] - 1)]
    }

    fn flat(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// The positions in `members` of the row of (up to) three cells around cell `c` along x, at
    /// `y` and `z`: the cells of a row are consecutive in the order, so the row is one range.
    fn row(&self, c: [usize; 3], y: usize, z: usize) -> std::ops::Range<usize> {
        let (x0, x1) = (c[0].saturating_sub(1), (c[0] + 1).min(self.dims[0] - 1));
        self.start[self.flat([x0, y, z])] as usize..self.start[self.flat([x1, y, z]) + 1] as usize
    }

    /// The grains of the rows of three cells around cell `c` (nine rows, each in increasing
    /// order): every grain of the 27 cells around it.
    fn rows(&self, c: [usize; 3]) -> impl Iterator<Item = &[u32]> {
        let d = self.dims;
        (c[2].saturating_sub(1)..=(c[2] + 1).min(d[2] - 1)).flat_map(move |z| {
            (c[1].saturating_sub(1)..=(c[1] + 1).min(d[1] - 1)).map(move |y| &self.members[self.row(c, y, z)])
        })
    }

    /// For grains in cell order (grain `k` is member `k`, so a row's positions are its grains),
    /// the indices `j > i` of the 27 cells around cell `c` of grain `i`, as ranges in increasing
    /// order: the rest of `i`'s own row of three cells, the row after it in `y`, and the three rows
    /// of the layer after it in `z`. The other rows (the layer before, the row before) come earlier
    /// in the order and hold only indices below `i`: five ranges instead of nine rows, with no
    /// search in any.
    fn later_ranges(&self, c: [usize; 3], i: usize) -> impl Iterator<Item = std::ops::Range<usize>> + '_ {
        let d = self.dims;
        let own = i + 1..self.row(c, c[1], c[2]).end;
        let next_row = (c[1] + 1 < d[1]).then(|| self.row(c, c[1] + 1, c[2]));
        let next_layer = (c[2] + 1 < d[2])
            .then(|| (c[1].saturating_sub(1)..=(c[1] + 1).min(d[1] - 1)).map(move |y| self.row(c, y, c[2] + 1)))
            .into_iter()
            .flatten();
        std::iter::once(own).chain(next_row).chain(next_layer)
    }

    /// All pairs `i < j` with `|r_i − r_j| < R_i + R_j + skin` (those that `keep(i, j)` when
    /// given), sorted, and the first slot of each grain ([`NeighbourList::pair_start`], `n + 1`
    /// entries).
    fn lists<K: Fn(usize, usize) -> bool + Sync>(
        &self,
        particles: &Particles,
        skin: f64,
        keep: Option<K>,
    ) -> (Vec<[u32; 2]>, Vec<u32>) {
        let n = particles.len();
        // Grains sorted by these cells ([`NeighbourList::rebuild_sorted`] sorts by this grid) are
        // their own members: `members[k] = k`.
        let in_cell_order = self.members.windows(2).all(|w| w[0] < w[1]);
        // Per chunk of grains in parallel, each grain's partners in increasing order (and the
        // grain's first slot in the chunk), then the chunks put together in grain order: sorted
        // pairs, the same on any number of threads.
        let per_chunk: Vec<(Vec<[u32; 2]>, Vec<u32>)> = (0..n.div_ceil(PAR_MIN))
            .into_par_iter()
            .map(|chunk| {
                let grains = chunk * PAR_MIN..((chunk + 1) * PAR_MIN).min(n);
                let mut out = Vec::with_capacity(8 * grains.len());
                let mut first_slot = Vec::with_capacity(grains.len());
                for i in grains {
                    let first = out.len();
                    first_slot.push(first as u32);
                    let pi = particles.position[i];
                    let ri = particles.radius[i];
                    let c = self.cell_of(&pi);
                    if in_cell_order {
                        // Every candidate written, the length moved on only for a hit: no branch
                        // on the test, whose outcome (most candidates miss) the processor cannot guess.
                        for range in self.later_ranges(c, i) {
                            out.reserve(range.len());
                            let spare = out.spare_capacity_mut().as_mut_ptr();
                            let mut hits = 0;
                            for j in range {
                                let cut = ri + particles.radius[j] + skin;
                                let hit = (particles.position[j] - pi).norm_squared() < cut * cut;
                                // SAFETY: `hits` stays below the `range.len()` reserved.
                                unsafe { spare.add(hits).write(std::mem::MaybeUninit::new([i as u32, j as u32])) };
                                hits += hit as usize;
                            }
                            // SAFETY: the `hits` elements after the old length are written.
                            unsafe { out.set_len(out.len() + hits) };
                        }
                    } else {
                        for row in self.rows(c) {
                            for j in row.iter().map(|&j| j as usize).filter(|&j| j > i) {
                                let cut = ri + particles.radius[j] + skin;
                                if (particles.position[j] - pi).norm_squared() < cut * cut {
                                    out.push([i as u32, j as u32]);
                                }
                            }
                        }
                        out[first..].sort_unstable_by_key(|p| p[1]);
                    }
                    if let Some(keep) = &keep {
                        let mut kept = first;
                        for k in first..out.len() {
                            if keep(i, out[k][1] as usize) {
                                out[kept] = out[k];
                                kept += 1;
                            }
                        }
                        out.truncate(kept);
                    }
                    debug_assert!(out[first..].windows(2).all(|w| w[0][1] < w[1][1]), "grain {i}'s partners in order");
                }
                (out, first_slot)
            })
            .collect();
        let pairs = concat(&per_chunk.iter().map(|c| &c.0[..]).collect::<Vec<_>>());
        let mut start = vec![0u32; n + 1];
        start[n] = pairs.len() as u32;
        // Each chunk's first slot in `pairs`.
        let offsets: Vec<u32> = per_chunk
            .iter()
            .scan(0u32, |next, c| {
                let first = *next;
                *next += c.0.len() as u32;
                Some(first)
            })
            .collect();
        start[..n].par_chunks_mut(PAR_MIN).zip(per_chunk.par_iter().zip(offsets)).for_each(|(s, (c, o))| {
            s.iter_mut().zip(&c.1).for_each(|(s, &f)| *s = o + f);
        });
        (pairs, start)
    }
}

/// How far (squared, m²) each grain may move from where it is before the lists of this build can
/// miss one of its contacts.
///
/// A pair `i, j` not in the list has a gap `g_ij = |r_ij| − R_i − R_j ≥ s_k` (the skin); it cannot
/// touch while `d_i + d_j < g_ij`, `d` being the displacements since the build. With a margin
/// `m_i ≤ g_ij` for every such pair of grain `i`, and `m_i ≤ 2 g_iw` for every wall `w` not in its
/// candidates (gap `g_iw ≥ s_k`), displacements `d_i < m_i / 2` keep every list complete. The
/// margin `s_k` holds for every grain (the usual half-skin rule); a grain faster than half the
/// fastest, which would use up its half skin first, gets its own margin: the smallest gap to a grain
/// of the 27 cells around it that is not its partner (members of one clump excepted: they never
/// touch), to any grain beyond those cells (no nearer than the faces of the block of cells, less
/// `R_i + R_max`), and twice the smallest gap to a wall not in its candidates; 1 % is kept back
/// for rounding. A grain falling alone below a hopper's orifice may then move several times
/// further than half the skin before a rebuild.
fn grain_reach(
    particles: &Particles,
    shapes: &[Option<PreparedShape>],
    grid: Option<&Grid>,
    group: &[u32],
    skin: f64,
    all_walls: bool,
) -> Vec<f64> {
    let n = particles.len();
    let half2 = 0.25 * skin * skin;
    let mut reach = vec![half2; n];
    let Some(grid) = grid else { return reach };
    let v2_max = particles.velocity.iter().map(|v| v.norm_squared()).fold(0.0, f64::max);
    let fast: Vec<usize> = (0..n).filter(|&i| particles.velocity[i].norm_squared() > 0.25 * v2_max).collect();
    let margins: Vec<f64> = fast
        .par_iter()
        .with_min_len(64)
        .map(|&i| {
            let (pi, ri) = (particles.position[i], particles.radius[i]);
            let c = grid.cell_of(&pi);
            // Beyond the block of 27 cells: no nearer than its faces (none at the box's edges,
            // outside which there are no grains).
            let mut beyond = f64::INFINITY;
            for a in 0..3 {
                let x = pi[a] - grid.lo[a];
                if c[a] >= 1 {
                    beyond = beyond.min(x - (c[a] - 1) as f64 * grid.cell);
                }
                if c[a] + 1 < grid.dims[a] {
                    beyond = beyond.min((c[a] + 2) as f64 * grid.cell - x);
                }
            }
            let mut m = beyond - ri - grid.r_max;
            for row in grid.rows(c) {
                for &j in row {
                    let j = j as usize;
                    if j == i || (!group.is_empty() && group[i] == group[j]) {
                        continue;
                    }
                    let rj = particles.radius[j];
                    let cut = ri + rj + skin;
                    let d2 = (particles.position[j] - pi).norm_squared();
                    // A partner (in the list) or farther than the margin found: no bound.
                    if d2 < cut * cut || d2 >= (m + ri + rj) * (m + ri + rj) {
                        continue;
                    }
                    m = m.min(d2.sqrt() - ri - rj);
                }
            }
            if !all_walls {
                for shape in shapes.iter().flatten() {
                    let gap = shape.gap(&pi, ri);
                    if gap >= skin {
                        m = m.min(2.0 * gap);
                    }
                }
            }
            // At most a cell (an isolated grain's block may have no faces and no other grain).
            let m = (0.99 * m).min(grid.cell).max(skin);
            0.25 * m * m
        })
        .collect();
    for (&i, m) in fast.iter().zip(margins) {
        reach[i] = m;
    }
    reach
}

/// All pairs `i < j` closer than `R_i + R_j + skin`, by the O(N²) loop; the reference for tests.
pub fn brute_force_pairs(particles: &Particles, skin: f64) -> Vec<[u32; 2]> {
    let n = particles.len();
    let mut pairs = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            let cut = particles.radius[i] + particles.radius[j] + skin;
            if (particles.position[j] - particles.position[i]).norm_squared() < cut * cut {
                pairs.push([i as u32, j as u32]);
            }
        }
    }
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::walls::WallShape;

    /// A pair's spring is the displacement of its first grain relative to the second: when a
    /// reordering swaps which grain comes first, the carried spring must change sign (found when
    /// sorted runs discharged 15-25 % faster than unsorted ones: friction pointed the wrong way
    /// for one step after each such rebuild).
    #[test]
    fn reordering_negates_the_spring_of_a_flipped_pair() {
        // Grain 0 rests on grain 1; grain 2, far away, puts the cell boundary (cells of 11 mm from
        // z = −6 mm) between them, so sorting puts grain 1 first.
        let mut p = Particles::new(false);
        p.push_sphere(Vec3::new(0.0, 0.0, 0.0099), Vec3::zeros(), Vec3::zeros(), 0.005, 8000.0).unwrap();
        p.push_sphere(Vec3::new(0.0, 0.0, 0.0), Vec3::zeros(), Vec3::zeros(), 0.005, 8000.0).unwrap();
        p.push_sphere(Vec3::new(0.1, 0.0, -0.006), Vec3::zeros(), Vec3::zeros(), 0.005, 8000.0).unwrap();
        let mut nl = NeighbourList::new(0.001);
        nl.rebuild(&p, &[]);
        assert_eq!(nl.pairs, vec![[0, 1]]);
        let spring = Vec3::new(1e-4, -2e-4, 0.0);
        nl.pair_history[0] = TangentialHistory::new(spring, true);
        nl.rebuild_sorted(&mut p, &[]);
        assert_eq!(p.id, vec![1, 2, 0], "sorted by z cell, then x cell");
        assert_eq!(nl.pairs, vec![[0, 2]], "the pair now starts with grain id 1");
        assert_eq!(nl.pair_history[0], TangentialHistory::new(-spring, true));
        // An unchanged order carries the spring as it is.
        nl.rebuild_sorted(&mut p, &[]);
        assert_eq!(nl.pair_history[0].spring, -spring);
    }

    /// Forgetting a grain resets every slot it is in, as `i` or as `j`, pair or wall, and no other;
    /// the incidence lists it needs are built on demand after a rebuild emptied them.
    /// A grain may move as far as its reach without the lists missing a contact. On a loose
    /// random packing over a floor, with a tenth of the grains ten times faster (so that they get
    /// reaches beyond half the skin), each such grain is pushed by its reach straight towards the
    /// nearest grain not in its list while that grain is pushed towards it by its own reach, and
    /// towards the floor: the pair must stay apart and the grain above the floor. Fails when the
    /// reach is the whole margin instead of half of it, or twice the floor gap.
    #[test]
    fn a_grain_moved_within_its_reach_misses_no_contact() {
        let mut p = crate::testing::random_packing(512, 11.5e-3, 0.05, 3);
        for i in (0..p.len()).step_by(10) {
            p.velocity[i] *= 10.0;
        }
        let floor = Wall::new("floor", WallShape::Plane { point: Vec3::new(0.0, 0.0, -7.5e-3), normal: Vec3::z() });
        let walls = [floor];
        let skin = 1e-3;
        let mut nl = NeighbourList::new(skin);
        nl.rebuild(&p, &walls);
        let reach = nl.reach().to_vec();
        let listed: std::collections::HashSet<[u32; 2]> = nl.pairs.iter().copied().collect();
        let half = 0.25 * skin * skin;
        let far: Vec<usize> = (0..p.len()).filter(|&i| reach[i] > 1.5 * half).collect();
        assert!(far.len() > 10, "the test needs grains with a reach beyond half the skin: {}", far.len());
        assert!(reach.iter().all(|&r| r >= half), "no grain may have less than half the skin");
        let (mut pairs_tested, mut floor_tested) = (0, 0);
        for &i in &far {
            let nearest = (0..p.len())
                .filter(|&j| j != i && !listed.contains(&[i.min(j) as u32, i.max(j) as u32]))
                .min_by(|&a, &b| {
                    let gap = |j: usize| (p.position[j] - p.position[i]).norm() - p.radius[i] - p.radius[j];
                    gap(a).total_cmp(&gap(b))
                })
                .unwrap();
            let j = nearest;
            let u = (p.position[j] - p.position[i]).normalize();
            let xi = p.position[i] + u * reach[i].sqrt();
            let xj = p.position[j] - u * reach[j].sqrt();
            assert!((xj - xi).norm() >= p.radius[i] + p.radius[j], "grains {i} and {j} touch unlisted");
            pairs_tested += 1;
            if !nl.wall_pairs.contains(&[i as u32, 0]) {
                let z = p.position[i].z - reach[i].sqrt();
                assert!(z - p.radius[i] >= -7.5e-3, "grain {i} reaches the floor unlisted");
                floor_tested += 1;
            }
        }
        assert!(pairs_tested > 10 && floor_tested > 10);

        // A fast grain 2 mm above a floor, far from the only other grain: the floor bounds its
        // reach, to half the gap.
        let mut p = Particles::new(false);
        p.push_sphere(Vec3::new(0.0, 0.0, 7e-3), Vec3::new(0.0, 0.0, -3.0), Vec3::zeros(), 5e-3, 8000.0).unwrap();
        p.push_sphere(Vec3::new(0.03, 0.0, 7e-3), Vec3::zeros(), Vec3::zeros(), 5e-3, 8000.0).unwrap();
        let floor = Wall::new("floor", WallShape::Plane { point: Vec3::zeros(), normal: Vec3::z() });
        let mut nl = NeighbourList::new(skin);
        nl.rebuild(&p, &[floor]);
        assert!(nl.wall_pairs.is_empty() && nl.pairs.is_empty());
        let reach = nl.reach()[0].sqrt();
        assert!(reach > 0.9e-3 && reach < 2e-3, "reach {reach:e} m for a floor gap of 2 mm");
    }

    #[test]
    fn forgetting_a_grain_resets_its_slots_only() {
        // A row of four touching grains over a floor: pairs 0-1, 1-2, 2-3, each on the floor.
        let mut p = Particles::new(false);
        for k in 0..4 {
            p.push_sphere(Vec3::new(0.0099 * k as f64, 0.0, 0.005), Vec3::zeros(), Vec3::zeros(), 0.005, 8000.0)
                .unwrap();
        }
        let floor = Wall::new("floor", WallShape::Plane { point: Vec3::zeros(), normal: Vec3::z() });
        let walls = [floor];
        let mut nl = NeighbourList::new(0.001);
        nl.rebuild(&p, &walls);
        assert_eq!(nl.pairs, vec![[0, 1], [1, 2], [2, 3]]);
        assert_eq!(nl.wall_pairs.len(), 4);
        assert!(nl.incidence.is_empty(), "a rebuild leaves the incidence lists to be built on demand");
        let used = TangentialHistory::new(Vec3::new(1e-5, 0.0, 0.0), true);
        nl.pair_history.iter_mut().for_each(|h| *h = used);
        nl.wall_history.iter_mut().for_each(|h| *h = used);
        nl.forget_grain(2);
        assert_eq!(nl.pair_history, vec![used, TangentialHistory::NEW, TangentialHistory::NEW]);
        assert_eq!(nl.wall_history, vec![used, used, TangentialHistory::NEW, used]);
        assert!(nl.stale);
        nl.forget_grain(0);
        assert_eq!(nl.pair_history, vec![TangentialHistory::NEW; 3]);
        assert_eq!(nl.wall_history, vec![TangentialHistory::NEW, used, TangentialHistory::NEW, used]);
    }
}
