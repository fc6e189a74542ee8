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

fn summarise_band(signal: &[f64], band: f64) -> PpSummary {
    let mut pp = HalfCyclePp::with_band(band);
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
    // 12 crossings in 2 s -> 13 half-cycles (the partial first and last included) -> 13
    // values: a (the first swing from rest), 11 x 2a, a + the small last one.
    assert_eq!(s.count, 13);
    assert!(rel_err(s.max_pp, 2.0 * a) < 1e-3, "{s:?}");
    assert!(rel_err(s.a95_pp, 2.0 * a) < 1e-3, "{s:?}");
}

#[test]
fn pp_hand_built_half_cycles() {
    // Every half-cycle counts, the first after a rest of peak 0 and the open last one:
    // 0 + 0.5, 0.5 + 1, 1 + 2, 2 + 3, 3 + 1, 1 + 5.
    let s = summarise(&half_cycles(&[-0.5, 1.0, -2.0, 3.0, -1.0, 5.0]));
    assert_eq!(
        s,
        PpSummary {
            max_pp: 6.0,
            a95_pp: 6.0,
            count: 6
        }
    );
}

#[test]
fn pp_first_swing_from_rest_is_counted() {
    // A response that starts from rest at the window opening: its largest swing is the
    // first, and both its excursion from rest (2) and its pair (2 + 1) count.
    let signal = [
        0.0, 0.0, 0.0, 1.0, 2.0, 1.0, -0.5, -1.0, -0.5, 0.2, 0.4, 0.1,
    ];
    let mut pp = HalfCyclePp::new();
    signal.iter().for_each(|&x| pp.push(x));
    let s = pp.finish();
    // Half-cycles 2, -1, 0.4 -> values 2, 3, 1.4.
    assert_eq!((s.count, s.max_pp, s.a95_pp), (3, 3.0, 3.0));
    // finish() leaves the state alone: more samples continue the open half-cycle.
    assert_eq!(pp.finish(), s);
    pp.push(0.9);
    assert_eq!(pp.finish().max_pp, 3.0);
    assert_eq!(pp.finish().count, 3);
    pp.push(-3.0);
    let s = pp.finish();
    assert_eq!((s.count, s.max_pp), (4, 3.9));
}

#[test]
fn pp_exact_zeros() {
    // Touching zero inside a half-cycle does not split it; zeros at a crossing
    // belong to neither side.
    let signal = [
        -1.0, 0.0, 0.5, 1.5, 0.0, 0.7, 0.0, 0.0, -2.0, -0.2, 0.0, -1.0, 0.0, 4.0, 0.0, -9.0,
    ];
    // Half-cycles: -1, +1.5, -2.0, +4.0, -9 -> P-P 1, 2.5, 3.5, 6.0, 13.
    let s = summarise(&signal);
    assert_eq!(s.count, 5);
    assert_eq!(s.max_pp, 13.0);
    assert_eq!(s.a95_pp, 13.0);
}

#[test]
fn pp_hysteresis_band_keeps_small_wiggles_inside_a_half_cycle() {
    // A swing that lingers near zero with a wiggle of 8e-4 on the other side.
    let signal = [1.0, 3.0, 1.0, 5e-4, -8e-4, 5e-4, 1.0, 2.0, -1.0, -4.0, -1.0];
    // Band 1e-3: half-cycles +3, -4 -> 3, 7.
    let s = summarise_band(&signal, 1e-3);
    assert_eq!((s.count, s.max_pp), (2, 7.0));
    // Without the band the wiggle is a half-cycle and cuts the swing: 3, 3.0008,
    // 2.0008, 6.
    let s = summarise_band(&signal, 0.0);
    assert_eq!(s.count, 4);
    assert!((s.max_pp - 6.0).abs() < 1e-12);
    // Samples within the band before the first swing are rest.
    let s = summarise_band(&[5e-4, -9e-4, 0.0, 2.0, -1.0], 1e-3);
    assert_eq!((s.count, s.max_pp), (2, 3.0));
}

#[test]
fn pp_negligible_added_input_moves_the_values_by_its_own_size() {
    // A decaying transient from rest, plus a sinusoid of amplitude eps smaller than the
    // band at any phase: the half-cycles stay the same, each peak moves by at most eps,
    // so max P-P and A95 move by at most 2 eps.
    let dt = 1e-3;
    let transient =
        |t: f64| (-t / 0.8).exp() * (2.0 * PI * 1.2 * t).sin() * (1.0 - (-t / 0.05).exp());
    // 4 s: every half-cycle stays well above the band (the tail ends near 7e-3).
    let base: Vec<f64> = (0..4000).map(|i| transient(i as f64 * dt)).collect();
    let s0 = summarise_band(&base, 1e-3);
    let eps = 2e-4;
    for k in 0..12 {
        let phase = k as f64 * 0.5;
        let noisy: Vec<f64> = base
            .iter()
            .enumerate()
            .map(|(i, &x)| x + eps * (2.0 * PI * 3.18 * i as f64 * dt + phase).cos())
            .collect();
        let s = summarise_band(&noisy, 1e-3);
        assert_eq!(s.count, s0.count, "phase {phase}");
        assert!(
            (s.max_pp - s0.max_pp).abs() <= 2.0 * eps,
            "phase {phase}: {s:?} vs {s0:?}"
        );
        assert!(
            (s.a95_pp - s0.a95_pp).abs() <= 2.0 * eps,
            "phase {phase}: {s:?} vs {s0:?}"
        );
    }
}

#[test]
fn pp_percentile_is_nearest_rank() {
    // Peaks 1..=41 alternate in sign -> P-P 1 (from rest), 3, 5, ..., 81 (41 values);
    // rank ceil(0.95 * 41) = 39 -> 77.
    let mut peaks: Vec<f64> = (1..=41)
        .map(|k| if k % 2 == 0 { -(k as f64) } else { k as f64 })
        .collect();
    let s = summarise(&half_cycles(&peaks));
    assert_eq!((s.count, s.max_pp, s.a95_pp), (41, 81.0, 77.0));

    // Descending: 41 (from rest), 81, 79, ..., 3: the 39th smallest is again 77.
    peaks.reverse();
    let s = summarise(&half_cycles(&peaks));
    assert_eq!((s.count, s.max_pp, s.a95_pp), (41, 81.0, 77.0));

    // 20 values 1, 3, ..., 39: rank ceil(0.95 * 20) = 19 exactly (no float round-up
    // to 20) -> 37.
    let peaks: Vec<f64> = (1..=20)
        .map(|k| if k % 2 == 0 { -(k as f64) } else { k as f64 })
        .collect();
    let s = summarise(&half_cycles(&peaks));
    assert_eq!((s.count, s.max_pp, s.a95_pp), (20, 39.0, 37.0));
}

#[test]
fn pp_few_half_cycles() {
    let empty = PpSummary {
        max_pp: 0.0,
        a95_pp: 0.0,
        count: 0,
    };
    assert_eq!(summarise(&[]), empty);
    assert_eq!(summarise(&[0.0, 0.0]), empty);
    assert_eq!(summarise_band(&[5e-4, -5e-4], 1e-3), empty);
    // One swing from rest: its excursion.
    let s = summarise(&half_cycles(&[1.0]));
    assert_eq!((s.count, s.max_pp, s.a95_pp), (1, 1.0, 1.0));
    let s = summarise(&half_cycles(&[1.0, -1.0]));
    assert_eq!((s.count, s.max_pp, s.a95_pp), (2, 2.0, 2.0));
    let s = summarise(&half_cycles(&[1.0, -2.0, 3.0, -1.0]));
    assert_eq!((s.count, s.max_pp, s.a95_pp), (4, 5.0, 5.0));
}

/// Feeding a record in pieces of any length gives the values of feeding it whole (the
/// block evaluation carries its state across the pieces), crossings at the pieces' ends
/// included.
#[test]
fn pp_push_all_in_pieces_is_the_whole_record() {
    let signal: Vec<f64> = (0..400)
        .map(|i| (i as f64 * 0.09).sin() * (1.0 + 0.5 * (i as f64 * 0.013).cos()))
        .collect();
    let mut whole = HalfCyclePp::with_band(0.05);
    for &x in &signal {
        whole.push(x);
    }
    for piece in [1, 2, 3, 7, 48, 399] {
        let mut pieces = HalfCyclePp::with_band(0.05);
        for c in signal.chunks(piece) {
            pieces.push_all(c);
        }
        assert_eq!(pieces.finish(), whole.clone().finish(), "pieces of {piece}");
    }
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
    assert_eq!(pp.finish().max_pp, 6.0);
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
        let f =
            dominant_frequency(&tone(n, 1.0 / rate, &[(1.0, f_true)], 0.0), rate).expect("valid");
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
            let slow =
                -0.5 * (1.0 - (-t / 0.1).exp()) * if t < 3.0 { 1.0 } else { (-(t - 3.0)).exp() };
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

// --- Vibration duration -------------------------------------------------------

#[test]
fn vibration_duration_exact_samples() {
    // From onset 2: P = 5, threshold 0.5; the last exceedance is index 4 (1.0), the next
    // sample 0.2: the deviation reaches 0.5 at 4 + 0.5 / 0.8 = 4.625.
    let s = [9.0, 9.0, 5.0, -3.0, 1.0, 0.2, 0.4, 0.1];
    let close = |d: Option<f64>, want: f64| d.is_some_and(|d| (d - want).abs() < 1e-12);
    assert!(close(vibration_duration(&s, 0.5, 2, 0.0, 0.1), 1.3125));
    // Threshold 4.95 right below the peak: between the peak (5) and -3.
    assert!(close(vibration_duration(&s, 0.5, 2, 0.0, 0.99), 0.0125));
    // Still above the threshold at the last sample: the duration runs to it.
    assert_eq!(
        vibration_duration(&[1.0, 0.5, 0.8], 0.5, 0, 0.0, 0.1),
        Some(1.0)
    );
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
    // Interpolated between samples: far better than the sample resolution.
    assert!((d - want).abs() <= 0.01 * dt, "d = {d}, want {want}");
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
    // A NaN before the onset is outside the evaluated range (1 -> 0 crosses 0.1 at 0.9).
    let d = vibration_duration(&[f64::NAN, 1.0, 0.0], 0.1, 1, 0.0, 0.1).expect("valid");
    assert!((d - 0.09).abs() < 1e-15, "{d}");
}
