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

// --- Peak-to-peak between zero crossings --------------------------------------

/// A signal whose half-cycles have the given signed peaks (five samples each).
fn half_cycles(peaks: &[f64]) -> Vec<f64> {
    peaks
        .iter()
        .flat_map(|&p| [0.25 * p, 0.6 * p, p, 0.5 * p, 0.1 * p])
        .collect()
}

fn summarise(signal: &[f64]) -> PpSummary {
    let mut pp = HalfCyclePp::new();
    signal.iter().for_each(|&x| pp.push(x));
    pp.finish()
}

#[test]
fn pp_sine_is_twice_amplitude() {
    let (a, f, dt) = (2.5, 3.0, 1e-4);
    let signal: Vec<f64> = (0..20_000)
        .map(|i| a * (2.0 * PI * f * i as f64 * dt + 0.3).sin())
        .collect();
    let s = summarise(&signal);
    // 12 crossings in 2 s -> 11 complete half-cycles -> 10 values.
    assert_eq!(s.count, 10);
    assert!(rel_err(s.max_pp, 2.0 * a) < 1e-3, "{s:?}");
    assert!(rel_err(s.a95_pp, 2.0 * a) < 1e-3, "{s:?}");
}

#[test]
fn pp_hand_built_half_cycles() {
    // Leading -0.5 and trailing +5 are incomplete and must be ignored.
    let s = summarise(&half_cycles(&[-0.5, 1.0, -2.0, 3.0, -1.0, 5.0]));
    // Complete peaks 1, 2, 3, 1 -> P-P 3, 5, 4.
    assert_eq!(
        s,
        PpSummary {
            max_pp: 5.0,
            a95_pp: 5.0,
            count: 3
        }
    );
}

#[test]
fn pp_exact_zeros() {
    // Touching zero inside a half-cycle does not split it; zeros at a crossing
    // belong to neither side.
    let signal = [
        -1.0, 0.0, 0.5, 1.5, 0.0, 0.7, 0.0, 0.0, -2.0, -0.2, 0.0, -1.0, 0.0, 4.0, 0.0, -9.0,
    ];
    // Complete half-cycles: +1.5, -2.0, +4.0 -> P-P 3.5, 6.0.
    let s = summarise(&signal);
    assert_eq!(s.count, 2);
    assert_eq!(s.max_pp, 6.0);
    assert_eq!(s.a95_pp, 6.0);
}

#[test]
fn pp_percentile_is_nearest_rank() {
    // Peaks 1..=41 alternate in sign -> P-P 3, 5, ..., 81 (40 values);
    // rank ceil(0.95 * 40) = 38 -> 77.
    let mut peaks: Vec<f64> = (1..=41)
        .map(|k| if k % 2 == 0 { -(k as f64) } else { k as f64 })
        .collect();
    let mut framed = [vec![-0.1], peaks.clone(), vec![-0.1]].concat();
    let s = summarise(&half_cycles(&framed));
    assert_eq!((s.count, s.max_pp, s.a95_pp), (40, 81.0, 77.0));

    // Same multiset in descending order.
    peaks.reverse();
    framed = [vec![-0.1], peaks, vec![-0.1]].concat();
    let s = summarise(&half_cycles(&framed));
    assert_eq!((s.count, s.max_pp, s.a95_pp), (40, 81.0, 77.0));

    // 20 values: rank ceil(0.95 * 20) = 19 exactly (no float round-up to 20).
    let peaks: Vec<f64> = (1..=21)
        .map(|k| if k % 2 == 0 { -(k as f64) } else { k as f64 })
        .collect();
    let framed = [vec![-0.1], peaks, vec![-0.1]].concat();
    let s = summarise(&half_cycles(&framed));
    assert_eq!((s.count, s.max_pp, s.a95_pp), (20, 41.0, 39.0));
}

#[test]
fn pp_too_few_half_cycles() {
    let empty = PpSummary {
        max_pp: 0.0,
        a95_pp: 0.0,
        count: 0,
    };
    assert_eq!(summarise(&[]), empty);
    assert_eq!(summarise(&[0.0, 0.0]), empty);
    assert_eq!(summarise(&half_cycles(&[1.0])), empty);
    assert_eq!(summarise(&half_cycles(&[1.0, -1.0])), empty);
    assert_eq!(summarise(&half_cycles(&[1.0, -1.0, 1.0])), empty);
    let s = summarise(&half_cycles(&[1.0, -2.0, 3.0, -1.0]));
    assert_eq!((s.count, s.max_pp, s.a95_pp), (1, 5.0, 5.0));
}

#[test]
fn pp_ignores_non_finite_and_reset_keeps_capacity() {
    let mut signal = half_cycles(&[-0.5, 1.0, -2.0, 3.0, -1.0, 5.0]);
    signal.insert(7, f64::NAN);
    signal.insert(12, f64::INFINITY);
    signal.insert(3, f64::NEG_INFINITY);
    let mut pp = HalfCyclePp::new();
    signal.iter().for_each(|&x| pp.push(x));
    assert_eq!(
        pp.finish(),
        summarise(&half_cycles(&[-0.5, 1.0, -2.0, 3.0, -1.0, 5.0]))
    );

    let long = half_cycles(
        &(0..1000)
            .map(|k| if k % 2 == 0 { 1.0 } else { -1.0 })
            .collect::<Vec<_>>(),
    );
    long.iter().for_each(|&x| pp.push(x));
    let cap = pp.values.capacity();
    assert!(cap >= 998);
    pp.reset();
    assert_eq!(pp.values.capacity(), cap);
    assert_eq!(pp.finish().count, 0);
    half_cycles(&[-0.5, 1.0, -2.0, 3.0, -1.0, 5.0])
        .iter()
        .for_each(|&x| pp.push(x));
    assert_eq!(pp.finish().max_pp, 5.0);
}

// --- Dominant frequency ------------------------------------------------------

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
    let dt = 1e-3;
    let signal = tone(8000, dt, &[(1.0, 3.18), (0.3, 7.0)], 2.0);
    let f = dominant_frequency(&signal, dt).expect("valid record");
    let bin = 1.0 / 8.0;
    assert!((f - 3.18).abs() < bin, "f = {f}");
    // The peak lies 0.44 bin off a bin centre; interpolation recovers it to a
    // small fraction of a bin.
    assert!((f - 3.18).abs() < 0.05 * bin, "f = {f}");
}

#[test]
fn dominant_frequency_bin_width_rule() {
    // n = 1000, dt = 0.01 s -> bins of 1/(n dt) = 0.1 Hz; 2.5 Hz is bin 25.
    let (n, dt) = (1000, 0.01);
    let f = dominant_frequency(&tone(n, dt, &[(1.0, 2.5)], 0.0), dt).expect("valid");
    assert!((f - 2.5).abs() < 1e-9, "f = {f}");
    // Off-bin tones: always within half a bin of the truth, usually far closer.
    for k in 0..=10 {
        let f_true = 2.0 + 0.01 * k as f64;
        let f = dominant_frequency(&tone(n, dt, &[(1.0, f_true)], 0.0), dt).expect("valid");
        assert!((f - f_true).abs() < 0.05 * 0.1, "true {f_true}, got {f}");
    }
}

#[test]
fn dominant_frequency_rejects_bad_input() {
    assert_eq!(
        dominant_frequency(&[1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0], 0.01),
        None
    );
    let mut s = tone(64, 0.01, &[(1.0, 5.0)], 0.0);
    assert_eq!(dominant_frequency(&s, 0.0), None);
    assert_eq!(dominant_frequency(&s, f64::NAN), None);
    assert_eq!(dominant_frequency(&[3.0; 64], 0.01), None);
    s[10] = f64::NAN;
    assert_eq!(dominant_frequency(&s, 0.01), None);
}

#[test]
fn dominant_frequency_nyquist_and_scratch_reuse() {
    // Alternating samples: all energy at the Nyquist bin n/2.
    let alt: Vec<f64> = (0..16)
        .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
        .collect();
    let f = dominant_frequency(&alt, 0.01).expect("valid");
    assert!((f - 50.0).abs() < 1e-9, "f = {f}");

    let mut scratch = FftScratch::new();
    for (n, f_true) in [(4096, 11.3), (1000, 4.2), (4096, 2.7)] {
        let s = tone(n, 1e-3, &[(1.0, f_true)], 0.0);
        let a = dominant_frequency_with(&mut scratch, &s, 1e-3).expect("valid");
        let b = dominant_frequency(&s, 1e-3).expect("valid");
        assert_eq!(a, b);
        assert!((a - f_true).abs() < 0.5 / (n as f64 * 1e-3));
    }
}

// --- Vibration duration -------------------------------------------------------

#[test]
fn vibration_duration_exact_samples() {
    // From onset 2: P = 5, threshold 0.5; the last exceedance is index 4 (1.0).
    let s = [9.0, 9.0, 5.0, -3.0, 1.0, 0.2, 0.4, 0.1];
    assert_eq!(vibration_duration(&s, 0.5, 2, 0.0, 0.1), Some(1.0));
    // The peak sample alone: duration 0.
    assert_eq!(vibration_duration(&s, 0.5, 2, 0.0, 0.99), Some(0.0));
}

#[test]
fn vibration_duration_exponential_decay() {
    let (tau, dt, onset) = (0.3, 1e-3, 500);
    let signal: Vec<f64> = (0..3000)
        .map(|i| {
            if i < onset {
                10.0 // before the onset: ignored
            } else {
                (-((i - onset) as f64 * dt) / tau).exp()
            }
        })
        .collect();
    let d = vibration_duration(&signal, dt, onset, 0.0, 0.1).expect("valid");
    let want = tau * 10f64.ln();
    assert!((d - want).abs() <= dt, "d = {d}, want {want}");
}

#[test]
fn vibration_duration_damped_sine() {
    let (f, tau, dt, level) = (2.0, 0.5, 1e-3, 1.5);
    let w = 2.0 * PI * f;
    let signal: Vec<f64> = (0..5000)
        .map(|i| {
            let t = i as f64 * dt;
            level + (-t / tau).exp() * (w * t).sin()
        })
        .collect();
    // Analytic peak of e^{-t/τ} sin(ωt): at tan(ωt) = ωτ.
    let t_pk = (w * tau).atan() / w;
    let p = (-t_pk / tau).exp() * (w * t_pk).sin();
    let t_env = tau * (1.0 / (0.1 * p)).ln();
    let d = vibration_duration(&signal, dt, 0, level, 0.1).expect("valid");
    assert!((d - t_env).abs() < 0.5 / f, "d = {d}, envelope {t_env}");
    assert!(d <= t_env + dt, "exceedance after the envelope crossing");
}

#[test]
fn vibration_duration_rejects_bad_input() {
    let s = [0.0, 1.0, 0.5, 0.1];
    assert_eq!(vibration_duration(&s, 0.1, 4, 0.0, 0.1), None);
    assert_eq!(vibration_duration(&s, 0.1, 99, 0.0, 0.1), None);
    assert_eq!(vibration_duration(&[], 0.1, 0, 0.0, 0.1), None);
    assert_eq!(vibration_duration(&[2.0; 5], 0.1, 0, 2.0, 0.1), None);
    assert_eq!(vibration_duration(&s, 0.0, 0, 0.0, 0.1), None);
    assert_eq!(vibration_duration(&s, f64::NAN, 0, 0.0, 0.1), None);
    assert_eq!(vibration_duration(&s, 0.1, 0, f64::NAN, 0.1), None);
    assert_eq!(vibration_duration(&s, 0.1, 0, 0.0, 1.0), None);
    assert_eq!(vibration_duration(&s, 0.1, 0, 0.0, -0.1), None);
    assert_eq!(vibration_duration(&s, 0.1, 0, 0.0, f64::NAN), None);
    assert_eq!(
        vibration_duration(&[0.0, 1.0, f64::NAN], 0.1, 0, 0.0, 0.1),
        None
    );
    // A NaN before the onset is outside the evaluated range.
    assert_eq!(
        vibration_duration(&[f64::NAN, 1.0, 0.0], 0.1, 1, 0.0, 0.1),
        Some(0.0)
    );
}
