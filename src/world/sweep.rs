//! The contact sweep: every pair and wall slot of the neighbour list evaluated, in parallel over
//! slabs of grains (even slabs, then odd ones), pair slots four at a time in vector lanes, the
//! per-grain sums in a fixed order set by the slabs (same bits on any number of threads), and the
//! grains finished as soon as their sums are complete ([`contact_forces`]).

use super::kernel::*;
use super::passes::*;
use super::*;
use crate::contact::rolling::{
    ConstantTorque, ElasticPlastic, NoRolling, Rolling, RollingKind, RollingModel, TangentialElasticPlastic,
};

/// Pair slots sorted at a time by the contact sweep into those that touch and those that do not
/// ([`Ctx::grains`]): a multiple of four, small enough for the two index buffers to stay in the
/// first-level cache.
pub(super) const SWEEP_BLOCK: usize = 64;

/// How a force evaluation is to be done.
pub(super) struct Prepared {
    /// Sort the grains by cell when the list is rebuilt.
    pub(super) sort: bool,
    /// Keep each pair's force ([`World::keep_pair_forces`]).
    pub(super) keep_pair_forces: bool,
    /// `None`: check the list, fill the views and zero the sums here. `Some(moved)`: the views are
    /// filled and the sums zeroed at these positions already, and `moved` says whether the list
    /// needs a rebuild ([`NeighbourList::needs_rebuild`] at these positions).
    pub(super) moved: Option<bool>,
}

/// The per-slot buffers of a force evaluation.
pub(super) struct Scratch<'a> {
    pub(super) pair_out: &'a mut Vec<PairOut>,
    pub(super) wall_out: &'a mut Vec<SlotOut>,
    pub(super) views: &'a mut Vec<GrainView>,
    pub(super) shapes: &'a mut Vec<Option<PreparedShape>>,
}

/// What the per-grain pass reads.
pub(super) struct Ctx<'a, L> {
    pub(super) law: &'a L,
    pub(super) wall_law: &'a L,
    /// The rolling resistance: its model picks the sweep's copy once per slab ([`slab`]).
    pub(super) rolling: &'a Rolling,
    pub(super) dt: f64,
    /// Read-only during the sweeps; a slab's views are rewritten by its finishing, which runs when
    /// no sweep reads them any more ([`contact_forces`]).
    pub(super) views: ViewChunks,
    pub(super) walls: &'a [Option<PreparedShape>],
    pub(super) pairs: &'a [[u32; 2]],
    pub(super) pair_start: &'a [u32],
    pub(super) wall_pairs: &'a [[u32; 2]],
    pub(super) wall_start: &'a [u32],
}

/// The slots and grains of a range of grains `a..b`: their pair slots (those with the grain as
/// `i`), their wall slots, and their force and torque.
pub(super) struct Slots<'a> {
    pub(super) pair_history: &'a mut [TangentialHistory],
    /// The EPSD rolling springs of the pair slots (N m); empty without them.
    pub(super) pair_rolling: &'a mut [Vec3],
    pub(super) pair_out: &'a mut [PairOut],
    pub(super) wall_history: &'a mut [TangentialHistory],
    /// The EPSD rolling springs of the wall slots (N m); empty without them.
    pub(super) wall_rolling: &'a mut [Vec3],
    pub(super) wall_out: &'a mut [SlotOut],
    pub(super) force: &'a mut [Vec3],
    pub(super) torque: &'a mut [Vec3],
}

/// One slab's task of [`contact_forces`], grains `a..b` through [`Ctx::grains`]: `s.force` and
/// `s.torque` cover the grains from `a` to the end of the next slab, the other slices this slab's
/// slots (`pair_out` empty unless `keep`). The `j` part of each pair goes straight into `j` (in
/// this slab or the next), each grain's own sum into it when it is done; with `keep`, every pair's
/// result is also kept in its slot.
#[inline(always)]
pub(super) fn slab_sweep<W: Wide, L: ContactLaw, R: RollingKind>(c: &Ctx<L>, a: usize, b: usize, keep: bool, s: Slots) {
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
    let Slots { pair_history, pair_rolling, pair_out, wall_history, wall_rolling, wall_out, force, torque } = s;
    let mut sink = Slab { pair_out, p0, force, torque, a, keep };
    let histories = Histories { pair: pair_history, pair_rolling, wall: wall_history, wall_rolling };
    c.grains::<W, R>(a, b, histories, p0, wall_out, w0, &mut sink);
}

/// The history slices of a slab's slots: tangential and rolling, of its pair and wall slots.
pub(super) struct Histories<'a> {
    pub(super) pair: &'a mut [TangentialHistory],
    pub(super) pair_rolling: &'a mut [Vec3],
    pub(super) wall: &'a mut [TangentialHistory],
    pub(super) wall_rolling: &'a mut [Vec3],
}

/// [`slab_sweep`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(super) fn slab_sweep_avx2<L: ContactLaw, R: RollingKind>(c: &Ctx<L>, a: usize, b: usize, keep: bool, s: Slots) {
    slab_sweep::<crate::contact::lanes::F4x, L, R>(c, a, b, keep, s)
}

/// [`slab_sweep`], in its AVX2 copy when [`uses_avx2`]: the lanes in AVX registers instead of
/// arrays (`sablier bench skip` shows the saving); the same operations, so the same bits. The
/// rolling model picks the copy compiled for it (once per slab, not per contact).
pub(super) fn slab<L: ContactLaw>(c: &Ctx<L>, a: usize, b: usize, keep: bool, s: Slots) {
    match c.rolling.model {
        RollingModel::None => slab_of::<L, NoRolling>(c, a, b, keep, s),
        RollingModel::Cdt => slab_of::<L, ConstantTorque>(c, a, b, keep, s),
        RollingModel::Epsd => slab_of::<L, ElasticPlastic>(c, a, b, keep, s),
        RollingModel::Epsd2 => slab_of::<L, TangentialElasticPlastic>(c, a, b, keep, s),
    }
}

/// [`slab`] for the rolling model `R`.
fn slab_of<L: ContactLaw, R: RollingKind>(c: &Ctx<L>, a: usize, b: usize, keep: bool, s: Slots) {
    #[cfg(target_arch = "x86_64")]
    if uses_avx2() {
        // SAFETY: the processor supports AVX2 (checked just above).
        unsafe { slab_sweep_avx2::<L, R>(c, a, b, keep, s) };
        return;
    }
    slab_sweep::<F4, L, R>(c, a, b, keep, s)
}

/// Where [`Ctx::grains`] hands its results.
pub(super) trait Sink {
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
pub(super) unsafe fn gather<W: Wide>(views: &ViewChunks, idx: [usize; 4]) -> LaneBody<W> {
    // Written out, not with `array::map`: the hot loop outgrows the inliner's budget otherwise.
    let v = |k: usize| unsafe { views.at(idx[k]).rows() };
    let rows = [v(0), v(1), v(2), v(3)];
    let [xx, xy, xz, r] = W::transpose([&rows[0][0], &rows[1][0], &rows[2][0], &rows[3][0]]);
    let [vx, vy, vz, m] = W::transpose([&rows[0][1], &rows[1][1], &rows[2][1], &rows[3][1]]);
    let [wx, wy, wz, _] = W::transpose([&rows[0][2], &rows[1][2], &rows[2][2], &rows[3][2]]);
    LaneBody { x: V3::new(xx, xy, xz), r, v: V3::new(vx, vy, vz), m, w: V3::new(wx, wy, wz) }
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
    pub(super) fn grains<W: Wide, R: RollingKind>(
        &self,
        a: usize,
        b: usize,
        histories: Histories,
        p0: usize,
        wall_out: &mut [SlotOut],
        w0: usize,
        sink: &mut impl Sink,
    ) {
        let Histories { pair: pair_history, pair_rolling, wall: wall_history, wall_rolling } = histories;
        // Every view this slab reads lies within the views: its grains, and both grains of each of
        // its pair slots (checked here at once, in vector code, instead of at every read).
        let own = &self.pairs[self.pair_start[a] as usize..self.pair_start[b] as usize];
        let top = own.iter().fold(0, |m, p| m.max(p[0]).max(p[1])) as usize;
        assert!(b <= self.views.1 && (own.is_empty() || top < self.views.1), "pair indices within the grains");
        let mut f = Vec3::zeros();
        let mut t = Vec3::zeros();
        // A law without history gets a scratch slot (never read): its history arrays are empty.
        let mut none = TangentialHistory::NEW;
        // Likewise a scratch rolling spring, for a model without one.
        let mut no_spring = Vec3::zeros();
        let mut g = a;
        // Close grain `g`: add its wall slots, hand its sum on, start the next from zero.
        macro_rules! finish {
            () => {{
                for slot in self.wall_start[g] as usize..self.wall_start[g + 1] as usize {
                    let wall = &self.walls[self.wall_pairs[slot][1] as usize];
                    let h = if L::HAS_HISTORY { &mut wall_history[slot - w0] } else { &mut none };
                    let s = if R::SPRING { &mut wall_rolling[slot - w0] } else { &mut no_spring };
                    // SAFETY: a slab's sweep reads views no finishing writes meanwhile (`contact_forces`).
                    let view = unsafe { self.views.at(g) };
                    let o = wall_contact::<L, R>(self.wall_law, &self.rolling.wall, view, wall, h, s, self.dt);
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
                let m = W::mask_store(geometry::touching(d.norm_squared(), ir + jr));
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
                if R::SPRING {
                    pair_rolling[s - p0] = Vec3::zeros();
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
                let mut spring = V3::<W>::zero();
                if R::SPRING {
                    for (k, &l) in ls.iter().enumerate() {
                        spring.set(k, &pair_rolling[l - p0]);
                    }
                }
                let o = pair_lanes::<W, L, R>(self.law, &self.rolling.pair, &ai, &bj, &mut h, &mut spring, self.dt);
                if R::SPRING {
                    // A padding lane rewrites its slot with the same value.
                    for (k, &l) in ls.iter().enumerate() {
                        pair_rolling[l - p0] = spring.get(k);
                    }
                }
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
pub(super) struct Shared {
    pub(super) force: *mut Vec3,
    pub(super) torque: *mut Vec3,
    pub(super) pair_history: *mut TangentialHistory,
    pub(super) pair_rolling: *mut Vec3,
    pub(super) pair_out: *mut PairOut,
    pub(super) wall_history: *mut TangentialHistory,
    pub(super) wall_rolling: *mut Vec3,
    pub(super) wall_out: *mut SlotOut,
    /// Whether the history and pair-output arrays are there (not empty).
    pub(super) history: bool,
    /// Whether the rolling-spring arrays are there (not empty).
    pub(super) springs: bool,
    pub(super) keep: bool,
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
    pub(super) unsafe fn slab<L>(&self, c: &Ctx<L>, a: usize, b: usize, e: usize) -> Slots<'_> {
        let (p0, p1) = (c.pair_start[a] as usize, c.pair_start[b] as usize);
        let (w0, w1) = (c.wall_start[a] as usize, c.wall_start[b] as usize);
        let piece = |ptr: *mut TangentialHistory, lo: usize, hi: usize, there: bool| {
            if there { unsafe { std::slice::from_raw_parts_mut(ptr.add(lo), hi - lo) } } else { &mut [][..] }
        };
        let springs = |ptr: *mut Vec3, lo: usize, hi: usize| {
            if self.springs { unsafe { std::slice::from_raw_parts_mut(ptr.add(lo), hi - lo) } } else { &mut [][..] }
        };
        unsafe {
            Slots {
                pair_history: piece(self.pair_history, p0, p1, self.history),
                pair_rolling: springs(self.pair_rolling, p0, p1),
                wall_rolling: springs(self.wall_rolling, w0, w1),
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
pub(super) fn contact_forces<L: ContactLaw>(
    law: &L,
    wall_law: &L,
    rolling: &Rolling,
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
    nl.ensure_rolling(rolling.has_spring());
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
        pair_rolling,
        wall_pairs,
        wall_history,
        wall_rolling,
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
    let ctx = Ctx { law, wall_law, rolling, dt, views, walls: shapes, pairs, pair_start, wall_pairs, wall_start };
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
        pair_rolling: pair_rolling.as_mut_ptr(),
        pair_out: pair_out.as_mut_ptr(),
        wall_history: wall_history.as_mut_ptr(),
        wall_rolling: wall_rolling.as_mut_ptr(),
        wall_out: wall_out.as_mut_ptr(),
        history: L::HAS_HISTORY,
        springs: rolling.has_spring(),
        keep: keep_pair_forces,
    };
    debug_assert!(
        !L::HAS_HISTORY || (pair_history.len() == ctx.pairs.len() && wall_history.len() == ctx.wall_pairs.len())
    );
    assert!(
        !rolling.has_spring() || (pair_rolling.len() == ctx.pairs.len() && wall_rolling.len() == ctx.wall_pairs.len()),
        "a rolling spring for every slot"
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
