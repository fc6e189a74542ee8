//! The outputs of a chunk of steps: one register-blocked product of the buffered states
//! and the output weights, the feedthrough added before each block is stored
//! ([`chunk_outputs`], and [`chunk_outputs_fma`] with intrinsics), in any lane format
//! ([`Simd`]: the AVX2 or AVX-512 vector of each and its reductions); in the
//! sixteen-lane format the stresses as outer products instead ([`outer_stresses`]).

use super::arith::{madd_lanes, Fused, Madd, Plain};
use super::lanes::{
    block_start, F32x16, F32x8, F64x4, F64x8, Lane, Lanes, Scalar, Weights, CHUNK, QUAD,
};
use crate::excitation::INPUTS;
use crate::reduced::layout::OUT_STRESS;

/// Steps the output product takes together: every block of them (their states stay in
/// L1 while the weights stream past).
const PRODUCT_STEPS: usize = 12;
/// Steps of one register block of the stress quads (times [`QUAD`] outputs: 3 x 4
/// accumulators of 4 lanes, twelve 4-wide registers).
pub(super) const STEP_BLOCK: usize = 3;
/// The accelerations' block, the outputs before `OUT_STRESS` (cabin and frame): 2 x 6
/// accumulators, or the cabin alone over [`PRODUCT_STEPS`] steps where the observer
/// does not read the frame (a sweep's metrics do not).
const PAIR: usize = 2;
const PAIR_STEPS: usize = 6;
const _: () = assert!(
    CHUNK.is_multiple_of(PRODUCT_STEPS)
        && PRODUCT_STEPS.is_multiple_of(PAIR_STEPS)
        && PRODUCT_STEPS.is_multiple_of(STEP_BLOCK)
        && OUT_STRESS == PAIR
);

/// The output product of the two kernels: [`chunk_outputs`], which the fused one
/// computes with intrinsics ([`chunk_outputs_fma`]), the same operations in the same
/// order but for the stresses of the outer-product format ([`Lane::OUTER`]).
pub(super) trait Product: Madd {
    /// The outputs of a chunk ([`chunk_outputs`]).
    #[inline(always)]
    fn chunk_outputs<T: Simd>(
        lanes: &Lanes<T>,
        x: &[T::Group],
        u: &[[f64; INPUTS]],
        want: (Wanted, usize),
        y: &mut [f64],
    ) where
        Self: Sized,
    {
        chunk_outputs::<Self, T>(lanes, x, u, want, y)
    }
}

impl Product for Plain {}

impl Product for Fused {
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn chunk_outputs<T: Simd>(
        lanes: &Lanes<T>,
        x: &[T::Group],
        u: &[[f64; INPUTS]],
        want: (Wanted, usize),
        y: &mut [f64],
    ) {
        // SAFETY: `Fused` is only used by `run_fma` and `run_avx512`, which run only
        // where the CPU has AVX2 and FMA, and AVX-512F for the AVX-512 formats
        // (`Kernel::available`); this is inlined into them.
        unsafe { chunk_outputs_fma::<T>(lanes, x, u, want, y) }
    }
}

/// Which outputs of a chunk the observer reads (see [`Observer::needs_all_outputs`] and
/// [`Observer::needs_frame`]); the cabin acceleration always.
#[derive(Debug, Clone, Copy)]
pub(super) struct Wanted {
    pub(super) stresses: bool,
    pub(super) frame: bool,
}

/// The wanted outputs of the chunk's steps `0..n` (rounded up to [`PRODUCT_STEPS`];
/// the others hold stale values): `y[t * ystride + k]` for step t of the chunk, from the
/// states at t + 1 in the chunk buffer `x` and the inputs `u[t]` at the same time (the
/// feedthrough [`Lanes::d`]). Twelve steps at a time, every block of them. Each
/// accumulator sums one output at one step lane-wise over the groups (whole-vector loads
/// of weights and states, no broadcasts); the four lanes are added at the end, then the
/// feedthrough of each active input in input order, before the block is stored (a
/// separate pass over the stored outputs cost about a sixth of the product). Each
/// output's sum is the same whatever block computes it.
#[inline(always)]
pub(super) fn chunk_outputs<A: Madd, T: Lane>(
    lanes: &Lanes<T>,
    x: &[T::Group],
    u: &[[f64; INPUTS]],
    (want, n): (Wanted, usize),
    y: &mut [f64],
) {
    let (groups, ys) = (lanes.groups(), lanes.ystride);
    let quads = if want.stresses { lanes.stress_quads } else { 0 };
    let block = |b: usize| {
        let first = block_start(b);
        (
            Block::<T> {
                w: &lanes.w[b * groups..(b + 1) * groups],
                d: &lanes.d[first..],
                inputs: &lanes.inputs,
                stride: ys,
            },
            first,
        )
    };
    for t0 in (0..n.div_ceil(PRODUCT_STEPS)).map(|b| b * PRODUCT_STEPS) {
        let (head, _) = block(0);
        if want.frame {
            for t in (t0..t0 + PRODUCT_STEPS).step_by(PAIR_STEPS) {
                head.run::<A, PAIR_STEPS, PAIR>(x, &u[t..], t, &mut y[t * ys..]);
            }
        } else {
            head.run::<A, PRODUCT_STEPS, 1>(x, &u[t0..], t0, &mut y[t0 * ys..]);
        }
        for q in 0..quads {
            let (b, first) = block(1 + q);
            for t in (t0..t0 + PRODUCT_STEPS).step_by(STEP_BLOCK) {
                b.run::<A, STEP_BLOCK, QUAD>(x, &u[t..], t, &mut y[t * ys + first..]);
            }
        }
    }
}

/// One register block of [`chunk_outputs`]: a block's weights `w` (by group), its
/// feedthrough `d` (from the block's first output, a row of `stride` per active input).
struct Block<'a, T: Lane> {
    pub(super) w: &'a [Weights<T::Group>],
    pub(super) d: &'a [f64],
    pub(super) inputs: &'a [usize],
    pub(super) stride: usize,
}

impl<T: Lane> Block<'_, T> {
    /// The first K outputs of the block at the chunk's steps t0..t0 + S (inputs `u` from
    /// step t0), into `y[t * stride + k]` (t, k from 0): sums in `T`, the lanes' sum
    /// widened to f64 before the feedthrough.
    #[inline(always)]
    pub(super) fn run<A: Madd, const S: usize, const K: usize>(
        &self,
        x: &[T::Group],
        u: &[[f64; INPUTS]],
        t0: usize,
        y: &mut [f64],
    ) {
        let stride = self.stride;
        let mut acc = [[T::Group::default(); K]; S];
        for (g, w) in self.w.iter().enumerate() {
            let at = g * (CHUNK + 1) + 1 + t0;
            for (a, xt) in acc.iter_mut().zip(&x[at..at + S]) {
                for (ak, wk) in a.iter_mut().zip(&w[..K]) {
                    *ak = madd_lanes::<A, T>(wk, xt, ak);
                }
            }
        }
        for ((t, a), ut) in acc.iter().enumerate().zip(u) {
            for (k, (yk, ak)) in y[t * stride..t * stride + K].iter_mut().zip(a).enumerate() {
                let mut v = T::sum(ak).to_f64();
                for (m, &i) in self.inputs.iter().enumerate() {
                    v = A::madd(self.d[m * stride + k], ut[i], v);
                }
                *yk = v;
            }
        }
    }
}

/// The lane formats' vectors for [`block_fma`]: load, fused multiply-add, and the
/// reductions of one, two or four accumulators to outputs (the lanes' sum in the order of
/// [`Lane::sum`], widened to f64, plus the feedthrough).
pub(super) trait Simd: Lane {
    #[cfg(target_arch = "x86_64")]
    type V: Copy;
    /// # Safety
    /// AVX2 + FMA, and AVX-512F for the AVX-512 formats (all the methods).
    #[cfg(target_arch = "x86_64")]
    unsafe fn zero() -> Self::V;
    /// # Safety
    /// `p` points at a whole group.
    #[cfg(target_arch = "x86_64")]
    unsafe fn load(p: *const Self::S) -> Self::V;
    #[cfg(target_arch = "x86_64")]
    unsafe fn fmadd(a: Self::V, b: Self::V, c: Self::V) -> Self::V;
    /// The sums of four accumulators, widened to f64 lane k for accumulator k.
    #[cfg(target_arch = "x86_64")]
    unsafe fn sum4(a: [Self::V; 4]) -> std::arch::x86_64::__m256d;
    /// The sums of two accumulators, widened to f64.
    #[cfg(target_arch = "x86_64")]
    unsafe fn sum2(a: [Self::V; 2]) -> std::arch::x86_64::__m128d;
    /// The sum of one accumulator, widened to f64.
    #[cfg(target_arch = "x86_64")]
    unsafe fn sum1(a: Self::V) -> f64;
    /// The stresses that fill whole vectors as outer products ([`outer_stresses`]),
    /// where the format takes them ([`Lane::OUTER`]); the other formats have none and
    /// run every stress quad as lane sums.
    ///
    /// # Safety
    /// As [`chunk_outputs_m`], which checked the bounds.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn outer_stresses<const M: usize>(
        _lanes: &Lanes<Self>,
        _x: *const Self::S,
        _t0: usize,
        _f: &Feed<M>,
        _y: *mut f64,
    ) {
    }
}

/// Eight f64 outputs `a` plus their feedthrough (see [`OuterBlock::run`]), stored at `y`.
///
/// # Safety
/// AVX-512F; eight values of `f.d` (per input) and of `y` in bounds.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn store8<const M: usize>(a: std::arch::x86_64::__m512d, f: &Feed<M>, y: *mut f64) {
    use std::arch::x86_64::*;
    let mut v = a;
    for (m, &i) in f.inputs.iter().enumerate() {
        let d = _mm512_loadu_pd(f.d.add(m * f.stride));
        v = _mm512_fmadd_pd(d, _mm512_set1_pd(*f.u.add(i)), v);
    }
    _mm512_storeu_pd(y, v);
}

#[cfg(target_arch = "x86_64")]
impl Simd for F64x4 {
    type V = std::arch::x86_64::__m256d;
    #[inline(always)]
    unsafe fn zero() -> Self::V {
        std::arch::x86_64::_mm256_setzero_pd()
    }
    #[inline(always)]
    unsafe fn load(p: *const f64) -> Self::V {
        std::arch::x86_64::_mm256_loadu_pd(p)
    }
    #[inline(always)]
    unsafe fn fmadd(a: Self::V, b: Self::V, c: Self::V) -> Self::V {
        std::arch::x86_64::_mm256_fmadd_pd(a, b, c)
    }
    #[inline(always)]
    unsafe fn sum4([a0, a1, a2, a3]: [Self::V; 4]) -> std::arch::x86_64::__m256d {
        use std::arch::x86_64::*;
        // [a0_0 + a0_1, a1_0 + a1_1, a0_2 + a0_3, a1_2 + a1_3] and the same of a2, a3:
        // the halves added give (a_k0 + a_k1) + (a_k2 + a_k3), as the portable sum.
        let h01 = _mm256_hadd_pd(a0, a1);
        let h23 = _mm256_hadd_pd(a2, a3);
        let lo = _mm256_permute2f128_pd::<0x20>(h01, h23);
        let hi = _mm256_permute2f128_pd::<0x31>(h01, h23);
        _mm256_add_pd(lo, hi)
    }
    #[inline(always)]
    unsafe fn sum2([a0, a1]: [Self::V; 2]) -> std::arch::x86_64::__m128d {
        use std::arch::x86_64::*;
        let h = _mm256_hadd_pd(a0, a1);
        _mm_add_pd(_mm256_castpd256_pd128(h), _mm256_extractf128_pd::<1>(h))
    }
    #[inline(always)]
    unsafe fn sum1(a0: Self::V) -> f64 {
        use std::arch::x86_64::*;
        let h = _mm256_hadd_pd(a0, a0);
        _mm_cvtsd_f64(_mm_add_pd(
            _mm256_castpd256_pd128(h),
            _mm256_extractf128_pd::<1>(h),
        ))
    }
}

#[cfg(target_arch = "x86_64")]
impl Simd for F32x8 {
    type V = std::arch::x86_64::__m256;
    #[inline(always)]
    unsafe fn zero() -> Self::V {
        std::arch::x86_64::_mm256_setzero_ps()
    }
    #[inline(always)]
    unsafe fn load(p: *const f32) -> Self::V {
        std::arch::x86_64::_mm256_loadu_ps(p)
    }
    #[inline(always)]
    unsafe fn fmadd(a: Self::V, b: Self::V, c: Self::V) -> Self::V {
        std::arch::x86_64::_mm256_fmadd_ps(a, b, c)
    }
    #[inline(always)]
    unsafe fn sum4([a0, a1, a2, a3]: [Self::V; 4]) -> std::arch::x86_64::__m256d {
        use std::arch::x86_64::*;
        // Two horizontal adds give lane k = (a_k0 + a_k1) + (a_k2 + a_k3) in the low half
        // and the same of lanes 4..8 in the high one: their sum is `Lane::sum`.
        let h = _mm256_hadd_ps(_mm256_hadd_ps(a0, a1), _mm256_hadd_ps(a2, a3));
        let s = _mm_add_ps(_mm256_castps256_ps128(h), _mm256_extractf128_ps::<1>(h));
        _mm256_cvtps_pd(s)
    }
    #[inline(always)]
    unsafe fn sum2([a0, a1]: [Self::V; 2]) -> std::arch::x86_64::__m128d {
        use std::arch::x86_64::*;
        let h01 = _mm256_hadd_ps(a0, a1);
        let h = _mm256_hadd_ps(h01, h01);
        let s = _mm_add_ps(_mm256_castps256_ps128(h), _mm256_extractf128_ps::<1>(h));
        _mm_cvtps_pd(s)
    }
    #[inline(always)]
    unsafe fn sum1(a0: Self::V) -> f64 {
        use std::arch::x86_64::*;
        let h0 = _mm256_hadd_ps(a0, a0);
        let h = _mm256_hadd_ps(h0, h0);
        let s = _mm_add_ps(_mm256_castps256_ps128(h), _mm256_extractf128_ps::<1>(h));
        _mm_cvtss_f32(s) as f64
    }
}

/// The AVX-512 formats reduce each accumulator to an AVX2 vector first (its two halves
/// added, as [`Lane::sum`] does) and then as the AVX2 format of their scalar.
#[cfg(target_arch = "x86_64")]
impl Simd for F64x8 {
    type V = std::arch::x86_64::__m512d;
    #[inline(always)]
    unsafe fn zero() -> Self::V {
        std::arch::x86_64::_mm512_setzero_pd()
    }
    #[inline(always)]
    unsafe fn load(p: *const f64) -> Self::V {
        std::arch::x86_64::_mm512_loadu_pd(p)
    }
    #[inline(always)]
    unsafe fn fmadd(a: Self::V, b: Self::V, c: Self::V) -> Self::V {
        std::arch::x86_64::_mm512_fmadd_pd(a, b, c)
    }
    #[inline(always)]
    unsafe fn sum4([a0, a1, a2, a3]: [Self::V; 4]) -> std::arch::x86_64::__m256d {
        use std::arch::x86_64::*;
        // The additions of `Lane::sum`, in its order, four accumulators at a time (a fold
        // of each to an AVX2 vector and then `F64x4::sum4` did the same additions in five
        // more instructions). Halves: [a0 lane(0..4), a1 lane(0..4)], lane(l) = a[l] + a[l + 4].
        let halves = |a: __m512d, b: __m512d| {
            _mm512_add_pd(
                _mm512_shuffle_f64x2::<0x44>(a, b),
                _mm512_shuffle_f64x2::<0xEE>(a, b),
            )
        };
        let (v01, v23) = (halves(a0, a1), halves(a2, a3));
        // Pairs lane(0) + lane(1), lane(2) + lane(3): [a0 p0, a2 p0, a0 p2, a2 p2, a1 p0,
        // a3 p0, a1 p2, a3 p2].
        let w = _mm512_add_pd(_mm512_unpacklo_pd(v01, v23), _mm512_unpackhi_pd(v01, v23));
        // p0 + p2, the 128-bit halves of each 256-bit half swapped: a0, a2 at 0, 1 and a1,
        // a3 at 4, 5.
        let s = _mm512_add_pd(w, _mm512_shuffle_f64x2::<0xB1>(w, w));
        let r = _mm512_permutexvar_pd(_mm512_set_epi64(0, 0, 0, 0, 5, 1, 4, 0), s);
        _mm512_castpd512_pd256(r)
    }
    #[inline(always)]
    unsafe fn sum2(a: [Self::V; 2]) -> std::arch::x86_64::__m128d {
        F64x4::sum2([fold_pd(a[0]), fold_pd(a[1])])
    }
    #[inline(always)]
    unsafe fn sum1(a: Self::V) -> f64 {
        F64x4::sum1(fold_pd(a))
    }
}

#[cfg(target_arch = "x86_64")]
impl Simd for F32x16 {
    type V = std::arch::x86_64::__m512;
    #[inline(always)]
    unsafe fn zero() -> Self::V {
        std::arch::x86_64::_mm512_setzero_ps()
    }
    #[inline(always)]
    unsafe fn load(p: *const f32) -> Self::V {
        std::arch::x86_64::_mm512_loadu_ps(p)
    }
    #[inline(always)]
    unsafe fn fmadd(a: Self::V, b: Self::V, c: Self::V) -> Self::V {
        std::arch::x86_64::_mm512_fmadd_ps(a, b, c)
    }
    #[inline(always)]
    unsafe fn sum4([a0, a1, a2, a3]: [Self::V; 4]) -> std::arch::x86_64::__m256d {
        use std::arch::x86_64::*;
        // The additions of `Lane::sum`, in its order, four accumulators at a time (as
        // `F64x8::sum4`). Halves: [a0 lane(0..8), a1 lane(0..8)], lane(l) = a[l] + a[l + 8].
        let halves = |a: __m512, b: __m512| {
            _mm512_add_ps(
                _mm512_shuffle_f32x4::<0x44>(a, b),
                _mm512_shuffle_f32x4::<0xEE>(a, b),
            )
        };
        let (v01, v23) = (halves(a0, a1), halves(a2, a3));
        // Pairs p(2j) = lane(2j) + lane(2j + 1), per 128-bit lane: [a0 p0, a0 p2, a2 p0,
        // a2 p2], [a0 p4, a0 p6, a2 p4, a2 p6], then the same of a1, a3.
        let w = _mm512_add_ps(
            _mm512_shuffle_ps::<0x88>(v01, v23),
            _mm512_shuffle_ps::<0xDD>(v01, v23),
        );
        // p0 + p2 and p4 + p6 (neighbours swapped), then their sum (128-bit lanes
        // swapped): a0, a2, a1, a3 at 0, 2, 8, 10.
        let q = _mm512_add_ps(w, _mm512_shuffle_ps::<0xB1>(w, w));
        let s = _mm512_add_ps(q, _mm512_shuffle_f32x4::<0xB1>(q, q));
        let idx = _mm512_set_epi32(0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 10, 2, 8, 0);
        _mm256_cvtps_pd(_mm512_castps512_ps128(_mm512_permutexvar_ps(idx, s)))
    }
    #[inline(always)]
    unsafe fn sum2(a: [Self::V; 2]) -> std::arch::x86_64::__m128d {
        F32x8::sum2([fold_ps(a[0]), fold_ps(a[1])])
    }
    #[inline(always)]
    unsafe fn sum1(a: Self::V) -> f64 {
        F32x8::sum1(fold_ps(a))
    }
    #[inline(always)]
    unsafe fn outer_stresses<const M: usize>(
        lanes: &Lanes<Self>,
        x: *const f32,
        t0: usize,
        f: &Feed<M>,
        y: *mut f64,
    ) {
        outer_stresses(lanes, x, t0, f, y);
    }
}

/// The low half of an AVX-512 vector plus its high half.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn fold_pd(v: std::arch::x86_64::__m512d) -> std::arch::x86_64::__m256d {
    use std::arch::x86_64::*;
    _mm256_add_pd(_mm512_castpd512_pd256(v), _mm512_extractf64x4_pd::<1>(v))
}

/// [`fold_pd`] of f32 lanes (the high half taken through the f64 view: AVX-512F alone).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn fold_ps(v: std::arch::x86_64::__m512) -> std::arch::x86_64::__m256 {
    use std::arch::x86_64::*;
    let hi = _mm256_castpd_ps(_mm512_extractf64x4_pd::<1>(_mm512_castps_pd(v)));
    _mm256_add_ps(_mm512_castps512_ps256(v), hi)
}

#[cfg(not(target_arch = "x86_64"))]
impl Simd for F64x4 {}
#[cfg(not(target_arch = "x86_64"))]
impl Simd for F32x8 {}
#[cfg(not(target_arch = "x86_64"))]
impl Simd for F64x8 {}
#[cfg(not(target_arch = "x86_64"))]
impl Simd for F32x16 {}

/// [`chunk_outputs`] with AVX2 + FMA or AVX-512 intrinsics (LLVM vectorises the portable
/// loop across the outputs, shuffles per multiply-add, instead of across the lanes): the
/// same blocks, the same operations in the same order, but for the stresses that fill
/// whole vectors in a format of [`Lane::OUTER`] ([`outer_stresses`]: the same sums in
/// row order, so other round-off). Inlined into the kernel's entry (`run_fma`,
/// `run_avx512`), whose target features it then has.
///
/// # Safety
/// The CPU has the features of `T`'s vectors (see [`Simd`]).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn chunk_outputs_fma<T: Simd>(
    lanes: &Lanes<T>,
    x: &[T::Group],
    u: &[[f64; INPUTS]],
    want: (Wanted, usize),
    y: &mut [f64],
) {
    let i = &lanes.inputs[..];
    let at = |k: usize| i.get(k).copied().unwrap_or(0);
    match i.len() {
        0 => chunk_outputs_m::<T, 0>(lanes, x, u, want, y, []),
        1 => chunk_outputs_m::<T, 1>(lanes, x, u, want, y, [at(0)]),
        2 => chunk_outputs_m::<T, 2>(lanes, x, u, want, y, [at(0), at(1)]),
        3 => chunk_outputs_m::<T, 3>(lanes, x, u, want, y, [at(0), at(1), at(2)]),
        _ => chunk_outputs_m::<T, INPUTS>(lanes, x, u, want, y, std::array::from_fn(at)),
    }
}

/// [`chunk_outputs_fma`] with `M` active inputs (`inputs`, in input order): the
/// feedthrough of every output is then M fused multiply-adds at fixed offsets, with no
/// loop or branch on the input count per output row.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn chunk_outputs_m<T: Simd, const M: usize>(
    lanes: &Lanes<T>,
    x: &[T::Group],
    u: &[[f64; INPUTS]],
    (want, n): (Wanted, usize),
    y: &mut [f64],
    inputs: [usize; M],
) {
    let (groups, ys) = (lanes.groups(), lanes.ystride);
    let quads = if want.stresses { lanes.stress_quads } else { 0 };
    let steps = n.div_ceil(PRODUCT_STEPS) * PRODUCT_STEPS;
    // The bounds, checked once for the raw reads and writes below.
    assert!(
        x.len() >= groups * (CHUNK + 1)
            && steps <= CHUNK
            && u.len() >= steps
            && lanes.w.len() >= (1 + quads) * groups
            && lanes.d.len() >= inputs.len() * ys
            && inputs.iter().all(|&i| i < INPUTS)
            && y.len() >= steps * ys
            && block_start(1 + quads) <= ys
            && (!T::OUTER
                || (lanes.order.len() + lanes.complex <= groups * T::LANES
                    && lanes.wt.len() >= (lanes.order.len() + lanes.complex) * lanes.wt_vectors
                    && lanes.wt_vectors * T::LANES <= quads * QUAD))
    );
    let (xp, wp, dp, up, yp) = (
        x.as_ptr().cast::<T::S>(),
        lanes.w.as_ptr().cast::<T::S>(),
        lanes.d.as_ptr(),
        u.as_ptr().cast::<f64>(),
        y.as_mut_ptr(),
    );
    // Block b's weights, and its feedthrough and outputs from step t on.
    // SAFETY (of the offsets): inside `lanes.w`, `lanes.d`, `u` and `y` for the blocks
    // and steps used below (asserted).
    let at = |b: usize, t: usize| {
        let first = block_start(b);
        let feed = Feed {
            d: dp.add(first),
            u: up.add(t * INPUTS),
            inputs,
            stride: ys,
        };
        (
            wp.add(b * groups * QUAD * T::LANES),
            feed,
            yp.add(t * ys + first),
        )
    };
    for t0 in (0..steps).step_by(PRODUCT_STEPS) {
        // SAFETY: the blocks' weights and feedthrough, the states at steps t + 1.., the
        // inputs and the outputs of steps t.. lie inside `lanes.w`, `lanes.d`, `x`, `u`
        // and `y` (asserted).
        if want.frame {
            for t in (t0..t0 + PRODUCT_STEPS).step_by(PAIR_STEPS) {
                let (w, f, yt) = at(0, t);
                block_fma::<T, PAIR_STEPS, PAIR, M>(w, xp, groups, t, &f, yt);
            }
        } else {
            let (w, f, yt) = at(0, t0);
            block_fma::<T, PRODUCT_STEPS, 1, M>(w, xp, groups, t0, &f, yt);
        }
        // The stresses that fill whole vectors as outer products, the quads after them
        // (fewer than a vector's worth) as the accelerations.
        let mut outer = 0;
        if T::OUTER && quads > 0 && lanes.wt_vectors > 0 {
            let (_, f, yt) = at(1, t0);
            T::outer_stresses::<M>(lanes, xp, t0, &f, yt);
            outer = lanes.wt_vectors * T::LANES / QUAD;
        }
        for q in outer..quads {
            for t in (t0..t0 + PRODUCT_STEPS).step_by(STEP_BLOCK) {
                let (w, f, yt) = at(1 + q, t);
                block_fma::<T, STEP_BLOCK, QUAD, M>(w, xp, groups, t, &f, yt);
            }
        }
    }
}

/// The stresses of the chunk's steps t0..t0 + [`PRODUCT_STEPS`] as outer products, in
/// the sixteen-lane format ([`Lane::OUTER`]): each step's stresses are the sum over rows r of the
/// state's row r (one broadcast) times row r of [`Lanes::wt`] (whole vectors of
/// outputs), in row order, so no accumulator needs a horizontal sum. `f` and `y` are the
/// feedthrough and the outputs of the first stress at step t0. Register blocks of two
/// output vectors by twelve steps: 24 accumulators of the 32 vector registers, two
/// loads of weights and twelve broadcasts per 24 multiply-adds.
///
/// # Safety
/// As [`chunk_outputs_m`], which checked the bounds.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn outer_stresses<const M: usize>(
    lanes: &Lanes<F32x16>,
    x: *const f32,
    t0: usize,
    f: &Feed<M>,
    y: *mut f64,
) {
    let (nv, n) = (lanes.wt_vectors, F32x16::LANES);
    let rows = lanes.order.len() + lanes.complex;
    let wt = lanes.wt.as_ptr().cast::<f32>();
    for v0 in (0..nv).step_by(2) {
        let b = OuterBlock {
            wt: wt.add(v0 * n),
            nv,
            rows,
            x,
            t: t0,
            feed: Feed {
                d: f.d.add(v0 * n),
                u: f.u,
                inputs: f.inputs,
                stride: f.stride,
            },
            y: y.add(v0 * n),
        };
        if nv - v0 == 1 {
            b.run::<PRODUCT_STEPS, 1>();
        } else {
            b.run::<PRODUCT_STEPS, 2>();
        }
    }
}

/// One register block of [`outer_stresses`]: output vectors from `wt` (row 0; `nv`
/// vectors a row) at the chunk's steps t.., their feedthrough and outputs at step t.
#[cfg(target_arch = "x86_64")]
struct OuterBlock<const M: usize> {
    wt: *const f32,
    nv: usize,
    rows: usize,
    x: *const f32,
    t: usize,
    feed: Feed<M>,
    y: *mut f64,
}

#[cfg(target_arch = "x86_64")]
impl<const M: usize> OuterBlock<M> {
    /// V output vectors at ST steps.
    ///
    /// # Safety
    /// AVX-512F; the rows' weights, the states of steps t + 1..=t + ST, and the block's
    /// feedthrough and outputs in bounds.
    #[inline(always)]
    unsafe fn run<const ST: usize, const V: usize>(&self) {
        use std::arch::x86_64::*;
        let n = F32x16::LANES;
        let mut acc = [[_mm512_setzero_ps(); V]; ST];
        for r in 0..self.rows {
            let (g, lane) = (r / n, r % n);
            let xr = self.x.add((g * (CHUNK + 1) + 1 + self.t) * n + lane);
            let wr = self.wt.add(r * self.nv * n);
            let mut wv = [_mm512_setzero_ps(); V];
            for (j, w) in wv.iter_mut().enumerate() {
                *w = _mm512_loadu_ps(wr.add(j * n));
            }
            for (s, a) in acc.iter_mut().enumerate() {
                let b = _mm512_set1_ps(*xr.add(s * n));
                for (aj, &w) in a.iter_mut().zip(&wv) {
                    *aj = _mm512_fmadd_ps(w, b, *aj);
                }
            }
        }
        // Each vector's halves widened to eight f64 outputs (the high half through the
        // f64 view: AVX-512F alone), each with its feedthrough.
        for (s, a) in acc.iter().enumerate() {
            for (j, &aj) in a.iter().enumerate() {
                let hi = _mm256_castpd_ps(_mm512_extractf64x4_pd::<1>(_mm512_castps_pd(aj)));
                let halves = [_mm512_castps512_ps256(aj), hi];
                for (h, &half) in halves.iter().enumerate() {
                    let at = j * n + 8 * h;
                    let f = Feed {
                        d: self.feed.d.add(at),
                        u: self.feed.u.add(s * INPUTS),
                        inputs: self.feed.inputs,
                        stride: self.feed.stride,
                    };
                    store8(
                        _mm512_cvtps_pd(half),
                        &f,
                        self.y.add(s * self.feed.stride + at),
                    );
                }
            }
        }
    }
}

/// What [`block_fma`] adds to its sums: the feedthrough of the block's first output
/// (`d`, a row of `stride` per active input) times the inputs of its first step (`u`,
/// [`INPUTS`] per step).
#[cfg(target_arch = "x86_64")]
pub(super) struct Feed<const M: usize> {
    pub(super) d: *const f64,
    pub(super) u: *const f64,
    pub(super) inputs: [usize; M],
    pub(super) stride: usize,
}

/// No closures here or in the [`Simd`] methods (`array::map`, `array::from_fn`): where
/// LLVM declines to inline one, its body is compiled without the kernel's target
/// features and every intrinsic in it becomes a call (an f32 AVX-512 build once ran 20x
/// slower so).
///
/// [`Block::run`] with intrinsics, from raw pointers: `wq` the block's weights of
/// group 0, `y` the first output of step t0 (the row stride is the feedthrough's). S <= K
/// keeps the states in registers and streams the weights, S > K the other way round:
/// twelve accumulators either way.
///
/// # Safety
/// The features of `T`'s vectors; `groups` groups of weights from `wq`, states of steps t0 + 1..=t0 + S
/// of every group in `x`, K feedthrough values per active input and S steps of inputs in
/// `f`, and S rows of K outputs from `y` in bounds.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn block_fma<T: Simd, const S: usize, const K: usize, const M: usize>(
    wq: *const T::S,
    x: *const T::S,
    groups: usize,
    t0: usize,
    f: &Feed<M>,
    y: *mut f64,
) {
    use std::arch::x86_64::*;
    let (stride, n) = (f.stride, T::LANES);
    let mut acc = [[T::zero(); K]; S];
    for g in 0..groups {
        let xg = x.add((g * (CHUNK + 1) + 1 + t0) * n);
        let wg = wq.add(g * QUAD * n);
        if S <= K {
            let mut xv = [T::zero(); S];
            for (t, v) in xv.iter_mut().enumerate() {
                *v = T::load(xg.add(t * n));
            }
            for k in 0..K {
                let wv = T::load(wg.add(k * n));
                for (a, &v) in acc.iter_mut().zip(&xv) {
                    a[k] = T::fmadd(wv, v, a[k]);
                }
            }
        } else {
            let mut wv = [T::zero(); K];
            for (k, w) in wv.iter_mut().enumerate() {
                *w = T::load(wg.add(k * n));
            }
            for (t, a) in acc.iter_mut().enumerate() {
                let v = T::load(xg.add(t * n));
                for (ak, &w) in a.iter_mut().zip(&wv) {
                    *ak = T::fmadd(w, v, *ak);
                }
            }
        }
    }
    if K == 1 && S.is_multiple_of(4) {
        // One output at S steps (the cabin alone): four steps' sums at once, each the
        // additions of `sum1` in its order, then each step's feedthrough as below.
        for t4 in (0..S).step_by(4) {
            let mut v = [0.0; 4];
            let four = [acc[t4][0], acc[t4 + 1][0], acc[t4 + 2][0], acc[t4 + 3][0]];
            _mm256_storeu_pd(v.as_mut_ptr(), T::sum4(four));
            for (j, vj) in v.iter_mut().enumerate() {
                let ut = f.u.add((t4 + j) * INPUTS);
                for (m, &i) in f.inputs.iter().enumerate() {
                    *vj = (*f.d.add(m * stride)).mul_add(*ut.add(i), *vj);
                }
                *y.add((t4 + j) * stride) = *vj;
            }
        }
        return;
    }
    for (t, a) in acc.iter().enumerate() {
        let (out, ut) = (y.add(t * stride), f.u.add(t * INPUTS));
        match a[..] {
            [a0, a1, a2, a3] => {
                let mut v = T::sum4([a0, a1, a2, a3]);
                for (m, &i) in f.inputs.iter().enumerate() {
                    let d = _mm256_loadu_pd(f.d.add(m * stride));
                    v = _mm256_fmadd_pd(d, _mm256_broadcast_sd(&*ut.add(i)), v);
                }
                _mm256_storeu_pd(out, v);
            }
            [a0, a1] => {
                let mut v = T::sum2([a0, a1]);
                for (m, &i) in f.inputs.iter().enumerate() {
                    let d = _mm_loadu_pd(f.d.add(m * stride));
                    v = _mm_fmadd_pd(d, _mm_set1_pd(*ut.add(i)), v);
                }
                _mm_storeu_pd(out, v);
            }
            [a0] => {
                let mut v = T::sum1(a0);
                for (m, &i) in f.inputs.iter().enumerate() {
                    v = (*f.d.add(m * stride)).mul_add(*ut.add(i), v);
                }
                *out = v;
            }
            _ => unreachable!("register blocks are 4, 2 or 1 outputs wide"),
        }
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;

    /// Accumulators of awkward values (sums that round differently in another order).
    fn groups<T: Lane>(seed: u64) -> [T::Group; 4] {
        let mut x = seed;
        std::array::from_fn(|_| {
            let mut g = T::Group::default();
            for l in 0..T::LANES {
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let v = ((x >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 10f64.powi((l % 7) as i32);
                g[l] = <T::S as Scalar>::from_f64(v);
            }
            g
        })
    }

    /// `sum4`, `sum2` and `sum1` of every format are `Lane::sum` of each accumulator,
    /// bit for bit (the portable kernel's order), so the blocks of every width agree.
    fn sums_are_the_lane_sum<T: Simd>() {
        for seed in 0..200 {
            let g = groups::<T>(seed);
            let want: Vec<f64> = g.iter().map(|a| T::sum(a).to_f64()).collect();
            // SAFETY: the callers run this only where the CPU has `T`'s features.
            let (four, two, one) = unsafe {
                let v = g.map(|a| T::load(&a[0]));
                let (mut four, mut two) = ([0.0; 4], [0.0; 2]);
                std::arch::x86_64::_mm256_storeu_pd(four.as_mut_ptr(), T::sum4(v));
                std::arch::x86_64::_mm_storeu_pd(two.as_mut_ptr(), T::sum2([v[0], v[1]]));
                (four, two, T::sum1(v[2]))
            };
            for k in 0..4 {
                assert_eq!(
                    four[k].to_bits(),
                    want[k].to_bits(),
                    "sum4 {k}, seed {seed}"
                );
            }
            for k in 0..2 {
                assert_eq!(two[k].to_bits(), want[k].to_bits(), "sum2 {k}, seed {seed}");
            }
            assert_eq!(one.to_bits(), want[2].to_bits(), "sum1, seed {seed}");
        }
    }

    /// A made-up variant's lane view in F64x4 (the view every format regroups from): 45
    /// rows (20 complex slots, 5 real), the cabin, the frame and 13 stress quads (three
    /// whole sixteen-lane vectors and one quad over), two active inputs; awkward
    /// weights, feedthrough, states and inputs.
    fn made_up_view() -> (Lanes<F64x4>, Vec<f64>) {
        let mut seed = 7u64;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let (slots, complex, quads) = (25, 20, 13);
        let mut v = Lanes::<F64x4> {
            order: (0..slots).collect(),
            complex,
            stress_quads: quads,
            inputs: vec![0, 2],
            ..Default::default()
        };
        let rows = slots + complex;
        v.groups = rows.div_ceil(4);
        v.pair_groups = (2 * complex).div_ceil(4);
        v.ystride = block_start(1 + quads).next_multiple_of(QUAD);
        v.coef = vec![Default::default(); v.groups];
        v.w = vec![Weights::default(); (1 + quads) * v.groups];
        for b in 0..=quads {
            let outputs = if b == 0 { OUT_STRESS } else { QUAD };
            for r in 0..rows {
                for k in 0..outputs {
                    v.w[b * v.groups + r / 4][k][r % 4] = next() * 10f64.powi((r % 5) as i32);
                }
            }
        }
        let outputs = block_start(1 + quads);
        v.d = vec![0.0; 2 * v.ystride];
        for m in 0..2 {
            for k in 0..outputs {
                v.d[m * v.ystride + k] = 100.0 * next();
            }
        }
        let states: Vec<f64> = (0..rows * (CHUNK + 1)).map(|_| next()).collect();
        (v, states)
    }

    /// The chunk's outputs in `T` by the fused kernel's product.
    ///
    /// # Safety
    /// AVX2, FMA and AVX-512F.
    #[target_feature(enable = "avx2,fma,avx512f")]
    unsafe fn fused_outputs<T: Simd>(
        lanes: &Lanes<T>,
        x: &[T::Group],
        u: &[[f64; INPUTS]],
        y: &mut [f64],
    ) {
        let want = Wanted {
            stresses: true,
            frame: true,
        };
        <Fused as Product>::chunk_outputs::<T>(lanes, x, u, (want, CHUNK), y);
    }

    /// The sixteen-lane format's product (stresses as outer products over rows, the
    /// quad left over and the accelerations as lane sums) against the same sums in f64
    /// straight from the weights: within f32 round-off of the sum of the terms' sizes at
    /// every output and step, the feedthrough included (it is of the terms' size here).
    #[test]
    fn the_outer_product_gives_every_output_of_the_sixteen_lane_format() {
        if !super::super::Kernel::Avx512.available() {
            eprintln!("no AVX-512F on this CPU: the sixteen-lane product does not run");
            return;
        }
        let (wide, states) = made_up_view();
        let mut lanes = Lanes::<F32x16>::default();
        lanes.regroup_from(&wide);
        assert_eq!(
            lanes.wt_vectors, 3,
            "three whole vectors of the 52 stresses"
        );
        let rows = wide.order.len() + wide.complex;
        let mut x = vec![[0f32; 16]; lanes.groups * (CHUNK + 1)];
        for r in 0..rows {
            for t in 0..=CHUNK {
                let (at, lane) = Lanes::<F32x16>::at(r, t);
                x[at][lane] = states[r * (CHUNK + 1) + t] as f32;
            }
        }
        let u: Vec<[f64; INPUTS]> = (0..CHUNK)
            .map(|t| std::array::from_fn(|i| ((t * 7 + i * 3) % 11) as f64 - 5.0))
            .collect();
        let ys = lanes.ystride;
        let mut y = vec![f64::NAN; CHUNK * ys];
        // SAFETY: AVX-512F is present (checked above).
        unsafe { fused_outputs(&lanes, &x, &u, &mut y) };
        let mut worst = 0.0_f64;
        for t in 0..CHUNK {
            for k in 0..block_start(1 + wide.stress_quads) {
                let (b, kk) = super::super::lanes::block_of(k);
                let (mut sum, mut size) = (0.0, 0.0);
                for r in 0..rows {
                    let w = lanes.w[b * lanes.groups + r / 16][kk][r % 16] as f64;
                    let term = w * x[Lanes::<F32x16>::at(r, t + 1).0][r % 16] as f64;
                    (sum, size) = (sum + term, size + term.abs());
                }
                for (m, &i) in wide.inputs.iter().enumerate() {
                    let term = wide.d[m * ys + k] * u[t][i];
                    (sum, size) = (sum + term, size + term.abs());
                }
                let err = (y[t * ys + k] - sum).abs() / size;
                assert!(
                    err < 1e-5,
                    "output {k} at step {t}: {} against {sum}",
                    y[t * ys + k]
                );
                worst = worst.max(err);
            }
        }
        // f32 sums, so not the f64 ones.
        assert!(worst > 0.0);
    }

    #[test]
    fn every_format_reduces_in_the_order_of_the_lane_sum() {
        if super::super::Kernel::Fma.available() {
            // SAFETY of the calls inside: AVX2 and FMA are present.
            sums_are_the_lane_sum::<F64x4>();
            sums_are_the_lane_sum::<F32x8>();
        }
        if super::super::Kernel::Avx512.available() {
            sums_are_the_lane_sum::<F64x8>();
            sums_are_the_lane_sum::<F32x16>();
        }
    }
}
