//! Several contacts at once: a number type [`Lane`] that is either one `f64` or four ([`F4`]), a
//! three-vector [`V3`] over it, and the contact geometry and history in that form.
//!
//! The laws' pair kernels ([`super::ContactLaw::force_lanes`]) are written once over [`Lane`] and
//! without branches (both sides computed, the result selected). With [`F4`] the compiler turns each
//! operation on four lanes into one vector instruction (AVX2 in the sweeps' AVX2 copy, two SSE2
//! instructions otherwise). Each lane performs exactly the IEEE operations of the one-`f64`
//! instance, in the same order, so four contacts evaluated together give the same bits as one at a
//! time (tested): results do not depend on how the slots fall into groups of four.

/// The bits of the last word of [`crate::contact::TangentialHistory`]'s four words when sliding:
/// the flag's byte 1 then seven zero bytes, in the machine's byte order (1 on little-endian
/// machines).
pub(crate) const SLIDING_WORD: u64 = u64::from_ne_bytes([1, 0, 0, 0, 0, 0, 0, 0]);
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// One `f64` or several, with the operations the contact kernels need. Every operation acts on
/// each lane alone, as the `f64` operation of the same name.
pub trait Lane:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    /// A truth value per lane.
    type Mask: Copy + BitAnd<Output = Self::Mask> + BitOr<Output = Self::Mask> + Not<Output = Self::Mask>;
    /// Number of lanes.
    const LANES: usize;
    /// Every lane `x`.
    fn splat(x: f64) -> Self;
    /// Square root ([`f64::sqrt`]).
    fn sqrt(self) -> Self;
    /// Absolute value ([`f64::abs`]).
    fn abs(self) -> Self;
    /// Larger of two, `if self > other { self } else { other }` in every lane type (so that the
    /// sign of a zero result is the same whatever the lane type; for a NaN `self` it gives `other`).
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        Self::select(self.gt(other), self, other)
    }
    /// `self < other`.
    fn lt(self, other: Self) -> Self::Mask;
    /// `self <= other`.
    fn le(self, other: Self) -> Self::Mask;
    /// `self > other`.
    fn gt(self, other: Self) -> Self::Mask;
    /// `self == other`.
    fn eq(self, other: Self) -> Self::Mask;
    /// `a` where `mask`, else `b`.
    fn select(mask: Self::Mask, a: Self, b: Self) -> Self;
    /// A mask with every lane `b`.
    fn mask_splat(b: bool) -> Self::Mask;
    /// Lane `k`.
    fn get(self, k: usize) -> f64;
    /// Set lane `k`.
    fn set(&mut self, k: usize, x: f64);
    /// Lane `k` of a mask.
    fn mask_get(m: Self::Mask, k: usize) -> bool;
    /// Set lane `k` of a mask.
    fn mask_set(m: &mut Self::Mask, k: usize, b: bool);
}

impl Lane for f64 {
    type Mask = bool;
    const LANES: usize = 1;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn lt(self, other: Self) -> bool {
        self < other
    }
    #[inline(always)]
    fn le(self, other: Self) -> bool {
        self <= other
    }
    #[inline(always)]
    fn gt(self, other: Self) -> bool {
        self > other
    }
    #[inline(always)]
    fn eq(self, other: Self) -> bool {
        self == other
    }
    #[inline(always)]
    fn select(mask: bool, a: Self, b: Self) -> Self {
        if mask { a } else { b }
    }
    #[inline(always)]
    fn mask_splat(b: bool) -> bool {
        b
    }
    #[inline(always)]
    fn get(self, _k: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn set(&mut self, _k: usize, x: f64) {
        *self = x;
    }
    #[inline(always)]
    fn mask_get(m: bool, _k: usize) -> bool {
        m
    }
    #[inline(always)]
    fn mask_set(m: &mut bool, _k: usize, b: bool) {
        *m = b;
    }
}

/// Four `f64` lanes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub struct F4(pub [f64; 4]);

/// Four truth values.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct M4(pub [bool; 4]);

#[inline(always)]
fn map2(a: F4, b: F4, f: impl Fn(f64, f64) -> f64) -> F4 {
    F4([f(a.0[0], b.0[0]), f(a.0[1], b.0[1]), f(a.0[2], b.0[2]), f(a.0[3], b.0[3])])
}

#[inline(always)]
fn cmp(a: F4, b: F4, f: impl Fn(f64, f64) -> bool) -> M4 {
    M4([f(a.0[0], b.0[0]), f(a.0[1], b.0[1]), f(a.0[2], b.0[2]), f(a.0[3], b.0[3])])
}

impl Add for F4 {
    type Output = F4;
    #[inline(always)]
    fn add(self, o: F4) -> F4 {
        map2(self, o, |a, b| a + b)
    }
}
impl Sub for F4 {
    type Output = F4;
    #[inline(always)]
    fn sub(self, o: F4) -> F4 {
        map2(self, o, |a, b| a - b)
    }
}
impl Mul for F4 {
    type Output = F4;
    #[inline(always)]
    fn mul(self, o: F4) -> F4 {
        map2(self, o, |a, b| a * b)
    }
}
impl Div for F4 {
    type Output = F4;
    #[inline(always)]
    fn div(self, o: F4) -> F4 {
        map2(self, o, |a, b| a / b)
    }
}
impl Neg for F4 {
    type Output = F4;
    #[inline(always)]
    fn neg(self) -> F4 {
        F4([-self.0[0], -self.0[1], -self.0[2], -self.0[3]])
    }
}
impl BitAnd for M4 {
    type Output = M4;
    #[inline(always)]
    fn bitand(self, o: M4) -> M4 {
        M4([self.0[0] & o.0[0], self.0[1] & o.0[1], self.0[2] & o.0[2], self.0[3] & o.0[3]])
    }
}
impl BitOr for M4 {
    type Output = M4;
    #[inline(always)]
    fn bitor(self, o: M4) -> M4 {
        M4([self.0[0] | o.0[0], self.0[1] | o.0[1], self.0[2] | o.0[2], self.0[3] | o.0[3]])
    }
}
impl Not for M4 {
    type Output = M4;
    #[inline(always)]
    fn not(self) -> M4 {
        M4([!self.0[0], !self.0[1], !self.0[2], !self.0[3]])
    }
}

impl Lane for F4 {
    type Mask = M4;
    const LANES: usize = 4;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        F4([x; 4])
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F4([self.0[0].sqrt(), self.0[1].sqrt(), self.0[2].sqrt(), self.0[3].sqrt()])
    }
    #[inline(always)]
    fn abs(self) -> Self {
        F4([self.0[0].abs(), self.0[1].abs(), self.0[2].abs(), self.0[3].abs()])
    }
    #[inline(always)]
    fn lt(self, other: Self) -> M4 {
        cmp(self, other, |a, b| a < b)
    }
    #[inline(always)]
    fn le(self, other: Self) -> M4 {
        cmp(self, other, |a, b| a <= b)
    }
    #[inline(always)]
    fn gt(self, other: Self) -> M4 {
        cmp(self, other, |a, b| a > b)
    }
    #[inline(always)]
    fn eq(self, other: Self) -> M4 {
        cmp(self, other, |a, b| a == b)
    }
    #[inline(always)]
    fn select(m: M4, a: Self, b: Self) -> Self {
        F4([
            if m.0[0] { a.0[0] } else { b.0[0] },
            if m.0[1] { a.0[1] } else { b.0[1] },
            if m.0[2] { a.0[2] } else { b.0[2] },
            if m.0[3] { a.0[3] } else { b.0[3] },
        ])
    }
    #[inline(always)]
    fn mask_splat(b: bool) -> M4 {
        M4([b; 4])
    }
    #[inline(always)]
    fn get(self, k: usize) -> f64 {
        self.0[k]
    }
    #[inline(always)]
    fn set(&mut self, k: usize, x: f64) {
        self.0[k] = x;
    }
    #[inline(always)]
    fn mask_get(m: M4, k: usize) -> bool {
        m.0[k]
    }
    #[inline(always)]
    fn mask_set(m: &mut M4, k: usize, b: bool) {
        m.0[k] = b;
    }
}

/// Four lanes that load from and store to arrays: the lane types of the grouped pair slots.
pub trait Wide: Lane {
    /// From four values.
    fn load(a: [f64; 4]) -> Self;
    /// To four values.
    fn store(self) -> [f64; 4];
    /// A mask from four truth values.
    fn mask_load(m: [bool; 4]) -> Self::Mask;
    /// A mask to four truth values.
    fn mask_store(m: Self::Mask) -> [bool; 4];
    /// Columns of the 4×4 matrix with rows `rows`: lane `k` of column `c` is `rows[k][c]`.
    #[inline(always)]
    fn transpose(rows: [&[f64; 4]; 4]) -> [Self; 4] {
        [0, 1, 2, 3].map(|c| Self::load([rows[0][c], rows[1][c], rows[2][c], rows[3][c]]))
    }
    /// Rows of the 4×4 matrix with columns `cols`: row `k` is lane `k` of each column (the
    /// inverse of [`Wide::transpose`]).
    #[inline(always)]
    fn rows(cols: [Self; 4]) -> [[f64; 4]; 4] {
        let c = cols.map(Self::store);
        [0, 1, 2, 3].map(|k| [c[0][k], c[1][k], c[2][k], c[3][k]])
    }
    /// True in the lanes whose bits are not all zero: the flag words of four tangential histories
    /// (their bits the crate's `SLIDING_WORD` or 0) as a mask.
    #[inline(always)]
    fn mask_of_word(self) -> Self::Mask {
        let w = self.store();
        Self::mask_load([0, 1, 2, 3].map(|k| w[k].to_bits() != 0))
    }
    /// Per lane the flag word of `m`: bits `SLIDING_WORD` where true, 0 where false.
    #[inline(always)]
    fn word_of_mask(m: Self::Mask) -> Self {
        Self::load(Self::mask_store(m).map(|b| f64::from_bits(if b { SLIDING_WORD } else { 0 })))
    }
}

impl Wide for F4 {
    #[inline(always)]
    fn load(a: [f64; 4]) -> Self {
        F4(a)
    }
    #[inline(always)]
    fn store(self) -> [f64; 4] {
        self.0
    }
    #[inline(always)]
    fn mask_load(m: [bool; 4]) -> M4 {
        M4(m)
    }
    #[inline(always)]
    fn mask_store(m: M4) -> [bool; 4] {
        m.0
    }
}

/// Four lanes in one AVX register. Crate-private and constructed only inside the sweeps compiled
/// for AVX2 after the processor was found to have it ([`crate::world::uses_avx2`]): its
/// operations are AVX instructions, inlined there.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(crate) struct F4x(std::arch::x86_64::__m256d);

#[cfg(target_arch = "x86_64")]
mod avx {
    //! [`F4x`]'s operations. SAFETY (every `unsafe` block below): AVX is available, as `F4x` values
    //! exist only in code that runs after the AVX2 check (see [`F4x`]).
    use super::{F4x, Lane, SLIDING_WORD, Wide};
    use std::arch::x86_64::*;
    use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

    /// Four masks in one AVX register (all bits set: true).
    #[derive(Clone, Copy)]
    pub(crate) struct M4x(__m256d);

    macro_rules! binop {
        ($tr:ident, $f:ident, $intr:ident) => {
            impl $tr for F4x {
                type Output = F4x;
                #[inline(always)]
                fn $f(self, o: F4x) -> F4x {
                    F4x(unsafe { $intr(self.0, o.0) })
                }
            }
        };
    }
    binop!(Add, add, _mm256_add_pd);
    binop!(Sub, sub, _mm256_sub_pd);
    binop!(Mul, mul, _mm256_mul_pd);
    binop!(Div, div, _mm256_div_pd);
    impl Neg for F4x {
        type Output = F4x;
        #[inline(always)]
        fn neg(self) -> F4x {
            // Flip the sign bit, as `-x` does.
            F4x(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
        }
    }
    impl BitAnd for M4x {
        type Output = M4x;
        #[inline(always)]
        fn bitand(self, o: M4x) -> M4x {
            M4x(unsafe { _mm256_and_pd(self.0, o.0) })
        }
    }
    impl BitOr for M4x {
        type Output = M4x;
        #[inline(always)]
        fn bitor(self, o: M4x) -> M4x {
            M4x(unsafe { _mm256_or_pd(self.0, o.0) })
        }
    }
    impl Not for M4x {
        type Output = M4x;
        #[inline(always)]
        fn not(self) -> M4x {
            M4x(unsafe { _mm256_xor_pd(self.0, _mm256_castsi256_pd(_mm256_set1_epi64x(-1))) })
        }
    }

    impl Lane for F4x {
        type Mask = M4x;
        const LANES: usize = 4;
        #[inline(always)]
        fn splat(x: f64) -> Self {
            F4x(unsafe { _mm256_set1_pd(x) })
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            F4x(unsafe { _mm256_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn abs(self) -> Self {
            // Clear the sign bit, as `f64::abs` does.
            F4x(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
        }
        // Ordered, non-signalling comparisons: false when either is NaN, as Rust's `<`.
        #[inline(always)]
        fn lt(self, o: Self) -> M4x {
            M4x(unsafe { _mm256_cmp_pd::<_CMP_LT_OQ>(self.0, o.0) })
        }
        #[inline(always)]
        fn le(self, o: Self) -> M4x {
            M4x(unsafe { _mm256_cmp_pd::<_CMP_LE_OQ>(self.0, o.0) })
        }
        #[inline(always)]
        fn gt(self, o: Self) -> M4x {
            M4x(unsafe { _mm256_cmp_pd::<_CMP_GT_OQ>(self.0, o.0) })
        }
        #[inline(always)]
        fn eq(self, o: Self) -> M4x {
            M4x(unsafe { _mm256_cmp_pd::<_CMP_EQ_OQ>(self.0, o.0) })
        }
        #[inline(always)]
        fn select(m: M4x, a: Self, b: Self) -> Self {
            F4x(unsafe { _mm256_blendv_pd(b.0, a.0, m.0) })
        }
        #[inline(always)]
        fn mask_splat(b: bool) -> M4x {
            M4x(unsafe { _mm256_castsi256_pd(_mm256_set1_epi64x(if b { -1 } else { 0 })) })
        }
        #[inline(always)]
        fn get(self, k: usize) -> f64 {
            self.store()[k]
        }
        #[inline(always)]
        fn set(&mut self, k: usize, x: f64) {
            let mut a = self.store();
            a[k] = x;
            *self = Self::load(a);
        }
        #[inline(always)]
        fn mask_get(m: M4x, k: usize) -> bool {
            Self::mask_store(m)[k]
        }
        #[inline(always)]
        fn mask_set(m: &mut M4x, k: usize, b: bool) {
            let mut a = Self::mask_store(*m);
            a[k] = b;
            *m = Self::mask_load(a);
        }
    }

    impl Wide for F4x {
        #[inline(always)]
        fn load(a: [f64; 4]) -> Self {
            F4x(unsafe { _mm256_loadu_pd(a.as_ptr()) })
        }
        #[inline(always)]
        fn store(self) -> [f64; 4] {
            let mut a = [0.0; 4];
            unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) };
            a
        }
        #[inline(always)]
        fn mask_load(m: [bool; 4]) -> M4x {
            let b = |x: bool| if x { -1i64 } else { 0 };
            M4x(unsafe { _mm256_castsi256_pd(_mm256_setr_epi64x(b(m[0]), b(m[1]), b(m[2]), b(m[3]))) })
        }
        #[inline(always)]
        fn mask_store(m: M4x) -> [bool; 4] {
            let bits = unsafe { _mm256_movemask_pd(m.0) };
            [bits & 1 != 0, bits & 2 != 0, bits & 4 != 0, bits & 8 != 0]
        }
        /// Four row loads and eight shuffles, instead of sixteen scalar stores and four loads that
        /// the processor cannot forward from the stores.
        #[inline(always)]
        fn transpose(rows: [&[f64; 4]; 4]) -> [Self; 4] {
            unsafe {
                let r = [
                    _mm256_loadu_pd(rows[0].as_ptr()),
                    _mm256_loadu_pd(rows[1].as_ptr()),
                    _mm256_loadu_pd(rows[2].as_ptr()),
                    _mm256_loadu_pd(rows[3].as_ptr()),
                ];
                let t0 = _mm256_unpacklo_pd(r[0], r[1]);
                let t1 = _mm256_unpackhi_pd(r[0], r[1]);
                let t2 = _mm256_unpacklo_pd(r[2], r[3]);
                let t3 = _mm256_unpackhi_pd(r[2], r[3]);
                [
                    F4x(_mm256_permute2f128_pd::<0x20>(t0, t2)),
                    F4x(_mm256_permute2f128_pd::<0x20>(t1, t3)),
                    F4x(_mm256_permute2f128_pd::<0x31>(t0, t2)),
                    F4x(_mm256_permute2f128_pd::<0x31>(t1, t3)),
                ]
            }
        }
        /// The shuffles of [`Wide::transpose`] (a transpose is its own inverse), then four row
        /// stores.
        #[inline(always)]
        fn rows(cols: [Self; 4]) -> [[f64; 4]; 4] {
            let mut out = [[0.0; 4]; 4];
            unsafe {
                let t0 = _mm256_unpacklo_pd(cols[0].0, cols[1].0);
                let t1 = _mm256_unpackhi_pd(cols[0].0, cols[1].0);
                let t2 = _mm256_unpacklo_pd(cols[2].0, cols[3].0);
                let t3 = _mm256_unpackhi_pd(cols[2].0, cols[3].0);
                _mm256_storeu_pd(out[0].as_mut_ptr(), _mm256_permute2f128_pd::<0x20>(t0, t2));
                _mm256_storeu_pd(out[1].as_mut_ptr(), _mm256_permute2f128_pd::<0x20>(t1, t3));
                _mm256_storeu_pd(out[2].as_mut_ptr(), _mm256_permute2f128_pd::<0x31>(t0, t2));
                _mm256_storeu_pd(out[3].as_mut_ptr(), _mm256_permute2f128_pd::<0x31>(t1, t3));
            }
            out
        }
        /// All bits set where the word is 1 (`0 − 1`), none where it is 0; a word is never other
        /// than 0 or [`SLIDING_WORD`], which is 1 on x86-64 (little-endian).
        #[inline(always)]
        fn mask_of_word(self) -> M4x {
            M4x(unsafe { _mm256_castsi256_pd(_mm256_sub_epi64(_mm256_setzero_si256(), _mm256_castpd_si256(self.0))) })
        }
        #[inline(always)]
        fn word_of_mask(m: M4x) -> Self {
            F4x(unsafe { _mm256_and_pd(m.0, _mm256_castsi256_pd(_mm256_set1_epi64x(SLIDING_WORD as i64))) })
        }
    }
}

/// A three-vector over lanes (for [`F4`]: four vectors, one per lane, stored by component).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct V3<T> {
    /// x component.
    pub x: T,
    /// y component.
    pub y: T,
    /// z component.
    pub z: T,
}

impl<T: Lane> V3<T> {
    /// From components.
    #[inline(always)]
    pub fn new(x: T, y: T, z: T) -> Self {
        Self { x, y, z }
    }
    /// Every lane the vector `v`.
    #[inline(always)]
    pub fn splat(v: &crate::Vec3) -> Self {
        Self { x: T::splat(v.x), y: T::splat(v.y), z: T::splat(v.z) }
    }
    /// The zero vector.
    #[inline(always)]
    pub fn zero() -> Self {
        Self::splat(&crate::Vec3::zeros())
    }
    /// Dot product, `(x x' + y y') + z z'`.
    #[inline(always)]
    pub fn dot(&self, o: &Self) -> T {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// Squared length.
    #[inline(always)]
    pub fn norm_squared(&self) -> T {
        self.dot(self)
    }
    /// Length.
    #[inline(always)]
    pub fn norm(&self) -> T {
        self.norm_squared().sqrt()
    }
    /// Cross product.
    #[inline(always)]
    pub fn cross(&self, o: &Self) -> Self {
        Self { x: self.y * o.z - self.z * o.y, y: self.z * o.x - self.x * o.z, z: self.x * o.y - self.y * o.x }
    }
    /// Each component times `s`.
    #[inline(always)]
    pub fn scale(&self, s: T) -> Self {
        Self { x: self.x * s, y: self.y * s, z: self.z * s }
    }
    /// Each component over `s`.
    #[inline(always)]
    pub fn over(&self, s: T) -> Self {
        Self { x: self.x / s, y: self.y / s, z: self.z / s }
    }
    /// `a` where `mask`, else `b`, per lane.
    #[inline(always)]
    pub fn select(mask: T::Mask, a: &Self, b: &Self) -> Self {
        Self { x: T::select(mask, a.x, b.x), y: T::select(mask, a.y, b.y), z: T::select(mask, a.z, b.z) }
    }
    /// Lane `k` as a vector.
    #[inline(always)]
    pub fn get(&self, k: usize) -> crate::Vec3 {
        crate::Vec3::new(self.x.get(k), self.y.get(k), self.z.get(k))
    }
    /// Set lane `k`.
    #[inline(always)]
    pub fn set(&mut self, k: usize, v: &crate::Vec3) {
        self.x.set(k, v.x);
        self.y.set(k, v.y);
        self.z.set(k, v.z);
    }
}

impl<T: Lane> Add for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self { x: self.x + o.x, y: self.y + o.y, z: self.z + o.z }
    }
}
impl<T: Lane> Sub for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self { x: self.x - o.x, y: self.y - o.y, z: self.z - o.z }
    }
}
impl<T: Lane> Neg for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self { x: -self.x, y: -self.y, z: -self.z }
    }
}

/// [`super::ContactGeometry`] over lanes.
#[derive(Clone, Copy, Debug)]
pub struct LaneGeometry<T> {
    /// Unit normal from `i` towards `j`.
    pub normal: V3<T>,
    /// Overlap (m); lanes not in contact carry any value, their result is discarded.
    pub overlap: T,
    /// Overlap rate (m/s), positive approaching.
    pub overlap_rate: T,
    /// Tangential relative velocity at the contact point (m/s).
    pub tangential_velocity: V3<T>,
    /// The rate of the spring of thesis Fig. 9 (m/s), [`super::ContactGeometry::contact_point_velocity`];
    /// any value where the law does not read it ([`super::ContactLaw::reads_contact_point_velocity`]).
    pub contact_point_velocity: V3<T>,
    /// Effective radius (m).
    pub r_eff: T,
    /// Effective mass (kg).
    pub m_eff: T,
}

/// [`super::TangentialHistory`] over lanes.
#[derive(Clone, Copy, Debug)]
pub struct LaneHistory<T: Lane> {
    /// Spring (m), world frame.
    pub spring: V3<T>,
    /// Sliding flag.
    pub sliding: T::Mask,
}

impl<T: Lane> LaneHistory<T> {
    /// A fresh history in every lane.
    #[inline(always)]
    pub fn new() -> Self {
        Self { spring: V3::zero(), sliding: T::mask_splat(false) }
    }
}

impl<T: Lane> Default for LaneHistory<T> {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;
    use crate::contact::TangentialHistory;

    /// Four histories through the sweep's path, in both lane types: their words transposed into
    /// lanes give back each spring component and sliding flag, and the lanes turned back into
    /// words and stored give the four histories again. Fails when the layout of a history or the
    /// flag's word is not what the transposes assume.
    fn histories_round_trip<W: Wide>() {
        let h = [
            TangentialHistory::new(Vec3::new(1e-6, -2e-6, 3e-6), true),
            TangentialHistory::new(Vec3::new(-4e-7, 5e-7, -6e-7), false),
            TangentialHistory::new(Vec3::new(8e-8, -9e-8, 7e-9), true),
            TangentialHistory::new(Vec3::new(-1e-9, 2e-9, -3e-9), false),
        ];
        let [x, y, z, flag] = W::transpose([h[0].words(), h[1].words(), h[2].words(), h[3].words()]);
        let sliding = W::mask_store(flag.mask_of_word());
        for k in 0..4 {
            assert_eq!(Vec3::new(x.get(k), y.get(k), z.get(k)), h[k].spring, "lane {k}");
            assert_eq!(sliding[k], h[k].sliding, "lane {k}");
        }
        let rows = W::rows([x, y, z, W::word_of_mask(flag.mask_of_word())]);
        let mut back = [TangentialHistory::new(Vec3::repeat(9.0), true); 4];
        for (b, row) in back.iter_mut().zip(rows) {
            // SAFETY: the flag word is `word_of_mask`'s.
            unsafe { b.set_words(row) };
        }
        // Bits, not values: a lane that took another lane's component shows.
        let bits = |h: &[TangentialHistory; 4]| h.map(|h| (h.spring.map(f64::to_bits), h.sliding));
        assert_eq!(bits(&back), bits(&h));
    }

    #[test]
    fn histories_round_trip_through_lanes() {
        histories_round_trip::<F4>();
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: AVX2 is there (checked just above).
            unsafe { avx2() };
        }
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2")]
        fn avx2() {
            histories_round_trip::<F4x>();
        }
    }
}
