//! Ride-quality signal metrics for lift cars: the ISO 2631-1 Wk frequency weighting
//! (analog magnitude and a causal digital filter, with its steady state for a sinusoid),
//! ISO 18738-1 peak-to-peak values between zero crossings (with a hysteresis band), the
//! dominant frequency of a decimated record and the vibration duration.

use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use std::f64::consts::{PI, SQRT_2};
use std::sync::Arc;

// ---------------------------------------------------------------------------
// ISO 2631-1 Wk weighting
// ---------------------------------------------------------------------------

/// Band-limiting high-pass corner f1 of Wk, Hz (ISO 2631-1:1997 Table A.2).
const WK_F1: f64 = 0.4;
/// Band-limiting low-pass corner f2 of Wk, Hz.
const WK_F2: f64 = 100.0;
/// Acceleration-velocity transition zero f3 of Wk, Hz.
const WK_F3: f64 = 12.5;
/// Acceleration-velocity transition pole f4 of Wk, Hz.
const WK_F4: f64 = 12.5;
/// Quality factor Q4 of the transition pole pair.
const WK_Q4: f64 = 0.63;
/// Upward-step zero f5 of Wk, Hz.
const WK_F5: f64 = 2.37;
/// Quality factor Q5 of the upward-step zero pair.
const WK_Q5: f64 = 0.91;
/// Upward-step pole f6 of Wk, Hz.
const WK_F6: f64 = 3.35;
/// Quality factor Q6 of the upward-step pole pair.
const WK_Q6: f64 = 0.91;

/// ISO 2631-1:1997 Table 3, Wk column: (one-third-octave nominal frequency in Hz,
/// weighting factor), 0.1 Hz to 400 Hz, as printed in the standard (there scaled by
/// 1000). The printed values are the exact weighting evaluated at the nominal
/// frequencies, rounded to three significant figures.
pub const WK_TABLE: &[(f64, f64)] = &[
    (0.1, 0.0312),
    (0.125, 0.0486),
    (0.16, 0.0790),
    (0.2, 0.121),
    (0.25, 0.182),
    (0.315, 0.263),
    (0.4, 0.352),
    (0.5, 0.418),
    (0.63, 0.459),
    (0.8, 0.477),
    (1.0, 0.482),
    (1.25, 0.484),
    (1.6, 0.494),
    (2.0, 0.531),
    (2.5, 0.631),
    (3.15, 0.804),
    (4.0, 0.967),
    (5.0, 1.039),
    (6.3, 1.054),
    (8.0, 1.036),
    (10.0, 0.988),
    (12.5, 0.902),
    (16.0, 0.768),
    (20.0, 0.636),
    (25.0, 0.513),
    (31.5, 0.405),
    (40.0, 0.314),
    (50.0, 0.246),
    (63.0, 0.186),
    (80.0, 0.132),
    (100.0, 0.0887),
    (125.0, 0.0540),
    (160.0, 0.0285),
    (200.0, 0.0152),
    (250.0, 0.0079),
    (315.0, 0.00398),
    (400.0, 0.00195),
];

/// One analog second-order section `(n0 s² + n1 s + n2) / (d0 s² + d1 s + d2)`,
/// coefficients in rad/s.
#[derive(Debug, Clone, Copy)]
struct AnalogSection {
    num: [f64; 3],
    den: [f64; 3],
}

fn omega(f_hz: f64) -> f64 {
    2.0 * PI * f_hz
}

/// The four factors of ISO 2631-1 Annex A, in the order H_h, H_l, H_t, H_s
/// (gain K = 1 for Wk):
///
/// - H_h = 1 / (1 + √2 ω1/s + (ω1/s)²)
/// - H_l = 1 / (1 + √2 s/ω2 + (s/ω2)²)
/// - H_t = (1 + s/ω3) / (1 + s/(Q4 ω4) + (s/ω4)²)
/// - H_s = (1 + s/(Q5 ω5) + (s/ω5)²) / (1 + s/(Q6 ω6) + (s/ω6)²) · (ω5/ω6)²
///
/// each rewritten as a ratio of polynomials in s.
fn wk_sections() -> [AnalogSection; 4] {
    let (w1, w2, w3, w4, w5, w6) = (
        omega(WK_F1),
        omega(WK_F2),
        omega(WK_F3),
        omega(WK_F4),
        omega(WK_F5),
        omega(WK_F6),
    );
    [
        AnalogSection {
            num: [1.0, 0.0, 0.0],
            den: [1.0, SQRT_2 * w1, w1 * w1],
        },
        AnalogSection {
            num: [0.0, 0.0, w2 * w2],
            den: [1.0, SQRT_2 * w2, w2 * w2],
        },
        AnalogSection {
            num: [0.0, w4 * w4 / w3, w4 * w4],
            den: [1.0, w4 / WK_Q4, w4 * w4],
        },
        AnalogSection {
            num: [1.0, w5 / WK_Q5, w5 * w5],
            den: [1.0, w6 / WK_Q6, w6 * w6],
        },
    ]
}

/// Evaluates `p0 s² + p1 s + p2`, divided by s² when |s| > 1 so that very high
/// frequencies neither overflow nor produce inf/inf.
fn eval_scaled(p: &[f64; 3], s: Complex<f64>, inverse: bool) -> Complex<f64> {
    if inverse {
        let u = s.inv();
        Complex::new(p[0], 0.0) + u * p[1] + u * u * p[2]
    } else {
        s * s * p[0] + s * p[1] + p[2]
    }
}

/// |H(j 2π f)| of the exact analog Wk weighting of ISO 2631-1:1997 Annex A
/// (vertical whole-body vibration, also prescribed by ISO 18738-1 for lift ride
/// quality and realised by instruments to ISO 8041).
///
/// `f_hz` in Hz; the result is dimensionless (1.0 = unweighted). The magnitude is
/// even in f, so negative frequencies give the value at |f|. Returns 0.0 at 0 Hz
/// and for infinite f, NaN for NaN.
pub fn wk_magnitude(f_hz: f64) -> f64 {
    if f_hz.is_nan() {
        return f64::NAN;
    }
    let f = f_hz.abs();
    if f == 0.0 || f.is_infinite() {
        return 0.0;
    }
    let s = Complex::new(0.0, omega(f));
    let inverse = s.norm() > 1.0;
    wk_sections()
        .iter()
        .map(|sec| eval_scaled(&sec.num, s, inverse) / eval_scaled(&sec.den, s, inverse))
        .fold(Complex::new(1.0, 0.0), |acc, h| acc * h)
        .norm()
}

/// Smallest sampling rate [`WkFilter::new`] accepts, Hz: with the Nyquist frequency
/// at 50 Hz (2.5 × the 20 Hz top of the band that matters for lift ride quality)
/// the digital weighting is still within 3 % of the analog one up to 20 Hz.
pub const WK_MIN_SAMPLE_RATE: f64 = 100.0;

/// Frequency at which the H_t (acceleration-velocity transition) section is
/// prewarped, Hz. Matching exactly at 18 Hz rather than at the 12.5 Hz corner
/// balances the bilinear warping error over 12.5–20 Hz at low sampling rates.
const HT_PREWARP_HZ: f64 = 18.0;

/// Biquad coefficients `[b0, b1, b2, a1, a2]` (a0 normalised to 1) of an analog
/// section under the bilinear substitution `s = k (1 - z⁻¹) / (1 + z⁻¹)`.
fn bilinear(sec: &AnalogSection, k: f64) -> [f64; 5] {
    // Dividing through by k² keeps the arithmetic finite for very small dt.
    let map = |p: &[f64; 3]| {
        let (c0, c1, c2) = (p[0], p[1] / k, p[2] / (k * k));
        [c0 + c1 + c2, 2.0 * (c2 - c0), c0 - c1 + c2]
    };
    let b = map(&sec.num);
    let a = map(&sec.den);
    [
        b[0] / a[0],
        b[1] / a[0],
        b[2] / a[0],
        a[1] / a[0],
        a[2] / a[0],
    ]
}

/// Causal digital Wk weighting filter (ISO 2631-1 Annex A), for use on a sampled
/// vertical acceleration (any unit; the output has the same unit).
///
/// Realised as a cascade of four Direct Form II transposed biquads, one per analog
/// factor (H_h, H_l, H_t, H_s), each mapped by the bilinear transform with its own
/// prewarping frequency, at which the digital response equals the analog one:
///
/// | section | prewarped at |
/// |---|---|
/// | H_h high-pass | f1 = 0.4 Hz |
/// | H_l low-pass  | f2 = 100 Hz if fs ≥ 4·f2 = 400 Hz, else not prewarped |
/// | H_t transition | 18 Hz (balances the warping error over 12.5–20 Hz) |
/// | H_s upward step | √(f5·f6) ≈ 2.82 Hz |
///
/// Below fs = 400 Hz (Nyquist < 2·f2) the 100 Hz band limit cannot be placed
/// faithfully, so the low-pass is mapped by the plain bilinear transform
/// (k = 2/dt): always stable, corner moved below Nyquist, < 0.1 % effect up to
/// 20 Hz. Accuracy against [`wk_magnitude`] up to 20 Hz: about 0.05 % at
/// fs = 1 kHz, 0.7 % at 200 Hz, 3 % at 100 Hz (the lowest rate accepted).
///
/// The state starts at zero, so the output has a start-up transient (the 0.4 Hz
/// high-pass settles in a few seconds), unless [`WkFilter::set_steady`] starts it in
/// its steady state for a sinusoid. A NaN/inf input propagates into the state,
/// as in any recursive filter; the output then stays NaN until [`WkFilter::reset`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WkFilter {
    /// Per section `[b0, b1, b2, a1, a2]`.
    coef: [[f64; 5]; 4],
    /// Per section DF2T state `[s1, s2]`.
    state: [[f64; 2]; 4],
}

/// One iteration of [`WkFilter::run`]'s skewed sections: section 0 takes `x0`, section
/// k > 0 section k - 1's last output `y[k - 1]`; `c` the coefficients `[b0, b1, b2, a1,
/// a2]` by section, `(s0, s1)` the states. Only the sections in `live` keep the result.
/// Returns section 3's output. The same operations as [`WkFilter::step`], lane by lane.
#[inline(always)]
fn skewed_step(
    c: &[[f64; 4]; 5],
    (s0, s1, y): (&mut [f64; 4], &mut [f64; 4], &mut [f64; 4]),
    x0: f64,
    live: [bool; 4],
) -> f64 {
    let [b0, b1, b2, a1, a2] = c;
    let input = [x0, y[0], y[1], y[2]];
    for k in 0..4 {
        let yk = b0[k] * input[k] + s0[k];
        let n0 = b1[k] * input[k] - a1[k] * yk + s1[k];
        let n1 = b2[k] * input[k] - a2[k] * yk;
        if live[k] {
            (y[k], s0[k], s1[k]) = (yk, n0, n1);
        }
    }
    y[3]
}

impl WkFilter {
    /// Designs the filter for sample interval `dt` seconds.
    ///
    /// Returns `None` when `dt` is not finite and positive, when the sampling rate
    /// 1/dt is below [`WK_MIN_SAMPLE_RATE`] (dt > 0.01 s), or when `dt` is so small
    /// that a section would not be numerically stable in f64 (poles not strictly
    /// inside the unit circle; this happens only for dt well below 1e-8 s). Checked
    /// against [`wk_magnitude`] to better than 1e-5 for dt from 1e-6 s to 1e-4 s
    /// (steady-state sine gain at 1, 4 and 16 Hz).
    pub fn new(dt: f64) -> Option<WkFilter> {
        if !dt.is_finite() || dt <= 0.0 || 1.0 / dt < WK_MIN_SAMPLE_RATE {
            return None;
        }
        let fs = 1.0 / dt;
        // k of the bilinear transform that makes the response exact at f_p.
        let prewarp = |f_p: f64| omega(f_p) / (PI * f_p * dt).tan();
        let sections = wk_sections();
        let ks = [
            prewarp(WK_F1),
            if fs >= 4.0 * WK_F2 {
                prewarp(WK_F2)
            } else {
                2.0 / dt
            },
            prewarp(HT_PREWARP_HZ),
            prewarp((WK_F5 * WK_F6).sqrt()),
        ];
        let mut coef = [[0.0; 5]; 4];
        for ((c, sec), k) in coef.iter_mut().zip(sections.iter()).zip(ks) {
            *c = bilinear(sec, k);
            let [_, _, _, a1, a2] = *c;
            let stable = c.iter().all(|v| v.is_finite()) && a2.abs() < 1.0 && a1.abs() < 1.0 + a2;
            if !stable {
                return None;
            }
        }
        Some(WkFilter {
            coef,
            state: [[0.0; 2]; 4],
        })
    }

    /// The designed sections, `[b0, b1, b2, a1, a2]` each (H(z) = (b0 + b1 z^-1 +
    /// b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)); the GPU path re-expresses them in modal form.
    pub fn coefficients(&self) -> &[[f64; 5]; 4] {
        &self.coef
    }

    /// Filters one sample and returns the weighted sample. Allocation-free: four
    /// biquads of five multiply-adds each.
    #[inline]
    pub fn step(&mut self, x: f64) -> f64 {
        let mut y = x;
        for (c, s) in self.coef.iter().zip(self.state.iter_mut()) {
            let input = y;
            y = c[0] * input + s[0];
            s[0] = c[1] * input - c[3] * y + s[1];
            s[1] = c[2] * input - c[4] * y;
        }
        y
    }

    /// [`WkFilter::step`] of each sample of `x` in turn, the weighted samples into `out`
    /// (`out.len()` of them, at most `x.len()`): the same operations on the same values,
    /// so the same bits.
    ///
    /// Why not a loop of `step`: in that loop, inlined into the accumulator's chunk pass,
    /// LLVM kept the eight state values on the stack, so each section's chain (a
    /// multiply and three adds, about twelve cycles a sample) also carried a store and a
    /// reload. Skewed, section k filters sample j - k while section 0 takes sample j:
    /// one iteration per sample updates all four sections from the previous iteration's
    /// values only, and the states stay in registers (LLVM emits it as scalar code; the
    /// chain is the same length either way).
    #[inline(always)]
    pub fn run(&mut self, x: &[f64], out: &mut [f64]) {
        let n = out.len().min(x.len());
        if n == 0 {
            return;
        }
        let lane = |i: usize| -> [f64; 4] { std::array::from_fn(|k| self.coef[k][i]) };
        let c = [lane(0), lane(1), lane(2), lane(3), lane(4)];
        let mut s0: [f64; 4] = std::array::from_fn(|k| self.state[k][0]);
        let mut s1: [f64; 4] = std::array::from_fn(|k| self.state[k][1]);
        // Each section's last output: the next section's input one iteration later.
        let mut y = [0.0; 4];
        // Iteration j feeds sample j to section 0 (while j < n) and gives sample j - 3's
        // output (from j = 3 on).
        let live = |j: usize| -> [bool; 4] { std::array::from_fn(|k| j >= k && j < n + k) };
        let edge = 3.min(n);
        for (j, &xj) in x[..edge].iter().enumerate() {
            let v = skewed_step(&c, (&mut s0, &mut s1, &mut y), xj, live(j));
            if j >= 3 {
                out[j - 3] = v;
            }
        }
        if n > 3 {
            for (o, &xj) in out[..n - 3].iter_mut().zip(&x[3..n]) {
                *o = skewed_step(&c, (&mut s0, &mut s1, &mut y), xj, [true; 4]);
            }
        }
        for j in n.max(edge)..n + 3 {
            let v = skewed_step(&c, (&mut s0, &mut s1, &mut y), 0.0, live(j));
            if j >= 3 {
                out[j - 3] = v;
            }
        }
        for k in 0..4 {
            self.state[k] = [s0[k], s1[k]];
        }
    }

    /// Clears the filter state (as after [`WkFilter::new`]); the design is kept.
    pub fn reset(&mut self) {
        self.state = [[0.0; 2]; 4];
    }

    /// Frequency response of one designed section at z = e^{i w}.
    pub fn section_response(c: &[f64; 5], w: f64) -> Complex<f64> {
        let z = Complex::from_polar(1.0, w);
        (z * z * c[0] + z * c[1] + c[2]) / (z * z + z * c[3] + c[4])
    }

    /// Sets the state to the steady state of the input x_n = Re(x e^{i w (n - n0)}), n0
    /// the next sample [`WkFilter::step`] takes (w in rad per sample): the filter then
    /// outputs its steady sinusoidal response from that sample on, with no start-up
    /// transient. Per DF2T section with input amplitude X and response H: y = Re(H X),
    /// s1 = y - b0 x = Re((H - b0) X) and, from s1' = b1 x - a1 y + s2,
    /// s2 = Re(((H - b0) e^{iw} - b1 + a1 H) X); X is then H X for the next section.
    pub fn set_steady(&mut self, x: Complex<f64>, w: f64) {
        let z = Complex::from_polar(1.0, w);
        let mut amp = x;
        for (c, s) in self.coef.iter().zip(self.state.iter_mut()) {
            let hw = WkFilter::section_response(c, w);
            s[0] = ((hw - c[0]) * amp).re;
            s[1] = (((hw - c[0]) * z - c[1] + hw * c[3]) * amp).re;
            amp *= hw;
        }
    }
}

// ---------------------------------------------------------------------------
// ISO 18738-1 peak-to-peak between zero crossings
// ---------------------------------------------------------------------------

/// Hysteresis band of the half-cycle P-P on the Wk-weighted cabin acceleration, m/s^2: a
/// half-cycle ends only where the signal goes more than this beyond zero on the other
/// side (see [`HalfCyclePp`]). 1e-3 m/s^2 is a fifteenth of the median perception
/// threshold of Wk-weighted vertical vibration (0.015 m/s^2 peak, ISO 2631-1:1997 Annex
/// C.3), far above f64 / f32 rounding noise: smaller oscillations, such as a negligible
/// added input before an event, cannot cut the event's swings. P-P values of a vibration
/// whose peaks stay within the band are not resolved (reported as 0). Shared by the CPU
/// accumulator and the shader.
pub const PP_HYSTERESIS: f64 = 1e-3;

/// Summary of the peak-to-peak values of a record, see [`HalfCyclePp`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PpSummary {
    /// Largest peak-to-peak value (signal units); 0.0 when `count == 0`.
    pub max_pp: f64,
    /// 95th percentile of the peak-to-peak values by nearest rank (the "A95" of
    /// ISO 18738-1); 0.0 when `count == 0`.
    pub a95_pp: f64,
    /// Number of peak-to-peak values.
    pub count: usize,
}

/// Streaming ISO 18738-1 peak-to-peak evaluation between zero crossings, with a
/// hysteresis band.
///
/// The signal is cut into half-cycles at its zero crossings. A crossing needs the signal
/// to go beyond the band on the other side: once a half-cycle of sign s has started, it
/// ends only at a sample with -s x > `band`; samples with |x| <= `band` on the other side
/// (and exact zeros) extend it. So oscillations smaller than the band (rounding noise, a
/// negligible added input) never cut a large swing in two. Each half-cycle's peak is its
/// largest |x|; a peak-to-peak value is the sum of the peaks of two adjacent half-cycles,
/// every adjacent pair, the last (still open) half-cycle included.
///
/// The record is taken to start from rest: before the first sample beyond the band lies
/// a half-cycle of peak 0, so the first swing gives the value 0 + its peak (its excursion
/// from rest) besides its pair with the second. A response that starts from rest, or an
/// event at the window opening, has its first swing counted, and it does not matter
/// whether a negligible input made a tiny half-cycle before it (tiny + peak instead of
/// 0 + peak). n half-cycles give n values. Non-finite samples are skipped.
///
/// State besides the values: O(1) (sign, current and previous peak), so the shader runs
/// the same rule and keeps only the largest values.
///
/// The values are kept in a `Vec<f64>` so the percentile can be taken at the end;
/// [`HalfCyclePp::reset`] keeps its capacity, so a reused instance stops allocating
/// once it has seen its longest record.
#[derive(Debug, Clone)]
pub struct HalfCyclePp {
    /// Sign of the current half-cycle; 0 before the first sample beyond the band.
    sign: i8,
    /// Largest |x| of the current half-cycle.
    cur_peak: f64,
    /// Peak of the previous half-cycle (0 for the rest before the first).
    prev_peak: f64,
    /// P-P values of the completed pairs (the open last pair is added by `finish`).
    values: Vec<f64>,
    /// Hysteresis band, signal units (0 by default: every sign change is a crossing).
    band: f64,
}

impl Default for HalfCyclePp {
    fn default() -> Self {
        HalfCyclePp::with_band(0.0)
    }
}

impl HalfCyclePp {
    /// An evaluator without hysteresis (every sign change of non-zero samples crosses).
    pub fn new() -> Self {
        Self::default()
    }

    /// An evaluator with hysteresis band `band` >= 0 (see the type's documentation).
    pub fn with_band(band: f64) -> Self {
        HalfCyclePp {
            sign: 0,
            cur_peak: 0.0,
            prev_peak: 0.0,
            values: Vec::new(),
            band: band.max(0.0),
        }
    }

    /// Feeds one sample.
    #[inline]
    pub fn push(&mut self, x: f64) {
        self.push_all(std::slice::from_ref(&x));
    }

    /// [`HalfCyclePp::push`] of each sample of `xs` in turn, with the state in locals
    /// for the run: the samples up to the next crossing go through a loop that neither
    /// stores nor calls (through `self`, or with the values' `Vec` growing inside the
    /// loop, the current peak was a store and a reload in every sample's chain).
    #[inline]
    pub fn push_all(&mut self, xs: &[f64]) {
        let (mut sign, mut cur, mut prev, band) =
            (self.sign, self.cur_peak, self.prev_peak, self.band);
        let mut samples = xs.iter();
        loop {
            // The magnitude of the sample that crosses, if one does.
            let mut crossing = None;
            for &x in samples.by_ref() {
                if !x.is_finite() {
                    continue;
                }
                let mag = x.abs();
                if sign == 0 {
                    if mag > band {
                        sign = if x > 0.0 { 1 } else { -1 };
                        cur = mag;
                    }
                    continue;
                }
                let along = if sign > 0 { x } else { -x };
                if along > 0.0 {
                    // The larger of two finite non-negative values: `f64::max` without
                    // its NaN handling.
                    cur = if mag > cur { mag } else { cur };
                } else if -along > band {
                    crossing = Some(mag);
                    break;
                }
            }
            let Some(mag) = crossing else { break };
            // The current half-cycle ends here.
            self.values.push(prev + cur);
            prev = cur;
            sign = -sign;
            cur = mag;
        }
        (self.sign, self.cur_peak, self.prev_peak) = (sign, cur, prev);
    }

    /// The peak-to-peak value of the last, still open pair of half-cycles, if any.
    pub fn open_pair(&self) -> Option<f64> {
        (self.sign != 0).then_some(self.prev_peak + self.cur_peak)
    }

    /// Summarises the peak-to-peak values seen so far, the open last pair included. Does
    /// not change the state: more samples may follow.
    ///
    /// The 95th percentile is the nearest-rank value: the smallest value v such that
    /// at least 95 % of the values are <= v, i.e. the ceil(0.95 n)-th smallest.
    /// With no values, `max_pp` and `a95_pp` are 0.0 and `count` is 0. The stored
    /// values are reordered in place (selection, O(n)), which is harmless.
    pub fn finish(&mut self) -> PpSummary {
        let open = self.open_pair();
        if let Some(v) = open {
            self.values.push(v);
        }
        let n = self.values.len();
        let summary = if n == 0 {
            PpSummary::default()
        } else {
            let max_pp = self.values.iter().copied().fold(0.0, f64::max);
            // Integer ceil(0.95 n) avoids float rounding at exact multiples of 20.
            let rank = (95 * n).div_ceil(100).clamp(1, n);
            let (_, a95, _) = self.values.select_nth_unstable_by(rank - 1, f64::total_cmp);
            PpSummary {
                max_pp,
                a95_pp: *a95,
                count: n,
            }
        };
        if let Some(v) = open {
            // Any copy of the value will do: the values are a multiset.
            if let Some(k) = self.values.iter().position(|x| x.to_bits() == v.to_bits()) {
                self.values.swap_remove(k);
            }
        }
        summary
    }

    /// Forgets everything, keeping the allocated capacity and the band.
    pub fn reset(&mut self) {
        self.sign = 0;
        self.cur_peak = 0.0;
        self.prev_peak = 0.0;
        self.values.clear();
    }
}

// ---------------------------------------------------------------------------
// Dominant frequency
// ---------------------------------------------------------------------------

/// Lowest sampling rate of the decimated record the dominant frequency is taken from,
/// Hz (five times the 20 Hz top of the ride-quality band, so the block means pass it).
pub const SPECTRUM_MIN_RATE: f64 = 200.0;

/// FFT length of the spectrum, a power of two: a record of up to this many decimated
/// samples is zero-padded to it; a longer one is averaged over half-overlapping segments
/// of this length (Welch). 4096 samples are 10 to 20 s at 200 to 400 Hz.
pub const SPECTRUM_LEN: usize = 4096;

/// The dominant frequency is searched at and above this frequency, Hz: the lower end of
/// the ISO 2631-1 comfort range (0.5 to 80 Hz). Below it lies the quasi-static part of an
/// event (a braking run's deceleration), which is motion, not vibration.
pub const DOMINANT_FLOOR_HZ: f64 = 0.5;

/// Block means of `k` consecutive samples: a record at 1 / (k dt) >= [`SPECTRUM_MIN_RATE`]
/// (or the step rate when that is lower), built on the fly with O(1) work per sample and no
/// transcendental. The block mean is a boxcar anti-alias filter (its first null at the
/// decimated rate; 0.1 % loss at 3 Hz and 213 Hz).
#[derive(Debug, Clone, Default)]
pub struct Decimator {
    k: u32,
    filled: u32,
    sum: f64,
    record: Vec<f64>,
}

impl Decimator {
    /// Block length for step `dt`: the largest k with 1 / (k dt) >= SPECTRUM_MIN_RATE, >= 1.
    pub fn factor(dt: f64) -> u32 {
        // A ratio within rounding of an integer counts as that integer.
        let k = (1.0 / (SPECTRUM_MIN_RATE * dt) + 1e-9).floor();
        if k.is_finite() && k >= 1.0 {
            k.min(u32::MAX as f64) as u32
        } else {
            1
        }
    }

    /// Empties the record and sets the block length for step `dt` (keeps capacity).
    pub fn reset(&mut self, dt: f64) {
        self.k = Decimator::factor(dt);
        self.filled = 0;
        self.sum = 0.0;
        self.record.clear();
    }

    /// Adds one sample; a block mean is appended every k samples (a partial last block is
    /// dropped).
    #[inline(always)]
    pub fn push(&mut self, x: f64) {
        self.push_all(std::slice::from_ref(&x));
    }

    /// [`Decimator::push`] of each sample of `xs` in turn, the running sum in a local.
    #[inline(always)]
    pub fn push_all(&mut self, xs: &[f64]) {
        let (k, mut filled, mut sum) = (self.k.max(1), self.filled, self.sum);
        for &x in xs {
            sum += x;
            filled += 1;
            if filled >= k {
                self.record.push(sum / filled as f64);
                sum = 0.0;
                filled = 0;
            }
        }
        (self.filled, self.sum) = (filled, sum);
    }

    /// Block length k.
    pub fn block(&self) -> u32 {
        self.k.max(1)
    }

    /// The decimated record so far.
    pub fn record(&self) -> &[f64] {
        &self.record
    }
}

/// The cached FFT plan (length [`SPECTRUM_LEN`]), Hann table and buffers of
/// [`Spectrum::dominant_frequency`]: nothing is planned per record, and the Hann table is
/// recomputed only when the record length changes (every variant of a sweep usually has
/// the same).
pub struct Spectrum {
    fft: Arc<dyn Fft<f64>>,
    /// Periodic Hann window of length `hann.len()`.
    hann: Vec<f64>,
    buffer: Vec<Complex<f64>>,
    work: Vec<Complex<f64>>,
    power: Vec<f64>,
}

impl Default for Spectrum {
    fn default() -> Self {
        Self::new()
    }
}

impl std::fmt::Debug for Spectrum {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Spectrum")
            .field("len", &SPECTRUM_LEN)
            .field("hann", &self.hann.len())
            .finish()
    }
}

impl Spectrum {
    pub fn new() -> Spectrum {
        // One plan per process: every record uses the same length.
        static PLAN: std::sync::OnceLock<Arc<dyn Fft<f64>>> = std::sync::OnceLock::new();
        let fft = PLAN
            .get_or_init(|| FftPlanner::new().plan_fft_forward(SPECTRUM_LEN))
            .clone();
        let work = vec![Complex::new(0.0, 0.0); fft.get_inplace_scratch_len()];
        Spectrum {
            fft,
            hann: Vec::new(),
            buffer: vec![Complex::new(0.0, 0.0); SPECTRUM_LEN],
            work,
            power: vec![0.0; SPECTRUM_LEN / 2 + 1],
        }
    }

    fn hann_for(&mut self, len: usize) {
        if self.hann.len() != len {
            self.hann.clear();
            self.hann
                .extend((0..len).map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / len as f64).cos()));
        }
    }

    /// Adds the Hann-windowed power spectrum of `seg` (mean `mean` removed, zero-padded to
    /// SPECTRUM_LEN) to `self.power`.
    fn add_segment(&mut self, seg: &[f64], mean: f64) {
        for (b, (&x, &w)) in self.buffer.iter_mut().zip(seg.iter().zip(&self.hann)) {
            *b = Complex::new((x - mean) * w, 0.0);
        }
        for b in &mut self.buffer[seg.len()..] {
            *b = Complex::new(0.0, 0.0);
        }
        self.fft
            .process_with_scratch(&mut self.buffer, &mut self.work);
        for (p, b) in self.power.iter_mut().zip(&self.buffer) {
            *p += b.norm_sqr();
        }
    }

    /// Dominant vibration frequency of `record` sampled at `rate` Hz.
    ///
    /// The mean is removed and the power spectrum taken with a periodic Hann window over
    /// the record zero-padded to [`SPECTRUM_LEN`] (bins of rate / SPECTRUM_LEN), or, for a
    /// longer record, averaged over Hann segments of SPECTRUM_LEN with half overlap, the
    /// last one ending at the record's end. The result is the largest local maximum of the
    /// spectrum at or above [`DOMINANT_FLOOR_HZ`] (a bin above both neighbours'), refined
    /// by a parabola through the log power of the bin and its neighbours (exact for a
    /// Gaussian peak, a close fit to the Hann main lobe), the shift clamped to half a bin.
    ///
    /// `None` for fewer than 8 samples, a non-finite sample, a rate not finite and
    /// positive, or no local maximum above the floor (no vibration).
    pub fn dominant_frequency(&mut self, record: &[f64], rate: f64) -> Option<f64> {
        let m = record.len();
        if m < 8 || !rate.is_finite() || rate <= 0.0 || record.iter().any(|x| !x.is_finite()) {
            return None;
        }
        let n = SPECTRUM_LEN;
        let mean = record.iter().sum::<f64>() / m as f64;
        self.power.fill(0.0);
        if m <= n {
            self.hann_for(m);
            self.add_segment(record, mean);
        } else {
            self.hann_for(n);
            let mut start = 0;
            loop {
                self.add_segment(&record[start..start + n], mean);
                if start + n == m {
                    break;
                }
                start = (start + n / 2).min(m - n);
            }
        }
        let df = rate / n as f64;
        let k_lo = ((DOMINANT_FLOOR_HZ / df).ceil() as usize).max(1);
        let p = &self.power;
        let (mut best, mut best_p) = (0, 0.0);
        for k in k_lo..n / 2 {
            if p[k] > best_p && p[k] >= p[k - 1] && p[k] > p[k + 1] {
                best = k;
                best_p = p[k];
            }
        }
        if best == 0 || !best_p.is_finite() {
            return None;
        }
        let (a, c) = (p[best - 1], p[best + 1]);
        let mut delta = 0.0;
        if a > 0.0 && c > 0.0 {
            let (la, lb, lc) = (a.ln(), best_p.ln(), c.ln());
            let curvature = la - 2.0 * lb + lc;
            if curvature < 0.0 {
                delta = (0.5 * (la - lc) / curvature).clamp(-0.5, 0.5);
            }
        }
        Some((best as f64 + delta) * df)
    }
}

/// [`Spectrum::dominant_frequency`] with a fresh (unshared) plan.
pub fn dominant_frequency(record: &[f64], rate: f64) -> Option<f64> {
    Spectrum::new().dominant_frequency(record, rate)
}

// ---------------------------------------------------------------------------
// Vibration duration
// ---------------------------------------------------------------------------

/// Vibration (settling) duration after an event, seconds.
///
/// From `onset_index` on, the deviation is d_i = |x_i - final_level| and its peak
/// P = max d_i over `signal[onset_index..]`. The result is the time from the onset
/// sample until the deviation falls to fraction P for good: after the last sample j with
/// d_j > fraction P, interpolated linearly between samples j and j + 1 (to sample j when
/// j is the last sample), i.e. (j + (d_j - f P) / (d_j - d_{j+1}) - onset_index) dt.
///
/// Returns `None` if `onset_index` is out of range, `dt` is not finite and positive,
/// `fraction` is not in [0, 1), or P is zero or not finite (which includes any
/// non-finite sample from the onset on, or a non-finite `final_level`).
pub fn vibration_duration(
    signal: &[f64],
    dt: f64,
    onset_index: usize,
    final_level: f64,
    fraction: f64,
) -> Option<f64> {
    let tail = signal.get(onset_index..).filter(|t| !t.is_empty())?;
    if !dt.is_finite() || dt <= 0.0 || !(0.0..1.0).contains(&fraction) {
        return None;
    }
    // NaN must not be swallowed by f64::max, so track non-finiteness explicitly.
    let mut peak = 0.0_f64;
    for &x in tail {
        let d = (x - final_level).abs();
        if !d.is_finite() {
            return None;
        }
        peak = peak.max(d);
    }
    if peak == 0.0 {
        return None;
    }
    let threshold = fraction * peak;
    let dev = |i: usize| (tail[i] - final_level).abs();
    let last = (0..tail.len()).rposition(|i| dev(i) > threshold)?;
    let frac = if last + 1 < tail.len() {
        let (a, b) = (dev(last), dev(last + 1));
        ((a - threshold) / (a - b)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    Some((last as f64 + frac) * dt)
}

#[cfg(test)]
#[path = "signal_tests.rs"]
mod tests;
