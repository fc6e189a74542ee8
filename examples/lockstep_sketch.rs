//! A sketch of a lockstep step loop, for judging the design before building it: the
//! variants of one model run in step with each other, lane l of every vector being
//! variant l, so the product's weights are broadcast operands and no accumulator needs
//! a horizontal sum (elevib's kernel puts a variant's state rows in the lanes instead).
//! The recursion and the output product, of the shapes of the paper model at n = 5 (50
//! state rows as 25 complex pairs, 21 outputs padded to 24), on made-up stable
//! coefficients and a fixed forcing: no inputs computed per step, no feedthrough. It
//! prints ns per variant-step, the recursion alone, the product alone and both, in f64
//! (eight lanes) and f32 (sixteen), built for AVX-512F where the CPU has it and for AVX2 +
//! FMA otherwise, with the product's sums in three orders ([`Order`]): one chain per
//! output in row order; the order of elevib's per-variant kernel today, so that a lane
//! has its variant's bits (checked bit for bit against scalar sums in that order); and
//! that order with the f64 stresses as outer products as the f32 ones are. Then the floor
//! of the n = 5 model at this core's peak, measured in the same run
//! (`elevib::integrate::fma_peak`); then the hot part of the metrics across eight f64
//! lanes on a synthetic chunk (`lanes8::Metrics`, AVX-512 only: the Wk-like sections,
//! the extremes, the mean square, the reversal tests; not the rainflow counting, the P-P
//! half-cycles or the spectrum), alone and behind an 8 x 8 transpose from eight
//! per-variant buffers (today's step loop run chunk by chunk for eight variants). See
//! docs/performance.md, "The floor" and "The lockstep's order of sums".
//!
//! `cargo run --release --example lockstep_sketch`

use std::time::Instant;

/// Steps per chunk: the recursion fills them, then the product reads them.
const CHUNK: usize = 48;
/// State rows: 25 complex pairs.
const ROWS: usize = 50;
/// Outputs the metrics read: the cabin acceleration and 20 stresses; padded to whole
/// blocks of the product.
const OUTPUTS: usize = 21;
const OUTPUTS_PADDED: usize = OUTPUTS.next_multiple_of(BLOCK_OUTPUTS);
/// Complex pairs the recursion advances together (their chains overlap).
const PAIRS: usize = 4;
/// Outputs and steps of one register block of the product.
const BLOCK_OUTPUTS: usize = 4;
const BLOCK_STEPS: usize = 6;
/// Steps timed per run, and runs (the fastest is kept).
const STEPS: usize = 36_000;
const RUNS: usize = 5;

trait Scalar: Copy + Default + std::ops::Mul<Output = Self> + std::ops::Add<Output = Self> {
    fn madd(a: Self, b: Self, c: Self) -> Self;
    fn of(x: f64) -> Self;
    fn to(self) -> f64;
}

impl Scalar for f64 {
    #[inline(always)]
    fn madd(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
    fn of(x: f64) -> f64 {
        x
    }
    fn to(self) -> f64 {
        self
    }
}

impl Scalar for f32 {
    #[inline(always)]
    fn madd(a: f32, b: f32, c: f32) -> f32 {
        a.mul_add(b, c)
    }
    fn of(x: f64) -> f32 {
        x as f32
    }
    fn to(self) -> f64 {
        self as f64
    }
}

/// One model's coefficients, shared by every lane: per row the recursion's pa, pb and
/// two forcing weights; per output and row a product weight.
struct Model<T> {
    pa: Vec<T>,
    pb: Vec<T>,
    a0: Vec<T>,
    ah: Vec<T>,
    w: Vec<T>,
    /// `w` with its rows padded to ROWS_PADDED (zero weights).
    wp: Vec<T>,
}

impl<T: Scalar> Model<T> {
    fn new() -> Model<T> {
        let g = |i: usize| T::of(((i * 7919) % 1000) as f64 * 1e-3 - 0.5);
        // A rotation by 0.05 rad damped to 0.99 per step: stable, never subnormal.
        let pb = |r: usize| T::of(if r.is_multiple_of(2) { -0.05 } else { 0.05 });
        let w: Vec<T> = (0..OUTPUTS_PADDED * ROWS)
            .map(|i| {
                if i < OUTPUTS * ROWS {
                    g(i + 11)
                } else {
                    T::of(0.0)
                }
            })
            .collect();
        let wp = (0..OUTPUTS_PADDED * ROWS_PADDED)
            .map(|i| {
                let (k, r) = (i / ROWS_PADDED, i % ROWS_PADDED);
                if r < ROWS {
                    w[k * ROWS + r]
                } else {
                    T::of(0.0)
                }
            })
            .collect();
        Model {
            pa: (0..ROWS).map(|r| T::of(0.99 - 1e-4 * r as f64)).collect(),
            pb: (0..ROWS).map(pb).collect(),
            a0: (0..ROWS).map(g).collect(),
            ah: (0..ROWS).map(|i| g(i + 3)).collect(),
            w,
            wp,
        }
    }
}

/// The recursion of the pairs `q0..q0 + P` over a chunk: row r of step t + 1 at
/// `x[r * (CHUNK + 1) + t + 1]`, from step t and the forcing `f[t]` (start, middle).
#[inline(always)]
fn recursion<T: Scalar, const L: usize, const P: usize>(
    m: &Model<T>,
    x: &mut [[T; L]],
    f: &[[[T; L]; 2]],
    q0: usize,
) {
    let at = |r: usize, t: usize| r * (CHUNK + 1) + t;
    let mut re: [[T; L]; P] = std::array::from_fn(|p| x[at(2 * (q0 + p), 0)]);
    let mut im: [[T; L]; P] = std::array::from_fn(|p| x[at(2 * (q0 + p) + 1, 0)]);
    for (t, ft) in f.iter().enumerate().take(CHUNK) {
        for p in 0..P {
            let (r, i) = (2 * (q0 + p), 2 * (q0 + p) + 1);
            let mut nr = [T::default(); L];
            let mut ni = [T::default(); L];
            for l in 0..L {
                let fr = T::madd(m.a0[r], ft[0][l], m.ah[r] * ft[1][l]);
                let fi = T::madd(m.a0[i], ft[0][l], m.ah[i] * ft[1][l]);
                nr[l] = T::madd(m.pb[r], im[p][l], T::madd(m.pa[r], re[p][l], fr));
                ni[l] = T::madd(m.pb[i], re[p][l], T::madd(m.pa[i], im[p][l], fi));
            }
            (re[p], im[p]) = (nr, ni);
            x[at(r, t + 1)] = nr;
            x[at(i, t + 1)] = ni;
        }
    }
}

/// Which parts a chunk runs, and in which order the product adds its terms.
#[derive(Clone, Copy)]
struct Parts {
    recursion: bool,
    product: bool,
    order: Order,
}

/// The order of an output's sum over the state rows.
#[derive(Clone, Copy, PartialEq)]
enum Order {
    /// One chain per output in row order (the cheapest in lockstep: one accumulator per
    /// output and step; what elevib's sixteen-lane kernel already does for its stresses).
    Rows,
    /// The order of elevib's per-variant kernel today, so that a lane gives the bits its
    /// variant gives alone: the rows in groups of the per-variant format's width W (8 in
    /// f64: `F64x8`, 16 in f32: `F32x16`), W partial chains per output (partial i takes
    /// rows i, W + i, 2W + i, ...), then `Lane::sum`'s tree over the partials. In f32 the
    /// stresses that fill a whole vector take `Rows` (as `F32x16`'s outer products do),
    /// the rest (the cabin and the leftover quad) the partials.
    Today,
    /// `Today` with `F64x8` computing its whole-vector stresses as outer products as
    /// `F32x16` does: in f64 too, the 16 stresses of whole vectors in row order, the
    /// cabin and the leftover quad in the eight partials.
    Outer,
}

/// One chunk: the recursion of every pair, then every output of every step into `y`
/// (`y[t * OUTPUTS_PADDED + k]`, one lane per variant).
#[inline(always)]
fn chunk<T: Scalar, const L: usize>(
    m: &Model<T>,
    x: &mut [[T; L]],
    f: &[[[T; L]; 2]],
    y: &mut [[T; L]],
    parts: Parts,
) {
    let mut q0 = 0;
    while parts.recursion && q0 < ROWS / 2 {
        match (ROWS / 2 - q0).min(PAIRS) {
            PAIRS => recursion::<T, L, PAIRS>(m, x, f, q0),
            3 => recursion::<T, L, 3>(m, x, f, q0),
            2 => recursion::<T, L, 2>(m, x, f, q0),
            _ => recursion::<T, L, 1>(m, x, f, q0),
        }
        q0 += (ROWS / 2 - q0).min(PAIRS);
    }
    if !parts.product {
        return;
    }
    match (parts.order, L) {
        (Order::Rows, _) => product_rows::<T, L>(m, x, y, 0..OUTPUTS_PADDED),
        // f64: every output in the partials of `F64x8`, three outputs to a register block
        // (24 accumulators).
        (Order::Today, 8) => product_partials::<T, L, 8, 3>(m, x, y, 0..OUTPUTS_PADDED),
        (Order::Outer, 8) => {
            product_rows::<T, L>(m, x, y, 0..16);
            product_partials::<T, L, 8, 3>(m, x, y, 16..OUTPUTS);
        }
        // f32: the 16 stresses of a whole vector in row order, the cabin and the four
        // leftover stresses in the partials of `F32x16`, one output to a block.
        _ => {
            product_rows::<T, L>(m, x, y, 0..16);
            product_partials::<T, L, 16, 1>(m, x, y, 16..OUTPUTS);
        }
    }
}

/// Rows padded to whole groups of the widest per-variant format (the padding has zero
/// state and zero weights, as in elevib's lanes).
const ROWS_PADDED: usize = ROWS.next_multiple_of(16);

/// The outputs `outputs` (whole blocks of BLOCK_OUTPUTS) of every step of the chunk, each
/// a chain over the rows in row order.
#[inline(always)]
fn product_rows<T: Scalar, const L: usize>(
    m: &Model<T>,
    x: &[[T; L]],
    y: &mut [[T; L]],
    outputs: std::ops::Range<usize>,
) {
    // Output blocks of BLOCK_OUTPUTS (the last padded with zero weights), so every loop
    // below has constant bounds: LLVM unrolls them and keeps the accumulators in
    // registers (a runtime bound on `acc` would keep it in memory).
    for k0 in outputs.step_by(BLOCK_OUTPUTS) {
        let w: [&[T]; BLOCK_OUTPUTS] =
            std::array::from_fn(|k| &m.w[(k0 + k) * ROWS..(k0 + k + 1) * ROWS]);
        for t0 in (0..CHUNK).step_by(BLOCK_STEPS) {
            let mut acc = [[[T::default(); L]; BLOCK_STEPS]; BLOCK_OUTPUTS];
            #[allow(clippy::needless_range_loop)]
            for r in 0..ROWS {
                let at = r * (CHUNK + 1) + 1 + t0;
                let xs: &[[T; L]; BLOCK_STEPS] = x[at..at + BLOCK_STEPS]
                    .first_chunk()
                    .expect("a block of steps inside the chunk");
                #[allow(clippy::needless_range_loop)]
                for k in 0..BLOCK_OUTPUTS {
                    let wk = w[k][r];
                    for s in 0..BLOCK_STEPS {
                        for l in 0..L {
                            acc[k][s][l] = T::madd(wk, xs[s][l], acc[k][s][l]);
                        }
                    }
                }
            }
            #[allow(clippy::needless_range_loop)]
            for k in 0..BLOCK_OUTPUTS {
                for s in 0..BLOCK_STEPS {
                    y[(t0 + s) * OUTPUTS_PADDED + k0 + k] = acc[k][s];
                }
            }
        }
    }
}

/// The outputs `outputs` of every step of the chunk in the order of a per-variant format
/// W lanes wide ([`Order::Today`]): B outputs to a register block (B W accumulators), one
/// step at a time.
#[inline(always)]
fn product_partials<T: Scalar, const L: usize, const W: usize, const B: usize>(
    m: &Model<T>,
    x: &[[T; L]],
    y: &mut [[T; L]],
    outputs: std::ops::Range<usize>,
) {
    let groups = ROWS.div_ceil(W);
    // Step by step, every output block of the step: a step's states (a few KB) stay in
    // L1 for all of them, where the chunk's (ROWS_PADDED x CHUNK lanes-wide vectors, some
    // 175 KB in f64) would stream from L2 once per block.
    for t in 0..CHUNK {
        let mut k0 = outputs.start;
        while k0 < outputs.end {
            let w: [&[T]; B] = std::array::from_fn(|k| {
                let o = (k0 + k).min(OUTPUTS_PADDED - 1);
                &m.wp[o * ROWS_PADDED..(o + 1) * ROWS_PADDED]
            });
            let mut acc = [[[T::default(); L]; W]; B];
            for g in 0..groups {
                for i in 0..W {
                    let r = g * W + i;
                    let xs = &x[r * (CHUNK + 1) + 1 + t];
                    for (a, wk) in acc.iter_mut().zip(&w) {
                        let wr = wk[r];
                        for l in 0..L {
                            a[i][l] = T::madd(wr, xs[l], a[i][l]);
                        }
                    }
                }
            }
            for (k, a) in acc.iter().enumerate() {
                if k0 + k < outputs.end {
                    y[t * OUTPUTS_PADDED + k0 + k] = tree::<T, L, W>(a);
                }
            }
            k0 += B;
        }
    }
}

/// `Lane::sum`'s order over W partials, lane by lane: the halves first where W is wider
/// than an AVX2 vector (4 f64 or 8 f32: W / 2 here), then pairs, then the pairs' sums.
#[inline(always)]
fn tree<T: Scalar, const L: usize, const W: usize>(a: &[[T; L]; W]) -> [T; L] {
    // A loop, not `array::from_fn`: a closure that LLVM leaves out of line loses the
    // caller's target features (docs/performance.md, "An intrinsic left out of line").
    let mut sum = [T::default(); L];
    for (l, s) in sum.iter_mut().enumerate() {
        *s = lane_sum::<T, W>(|i| a[i][l]);
    }
    sum
}

/// `Lane::sum`'s tree over W partials `p(0..W)`: the halves, then pairs, then the pairs'
/// sums (W = 8 or 16).
#[inline(always)]
fn lane_sum<T: Scalar, const W: usize>(p: impl Fn(usize) -> T) -> T {
    let lane = |i: usize| p(i) + p(i + W / 2);
    let pair = |i: usize| lane(i) + lane(i + 1);
    if W == 8 {
        pair(0) + pair(2)
    } else {
        (pair(0) + pair(2)) + (pair(4) + pair(6))
    }
}

/// Output `k` of step `t` of lane `l`, as elevib's per-variant kernel of width W adds it
/// (scalar, for [`check_order`]).
fn today_scalar<T: Scalar, const L: usize, const W: usize>(
    m: &Model<T>,
    x: &[[T; L]],
    k: usize,
    t: usize,
    l: usize,
) -> T {
    let mut p = [T::default(); W];
    let rows = ROWS.div_ceil(W) * W;
    for (r, &wr) in m.wp[k * ROWS_PADDED..k * ROWS_PADDED + rows]
        .iter()
        .enumerate()
    {
        p[r % W] = T::madd(wr, x[r * (CHUNK + 1) + 1 + t][l], p[r % W]);
    }
    // Written out again, not `lane_sum`: the reference of the check must not share the
    // code it checks (a broken tree would pass against itself).
    let half = |i: usize| p[i] + p[i + W / 2];
    if W == 8 {
        (half(0) + half(1)) + (half(2) + half(3))
    } else {
        ((half(0) + half(1)) + (half(2) + half(3))) + ((half(4) + half(5)) + (half(6) + half(7)))
    }
}

/// The per-step metrics of one chunk across eight f64 lanes (the metrics' scalar in every
/// precision), in AVX-512 intrinsics (plain loops over lanes inside the loop over outputs
/// were vectorised across the outputs instead, with gathers): the cabin acceleration
/// (output 0) through four Wk-like second-order sections, skewed as `WkFilter::run` skews
/// them, its extremes and mean square; every stress (outputs 1..OUTPUTS) widening its
/// extremes and testing for a reversal (a change against the direction so far), the steps
/// with a reversal in any lane counted (the rainflow counting a reversal starts would run
/// per lane, a few times a period). Plain multiplies and adds, as today's accumulator, so
/// a lane would give its variant's bits.
#[cfg(target_arch = "x86_64")]
mod lanes8 {
    use super::{CHUNK, OUTPUTS, OUTPUTS_PADDED};
    use std::arch::x86_64::*;

    pub const L: usize = 8;
    const STRESSES: usize = OUTPUTS - 1;

    /// Lane l of `y[i]` from `own[l][i]`, for every row i of a chunk: eight values of
    /// eight variants at a time, an 8 x 8 transpose in 24 shuffles.
    ///
    /// # Safety
    /// The CPU has AVX-512F.
    #[target_feature(enable = "avx512f")]
    pub unsafe fn transpose(own: &[Vec<f64>], y: &mut [[f64; L]]) {
        assert!(
            own.len() == L && own.iter().all(|v| v.len() >= y.len()) && y.len().is_multiple_of(L)
        );
        for i in (0..y.len()).step_by(L) {
            // A loop, not `array::from_fn`: see `tree`.
            let mut r = [_mm512_setzero_pd(); L];
            for (v, row) in r.iter_mut().zip(own) {
                *v = _mm512_loadu_pd(row.as_ptr().add(i));
            }
            let lo = |a, b| _mm512_unpacklo_pd(a, b);
            let hi = |a, b| _mm512_unpackhi_pd(a, b);
            let t = [
                lo(r[0], r[1]),
                hi(r[0], r[1]),
                lo(r[2], r[3]),
                hi(r[2], r[3]),
                lo(r[4], r[5]),
                hi(r[4], r[5]),
                lo(r[6], r[7]),
                hi(r[6], r[7]),
            ];
            let even = |a, b| _mm512_shuffle_f64x2::<0x88>(a, b);
            let odd = |a, b| _mm512_shuffle_f64x2::<0xDD>(a, b);
            let u = [
                even(t[0], t[2]),
                odd(t[0], t[2]),
                even(t[1], t[3]),
                odd(t[1], t[3]),
                even(t[4], t[6]),
                odd(t[4], t[6]),
                even(t[5], t[7]),
                odd(t[5], t[7]),
            ];
            // Column j of the eight rows goes to y[i + j].
            let cols = [
                even(u[0], u[4]),
                even(u[2], u[6]),
                even(u[1], u[5]),
                even(u[3], u[7]),
                odd(u[0], u[4]),
                odd(u[2], u[6]),
                odd(u[1], u[5]),
                odd(u[3], u[7]),
            ];
            for (j, c) in cols.into_iter().enumerate() {
                _mm512_storeu_pd(y[i + j].as_mut_ptr(), c);
            }
        }
    }

    pub struct Metrics {
        /// Per section: b0, b1, b2, a1, a2 (made-up, stable).
        coef: [[f64; 5]; 4],
        state: [[[f64; L]; 3]; 4],
        cabin: [[f64; L]; 3],
        stress: [[[f64; L]; 4]; STRESSES],
        offset: [f64; STRESSES],
        pub reversals: u64,
    }

    impl Metrics {
        pub fn new() -> Metrics {
            let section = |k: usize| {
                let r = 0.9 - 0.05 * k as f64;
                [0.1, 0.05, 0.02, -2.0 * r * 0.95, r * r]
            };
            let stress = [
                [f64::NEG_INFINITY; L],
                [f64::INFINITY; L],
                [0.0; L],
                [1.0; L],
            ];
            Metrics {
                coef: std::array::from_fn(section),
                state: [[[0.0; L]; 3]; 4],
                cabin: [[f64::NEG_INFINITY; L], [f64::INFINITY; L], [0.0; L]],
                stress: [stress; STRESSES],
                offset: std::array::from_fn(|k| 1e8 + 1e6 * k as f64),
                reversals: 0,
            }
        }

        /// The metrics of the chunk's rows `y[t * OUTPUTS_PADDED + k]`.
        ///
        /// # Safety
        /// The CPU has AVX-512F.
        #[target_feature(enable = "avx512f")]
        pub unsafe fn observe(&mut self, y: &[[f64; L]]) {
            let ld = |a: &[f64; L]| _mm512_loadu_pd(a.as_ptr());
            let st = |a: &mut [f64; L], v: __m512d| _mm512_storeu_pd(a.as_mut_ptr(), v);
            let c: [[__m512d; 5]; 4] = self.coef.map(|s| s.map(|x| _mm512_set1_pd(x)));
            let mut s0: [__m512d; 4] = std::array::from_fn(|k| ld(&self.state[k][0]));
            let mut s1: [__m512d; 4] = std::array::from_fn(|k| ld(&self.state[k][1]));
            let mut out: [__m512d; 4] = std::array::from_fn(|k| ld(&self.state[k][2]));
            let [mut hi, mut lo, mut sq] = self.cabin.each_ref().map(ld);
            let zero = _mm512_setzero_pd();
            let one = _mm512_set1_pd(1.0);
            let sign = _mm512_set1_pd(-0.0);
            for row in y.chunks_exact(OUTPUTS_PADDED).take(CHUNK) {
                let a = ld(&row[0]);
                let input = [a, out[0], out[1], out[2]];
                for k in 0..4 {
                    let [b0, b1, b2, a1, a2] = c[k];
                    let yk = _mm512_add_pd(_mm512_mul_pd(b0, input[k]), s0[k]);
                    let n0 = _mm512_sub_pd(_mm512_mul_pd(b1, input[k]), _mm512_mul_pd(a1, yk));
                    s0[k] = _mm512_add_pd(n0, s1[k]);
                    s1[k] = _mm512_sub_pd(_mm512_mul_pd(b2, input[k]), _mm512_mul_pd(a2, yk));
                    out[k] = yk;
                }
                hi = _mm512_max_pd(hi, a);
                lo = _mm512_min_pd(lo, a);
                sq = _mm512_add_pd(sq, _mm512_mul_pd(a, a));
                let mut any: __mmask8 = 0;
                for (k, v) in row[1..OUTPUTS].iter().enumerate() {
                    let v = ld(v);
                    let [h, w, last, dir] = &mut self.stress[k];
                    st(h, _mm512_max_pd(ld(h), v));
                    st(w, _mm512_min_pd(ld(w), v));
                    let s = _mm512_add_pd(v, _mm512_set1_pd(self.offset[k]));
                    let d = _mm512_sub_pd(s, ld(last));
                    let dr = ld(dir);
                    any |= _mm512_cmp_pd_mask::<_CMP_LT_OQ>(_mm512_mul_pd(d, dr), zero);
                    // sign(d) where d moved, else the old direction.
                    let moved = _mm512_cmp_pd_mask::<_CMP_NEQ_OQ>(d, zero);
                    let signed = _mm512_castsi512_pd(_mm512_or_si512(
                        _mm512_castpd_si512(one),
                        _mm512_and_si512(_mm512_castpd_si512(d), _mm512_castpd_si512(sign)),
                    ));
                    st(dir, _mm512_mask_blend_pd(moved, dr, signed));
                    st(last, s);
                }
                // The rare branch: a reversal in some lane (counted, not counted through).
                if any != 0 {
                    self.reversals += 1;
                }
            }
            for k in 0..4 {
                st(&mut self.state[k][0], s0[k]);
                st(&mut self.state[k][1], s1[k]);
                st(&mut self.state[k][2], out[k]);
            }
            let [h, w, q] = &mut self.cabin;
            st(h, hi);
            st(w, lo);
            st(q, sq);
        }

        pub fn sink(&self) -> f64 {
            self.cabin[2][0] + self.stress[0][0][0]
        }
    }
}

/// The buffers of a chunk: the states (step 0 of row r at `r * (CHUNK + 1)`, set by
/// `x0(r, l)`; the padding rows zero), the forcing of every step and the outputs.
#[allow(clippy::type_complexity)]
fn buffers<T: Scalar, const L: usize>(
    x0: impl Fn(usize, usize) -> f64,
) -> (Vec<[T; L]>, Vec<[[T; L]; 2]>, Vec<[T; L]>) {
    let mut x = vec![[T::default(); L]; ROWS_PADDED * (CHUNK + 1)];
    for r in 0..ROWS {
        x[r * (CHUNK + 1)] = std::array::from_fn(|l| T::of(x0(r, l)));
    }
    let f: Vec<[[T; L]; 2]> = (0..CHUNK)
        .map(|t| {
            let at = |l: usize| (t as f64 * 0.01 + l as f64).sin();
            [
                std::array::from_fn(|l| T::of(at(l))),
                std::array::from_fn(|l| T::of(at(l + 1))),
            ]
        })
        .collect();
    (x, f, vec![[T::default(); L]; CHUNK * OUTPUTS_PADDED])
}

/// `STEPS` steps of L variants; returns one output, so nothing is optimised away.
#[inline(always)]
fn run<T: Scalar, const L: usize>(m: &Model<T>, parts: Parts) -> f64 {
    let (mut x, f, mut y) = buffers::<T, L>(|r, _| 1e-3 * r as f64);
    let mut sink = 0.0;
    for _ in 0..STEPS / CHUNK {
        chunk::<T, L>(m, &mut x, &f, &mut y, parts);
        for r in 0..ROWS {
            x[r * (CHUNK + 1)] = x[r * (CHUNK + 1) + CHUNK];
        }
        sink += y[5][0].to();
    }
    sink
}

/// One chunk of the recursion and the product in `order` (built as `time` builds them),
/// every output of every step and lane against the scalar sums of that order, bit for bit.
fn check_order<T: Scalar, const L: usize>(order: Order) -> bool {
    let m = Model::<T>::new();
    let (mut x, f, mut y) = buffers::<T, L>(|r, l| 1e-3 * (r + l) as f64);
    let parts = Parts {
        recursion: true,
        product: true,
        order,
    };
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx512f") {
        // SAFETY: the CPU has AVX-512F (and so AVX2 and FMA).
        unsafe { chunk_avx512::<T, L>(&m, &mut x, &f, &mut y, parts) };
    } else {
        chunk::<T, L>(&m, &mut x, &f, &mut y, parts);
    }
    #[cfg(not(target_arch = "x86_64"))]
    chunk::<T, L>(&m, &mut x, &f, &mut y, parts);
    let width = if L == 8 { 8 } else { 16 };
    (0..CHUNK).all(|t| {
        (0..OUTPUTS).all(|k| {
            (0..L).all(|l| {
                let want = if k < 16 && (width == 16 || order == Order::Outer) {
                    rows_scalar(&m, &x, k, t, l)
                } else if width == 8 {
                    today_scalar::<T, L, 8>(&m, &x, k, t, l)
                } else {
                    today_scalar::<T, L, 16>(&m, &x, k, t, l)
                };
                want.to().to_bits() == y[t * OUTPUTS_PADDED + k][l].to().to_bits()
            })
        })
    })
}

/// Output `k` of step `t` of lane `l` as one chain over the rows in row order.
fn rows_scalar<T: Scalar, const L: usize>(
    m: &Model<T>,
    x: &[[T; L]],
    k: usize,
    t: usize,
    l: usize,
) -> T {
    let mut a = T::default();
    for r in 0..ROWS {
        a = T::madd(m.w[k * ROWS + r], x[r * (CHUNK + 1) + 1 + t][l], a);
    }
    a
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,avx512f")]
unsafe fn chunk_avx512<T: Scalar, const L: usize>(
    m: &Model<T>,
    x: &mut [[T; L]],
    f: &[[[T; L]; 2]],
    y: &mut [[T; L]],
    parts: Parts,
) {
    chunk::<T, L>(m, x, f, y, parts);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,avx512f")]
unsafe fn run_avx512<T: Scalar, const L: usize>(m: &Model<T>, parts: Parts) -> f64 {
    run::<T, L>(m, parts)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_avx2<T: Scalar, const L: usize>(m: &Model<T>, parts: Parts) -> f64 {
    run::<T, L>(m, parts)
}

/// The fastest of [`RUNS`] runs, ns per variant-step.
fn time<T: Scalar, const L: usize>(parts: Parts) -> f64 {
    let m = Model::<T>::new();
    let mut best = f64::MAX;
    for _ in 0..RUNS {
        let start = Instant::now();
        #[cfg(target_arch = "x86_64")]
        let sink = if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F (and so AVX2 and FMA on every such x86 CPU,
            // checked below for the other entry).
            unsafe { run_avx512::<T, L>(&m, parts) }
        } else if std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU has AVX2 and FMA.
            unsafe { run_avx2::<T, L>(&m, parts) }
        } else {
            run::<T, L>(&m, parts)
        };
        #[cfg(not(target_arch = "x86_64"))]
        let sink = run::<T, L>(&m, parts);
        std::hint::black_box(sink);
        let s = start.elapsed().as_secs_f64();
        best = best.min(s / (STEPS * L) as f64);
    }
    best * 1e9
}

/// The fastest of [`RUNS`] runs of the metrics over `STEPS` steps of eight f64 lanes, on
/// one synthetic chunk (sines of about a hundred steps' period, a phase per output and
/// lane), ns per variant-step; `None` without AVX-512F. With `transpose`, each chunk's
/// rows first come from eight per-variant buffers (`[step][output]` each, as elevib's
/// kernel writes them today) into the lanes: what the metrics across lanes would cost
/// behind today's per-variant step loop, run chunk by chunk for eight variants at once.
fn time_metrics(transpose: bool) -> Option<f64> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx512f") {
        use lanes8::{Metrics, L};
        let value = |t: usize, k: usize, l: usize| {
            (0.06 * t as f64 + k as f64 + 0.3 * l as f64).sin() * 1e6
        };
        let mut y: Vec<[f64; L]> = (0..CHUNK * OUTPUTS_PADDED)
            .map(|i| {
                let (t, k) = (i / OUTPUTS_PADDED, i % OUTPUTS_PADDED);
                let mut v = [0.0; L];
                for (l, x) in v.iter_mut().enumerate() {
                    *x = value(t, k, l);
                }
                v
            })
            .collect();
        let own: Vec<Vec<f64>> = (0..L)
            .map(|l| {
                (0..CHUNK * OUTPUTS_PADDED)
                    .map(|i| value(i / OUTPUTS_PADDED, i % OUTPUTS_PADDED, l))
                    .collect()
            })
            .collect();
        if transpose {
            let mut t = vec![[0.0; L]; y.len()];
            // SAFETY: the CPU has AVX-512F (checked above).
            unsafe { lanes8::transpose(&own, &mut t) };
            assert!(t == y, "the transpose puts every value in its lane");
        }
        let mut best = f64::MAX;
        for _ in 0..RUNS {
            let mut m = Metrics::new();
            let start = Instant::now();
            for _ in 0..STEPS / CHUNK {
                if transpose {
                    // SAFETY: the CPU has AVX-512F (checked above).
                    unsafe { lanes8::transpose(std::hint::black_box(&own), &mut y) };
                }
                // SAFETY: the CPU has AVX-512F (checked above).
                unsafe { m.observe(std::hint::black_box(&y)) };
            }
            std::hint::black_box((m.sink(), m.reversals));
            best = best.min(start.elapsed().as_secs_f64() / (STEPS * L) as f64);
        }
        return Some(best * 1e9);
    }
    None
}

fn main() {
    println!(
        "lockstep_sketch: {ROWS} rows, {OUTPUTS} outputs, {STEPS} steps, fastest of {RUNS}; ns per variant-step"
    );
    for (name, parts) in [
        ("recursion", (true, false, Order::Rows)),
        ("product", (false, true, Order::Rows)),
        ("both", (true, true, Order::Rows)),
        ("product, today's order", (false, true, Order::Today)),
        ("both, today's order", (true, true, Order::Today)),
        ("product, outer order", (false, true, Order::Outer)),
        ("both, outer order", (true, true, Order::Outer)),
    ] {
        let parts = Parts {
            recursion: parts.0,
            product: parts.1,
            order: parts.2,
        };
        println!(
            "{name:>22}: f64 x 8 lanes {:6.2}, f32 x 16 lanes {:6.2}",
            time::<f64, 8>(parts),
            time::<f32, 16>(parts)
        );
    }
    // The lanes of the today's-order product are the bits of a per-variant sum in that
    // order (else its timing would prove nothing).
    for (name, order) in [("today's", Order::Today), ("outer", Order::Outer)] {
        let (b64, b32) = (check_order::<f64, 8>(order), check_order::<f32, 16>(order));
        println!(
            "  {name} order, every lane the bits of its variant's own sum: f64 {b64}, f32 {b32}"
        );
    }
    // The floor of the n = 5 model (integrate::multiply_adds_per_step: 1 250
    // multiply-adds a variant-step) at this core's peak, measured now: the share of it
    // moves less with the load than the times do.
    let kernel = elevib::integrate::Kernel::best();
    let floor = |p| 1250.0 / elevib::integrate::fma_peak(kernel, p, 1 << 23) * 1e9;
    let (f64_floor, f32_floor) = (
        floor(elevib::integrate::Precision::F64),
        floor(elevib::integrate::Precision::F32),
    );
    println!(
        "    floor: f64 x 8 lanes {f64_floor:6.2}, f32 x 16 lanes {f32_floor:6.2} (the n = 5 model's 1 250 multiply-adds at the {} peak)",
        kernel.name()
    );
    match (time_metrics(false), time_metrics(true)) {
        (Some(ns), Some(tr)) => println!(
            "  metrics: f64 x 8 lanes {ns:6.2} (f32 runs widen to f64: the same per variant); from eight per-variant buffers {tr:6.2}"
        ),
        _ => println!("  metrics: not timed (the sketch of them needs AVX-512F)"),
    }
}
