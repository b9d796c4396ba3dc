//! Eight-lane f64 vectors for the neighbour loops, with a portable, an
//! AVX2 + FMA and an AVX-512 implementation that give bit-identical results.
//!
//! The hot loops ([`crate::physics::density`], [`crate::physics::forces`])
//! are written once, generic over [`Lanes`], and take the list entries eight
//! at a time: lane l accumulates entries l, l+8, l+16, … and the lanes are
//! summed in a fixed order at the end ([`Lanes::sum`]). Every lane
//! operation is a correctly rounded IEEE operation (add, sub, mul, div,
//! sqrt, and the fused multiply-add [`Lanes::mul_add`], rounded once; no
//! approximate reciprocal), so the portable [`Portable`] and the AVX-512
//! [`Avx512`] versions agree bit for bit and a run's results do not depend
//! on which one the CPU gets. The choice is made once at run time
//! ([`Impl::chosen`]); `DROPSPH_LANES` forces one. [`Avx2`] and [`Avx512`]
//! compose their gathers from scalar loads: the hardware gathers were
//! slower on both CPUs timed (1.5×). The
//! default build stays portable (no `target-cpu`); on x86-64 the portable
//! loops run compiled for AVX2 + FMA where the CPU has them
//! ([`Impl::Fma`]), since without FMA a fused multiply-add is a libm call.
//!
//! Safe to call: a lane value (and its index type) can only be made through
//! a [`Cpu`] token, which exists only where the CPU runs that type's
//! instructions, so a value proves its CPU and its arithmetic is safe. The
//! one `unsafe` left to the physics is memory: a gather reads
//! `base[idx[l]]` without bounds checks. Inside the x86 implementations
//! each `unsafe` block calls the type's intrinsics under that proof.
//!
//! Measurements behind each choice (the scalar gathers, FMA, the index
//! lanes of [`Avx2`]): `docs/performance.md`.

use std::marker::PhantomData;

/// Lanes per vector.
pub const W: usize = 8;

/// Proof that this CPU runs the instructions of the lane type `V`: made
/// by [`Cpu::detect`] (which checks), by [`Cpu::new_unchecked`] (the
/// caller vouches, as [`lane_dispatch!`] does for its chosen [`Impl`]) or
/// by [`Lanes::cpu`] from a value (whose existence proves it). Zero-sized.
pub struct Cpu<V>(PhantomData<fn() -> V>);

impl<V> Clone for Cpu<V> {
    #[inline(always)]
    fn clone(&self) -> Self {
        *self
    }
}
impl<V> Copy for Cpu<V> {}
impl<V> std::fmt::Debug for Cpu<V> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Cpu")
    }
}

impl<V: Lanes> Cpu<V> {
    /// The token, where this CPU runs `V`.
    pub fn detect() -> Option<Self> {
        V::available().then_some(Cpu(PhantomData))
    }
    /// The token without a check.
    ///
    /// # Safety
    /// This CPU must run `V`'s instructions ([`Lanes::available`]).
    #[inline(always)]
    pub unsafe fn new_unchecked() -> Self {
        Cpu(PhantomData)
    }
    /// `v` in every lane.
    #[inline(always)]
    pub fn splat(self, v: f64) -> V {
        V::splat(self, v)
    }
    #[inline(always)]
    pub fn from_array(self, a: [f64; W]) -> V {
        V::from_array(self, a)
    }
    /// Eight list entries from memory.
    #[inline(always)]
    pub fn load_idx(self, p: &[u32; W]) -> V::Idx {
        V::load_idx(self, p)
    }
    /// The entries of `p` (fewer than [`W`]) in the first lanes, `fill` in
    /// the others.
    #[inline(always)]
    pub fn load_idx_tail(self, p: &[u32], fill: u32) -> V::Idx {
        V::load_idx_tail(self, p, fill)
    }
}

/// [`Lanes::gather_vec`] by one gather per component.
///
/// # Safety
/// Every `base + idx[l]` must be a readable `[f64; D]`.
#[inline(always)]
unsafe fn gather_components<V: Lanes, const D: usize>(
    base: *const [f64; D],
    idx: V::Idx,
) -> [V; D] {
    let b = base as *const f64;
    // no closure (it would not inherit the caller's target features)
    // SAFETY: component c of entry k is f64 number D k + c
    let mut out = [unsafe { V::gather_at(b, V::idx_scale(idx, D as i32, 0)) }; D];
    for (c, o) in out.iter_mut().enumerate().skip(1) {
        *o = unsafe { V::gather_at(b, V::idx_scale(idx, D as i32, c as i32)) };
    }
    out
}

/// Eight f64 lanes. Constructors take a [`Cpu`] token; everything else is
/// a method of a value (or of an index value), which proves the CPU. Only
/// the gathers are `unsafe`: they read `base[idx[l]]` without bounds
/// checks.
pub trait Lanes: Copy {
    /// Eight 32-bit indices.
    type Idx: Copy;
    /// Whether this CPU runs the type's instructions.
    fn available() -> bool;
    /// The token this value proves.
    #[inline(always)]
    fn cpu(self) -> Cpu<Self> {
        Cpu(PhantomData)
    }
    fn load_idx(cpu: Cpu<Self>, p: &[u32; W]) -> Self::Idx;
    fn load_idx_tail(cpu: Cpu<Self>, p: &[u32], fill: u32) -> Self::Idx;
    /// `idx[l] * m + c` (the index of component c of a `[f64; m]`).
    fn idx_scale(idx: Self::Idx, m: i32, c: i32) -> Self::Idx;
    /// `base[idx[l]]` for every lane.
    ///
    /// # Safety
    /// Every `base + idx[l]` must be a readable f64.
    unsafe fn gather_at(base: *const f64, idx: Self::Idx) -> Self;
    /// Every component of `base[idx[l]]` of an array of `[f64; D]`: the
    /// same values as [`Lanes::gather_at`] of each component.
    ///
    /// # Safety
    /// Every `base + idx[l]` must be a readable `[f64; D]`.
    #[inline(always)]
    unsafe fn gather_vec<const D: usize>(base: *const [f64; D], idx: Self::Idx) -> [Self; D] {
        // SAFETY: passed on from the caller
        unsafe { gather_components(base, idx) }
    }
    /// `base[idx[l]]` of an i32 array.
    ///
    /// # Safety
    /// Every `base + idx[l]` must be a readable i32.
    unsafe fn gather_i32(base: *const i32, idx: Self::Idx) -> Self::Idx;
    /// `idx[l] & m`.
    fn idx_and(idx: Self::Idx, m: i32) -> Self::Idx;
    /// Bit l set where `idx[l] == v`.
    fn idx_eq(idx: Self::Idx, v: i32) -> u8;
    /// `a[l]` where bit l of `m` is set, else `b[l]`.
    fn idx_select(m: u8, a: Self::Idx, b: Self::Idx) -> Self::Idx;
    /// Writes the lanes of `idx` whose bit is set in `m`, in lane order,
    /// to the front of `out`; returns how many.
    fn compress(idx: Self::Idx, m: u8, out: &mut [u32; W]) -> usize;
    fn splat(cpu: Cpu<Self>, v: f64) -> Self;
    fn from_array(cpu: Cpu<Self>, a: [f64; W]) -> Self;
    fn to_array(self) -> [f64; W];
    /// `base[idx[l]]` for every lane.
    ///
    /// # Safety
    /// Every `base + idx[l]` must be a readable f64.
    unsafe fn gather(cpu: Cpu<Self>, base: *const f64, idx: &[i32; W]) -> Self;
    fn add(self, o: Self) -> Self;
    fn sub(self, o: Self) -> Self;
    fn mul(self, o: Self) -> Self;
    /// `self * b + c`, rounded once (fused multiply-add).
    fn mul_add(self, b: Self, c: Self) -> Self;
    fn div(self, o: Self) -> Self;
    fn sqrt(self) -> Self;
    /// `x` where `x > 0`, else `+0` (also for NaN).
    fn max0(self) -> Self;
    /// Bit l set where `self[l] < o[l]`.
    fn lt(self, o: Self) -> u8;
    /// Lanes where bit l of `m` is set, `+0` elsewhere.
    fn keep(self, m: u8) -> Self;
    /// The lanes summed in a fixed order (a balanced tree).
    #[inline(always)]
    fn sum(self) -> f64 {
        let a = self.to_array();
        ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]))
    }
}

/// Each vector's [`Lanes::sum`]. A loop rather than `array::from_fn`: a
/// closure handed to `from_fn` is compiled outside the lane function's
/// target features, so its lane stores would become calls.
#[inline(always)]
pub fn sums<V: Lanes, const N: usize>(a: &[V; N]) -> [f64; N] {
    let mut s = [0.0; N];
    for c in 0..N {
        s[c] = a[c].sum();
    }
    s
}

/// One f64 or eight lanes: the operations of a formula written once for
/// both (e.g. [`crate::kernel::Kernel::w_q`]). Each is correctly rounded,
/// so the f64 and the lane evaluation of one formula give the same bits
/// value for value. Implemented by `f64` and by every [`Lanes`] type (the
/// names differ from the [`Lanes`] methods so that both traits can be in
/// scope). A constant is made from a value of the type (`q.lit(2.0)`),
/// which proves the CPU.
pub trait Real: Copy {
    /// `v` as this type.
    fn lit(self, v: f64) -> Self;
    fn plus(self, o: Self) -> Self;
    fn minus(self, o: Self) -> Self;
    fn times(self, o: Self) -> Self;
    fn over(self, o: Self) -> Self;
    /// `self * b + c`, rounded once (a fused multiply-add).
    fn times_plus(self, b: Self, c: Self) -> Self;
    /// `x` where `x > 0`, else `+0` (also for NaN).
    fn max_zero(self) -> Self;
    /// `self`, or `other` where `q < bound`.
    fn or_where_below(self, q: Self, bound: f64, other: Self) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn lit(self, v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn plus(self, o: Self) -> Self {
        self + o
    }
    #[inline(always)]
    fn minus(self, o: Self) -> Self {
        self - o
    }
    #[inline(always)]
    fn times(self, o: Self) -> Self {
        self * o
    }
    #[inline(always)]
    fn over(self, o: Self) -> Self {
        self / o
    }
    #[inline(always)]
    fn times_plus(self, b: Self, c: Self) -> Self {
        self.mul_add(b, c)
    }
    #[inline(always)]
    fn max_zero(self) -> Self {
        if self > 0.0 { self } else { 0.0 }
    }
    #[inline(always)]
    fn or_where_below(self, q: Self, bound: f64, other: Self) -> Self {
        if q < bound { other } else { self }
    }
}

/// An f64 whose [`Real::times_plus`] rounds twice (`a * b`, then `+ c`):
/// the arithmetic the wall pairs of [`crate::physics::pressure`] have
/// always used. Not bit-equal to the lanes where a formula fuses; kept so
/// that wall cases keep their bits (fusing the wall pairs moves the
/// default case's history by up to 8e-11 of a column's range by 0.3 t*).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unfused(pub f64);

impl Real for Unfused {
    #[inline(always)]
    fn lit(self, v: f64) -> Self {
        Unfused(v)
    }
    #[inline(always)]
    fn plus(self, o: Self) -> Self {
        Unfused(self.0 + o.0)
    }
    #[inline(always)]
    fn minus(self, o: Self) -> Self {
        Unfused(self.0 - o.0)
    }
    #[inline(always)]
    fn times(self, o: Self) -> Self {
        Unfused(self.0 * o.0)
    }
    #[inline(always)]
    fn over(self, o: Self) -> Self {
        Unfused(self.0 / o.0)
    }
    #[inline(always)]
    fn times_plus(self, b: Self, c: Self) -> Self {
        Unfused(self.0 * b.0 + c.0)
    }
    #[inline(always)]
    fn max_zero(self) -> Self {
        Unfused(self.0.max_zero())
    }
    #[inline(always)]
    fn or_where_below(self, q: Self, bound: f64, other: Self) -> Self {
        if q.0 < bound { other } else { self }
    }
}

impl<V: Lanes> Real for V {
    #[inline(always)]
    fn lit(self, v: f64) -> Self {
        self.cpu().splat(v)
    }
    #[inline(always)]
    fn plus(self, o: Self) -> Self {
        self.add(o)
    }
    #[inline(always)]
    fn minus(self, o: Self) -> Self {
        self.sub(o)
    }
    #[inline(always)]
    fn times(self, o: Self) -> Self {
        self.mul(o)
    }
    #[inline(always)]
    fn over(self, o: Self) -> Self {
        self.div(o)
    }
    #[inline(always)]
    fn times_plus(self, b: Self, c: Self) -> Self {
        self.mul_add(b, c)
    }
    #[inline(always)]
    fn max_zero(self) -> Self {
        self.max0()
    }
    #[inline(always)]
    fn or_where_below(self, q: Self, bound: f64, other: Self) -> Self {
        let m = q.lt(q.lit(bound));
        self.keep(!m).add(other.keep(m))
    }
}

/// Plain arrays: runs everywhere.
#[derive(Clone, Copy, Debug)]
pub struct Portable([f64; W]);

impl Lanes for Portable {
    type Idx = [i32; W];
    #[inline(always)]
    fn available() -> bool {
        true
    }
    #[inline(always)]
    fn load_idx(_: Cpu<Self>, p: &[u32; W]) -> Self::Idx {
        std::array::from_fn(|l| p[l] as i32)
    }
    #[inline(always)]
    fn load_idx_tail(_: Cpu<Self>, p: &[u32], fill: u32) -> Self::Idx {
        std::array::from_fn(|l| p.get(l).copied().unwrap_or(fill) as i32)
    }
    #[inline(always)]
    fn idx_scale(idx: Self::Idx, m: i32, c: i32) -> Self::Idx {
        std::array::from_fn(|l| idx[l] * m + c)
    }
    #[inline(always)]
    unsafe fn gather_at(base: *const f64, idx: Self::Idx) -> Self {
        // SAFETY: passed on from the caller
        unsafe { Self::gather(Cpu(PhantomData), base, &idx) }
    }
    #[inline(always)]
    unsafe fn gather_i32(base: *const i32, idx: Self::Idx) -> Self::Idx {
        // SAFETY: the caller guarantees every index is in bounds
        std::array::from_fn(|l| unsafe { *base.add(idx[l] as usize) })
    }
    #[inline(always)]
    fn idx_and(idx: Self::Idx, m: i32) -> Self::Idx {
        std::array::from_fn(|l| idx[l] & m)
    }
    #[inline(always)]
    fn idx_eq(idx: Self::Idx, v: i32) -> u8 {
        let mut m = 0u8;
        for l in 0..W {
            m |= ((idx[l] == v) as u8) << l;
        }
        m
    }
    #[inline(always)]
    fn idx_select(m: u8, a: Self::Idx, b: Self::Idx) -> Self::Idx {
        std::array::from_fn(|l| if m >> l & 1 == 1 { a[l] } else { b[l] })
    }
    #[inline(always)]
    fn compress(idx: Self::Idx, m: u8, out: &mut [u32; W]) -> usize {
        let mut k = 0;
        for l in 0..W {
            out[k] = idx[l] as u32;
            k += (m >> l & 1) as usize;
        }
        k
    }
    #[inline(always)]
    fn splat(_: Cpu<Self>, v: f64) -> Self {
        Portable([v; W])
    }
    #[inline(always)]
    fn from_array(_: Cpu<Self>, a: [f64; W]) -> Self {
        Portable(a)
    }
    #[inline(always)]
    fn to_array(self) -> [f64; W] {
        self.0
    }
    #[inline(always)]
    unsafe fn gather(_: Cpu<Self>, base: *const f64, idx: &[i32; W]) -> Self {
        // SAFETY: the caller guarantees every index is in bounds
        Portable(std::array::from_fn(|l| unsafe {
            *base.add(idx[l] as usize)
        }))
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Portable(std::array::from_fn(|l| self.0[l] + o.0[l]))
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Portable(std::array::from_fn(|l| self.0[l] - o.0[l]))
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Portable(std::array::from_fn(|l| self.0[l] * o.0[l]))
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        Portable(std::array::from_fn(|l| self.0[l].mul_add(b.0[l], c.0[l])))
    }
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        Portable(std::array::from_fn(|l| self.0[l] / o.0[l]))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Portable(std::array::from_fn(|l| self.0[l].sqrt()))
    }
    #[inline(always)]
    fn max0(self) -> Self {
        Portable(std::array::from_fn(|l| {
            let x = self.0[l];
            if x > 0.0 { x } else { 0.0 }
        }))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> u8 {
        let mut m = 0u8;
        for l in 0..W {
            m |= ((self.0[l] < o.0[l]) as u8) << l;
        }
        m
    }
    #[inline(always)]
    fn keep(self, m: u8) -> Self {
        Portable(std::array::from_fn(|l| {
            if m >> l & 1 == 1 { self.0[l] } else { 0.0 }
        }))
    }
}

#[cfg(target_arch = "x86_64")]
pub use x86::{Avx512, IdxZ};

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{Cpu, Lanes, W};
    use std::arch::x86_64::*;

    /// One AVX-512 register (needs AVX-512F, AVX-512VL and AVX2); gathers
    /// from scalar loads, as [`super::Avx2`].
    #[derive(Clone, Copy, Debug)]
    pub struct Avx512(__m512d);

    /// The indices of [`Avx512`]: eight i32 in one 256-bit register (a
    /// type of its own, so that only [`Avx512`]'s code makes one).
    #[derive(Clone, Copy, Debug)]
    pub struct IdxZ(__m256i);

    impl Lanes for Avx512 {
        type Idx = IdxZ;
        fn available() -> bool {
            super::Impl::Avx512.available()
        }
        #[inline(always)]
        fn load_idx(_: Cpu<Self>, p: &[u32; W]) -> Self::Idx {
            // SAFETY: an unaligned load of eight u32 from `p`
            IdxZ(unsafe { _mm256_loadu_si256(p.as_ptr() as *const __m256i) })
        }
        #[inline(always)]
        fn load_idx_tail(_: Cpu<Self>, p: &[u32], fill: u32) -> Self::Idx {
            let m = ((1u32 << p.len().min(W)) - 1) as u8;
            // SAFETY: a masked load reads only the lanes of the mask, all
            // within `p`
            IdxZ(unsafe {
                _mm256_mask_loadu_epi32(_mm256_set1_epi32(fill as i32), m, p.as_ptr() as *const i32)
            })
        }
        #[inline(always)]
        fn idx_scale(idx: Self::Idx, m: i32, c: i32) -> Self::Idx {
            // SAFETY: the index value proves the CPU
            IdxZ(unsafe {
                _mm256_add_epi32(
                    _mm256_mullo_epi32(idx.0, _mm256_set1_epi32(m)),
                    _mm256_set1_epi32(c),
                )
            })
        }
        #[inline(always)]
        unsafe fn gather_at(base: *const f64, idx: Self::Idx) -> Self {
            // SAFETY: the caller guarantees every index is in bounds; the
            // index value proves the CPU
            unsafe {
                let mut a = [0i32; W];
                _mm256_storeu_si256(a.as_mut_ptr() as *mut __m256i, idx.0);
                let g = |l: usize| *base.add(a[l] as usize);
                let lo = _mm256_setr_pd(g(0), g(1), g(2), g(3));
                let hi = _mm256_setr_pd(g(4), g(5), g(6), g(7));
                Avx512(_mm512_insertf64x4::<1>(_mm512_castpd256_pd512(lo), hi))
            }
        }
        #[inline(always)]
        unsafe fn gather_i32(base: *const i32, idx: Self::Idx) -> Self::Idx {
            // SAFETY: the caller guarantees every index is in bounds; the
            // index value proves the CPU
            unsafe {
                let mut a = [0i32; W];
                _mm256_storeu_si256(a.as_mut_ptr() as *mut __m256i, idx.0);
                let g = |l: usize| *base.add(a[l] as usize);
                IdxZ(_mm256_setr_epi32(
                    g(0),
                    g(1),
                    g(2),
                    g(3),
                    g(4),
                    g(5),
                    g(6),
                    g(7),
                ))
            }
        }
        #[inline(always)]
        fn idx_and(idx: Self::Idx, m: i32) -> Self::Idx {
            // SAFETY: the index value proves the CPU
            IdxZ(unsafe { _mm256_and_si256(idx.0, _mm256_set1_epi32(m)) })
        }
        #[inline(always)]
        fn idx_eq(idx: Self::Idx, v: i32) -> u8 {
            // SAFETY: the index value proves the CPU
            unsafe {
                let e = _mm256_cmpeq_epi32(idx.0, _mm256_set1_epi32(v));
                _mm256_movemask_ps(_mm256_castsi256_ps(e)) as u8
            }
        }
        #[inline(always)]
        fn idx_select(m: u8, a: Self::Idx, b: Self::Idx) -> Self::Idx {
            // SAFETY: the index values prove the CPU
            IdxZ(unsafe {
                let bits = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
                let on =
                    _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(m as i32), bits), bits);
                _mm256_blendv_epi8(b.0, a.0, on)
            })
        }
        #[inline(always)]
        fn compress(idx: Self::Idx, m: u8, out: &mut [u32; W]) -> usize {
            // the kept lanes to the front of a 512-bit register (the upper
            // half of the 16 i32 lanes is unused), then one store
            // SAFETY: the index value proves the CPU; `out` has room for
            // eight u32
            unsafe {
                let wide = _mm512_castsi256_si512(idx.0);
                let packed = _mm512_maskz_compress_epi32(m as u16, wide);
                _mm256_storeu_si256(
                    out.as_mut_ptr() as *mut __m256i,
                    _mm512_castsi512_si256(packed),
                )
            };
            m.count_ones() as usize
        }
        #[inline(always)]
        fn splat(_: Cpu<Self>, v: f64) -> Self {
            // SAFETY: the token proves the CPU
            Avx512(unsafe { _mm512_set1_pd(v) })
        }
        #[inline(always)]
        fn from_array(_: Cpu<Self>, a: [f64; W]) -> Self {
            // SAFETY: the token proves the CPU; an unaligned load of eight
            // f64 from `a`
            Avx512(unsafe { _mm512_loadu_pd(a.as_ptr()) })
        }
        #[inline(always)]
        fn to_array(self) -> [f64; W] {
            let mut a = [0.0; W];
            // SAFETY: the value proves the CPU; an unaligned store of eight
            // f64 to `a`
            unsafe { _mm512_storeu_pd(a.as_mut_ptr(), self.0) };
            a
        }
        #[inline(always)]
        unsafe fn gather(_: Cpu<Self>, base: *const f64, idx: &[i32; W]) -> Self {
            // SAFETY: the token proves the CPU; the caller guarantees every
            // index is in bounds
            unsafe {
                let vi = IdxZ(_mm256_loadu_si256(idx.as_ptr() as *const __m256i));
                Self::gather_at(base, vi)
            }
        }
        #[inline(always)]
        fn add(self, o: Self) -> Self {
            // SAFETY: the value proves the CPU
            Avx512(unsafe { _mm512_add_pd(self.0, o.0) })
        }
        #[inline(always)]
        fn sub(self, o: Self) -> Self {
            // SAFETY: the value proves the CPU
            Avx512(unsafe { _mm512_sub_pd(self.0, o.0) })
        }
        #[inline(always)]
        fn mul(self, o: Self) -> Self {
            // SAFETY: the value proves the CPU
            Avx512(unsafe { _mm512_mul_pd(self.0, o.0) })
        }
        #[inline(always)]
        fn mul_add(self, b: Self, c: Self) -> Self {
            // SAFETY: the value proves the CPU
            Avx512(unsafe { _mm512_fmadd_pd(self.0, b.0, c.0) })
        }
        #[inline(always)]
        fn div(self, o: Self) -> Self {
            // SAFETY: the value proves the CPU
            Avx512(unsafe { _mm512_div_pd(self.0, o.0) })
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            // SAFETY: the value proves the CPU
            Avx512(unsafe { _mm512_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn max0(self) -> Self {
            // x > 0 (ordered: false for NaN) keeps x, else +0
            // SAFETY: the value proves the CPU
            Avx512(unsafe {
                let m = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, _mm512_setzero_pd());
                _mm512_maskz_mov_pd(m, self.0)
            })
        }
        #[inline(always)]
        fn lt(self, o: Self) -> u8 {
            // SAFETY: the value proves the CPU
            unsafe { _mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn keep(self, m: u8) -> Self {
            // SAFETY: the value proves the CPU
            Avx512(unsafe { _mm512_maskz_mov_pd(m, self.0) })
        }
    }
}

#[cfg(target_arch = "x86_64")]
pub use x86avx2::{Avx2, Idx2};

#[cfg(target_arch = "x86_64")]
mod x86avx2 {
    use super::{Cpu, Lanes, W};
    use std::arch::x86_64::*;

    /// Two AVX2 registers of four f64 (needs AVX2 and FMA): lanes 0–3 and
    /// 4–7. Gathers compose each register from scalar loads (addressed
    /// from [`Idx2`]'s `usize` lanes), compares give a mask by movemask.
    #[derive(Clone, Copy, Debug)]
    pub struct Avx2(__m256d, __m256d);

    /// The bits of a lane mask `m` as all-ones 64-bit lanes: lanes 0–3
    /// (`hi` false) or 4–7.
    ///
    /// # Safety
    /// The CPU must run AVX2.
    #[inline(always)]
    unsafe fn mask_pd(m: u8, hi: bool) -> __m256d {
        // SAFETY: passed on from the caller
        unsafe {
            let bits = if hi {
                _mm256_setr_epi64x(16, 32, 64, 128)
            } else {
                _mm256_setr_epi64x(1, 2, 4, 8)
            };
            let on = _mm256_cmpeq_epi64(_mm256_and_si256(_mm256_set1_epi64x(m as i64), bits), bits);
            _mm256_castsi256_pd(on)
        }
    }

    /// Entries `a[l..l + 4]` of an array of `[f64; 3]` (at `b`), one
    /// register per component, by masked 256-bit loads and a transpose.
    ///
    /// # Safety
    /// The CPU must run AVX2; every `b + 3 a[k]` must start a readable
    /// `[f64; 3]`.
    #[inline(always)]
    unsafe fn transposed3(b: *const f64, a: &[usize; W], l: usize) -> [__m256d; 3] {
        // SAFETY: passed on from the caller
        unsafe {
            let m = _mm256_setr_epi64x(-1, -1, -1, 0);
            let r0 = _mm256_maskload_pd(b.add(3 * a[l]), m);
            let r1 = _mm256_maskload_pd(b.add(3 * a[l + 1]), m);
            let r2 = _mm256_maskload_pd(b.add(3 * a[l + 2]), m);
            let r3 = _mm256_maskload_pd(b.add(3 * a[l + 3]), m);
            let t0 = _mm256_unpacklo_pd(r0, r1);
            let t1 = _mm256_unpackhi_pd(r0, r1);
            let t2 = _mm256_unpacklo_pd(r2, r3);
            let t3 = _mm256_unpackhi_pd(r2, r3);
            [
                _mm256_permute2f128_pd::<0x20>(t0, t2),
                _mm256_permute2f128_pd::<0x20>(t1, t3),
                _mm256_permute2f128_pd::<0x31>(t0, t2),
            ]
        }
    }

    /// For each lane mask, the positions of its set lanes in order, four
    /// bits per position (the rest 0): the permutation of `compress`.
    const COMPRESS: [u32; 256] = {
        let mut t = [0u32; 256];
        let mut m = 0;
        while m < 256 {
            let (mut k, mut v, mut l) = (0, 0u32, 0);
            while l < W {
                if m >> l & 1 == 1 {
                    v |= (l as u32) << (4 * k);
                    k += 1;
                }
                l += 1;
            }
            t[m] = v;
            m += 1;
        }
        t
    };

    /// The indices of [`Avx2`]: the vector (for compares, masks and
    /// `compress`) and the same entries as `usize` lanes, from which the
    /// scalar loads of a gather take their addresses. The compiler keeps
    /// whichever form a loop uses: a gather then needs no `vpextrd` per
    /// lane, and the components `3j + c` of one entry share one address
    /// register with a displacement (wrapping `usize` arithmetic is the
    /// pointer's own).
    #[derive(Clone, Copy, Debug)]
    pub struct Idx2 {
        v: __m256i,
        a: [usize; W],
    }

    impl Lanes for Avx2 {
        type Idx = Idx2;
        fn available() -> bool {
            super::Impl::Avx2.available()
        }
        #[inline(always)]
        fn load_idx(_: Cpu<Self>, p: &[u32; W]) -> Self::Idx {
            // SAFETY: the token proves the CPU; an unaligned load of eight
            // u32 from `p`
            let v = unsafe { _mm256_loadu_si256(p.as_ptr() as *const __m256i) };
            Idx2 {
                v,
                a: std::array::from_fn(|l| p[l] as usize),
            }
        }
        #[inline(always)]
        fn load_idx_tail(_: Cpu<Self>, p: &[u32], fill: u32) -> Self::Idx {
            let n = p.len().min(W) as i32;
            // SAFETY: the token proves the CPU; a masked load reads only the
            // lanes of the mask, all within `p`
            let v = unsafe {
                let on = _mm256_cmpgt_epi32(
                    _mm256_set1_epi32(n),
                    _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
                );
                let v = _mm256_maskload_epi32(p.as_ptr() as *const i32, on);
                _mm256_blendv_epi8(_mm256_set1_epi32(fill as i32), v, on)
            };
            Idx2 {
                v,
                a: std::array::from_fn(|l| p.get(l).copied().unwrap_or(fill) as usize),
            }
        }
        #[inline(always)]
        fn idx_scale(idx: Self::Idx, m: i32, c: i32) -> Self::Idx {
            // SAFETY: the index value proves the CPU
            let v = unsafe {
                _mm256_add_epi32(
                    _mm256_mullo_epi32(idx.v, _mm256_set1_epi32(m)),
                    _mm256_set1_epi32(c),
                )
            };
            Idx2 {
                v,
                a: idx
                    .a
                    .map(|j| j.wrapping_mul(m as usize).wrapping_add(c as usize)),
            }
        }
        #[inline(always)]
        unsafe fn gather_at(base: *const f64, idx: Self::Idx) -> Self {
            // SAFETY: the caller guarantees every index is in bounds; the
            // index value proves the CPU
            unsafe {
                let g = |l: usize| *base.add(idx.a[l]);
                Avx2(
                    _mm256_setr_pd(g(0), g(1), g(2), g(3)),
                    _mm256_setr_pd(g(4), g(5), g(6), g(7)),
                )
            }
        }
        #[inline(always)]
        unsafe fn gather_vec<const D: usize>(base: *const [f64; D], idx: Self::Idx) -> [Self; D] {
            if D != 3 {
                // SAFETY: passed on from the caller
                return unsafe { super::gather_components(base, idx) };
            }
            // three components of each entry by one masked 256-bit load (the
            // fourth lane neither read nor faulted), transposed four entries
            // at a time: 8 loads and 12 shuffles for the 24 scalar loads and
            // 18 inserts of three gathers, the same values. Used where it
            // measured faster (the continuity pass, x and v); in the density
            // pass, x alone, it was 5 % slower (docs/performance.md, stop 44)
            // SAFETY: the caller guarantees every index is in bounds; the
            // index value proves the CPU
            unsafe {
                let b = base as *const f64;
                let (lo, hi) = (transposed3(b, &idx.a, 0), transposed3(b, &idx.a, 4));
                std::array::from_fn(|c| Avx2(lo[c], hi[c]))
            }
        }
        #[inline(always)]
        unsafe fn gather_i32(base: *const i32, idx: Self::Idx) -> Self::Idx {
            // eight scalar loads (see `gather_at`)
            // SAFETY: the caller guarantees every index is in bounds; the
            // index value proves the CPU
            unsafe {
                let g: [i32; W] = std::array::from_fn(|l| *base.add(idx.a[l]));
                Idx2 {
                    v: _mm256_setr_epi32(g[0], g[1], g[2], g[3], g[4], g[5], g[6], g[7]),
                    a: g.map(|t| t as u32 as usize),
                }
            }
        }
        #[inline(always)]
        fn idx_and(idx: Self::Idx, m: i32) -> Self::Idx {
            Idx2 {
                // SAFETY: the index value proves the CPU
                v: unsafe { _mm256_and_si256(idx.v, _mm256_set1_epi32(m)) },
                a: idx.a.map(|j| j & m as u32 as usize),
            }
        }
        #[inline(always)]
        fn idx_eq(idx: Self::Idx, v: i32) -> u8 {
            // SAFETY: the index value proves the CPU
            unsafe {
                let e = _mm256_cmpeq_epi32(idx.v, _mm256_set1_epi32(v));
                _mm256_movemask_ps(_mm256_castsi256_ps(e)) as u8
            }
        }
        #[inline(always)]
        fn idx_select(m: u8, a: Self::Idx, b: Self::Idx) -> Self::Idx {
            // SAFETY: the index values prove the CPU
            let v = unsafe {
                let bits = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
                let on =
                    _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(m as i32), bits), bits);
                _mm256_blendv_epi8(b.v, a.v, on)
            };
            Idx2 {
                v,
                a: std::array::from_fn(|l| if m >> l & 1 == 1 { a.a[l] } else { b.a[l] }),
            }
        }
        #[inline(always)]
        fn compress(idx: Self::Idx, m: u8, out: &mut [u32; W]) -> usize {
            // the kept lanes' positions, four bits each, from a table; one
            // permute moves them to the front, one store writes them
            // SAFETY: the index value proves the CPU; `out` has room for
            // eight u32
            unsafe {
                let shifts = _mm256_setr_epi32(0, 4, 8, 12, 16, 20, 24, 28);
                let perm = _mm256_and_si256(
                    _mm256_srlv_epi32(_mm256_set1_epi32(COMPRESS[m as usize] as i32), shifts),
                    _mm256_set1_epi32(0xf),
                );
                let packed = _mm256_permutevar8x32_epi32(idx.v, perm);
                _mm256_storeu_si256(out.as_mut_ptr() as *mut __m256i, packed)
            };
            m.count_ones() as usize
        }
        #[inline(always)]
        fn splat(_: Cpu<Self>, v: f64) -> Self {
            // SAFETY: the token proves the CPU
            unsafe { Avx2(_mm256_set1_pd(v), _mm256_set1_pd(v)) }
        }
        #[inline(always)]
        fn from_array(_: Cpu<Self>, a: [f64; W]) -> Self {
            // SAFETY: the token proves the CPU; two unaligned loads of four
            // f64 within `a`
            unsafe {
                Avx2(
                    _mm256_loadu_pd(a.as_ptr()),
                    _mm256_loadu_pd(a.as_ptr().add(4)),
                )
            }
        }
        #[inline(always)]
        fn to_array(self) -> [f64; W] {
            let mut a = [0.0; W];
            // SAFETY: the value proves the CPU; two unaligned stores of four
            // f64 within `a`
            unsafe {
                _mm256_storeu_pd(a.as_mut_ptr(), self.0);
                _mm256_storeu_pd(a.as_mut_ptr().add(4), self.1);
            }
            a
        }
        #[inline(always)]
        unsafe fn gather(_: Cpu<Self>, base: *const f64, idx: &[i32; W]) -> Self {
            // SAFETY: the caller guarantees every index is in bounds; the
            // token proves the CPU
            unsafe {
                let g = |l: usize| *base.add(idx[l] as usize);
                Avx2(
                    _mm256_setr_pd(g(0), g(1), g(2), g(3)),
                    _mm256_setr_pd(g(4), g(5), g(6), g(7)),
                )
            }
        }
        #[inline(always)]
        fn add(self, o: Self) -> Self {
            // SAFETY: the value proves the CPU
            unsafe { Avx2(_mm256_add_pd(self.0, o.0), _mm256_add_pd(self.1, o.1)) }
        }
        #[inline(always)]
        fn sub(self, o: Self) -> Self {
            // SAFETY: the value proves the CPU
            unsafe { Avx2(_mm256_sub_pd(self.0, o.0), _mm256_sub_pd(self.1, o.1)) }
        }
        #[inline(always)]
        fn mul(self, o: Self) -> Self {
            // SAFETY: the value proves the CPU
            unsafe { Avx2(_mm256_mul_pd(self.0, o.0), _mm256_mul_pd(self.1, o.1)) }
        }
        #[inline(always)]
        fn mul_add(self, b: Self, c: Self) -> Self {
            // SAFETY: the value proves the CPU
            unsafe {
                Avx2(
                    _mm256_fmadd_pd(self.0, b.0, c.0),
                    _mm256_fmadd_pd(self.1, b.1, c.1),
                )
            }
        }
        #[inline(always)]
        fn div(self, o: Self) -> Self {
            // SAFETY: the value proves the CPU
            unsafe { Avx2(_mm256_div_pd(self.0, o.0), _mm256_div_pd(self.1, o.1)) }
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            // SAFETY: the value proves the CPU
            unsafe { Avx2(_mm256_sqrt_pd(self.0), _mm256_sqrt_pd(self.1)) }
        }
        #[inline(always)]
        fn max0(self) -> Self {
            // x > 0 (ordered: false for NaN) keeps x, else +0
            // SAFETY: the value proves the CPU
            unsafe {
                let z = _mm256_setzero_pd();
                Avx2(
                    _mm256_and_pd(_mm256_cmp_pd::<_CMP_GT_OQ>(self.0, z), self.0),
                    _mm256_and_pd(_mm256_cmp_pd::<_CMP_GT_OQ>(self.1, z), self.1),
                )
            }
        }
        #[inline(always)]
        fn lt(self, o: Self) -> u8 {
            // SAFETY: the value proves the CPU
            unsafe {
                let lo = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(self.0, o.0));
                let hi = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(self.1, o.1));
                (lo | hi << 4) as u8
            }
        }
        #[inline(always)]
        fn keep(self, m: u8) -> Self {
            // SAFETY: the value proves the CPU
            unsafe {
                Avx2(
                    _mm256_and_pd(mask_pd(m, false), self.0),
                    _mm256_and_pd(mask_pd(m, true), self.1),
                )
            }
        }
    }
}

/// The separations `x_i − x_j` of the eight neighbours `idx` from `xi` (`x`
/// a `[f64; D]` array at `base`) and their squared lengths, summed with
/// fused multiply-adds (the colour and curvature sums).
///
/// # Safety
/// Every `base + idx[l] D + c` must be a readable f64.
#[inline(always)]
pub unsafe fn separations<V: Lanes, const D: usize>(
    cpu: Cpu<V>,
    xi: &[f64; D],
    base: *const f64,
    idx: V::Idx,
) -> ([V; D], V) {
    let mut d = [cpu.splat(0.0); D];
    let mut r2 = cpu.splat(0.0);
    for c in 0..D {
        let ic = V::idx_scale(idx, D as i32, c as i32);
        // SAFETY: passed on from the caller
        d[c] = cpu.splat(xi[c]).sub(unsafe { V::gather_at(base, ic) });
        r2 = d[c].mul_add(d[c], r2);
    }
    (d, r2)
}

/// The squared distances of the eight neighbours `idx` from `xi`, with
/// separate products and sums (the density loops).
///
/// # Safety
/// As [`separations`].
#[inline(always)]
pub unsafe fn distances2<V: Lanes, const D: usize>(
    cpu: Cpu<V>,
    xi: &[f64; D],
    base: *const f64,
    idx: V::Idx,
) -> V {
    let mut r2 = cpu.splat(0.0);
    for c in 0..D {
        let ic = V::idx_scale(idx, D as i32, c as i32);
        // SAFETY: passed on from the caller
        let d = cpu.splat(xi[c]).sub(unsafe { V::gather_at(base, ic) });
        r2 = r2.add(d.mul(d));
    }
    r2
}

/// Which [`Lanes`] type the loops use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Impl {
    /// [`Portable`] lanes compiled for the build's baseline CPU. On x86-64
    /// without FMA its [`Lanes::mul_add`] is libm's `fma` (correctly
    /// rounded, so the same bits, but a call per lane).
    Portable,
    /// [`Portable`] lanes compiled for AVX2 and FMA (x86-64 only): the
    /// same source and bits, `mul_add` one instruction.
    Fma,
    /// [`Avx2`]: two 256-bit registers, gathers from scalar loads (x86-64
    /// with AVX2 and FMA).
    Avx2,
    Avx512,
}

impl Impl {
    /// Every implementation, [`Impl::Portable`] first.
    const ALL: [Impl; 4] = [Impl::Portable, Impl::Fma, Impl::Avx2, Impl::Avx512];

    /// The implementation of this run: [`Impl::Avx512`] when the CPU has
    /// AVX-512F, AVX-512VL and AVX2, else [`Impl::Avx2`] when it has AVX2
    /// and FMA, else [`Impl::Portable`]. `DROPSPH_LANES` (one of
    /// [`Impl::name`]'s names, e.g. `portable`, `avx2`, `avx512`) forces one;
    /// a name this CPU cannot run stops the program with a message.
    /// `DROPSPH_NO_SIMD` set (the older switch) means `portable+fma`. Read
    /// once.
    pub fn chosen() -> Impl {
        static CHOICE: std::sync::OnceLock<Impl> = std::sync::OnceLock::new();
        *CHOICE.get_or_init(|| match Impl::requested() {
            Ok(Some(i)) => i,
            Ok(None) => Impl::best(),
            Err(e) => {
                eprintln!("error: {e}");
                std::process::exit(2)
            }
        })
    }

    /// The fastest implementation this CPU runs.
    pub fn best() -> Impl {
        Impl::ALL
            .into_iter()
            .rev()
            .find(|i| i.available())
            .unwrap_or(Impl::Portable)
    }

    /// The implementation `DROPSPH_LANES` (or `DROPSPH_NO_SIMD`) asks for,
    /// None when neither is set; an error names the variable and what this
    /// CPU can run.
    pub fn requested() -> Result<Option<Impl>, String> {
        if let Some(v) = std::env::var_os("DROPSPH_LANES") {
            let v = v.to_string_lossy().to_string();
            let found = Impl::ALL
                .into_iter()
                .find(|i| i.name() == v || (v == "fma" && *i == Impl::Fma));
            let names = || {
                Impl::all_available()
                    .iter()
                    .map(|i| i.name())
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            return match found {
                Some(i) if i.available() => Ok(Some(i)),
                Some(i) => Err(format!(
                    "DROPSPH_LANES={v}: this CPU cannot run the {} lanes (it can: {})",
                    i.name(),
                    names()
                )),
                None => Err(format!(
                    "DROPSPH_LANES={v}: unknown lanes (this CPU can run: {})",
                    names()
                )),
            };
        }
        if std::env::var_os("DROPSPH_NO_SIMD").is_some() && Impl::Fma.available() {
            return Ok(Some(Impl::Fma));
        }
        Ok(None)
    }

    /// Every implementation this CPU can run, [`Impl::Portable`] first.
    pub fn all_available() -> Vec<Impl> {
        Impl::ALL.into_iter().filter(|i| i.available()).collect()
    }

    /// Whether this CPU can run it.
    pub fn available(self) -> bool {
        match self {
            Impl::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Impl::Fma | Impl::Avx2 => {
                std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
            }
            #[cfg(not(target_arch = "x86_64"))]
            Impl::Fma | Impl::Avx2 => false,
            #[cfg(target_arch = "x86_64")]
            Impl::Avx512 => {
                std::is_x86_feature_detected!("avx512f")
                    && std::is_x86_feature_detected!("avx512vl")
                    && std::is_x86_feature_detected!("avx2")
                    && std::is_x86_feature_detected!("popcnt")
            }
            #[cfg(not(target_arch = "x86_64"))]
            Impl::Avx512 => false,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Impl::Portable => "portable",
            Impl::Fma => "portable+fma",
            Impl::Avx2 => "avx2",
            Impl::Avx512 => "avx512",
        }
    }
}

/// Defines `$name(lanes, args…)`, which runs the lane-generic
/// `$inner::<V, …>(cpu, args…)` with the [`Lanes`] type of `lanes` and its
/// [`Cpu`] token, each compiled for its CPU features (a generic function
/// is compiled for the caller's features, so each implementation needs its
/// own `#[target_feature]` entry point; this macro writes them once for
/// every kernel):
///
/// ```ignore
/// lane_dispatch!(unsafe fn kernel_sum_with[const D: usize](k: &Kernel, …) -> f64
///     = kernel_sum[D]);
/// ```
///
/// # Safety
/// The generated function is `unsafe` with the contract of `$inner`, and
/// `lanes` must be [`Impl::available`] (this is where the token is vouched
/// for).
#[macro_export]
macro_rules! lane_dispatch {
    ($vis:vis unsafe fn $name:ident [$($gen:tt)*] ($($arg:ident : $ty:ty),* $(,)?) -> $ret:ty
        = $inner:ident [$($garg:tt)*]) => {
        #[inline(always)]
        $vis unsafe fn $name<$($gen)*>(lanes: $crate::simd::Impl, $($arg: $ty),*) -> $ret {
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx512f,avx512vl,avx2,popcnt")]
            unsafe fn avx512<$($gen)*>($($arg: $ty),*) -> $ret {
                // SAFETY: passed on from the caller (the CPU runs AVX-512)
                unsafe {
                    let cpu = $crate::simd::Cpu::<$crate::simd::Avx512>::new_unchecked();
                    $inner::<$crate::simd::Avx512, $($garg)*>(cpu, $($arg),*)
                }
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn avx2<$($gen)*>($($arg: $ty),*) -> $ret {
                // SAFETY: passed on from the caller (the CPU runs AVX2)
                unsafe {
                    let cpu = $crate::simd::Cpu::<$crate::simd::Avx2>::new_unchecked();
                    $inner::<$crate::simd::Avx2, $($garg)*>(cpu, $($arg),*)
                }
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn fma<$($gen)*>($($arg: $ty),*) -> $ret {
                // SAFETY: portable lanes run everywhere; the rest is passed
                // on from the caller
                unsafe {
                    let cpu = $crate::simd::Cpu::<$crate::simd::Portable>::new_unchecked();
                    $inner::<$crate::simd::Portable, $($garg)*>(cpu, $($arg),*)
                }
            }
            // SAFETY: the caller's CPU runs `lanes` and the contract of
            // `$inner` holds
            unsafe {
                match lanes {
                    #[cfg(target_arch = "x86_64")]
                    $crate::simd::Impl::Avx512 => avx512::<$($garg)*>($($arg),*),
                    #[cfg(target_arch = "x86_64")]
                    $crate::simd::Impl::Avx2 => avx2::<$($garg)*>($($arg),*),
                    #[cfg(target_arch = "x86_64")]
                    $crate::simd::Impl::Fma => fma::<$($garg)*>($($arg),*),
                    _ => {
                        let cpu = $crate::simd::Cpu::<$crate::simd::Portable>::new_unchecked();
                        $inner::<$crate::simd::Portable, $($garg)*>(cpu, $($arg),*)
                    }
                }
            }
        }
    };
}

/// Runs `$body` with `$idx` (the entries as a `V::Idx` of the token
/// `$cpu: Cpu<V>`) and `$valid: u8` bound for every block of [`W`]
/// entries of `$list`, in list order: every full block read in place with
/// `valid = 0xff`, then the short last block (if any) by
/// [`Cpu::load_idx_tail`], `$fill` in the lanes past the end, with the
/// mask of its real lanes.
///
/// A macro, not a function taking a closure: a closure is not inlined into
/// a generic helper compiled without the caller's target features. The
/// full blocks' body is compiled with its mask known and the short last
/// block read by a masked load, so no call sits among the loop's lane sums
/// and they stay in registers (measurements: `docs/performance.md`).
#[macro_export]
macro_rules! for_blocks {
    ($cpu:expr, $list:expr, $fill:expr, |$idx:ident, $valid:ident| $body:block) => {{
        let cpu = $cpu;
        let list: &[u32] = $list;
        let full = list.len() - list.len() % $crate::simd::W;
        let (head, tail) = list.split_at(full);
        for blk in head.chunks_exact($crate::simd::W) {
            let $idx = cpu.load_idx(blk.try_into().expect("a block of W entries"));
            let $valid: u8 = 0xff;
            $body
        }
        if !tail.is_empty() {
            let $idx = cpu.load_idx_tail(tail, $fill);
            let $valid: u8 = (1u8 << tail.len()) - 1;
            $body
        }
    }};
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The blocks of lists of every length up to 3 W + 1: entries in list
    /// order, the fill past the end, the mask of the real lanes.
    #[test]
    fn blocks_cover_the_list_with_the_fill_past_its_end() {
        let list: Vec<u32> = (0..(3 * W as u32 + 1)).map(|k| 1000 + 7 * k).collect();
        for lanes in Impl::all_available() {
            for n in 0..=list.len() {
                let l = &list[..n];
                // SAFETY: `lanes` is available
                let got = unsafe {
                    match lanes {
                        #[cfg(target_arch = "x86_64")]
                        Impl::Avx512 => blocks_avx512(l),
                        #[cfg(target_arch = "x86_64")]
                        Impl::Avx2 => blocks_avx2(l),
                        _ => blocks::<Portable>(Cpu::detect().unwrap(), l),
                    }
                };
                let mut want = Vec::new();
                for (b, blk) in l.chunks(W).enumerate() {
                    for k in 0..W {
                        let e = blk.get(k).copied().unwrap_or(99);
                        want.push((b, e, k < blk.len()));
                    }
                }
                assert_eq!(got, want, "{} entries, {}", n, lanes.name());
            }
        }
    }

    fn blocks<V: Lanes>(cpu: Cpu<V>, l: &[u32]) -> Vec<(usize, u32, bool)> {
        let mut out = Vec::new();
        let mut b = 0;
        crate::for_blocks!(cpu, l, 99, |idx, valid| {
            let mut o = [0u32; W];
            V::compress(idx, 0xff, &mut o);
            for (k, &e) in o.iter().enumerate() {
                out.push((b, e, valid >> k & 1 == 1));
            }
            b += 1;
        });
        assert_eq!(b, l.len().div_ceil(W));
        out
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512vl,avx2,popcnt")]
    unsafe fn blocks_avx512(l: &[u32]) -> Vec<(usize, u32, bool)> {
        blocks::<Avx512>(Cpu::detect().unwrap(), l)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn blocks_avx2(l: &[u32]) -> Vec<(usize, u32, bool)> {
        blocks::<Avx2>(Cpu::detect().unwrap(), l)
    }

    /// Every operation, on awkward values, lane by lane: the AVX-512 and AVX2 types
    /// (where the CPU has it) gives the same bits as the portable one.
    #[test]
    fn implementations_agree_bit_for_bit() {
        let a = [1.0, -2.5, 0.0, -0.0, 3e-300, 7.0, f64::NAN, 1e300];
        let b = [3.0, 0.1, -0.0, 2.0, 1e-10, -7.0, 1.0, 1e-300];
        let base: Vec<f64> = (0..40).map(|k| (k as f64).sqrt() - 2.0).collect();
        let idx = [3, 0, 39, 7, 7, 12, 1, 20];
        let run = |f: &dyn Fn() -> Vec<u64>| f();
        let cpu = Cpu::<Portable>::detect().unwrap();
        let portable = run(&|| ops(cpu, a, b, &base, &idx));
        assert_eq!(portable.len(), 8 * 14 + 3 + 3 + 12 + 1 + 8 + 5 * 8);
        // a few values by hand
        let p = cpu.from_array(a);
        assert_eq!(p.max0().to_array()[3].to_bits(), 0.0f64.to_bits());
        assert_eq!(p.max0().to_array()[6].to_bits(), 0.0f64.to_bits());
        // SAFETY: the indices are within `base`
        let g = unsafe { Portable::gather(cpu, base.as_ptr(), &idx) };
        assert_eq!(g.to_array()[2], base[39]);
        #[cfg(target_arch = "x86_64")]
        if let Some(cpu) = Cpu::<Avx512>::detect() {
            let simd = run(&|| ops(cpu, a, b, &base, &idx));
            assert_eq!(portable, simd);
        }
        #[cfg(target_arch = "x86_64")]
        if let Some(cpu) = Cpu::<Avx2>::detect() {
            let simd = run(&|| ops(cpu, a, b, &base, &idx));
            assert_eq!(portable, simd, "avx2");
        }
        assert!(Cpu::<Portable>::detect().is_some());
    }

    fn ops<V: Lanes>(
        cpu: Cpu<V>,
        a: [f64; W],
        b: [f64; W],
        base: &[f64],
        idx: &[i32; W],
    ) -> Vec<u64> {
        let uidx: [u32; W] = std::array::from_fn(|l| idx[l] as u32 / 2);
        {
            let (x, y) = (cpu.from_array(a), cpu.from_array(b));
            let mut out = Vec::new();
            for v in [
                x.add(y),
                x.sub(y),
                x.mul(y),
                x.div(y),
                x.sqrt(),
                x.max0(),
                x.keep(0b1010_0110),
                cpu.splat(-0.0),
                // SAFETY: the indices are within `base`
                unsafe { V::gather(cpu, base.as_ptr(), idx) },
                // SAFETY: as above (2 (idx / 2) + 1 < 40)
                unsafe { V::gather_at(base.as_ptr(), V::idx_scale(cpu.load_idx(&uidx), 2, 1)) },
                x.mul(y).add(x).sqrt().max0(),
                y.div(x).sub(y),
                x.mul_add(y, cpu.splat(1e-17)),
                y.mul_add(y, x),
            ] {
                // a NaN's sign and payload are not specified (the compiler
                // folds constants to +NaN, x86 makes −NaN): any NaN is one
                out.extend(
                    v.to_array()
                        .iter()
                        .map(|f| if f.is_nan() { 1 } else { f.to_bits() }),
                );
            }
            out.push(x.lt(y) as u64);
            // whole [f64; 3] and [f64; 2] entries, the last entry (19) too:
            // the values of one gather per component
            let v3: Vec<[f64; 3]> = (0..20)
                .map(|k| [base[k], base[k + 7], base[k + 13]])
                .collect();
            let v2: Vec<[f64; 2]> = (0..20).map(|k| [base[k + 3], base[k + 11]]).collect();
            let iv = cpu.load_idx(&uidx);
            // SAFETY: the indices (below 20) are within both arrays
            let (g3, g2) = unsafe {
                (
                    V::gather_vec(v3.as_ptr(), iv),
                    V::gather_vec(v2.as_ptr(), iv),
                )
            };
            for (c, g) in g3.iter().chain(g2.iter()).enumerate() {
                let (m, b, c) = if c < 3 {
                    (3, v3.as_ptr() as *const f64, c)
                } else {
                    (2, v2.as_ptr() as *const f64, c - 3)
                };
                // SAFETY: as above
                let want = unsafe { V::gather_at(b, V::idx_scale(iv, m, c as i32)) };
                assert_eq!(
                    g.to_array().map(f64::to_bits),
                    want.to_array().map(f64::to_bits)
                );
                out.extend(g.to_array().map(f64::to_bits));
            }
            let tags: Vec<i32> = (0..40).map(|k| k * 7 % 5).collect();
            // SAFETY: the indices are within `tags`
            let g = unsafe { V::gather_i32(tags.as_ptr(), iv) };
            for m in [0u8, 0xff, 0b1011_0010] {
                let mut o = [0u32; W];
                let k = V::compress(g, m, &mut o);
                out.push(k as u64);
                out.extend(o[..k].iter().map(|&v| v as u64));
            }
            out.push(V::idx_eq(V::idx_and(g, 3), 1) as u64);
            let mut o = [0u32; W];
            V::compress(V::idx_select(0b0110_1001, g, iv), 0xff, &mut o);
            out.extend(o.iter().map(|&v| v as u64));
            let bits = |f: f64| if f.is_nan() { 1 } else { f.to_bits() };
            out.push(bits(x.sum()));
            out.push(bits(y.sum()));
            out
        }
    }
}
