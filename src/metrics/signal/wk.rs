//! The ISO 2631-1 Wk frequency weighting of vertical whole-body vibration: the exact
//! analog magnitude ([`wk_magnitude`]) and a causal digital filter ([`WkFilter`]: four
//! bilinear biquads), with its steady state for a sinusoid.

use rustfft::num_complex::Complex;
use std::f64::consts::{PI, SQRT_2};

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
    /// LLVM keeps the eight state values on the stack, so each section's chain (a
    /// multiply and three adds, about twelve cycles a sample) also carries a store and a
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

#[cfg(test)]
mod tests {
    use super::*;

    fn rel_err(got: f64, want: f64) -> f64 {
        ((got - want) / want).abs()
    }

    // --- Wk weighting -----------------------------------------------------------

    #[test]
    fn wk_magnitude_matches_iso_2631_table_3() {
        // The printed factors have three significant figures; the exact weighting at
        // the nominal frequencies reproduces them to well within 0.5 %.
        assert_eq!(WK_TABLE.len(), 37);
        for &(f, w) in WK_TABLE {
            let got = wk_magnitude(f);
            assert!(
                rel_err(got, w) < 5e-3,
                "Wk({f} Hz) = {got}, table {w}, rel err {}",
                rel_err(got, w)
            );
        }
    }

    #[test]
    fn wk_table_spot_values() {
        // Guards the table itself against transcription slips.
        let lookup = |f: f64| WK_TABLE.iter().find(|e| e.0 == f).map(|e| e.1);
        assert_eq!(lookup(0.5), Some(0.418));
        assert_eq!(lookup(1.0), Some(0.482));
        assert_eq!(lookup(4.0), Some(0.967));
        assert_eq!(lookup(8.0), Some(1.036));
        assert_eq!(lookup(16.0), Some(0.768));
        assert_eq!(lookup(100.0), Some(0.0887));
        assert!(WK_TABLE.windows(2).all(|w| w[0].0 < w[1].0));
    }

    #[test]
    fn wk_magnitude_edge_inputs() {
        assert_eq!(wk_magnitude(0.0), 0.0);
        assert_eq!(wk_magnitude(f64::INFINITY), 0.0);
        assert!(wk_magnitude(f64::NAN).is_nan());
        assert_eq!(wk_magnitude(-4.0), wk_magnitude(4.0));
        let huge = wk_magnitude(1e300);
        assert!(huge.is_finite() && (0.0..1e-100).contains(&huge));
        let tiny = wk_magnitude(1e-300);
        assert!(tiny.is_finite() && (0.0..1e-100).contains(&tiny));
    }

    #[test]
    fn wk_magnitude_asymptotes() {
        // Low end: H_h ~ (f/f1)², H_s -> (f5/f6)², the rest -> 1.
        let f = 1e-3;
        let want = (f / 0.4_f64).powi(2) * (2.37_f64 / 3.35).powi(2);
        assert!(rel_err(wk_magnitude(f), want) < 1e-4);
        // High end: H_l ~ (f2/f)², H_t ~ f4²/(f3 f), H_s -> 1.
        let f = 1e6;
        let want = (100.0 / f) * (100.0 / f) * (12.5 * 12.5 / (12.5 * f));
        assert!(rel_err(wk_magnitude(f), want) < 1e-4);
    }

    /// |H(e^{j 2π f dt})| of the designed cascade, straight from its coefficients.
    fn digital_magnitude(filter: &WkFilter, f: f64, dt: f64) -> f64 {
        let z1 = Complex::from_polar(1.0, -2.0 * PI * f * dt);
        filter
            .coef
            .iter()
            .map(|c| {
                let num = Complex::new(c[0], 0.0) + z1 * c[1] + z1 * z1 * c[2];
                let den = Complex::new(1.0, 0.0) + z1 * c[3] + z1 * z1 * c[4];
                num / den
            })
            .fold(Complex::new(1.0, 0.0), |acc, h| acc * h)
            .norm()
    }

    /// Steady-state amplitude of the filter's response to a unit sine at `f`, from a
    /// least-squares fit over whole periods after the start-up transient.
    fn measured_gain(dt: f64, f: f64) -> f64 {
        let mut filt = WkFilter::new(dt).expect("valid dt");
        let settle = (30.0 / dt) as usize;
        let per_period = 1.0 / (f * dt);
        let fit_len = (per_period * (4.0 * f).ceil()).round() as usize;
        let (mut sc, mut cc, mut n) = (0.0, 0.0, 0usize);
        for i in 0..settle + fit_len {
            let t = i as f64 * dt;
            let y = filt.step((2.0 * PI * f * t).sin());
            if i >= settle {
                sc += y * (2.0 * PI * f * t).sin();
                cc += y * (2.0 * PI * f * t).cos();
                n += 1;
            }
        }
        2.0 * (sc * sc + cc * cc).sqrt() / n as f64
    }

    #[test]
    fn wk_filter_sine_gain_matches_analog_at_1khz() {
        let table = [(1.0, 0.482), (4.0, 0.967), (8.0, 1.036), (16.0, 0.768)];
        for (f, printed) in table {
            let g = measured_gain(1e-3, f);
            let w = wk_magnitude(f);
            assert!(rel_err(g, w) < 0.01, "{f} Hz: gain {g}, Wk {w}");
            assert!(
                rel_err(g, printed) < 0.01,
                "{f} Hz: gain {g}, table {printed}"
            );
        }
    }

    #[test]
    fn wk_filter_response_accuracy_by_sample_rate() {
        // Documented accuracy up to 20 Hz: ~0.05 % at 1 kHz, < 1 % at 200 Hz, < 3 % at
        // the lowest accepted rate of 100 Hz.
        for (dt, tol) in [
            (1e-4, 2e-4),
            (1e-3, 1e-3),
            (2.5e-3, 4e-3),
            (5e-3, 1e-2),
            (1e-2, 3e-2),
        ] {
            let filt = WkFilter::new(dt).expect("valid dt");
            for &(f, _) in WK_TABLE.iter().filter(|e| e.0 <= 20.0) {
                let e = rel_err(digital_magnitude(&filt, f, dt), wk_magnitude(f));
                assert!(e < tol, "dt {dt}, {f} Hz: rel err {e}");
            }
        }
    }

    #[test]
    fn wk_filter_band_limits_at_1khz() {
        let dt = 1e-3;
        let filt = WkFilter::new(dt).expect("valid dt");
        // The 100 Hz corner is prewarped, so the response there is close to analog.
        assert!(rel_err(digital_magnitude(&filt, 100.0, dt), wk_magnitude(100.0)) < 0.05);
        // Zero at DC and at Nyquist.
        assert!(digital_magnitude(&filt, 0.0, dt) < 1e-12);
        assert!(digital_magnitude(&filt, 500.0, dt) < 1e-12);
    }

    #[test]
    fn wk_filter_rejects_bad_dt() {
        for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY, 0.0101, 1.0, 1e-300] {
            assert!(WkFilter::new(dt).is_none(), "dt {dt} accepted");
        }
        for dt in [0.01, 5e-3, 1e-3, 1e-5] {
            assert!(WkFilter::new(dt).is_some(), "dt {dt} rejected");
        }
    }

    #[test]
    fn wk_filter_constant_input_decays_to_zero() {
        let mut filt = WkFilter::new(1e-3).expect("valid dt");
        let mut y = 1.0;
        for _ in 0..60_000 {
            y = filt.step(9.81);
        }
        assert!(y.abs() < 1e-6, "DC leaks: {y}");
    }

    #[test]
    fn wk_filter_reset_copy_and_nan() {
        let mut a = WkFilter::new(1e-3).expect("valid dt");
        let input: Vec<f64> = (0..500).map(|i| (i as f64 * 0.037).sin()).collect();
        let first: Vec<f64> = input.iter().map(|&x| a.step(x)).collect();
        // A copy carries the state and then evolves independently.
        let mut b = a;
        assert_eq!(a.step(0.5), b.step(0.5));
        a.reset();
        let again: Vec<f64> = input.iter().map(|&x| a.step(x)).collect();
        assert_eq!(first, again);
        assert!(a.step(f64::NAN).is_nan());
        assert!(a.step(1.0).is_nan());
        a.reset();
        assert!(a.step(1.0).is_finite());
    }

    /// The skewed block filter is the sample-by-sample one, bit for bit: at every record
    /// length around its three-sample skew (shorter than it included), from rest and from a
    /// state left by an earlier block, and with a NaN in the record.
    #[test]
    fn wk_filter_run_is_step_by_step_bit_for_bit() {
        let input: Vec<f64> = (0..200)
            .map(|i| (i as f64 * 0.061).sin() + 0.3 * (i as f64 * 0.53).cos())
            .collect();
        for dt in [1e-3, 2.5e-3, 1e-4] {
            let fresh = WkFilter::new(dt).expect("valid dt");
            for len in (0..=9).chain([47, 48, 49, 200]) {
                for warm in [0, 13] {
                    let (mut a, mut b) = (fresh, fresh);
                    for &x in &input[..warm] {
                        a.step(x);
                        b.step(x);
                    }
                    let want: Vec<f64> = input[..len].iter().map(|&x| a.step(x)).collect();
                    let mut got = vec![0.0; len];
                    b.run(&input[..len], &mut got);
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(
                        bits(&got),
                        bits(&want),
                        "dt {dt}, length {len}, warm {warm}"
                    );
                    // The state carries on identically too.
                    assert_eq!(a.step(0.25).to_bits(), b.step(0.25).to_bits());
                }
            }
            let mut with_nan = input[..20].to_vec();
            with_nan[7] = f64::NAN;
            let (mut a, mut b) = (fresh, fresh);
            let want: Vec<f64> = with_nan.iter().map(|&x| a.step(x)).collect();
            let mut got = vec![0.0; with_nan.len()];
            b.run(&with_nan, &mut got);
            assert_eq!(format!("{got:?}"), format!("{want:?}"));
        }
    }

    // --- Wk steady state -----------------------------------------------------------

    #[test]
    fn wk_steady_start_equals_the_settled_filter() {
        // Independent reference: the same filter run from rest until its start-up transient
        // has died out (the slowest pole, the 0.4 Hz high-pass, decays as e^{-1.8 t}).
        let (dt, f, phase) = (1e-3, 3.18, 0.7);
        let w = 2.0 * PI * f * dt;
        let x = |n: usize| 0.8 * (w * n as f64 + phase).cos();
        let mut settled = WkFilter::new(dt).expect("valid dt");
        let warm = 60_000;
        for n in 0..warm {
            settled.step(x(n));
        }
        let mut steady = WkFilter::new(dt).expect("valid dt");
        steady.set_steady(Complex::from_polar(0.8, w * warm as f64 + phase), w);
        let mut worst = 0.0_f64;
        let mut peak = 0.0_f64;
        for n in warm..warm + 2000 {
            let (a, b) = (settled.step(x(n)), steady.step(x(n)));
            worst = worst.max((a - b).abs());
            peak = peak.max(b.abs());
        }
        assert!(
            worst < 1e-12 * peak,
            "steady start off by {worst:e} (peak {peak})"
        );
        // And the steady amplitude is the analog weighting's within the filter's accuracy.
        assert!(
            rel_err(peak / 0.8, wk_magnitude(f)) < 2e-3,
            "gain {}",
            peak / 0.8
        );
    }
}
