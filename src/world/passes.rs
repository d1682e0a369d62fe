//! The per-grain passes of a step, in chunks of [`CHUNK`] grains: pass (1), the integrator's first
//! half, the neighbour-list check, the contact views and the zeroed sums; pass (2), the
//! integrator's second half and the finiteness check. Each has an AVX2 copy, chosen by
//! [`super::uses_avx2`], with the same operations (so the same bits).

use super::*;

/// Grains per task of the per-grain passes of a step.
pub(super) const CHUNK: usize = 512;

/// The contact views, to cut the chunks of a per-grain pass from, or to read one by one while
/// other grains' views are being written.
#[derive(Clone, Copy)]
pub(super) struct ViewChunks(pub(super) *mut GrainView, pub(super) usize);

// SAFETY: `chunk` hands out ranges the caller keeps disjoint, of a buffer borrowed for the pass.
unsafe impl Send for ViewChunks {}
unsafe impl Sync for ViewChunks {}

impl ViewChunks {
    /// Views `start .. start + len`.
    ///
    /// # Safety
    /// No other live chunk overlaps it, and it lies within the buffer.
    #[allow(clippy::mut_from_ref)]
    pub(super) unsafe fn chunk(&self, start: usize, len: usize) -> &mut [GrainView] {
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
    pub(super) unsafe fn at(&self, i: usize) -> &GrainView {
        debug_assert!(i < self.1);
        unsafe { &*self.0.add(i) }
    }
}

/// Fill the contact views of the grains of chunk `g`.
pub(super) fn fill_views(g: &ParticlesChunk, views: &mut [GrainView]) {
    for (i, view) in views.iter_mut().enumerate() {
        *view = GrainView::of(g, i);
    }
}

/// The two halves of an integrator's step on a chunk of spheres. A trait rather than closures: its
/// methods inline into the AVX2 copies of the passes ([`first_pass`], [`second_pass`]), which a
/// closure, compiled apart without the target feature, would not.
pub(super) trait Halves: Sync {
    /// The first half (Gear predictor, Verlet kick-drift).
    fn first(&self, c: &mut ParticlesChunk);
    /// The second half (Gear corrector, Verlet kick) from the forces and torques.
    fn second(&self, c: &mut ParticlesChunk);
}

/// Velocity Verlet's halves ([`verlet`]) at time step `dt` (s) under `gravity` (m/s²).
pub(super) struct VerletHalves {
    pub(super) dt: f64,
    pub(super) gravity: Vec3,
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
pub(super) struct GearHalves {
    pub(super) dt: f64,
    pub(super) m: [f64; 5],
    pub(super) gravity: Vec3,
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
pub(super) fn first_pass<H: Halves>(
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
pub(super) fn first_pass_avx2<H: Halves>(
    h: &H,
    g: &mut ParticlesChunk,
    views: &mut [GrainView],
    tracker: Option<Tracker>,
    found: &mut Finished,
) {
    first_pass_body(h, g, views, tracker, found)
}

#[inline(always)]
pub(super) fn first_pass_body<H: Halves>(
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
pub(super) fn second_pass<H: Halves>(h: &H, g: &mut ParticlesChunk) -> bool {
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
pub(super) fn second_pass_avx2<H: Halves>(h: &H, g: &mut ParticlesChunk) -> bool {
    second_pass_body(h, g)
}

#[inline(always)]
pub(super) fn second_pass_body<H: Halves>(h: &H, g: &mut ParticlesChunk) -> bool {
    h.second(g);
    finite(g.position) && finite(g.velocity) && finite(g.omega)
}

/// [`first_pass`] with the integrator chosen.
pub(super) type FirstPass<'a> =
    dyn Fn(&mut ParticlesChunk, &mut [GrainView], Option<Tracker>, &mut Finished) + Sync + 'a;

/// [`second_pass`] with the integrator chosen.
pub(super) type SecondPass<'a> = dyn Fn(&mut ParticlesChunk) -> bool + Sync + 'a;

/// What the finishing of the grains does once their forces are complete ([`contact_forces`]).
pub(super) struct Finish<'f> {
    /// The integrator's second half and the finiteness check of the state ([`second_pass`]).
    pub(super) second: &'f SecondPass<'f>,
    /// Pass (1) of the next step ([`first_pass`]), if it is to follow.
    pub(super) next: Option<&'f FirstPass<'f>>,
}

/// What the passes over the grains found, folded over chunks or slabs.
#[derive(Clone, Copy, Debug)]
pub(super) struct Finished {
    /// The state after a second half is finite.
    pub(super) sound: bool,
    /// The positions after a first half are finite.
    pub(super) placed: bool,
    /// Some grain moved beyond its reach since the last build (or the list is stale).
    pub(super) moved: bool,
}

impl Finished {
    pub(super) fn new() -> Self {
        Self { sound: true, placed: true, moved: false }
    }

    pub(super) fn and(self, o: Self) -> Self {
        Self { sound: self.sound && o.sound, placed: self.placed && o.placed, moved: self.moved || o.moved }
    }
}
