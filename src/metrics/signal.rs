//! Ride-quality signal metrics for lift cars: the ISO 2631-1 Wk frequency weighting
//! (analog magnitude and a causal digital filter), ISO 18738-1 peak-to-peak values
//! between zero crossings, the dominant frequency of a record and the vibration duration.

use rustfft::num_complex::Complex;
use rustfft::FftPlanner;
use std::f64::consts::{PI, SQRT_2};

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
/// high-pass settles in a few seconds). A NaN/inf input propagates into the state,
/// as in any recursive filter; the output then stays NaN until [`WkFilter::reset`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WkFilter {
    /// Per section `[b0, b1, b2, a1, a2]`.
    coef: [[f64; 5]; 4],
    /// Per section DF2T state `[s1, s2]`.
    state: [[f64; 2]; 4],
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

    /// Clears the filter state (as after [`WkFilter::new`]); the design is kept.
    pub fn reset(&mut self) {
        self.state = [[0.0; 2]; 4];
    }
}

// ---------------------------------------------------------------------------
// ISO 18738-1 peak-to-peak between zero crossings
// ---------------------------------------------------------------------------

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

/// Streaming ISO 18738-1 peak-to-peak evaluation between zero crossings.
///
/// The signal is cut into half-cycles at its zero crossings, i.e. where the sign of
/// consecutive non-zero samples changes. Samples exactly equal to zero belong to no
/// half-cycle and never form a crossing on their own, so a signal that touches zero
/// and returns to the same sign stays in one half-cycle. Non-finite samples are
/// skipped. Each half-cycle's peak is its largest |x|; a peak-to-peak value is the
/// sum of the peaks of two adjacent half-cycles (every adjacent pair, so n complete
/// half-cycles give n − 1 values).
///
/// As in ISO practice only complete half-cycles count: the part before the first
/// crossing and the part after the last crossing are discarded.
///
/// The values are kept in a `Vec<f64>` so the percentile can be taken at the end;
/// [`HalfCyclePp::reset`] keeps its capacity, so a reused instance stops allocating
/// once it has seen its longest record.
#[derive(Debug, Clone, Default)]
pub struct HalfCyclePp {
    /// Sign of the current half-cycle; 0 before the first non-zero sample.
    sign: i8,
    /// Whether the current half-cycle started at a crossing (so it is complete once
    /// the next crossing arrives).
    after_crossing: bool,
    /// Largest |x| of the current half-cycle.
    cur_peak: f64,
    /// Peak of the last completed half-cycle.
    prev_peak: Option<f64>,
    values: Vec<f64>,
    /// Samples with |x| <= floor count as zero (0 by default).
    floor: f64,
}

impl HalfCyclePp {
    /// An empty evaluator.
    pub fn new() -> Self {
        Self::default()
    }

    /// An evaluator that treats |x| <= `floor` as zero, so rounding noise around an
    /// exact zero (a response that has not started yet) cannot decide whether a
    /// half-cycle is complete.
    pub fn with_floor(floor: f64) -> Self {
        HalfCyclePp {
            floor: floor.max(0.0),
            ..Self::default()
        }
    }

    /// Feeds one sample.
    pub fn push(&mut self, x: f64) {
        if !x.is_finite() || x.abs() <= self.floor {
            return;
        }
        let sign: i8 = if x > 0.0 { 1 } else { -1 };
        let mag = x.abs();
        if sign == self.sign {
            self.cur_peak = self.cur_peak.max(mag);
            return;
        }
        if self.sign != 0 {
            // A crossing: the current half-cycle ends here.
            if self.after_crossing {
                if let Some(prev) = self.prev_peak {
                    self.values.push(prev + self.cur_peak);
                }
                self.prev_peak = Some(self.cur_peak);
            }
            self.after_crossing = true;
        }
        self.sign = sign;
        self.cur_peak = mag;
    }

    /// Summarises the peak-to-peak values seen so far (the open half-cycle after the
    /// last crossing is not included). Does not reset: more samples may follow.
    ///
    /// The 95th percentile is the nearest-rank value: the smallest value v such that
    /// at least 95 % of the values are ≤ v, i.e. the ⌈0.95·n⌉-th smallest.
    /// With no values, `max_pp` and `a95_pp` are 0.0 and `count` is 0. The stored
    /// values are reordered in place (selection, O(n)), which is harmless.
    pub fn finish(&mut self) -> PpSummary {
        let n = self.values.len();
        if n == 0 {
            return PpSummary::default();
        }
        let max_pp = self.values.iter().copied().fold(0.0, f64::max);
        // Integer ceil(0.95 n) avoids float rounding at exact multiples of 20.
        let rank = (95 * n).div_ceil(100).clamp(1, n);
        let (_, a95, _) = self.values.select_nth_unstable_by(rank - 1, f64::total_cmp);
        PpSummary {
            max_pp,
            a95_pp: *a95,
            count: n,
        }
    }

    /// Forgets everything, keeping the allocated capacity.
    pub fn reset(&mut self) {
        self.sign = 0;
        self.after_crossing = false;
        self.cur_peak = 0.0;
        self.prev_peak = None;
        self.values.clear();
    }
}

// ---------------------------------------------------------------------------
// Dominant frequency
// ---------------------------------------------------------------------------

/// Reusable FFT plans and buffers for [`dominant_frequency_with`], so repeated calls
/// on records of the same length do not re-plan or reallocate.
pub struct FftScratch {
    planner: FftPlanner<f64>,
    buffer: Vec<Complex<f64>>,
    work: Vec<Complex<f64>>,
}

impl Default for FftScratch {
    fn default() -> Self {
        Self::new()
    }
}

impl FftScratch {
    /// Empty scratch; plans and buffers are created on first use.
    pub fn new() -> Self {
        FftScratch {
            planner: FftPlanner::new(),
            buffer: Vec::new(),
            work: Vec::new(),
        }
    }
}

/// Dominant frequency of `signal` sampled every `dt` seconds, Hz.
///
/// The mean is removed, a periodic Hann window applied and the spectrum taken with
/// an n-point FFT (bin width 1/(n·dt) Hz). The largest-magnitude bin k in
/// 1..=n/2 (DC excluded) is refined by parabolic interpolation of the log-magnitude
/// through bins k−1, k, k+1 (exact for a Gaussian peak, a close fit to the Hann
/// main lobe); the correction is clamped to ±½ bin. No refinement is made when k is
/// 1 or n/2 (a neighbour would be DC or mirrored) or a neighbour is zero.
///
/// Returns `None` for fewer than 8 samples, non-finite samples, `dt` not finite
/// and positive, or a constant signal (no non-DC content).
pub fn dominant_frequency(signal: &[f64], dt: f64) -> Option<f64> {
    dominant_frequency_with(&mut FftScratch::new(), signal, dt)
}

/// [`dominant_frequency`] using caller-owned plans and buffers.
pub fn dominant_frequency_with(scratch: &mut FftScratch, signal: &[f64], dt: f64) -> Option<f64> {
    let n = signal.len();
    if n < 8 || !dt.is_finite() || dt <= 0.0 || signal.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let mean = signal.iter().sum::<f64>() / n as f64;
    let fft = scratch.planner.plan_fft_forward(n);
    scratch.buffer.clear();
    scratch
        .buffer
        .extend(signal.iter().enumerate().map(|(i, &x)| {
            let w = 0.5 - 0.5 * (2.0 * PI * i as f64 / n as f64).cos();
            Complex::new((x - mean) * w, 0.0)
        }));
    scratch
        .work
        .resize(fft.get_inplace_scratch_len(), Complex::new(0.0, 0.0));
    fft.process_with_scratch(&mut scratch.buffer, &mut scratch.work);

    let half = n / 2;
    let mag = |k: usize| scratch.buffer[k].norm();
    let (k, peak) =
        (1..=half).map(|k| (k, mag(k))).fold(
            (0, 0.0),
            |best, cur| if cur.1 > best.1 { cur } else { best },
        );
    if k == 0 || !peak.is_finite() {
        return None;
    }
    let mut delta = 0.0;
    if k > 1 && k < half {
        let (a, c) = (mag(k - 1), mag(k + 1));
        if a > 0.0 && c > 0.0 {
            let (la, lb, lc) = (a.ln(), peak.ln(), c.ln());
            let curvature = la - 2.0 * lb + lc;
            if curvature < 0.0 {
                delta = (0.5 * (la - lc) / curvature).clamp(-0.5, 0.5);
            }
        }
    }
    Some((k as f64 + delta) / (n as f64 * dt))
}

// ---------------------------------------------------------------------------
// Vibration duration
// ---------------------------------------------------------------------------

/// Vibration (settling) duration after an event, seconds.
///
/// From `onset_index` on, the deviation is d_i = |x_i − final_level| and its peak
/// P = max d_i over `signal[onset_index..]`. The result is the time from the onset
/// sample to the last sample with d_i > fraction·P, i.e. (j − onset_index)·dt for
/// that last sample j; after it the deviation stays at or below fraction·P. Sample
/// resolution (no interpolation between samples).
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
    let last = tail
        .iter()
        .rposition(|&x| (x - final_level).abs() > threshold)?;
    Some(last as f64 * dt)
}

#[cfg(test)]
#[path = "signal_tests.rs"]
mod tests;
