//! Spectra of a record, all from one Hann-windowed transform: the dominant frequency
//! (block means on the fly, [`Decimator`], and the power spectrum with a cached FFT plan,
//! [`Spectrum`]) and the amplitude spectrum of a whole record ([`amplitude_spectrum`]).

use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use std::f64::consts::PI;
use std::sync::Arc;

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

    /// Adds the Hann-windowed power spectrum of `seg` (mean `mean` removed, zero-padded to
    /// SPECTRUM_LEN) to `self.power`.
    fn add_segment(&mut self, seg: &[f64], mean: f64) {
        let (buffer, work) = (&mut self.buffer[..], &mut self.work[..]);
        windowed_fft(&*self.fft, seg, mean, &self.hann, buffer, work);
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
        let mean = mean(record);
        self.power.fill(0.0);
        if m <= n {
            hann_window(&mut self.hann, m);
            self.add_segment(record, mean);
        } else {
            hann_window(&mut self.hann, n);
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

/// The mean of a non-empty record.
fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// A periodic Hann window of `len` samples into `hann` (left as it is when it already has
/// that length: every variant of a sweep usually has the same).
fn hann_window(hann: &mut Vec<f64>, len: usize) {
    if hann.len() != len {
        hann.clear();
        hann.extend((0..len).map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / len as f64).cos()));
    }
}

/// The windowed transform every spectrum here is taken from: `seg` with `mean` removed,
/// times `hann` (as long as `seg`), zero-padded to the transform's length
/// (`buffer.len()`), into `buffer`, transformed in place by `fft` (`work` its scratch).
fn windowed_fft(
    fft: &dyn Fft<f64>,
    seg: &[f64],
    mean: f64,
    hann: &[f64],
    buffer: &mut [Complex<f64>],
    work: &mut [Complex<f64>],
) {
    for (b, (&x, &w)) in buffer.iter_mut().zip(seg.iter().zip(hann)) {
        *b = Complex::new((x - mean) * w, 0.0);
    }
    for b in &mut buffer[seg.len()..] {
        *b = Complex::new(0.0, 0.0);
    }
    fft.process_with_scratch(buffer, work);
}

/// Single-sided amplitude spectrum of `signal` sampled every `dt` s (mean removed,
/// periodic Hann window, amplitude-corrected, one transform of the whole record) up to
/// 25 Hz, and the bin width; empty (and a NaN width) for fewer than 8 samples or a `dt`
/// that is not positive.
pub fn amplitude_spectrum(signal: &[f64], dt: f64) -> (Vec<(f64, f64)>, f64) {
    let n = signal.len();
    if n < 8 || dt.is_nan() || dt <= 0.0 {
        return (Vec::new(), f64::NAN);
    }
    let fft = FftPlanner::new().plan_fft_forward(n);
    let mut hann = Vec::with_capacity(n);
    hann_window(&mut hann, n);
    let mut buffer = vec![Complex::new(0.0, 0.0); n];
    let mut work = vec![Complex::new(0.0, 0.0); fft.get_inplace_scratch_len()];
    windowed_fft(&*fft, signal, mean(signal), &hann, &mut buffer, &mut work);
    let bin = 1.0 / (n as f64 * dt);
    // Hann coherent gain 0.5; single-sided doubles.
    let scale = 2.0 / (0.5 * n as f64);
    let spec = (1..=n / 2)
        .map(|k| (k as f64 * bin, buffer[k].norm() * scale))
        .take_while(|(f, _)| *f <= 25.0)
        .collect();
    (spec, bin)
}

/// [`Spectrum::dominant_frequency`] with a fresh (unshared) plan.
pub fn dominant_frequency(record: &[f64], rate: f64) -> Option<f64> {
    Spectrum::new().dominant_frequency(record, rate)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tone(n: usize, dt: f64, parts: &[(f64, f64)], offset: f64) -> Vec<f64> {
        (0..n)
            .map(|i| {
                let t = i as f64 * dt;
                offset
                    + parts
                        .iter()
                        .map(|&(a, f)| a * (2.0 * PI * f * t).sin())
                        .sum::<f64>()
            })
            .collect()
    }

    #[test]
    fn dominant_frequency_two_tones() {
        // 8000 samples at 1 kHz: longer than SPECTRUM_LEN, so Welch segments.
        let rate = 1000.0;
        let signal = tone(8000, 1.0 / rate, &[(1.0, 3.18), (0.3, 7.0)], 2.0);
        let f = dominant_frequency(&signal, rate).expect("valid record");
        let bin = rate / SPECTRUM_LEN as f64;
        assert!((f - 3.18).abs() < 0.05 * bin, "f = {f}");
    }

    #[test]
    fn dominant_frequency_of_a_short_record_is_interpolated() {
        // 1000 samples at 100 Hz, zero-padded to SPECTRUM_LEN: within a twentieth of the
        // record's own resolution 1 / (n dt) = 0.1 Hz, on and off its bins.
        let (n, rate) = (1000, 100.0);
        for k in 0..=10 {
            let f_true = 2.0 + 0.05 * k as f64;
            let f = dominant_frequency(&tone(n, 1.0 / rate, &[(1.0, f_true)], 0.0), rate)
                .expect("valid");
            assert!((f - f_true).abs() < 0.005, "true {f_true}, got {f}");
        }
    }

    #[test]
    fn dominant_frequency_skips_the_quasi_static_part() {
        // A braking-like record: a large slow deceleration pulse (0.1 Hz scale) and a small
        // 4 Hz ringing. The largest spectral value is near 0 Hz; the vibration is the 4 Hz.
        let (rate, n) = (200.0, 1600);
        let signal: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 / rate;
                let slow = -0.5
                    * (1.0 - (-t / 0.1).exp())
                    * if t < 3.0 { 1.0 } else { (-(t - 3.0)).exp() };
                slow + 0.05 * (-t / 3.0).exp() * (2.0 * PI * 4.0 * t).sin()
            })
            .collect();
        let f = dominant_frequency(&signal, rate).expect("valid");
        assert!((f - 4.0).abs() < 0.05, "f = {f}");
    }

    #[test]
    fn dominant_frequency_rejects_bad_input() {
        assert_eq!(
            dominant_frequency(&[1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0], 100.0),
            None
        );
        let mut s = tone(64, 0.01, &[(1.0, 5.0)], 0.0);
        assert_eq!(dominant_frequency(&s, 0.0), None);
        assert_eq!(dominant_frequency(&s, f64::NAN), None);
        assert_eq!(dominant_frequency(&[3.0; 64], 100.0), None);
        s[10] = f64::NAN;
        assert_eq!(dominant_frequency(&s, 100.0), None);
    }

    #[test]
    fn spectrum_reuse_and_decimation() {
        let mut spectrum = Spectrum::new();
        for (n, f_true) in [(4096, 11.3), (1000, 4.2), (4096, 2.7), (9000, 6.1)] {
            let s = tone(n, 1e-3, &[(1.0, f_true)], 0.0);
            let a = spectrum.dominant_frequency(&s, 1e3).expect("valid");
            let b = dominant_frequency(&s, 1e3).expect("valid");
            assert_eq!(a, b);
            assert!((a - f_true).abs() < 0.05, "{n}: {a} vs {f_true}");
        }
        // Block means: the factor keeps the rate at or above SPECTRUM_MIN_RATE.
        for dt in [1e-5, 3.9e-4, 1e-3, 4e-3, 1e-2] {
            let k = Decimator::factor(dt);
            let rate = 1.0 / (k as f64 * dt);
            assert!(
                rate >= SPECTRUM_MIN_RATE.min(1.0 / dt) - 1e-9,
                "dt {dt}: k {k}"
            );
            assert!(k == 1 || rate < 2.0 * SPECTRUM_MIN_RATE, "dt {dt}: k {k}");
        }
        let mut d = Decimator::default();
        d.reset(1.0 / 600.0); // k = 3
        assert_eq!(d.block(), 3);
        for x in [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0] {
            d.push(x);
        }
        assert_eq!(d.record(), &[2.0, 5.0]);
    }
}
