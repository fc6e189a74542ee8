//! A sketch of a lockstep step loop, for judging the design before building it: the
//! variants of one model run in step with each other, lane l of every vector being
//! variant l, so the product's weights are broadcast operands and no accumulator needs
//! a horizontal sum (elevib's kernel puts a variant's state rows in the lanes instead).
//! Only the recursion and the output product, of the shapes of the paper model at n = 5
//! (50 state rows as 25 complex pairs, 21 outputs padded to 24), on made-up stable
//! coefficients and a fixed forcing: no inputs computed per step, no feedthrough, no
//! metrics. It prints ns per variant-step, the recursion alone, the product alone and
//! both, in f64 (eight lanes) and f32 (sixteen), built for AVX-512F where the CPU has it
//! and for AVX2 + FMA otherwise (docs/performance.md, "The floor").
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

trait Scalar: Copy + Default + std::ops::Mul<Output = Self> {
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
}

impl<T: Scalar> Model<T> {
    fn new() -> Model<T> {
        let g = |i: usize| T::of(((i * 7919) % 1000) as f64 * 1e-3 - 0.5);
        // A rotation by 0.05 rad damped to 0.99 per step: stable, never subnormal.
        let pb = |r: usize| T::of(if r.is_multiple_of(2) { -0.05 } else { 0.05 });
        Model {
            pa: (0..ROWS).map(|r| T::of(0.99 - 1e-4 * r as f64)).collect(),
            pb: (0..ROWS).map(pb).collect(),
            a0: (0..ROWS).map(g).collect(),
            ah: (0..ROWS).map(|i| g(i + 3)).collect(),
            w: (0..OUTPUTS_PADDED * ROWS)
                .map(|i| {
                    if i < OUTPUTS * ROWS {
                        g(i + 11)
                    } else {
                        T::of(0.0)
                    }
                })
                .collect(),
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

/// Which parts a chunk runs.
#[derive(Clone, Copy)]
struct Parts {
    recursion: bool,
    product: bool,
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
    // Output blocks of BLOCK_OUTPUTS (the last padded with zero weights), so every loop
    // below has constant bounds: LLVM unrolls them and keeps the accumulators in
    // registers (a runtime bound on `acc` would keep it in memory).
    for k0 in (0..OUTPUTS_PADDED).step_by(BLOCK_OUTPUTS) {
        let w: [&[T]; BLOCK_OUTPUTS] =
            std::array::from_fn(|k| &m.w[(k0 + k) * ROWS..(k0 + k + 1) * ROWS]);
        for t0 in (0..CHUNK).step_by(BLOCK_STEPS) {
            if !parts.product {
                break;
            }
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

/// `STEPS` steps of L variants; returns one output, so nothing is optimised away.
#[inline(always)]
fn run<T: Scalar, const L: usize>(m: &Model<T>, parts: Parts) -> f64 {
    let mut x = vec![[T::default(); L]; ROWS * (CHUNK + 1)];
    for r in 0..ROWS {
        x[r * (CHUNK + 1)] = [T::of(1e-3 * r as f64); L];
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
    let mut y = vec![[T::default(); L]; CHUNK * OUTPUTS_PADDED];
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

fn main() {
    println!(
        "lockstep_sketch: {ROWS} rows, {OUTPUTS} outputs, {STEPS} steps, fastest of {RUNS}; ns per variant-step"
    );
    for (name, parts) in [
        ("recursion", (true, false)),
        ("product", (false, true)),
        ("both", (true, true)),
    ] {
        let parts = Parts {
            recursion: parts.0,
            product: parts.1,
        };
        println!(
            "{name:>9}: f64 x 8 lanes {:6.2}, f32 x 16 lanes {:6.2}",
            time::<f64, 8>(parts),
            time::<f32, 16>(parts)
        );
    }
}
