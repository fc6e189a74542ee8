use super::*;

fn spec(residue: Residue) -> FatigueSpec {
    let mut p = Params::paper();
    p.fatigue.residue = Some(residue);
    FatigueSpec::new(&p, false)
}

/// Streams `history` through a one-segment counter (all four sections get the same
/// signal) and returns the hoist_car cycles and the summary.
fn stream(history: &[f64], spec: FatigueSpec) -> (Vec<Cycle>, FatigueSummary) {
    let mut c = Counter::new();
    c.reset(1, spec);
    c.record();
    for &s in history {
        c.observe(&[s; 4]);
    }
    let summary = c.finish(1.0);
    let cycles = c
        .take_recorded()
        .into_iter()
        .filter(|r| r.section == RopeSection::HoistCar)
        .map(|r| r.cycle)
        .collect();
    (cycles, summary)
}

fn sorted(mut v: Vec<Cycle>) -> Vec<Cycle> {
    v.sort_by(|a, b| {
        a.range
            .total_cmp(&b.range)
            .then(a.mean.total_cmp(&b.mean))
            .then(a.count.total_cmp(&b.count))
    });
    v
}

/// Total count per range (ranges within 1e-9 relative are one bin).
fn histogram(cycles: &[Cycle]) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    for c in sorted(cycles.to_vec()) {
        match out.last_mut() {
            Some((r, n)) if (c.range - *r).abs() <= 1e-9 * r.abs() => *n += c.count,
            _ => out.push((c.range, c.count)),
        }
    }
    out
}

// --- ASTM E1049-85 --------------------------------------------------------------

/// The load history of ASTM E1049-85, Fig. 6 (points A..I).
const ASTM: [f64; 9] = [-2.0, 1.0, -3.0, 5.0, -1.0, 3.0, -4.0, 4.0, -2.0];

#[test]
fn astm_e1049_worked_example_published_table() {
    // ASTM E1049-85 Fig. 6(f): range (units) -> cycle count; ranges not listed count 0.
    let published = [(3.0, 0.5), (4.0, 1.5), (6.0, 0.5), (8.0, 1.0), (9.0, 0.5)];
    // Worked by hand with 5.4.4: A-B half (S moves to B), B-C half (S to C), E-F full,
    // C-D half (S to D); D-G, G-H, H-I are left and count half.
    let by_hand = [
        (3.0, -0.5, 0.5),
        (4.0, -1.0, 0.5),
        (4.0, 1.0, 1.0),
        (8.0, 1.0, 0.5),
        (9.0, 0.5, 0.5),
        (8.0, 0.0, 0.5),
        (6.0, 1.0, 0.5),
    ];
    let batch = rainflow(&ASTM, Residue::Half);
    let (streamed, _) = stream(&ASTM, spec(Residue::Half));
    for cycles in [&batch, &streamed] {
        assert_eq!(histogram(cycles), published.to_vec());
        let got: Vec<(f64, f64, f64)> = cycles.iter().map(|c| (c.range, c.mean, c.count)).collect();
        assert_eq!(
            got,
            by_hand.to_vec(),
            "ranges, means and counts in counting order"
        );
    }
}

#[test]
fn astm_example_as_a_repeating_history() {
    // 5.4.5 by hand: rearranged to start at 5 (the largest magnitude):
    // 5, -1, 3, -4, 4, -2, 1, -3, 5 closes (-1, 3), (-2, 1), (4, -3), (5, -4).
    let by_hand = sorted(vec![
        Cycle::between(-1.0, 3.0, 1.0),
        Cycle::between(-2.0, 1.0, 1.0),
        Cycle::between(4.0, -3.0, 1.0),
        Cycle::between(5.0, -4.0, 1.0),
    ]);
    assert_eq!(sorted(rainflow(&ASTM, Residue::Repeat)), by_hand);
    assert_eq!(sorted(stream(&ASTM, spec(Residue::Repeat)).0), by_hand);
}

// --- streaming = offline ----------------------------------------------------------

/// xorshift64*: a reproducible random history without a dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A long history with what a stress signal has: oscillation of varying amplitude, noise,
/// slow drift, plateaus (repeated samples) and monotone runs (non-reversal points).
fn random_history(seed: u64, len: usize) -> Vec<f64> {
    let mut rng = Rng(seed);
    let mut h = Vec::with_capacity(len);
    let mut x = 300e6;
    for i in 0..len {
        let t = i as f64 * 1e-3;
        let r = rng.next();
        if r < 0.05 {
            // Plateau: repeat the last sample.
        } else {
            x = 300e6
                + 20e6 * (20.0 * t).sin() * (0.3 * t).cos()
                + 5e6 * (97.0 * t).sin()
                + 2e6 * (rng.next() - 0.5)
                + 1e5 * t;
        }
        h.push(x);
    }
    h
}

#[test]
fn streaming_equals_offline_rainflow_cycle_for_cycle() {
    for seed in [1, 7, 42] {
        let h = random_history(seed, 200_000);
        // The same algorithm in both: the same cycles in the same order.
        let (streamed, _) = stream(&h, spec(Residue::Half));
        let batch = rainflow(&h, Residue::Half);
        assert!(batch.len() > 1000, "a history with many cycles");
        assert_eq!(streamed, batch, "seed {seed}, half");
        // Repeat: the streamed four-point residue closed by doubling against the
        // standard's rearranged history (a different algorithm): the same cycles.
        let (streamed, _) = stream(&h, spec(Residue::Repeat));
        let batch = rainflow(&h, Residue::Repeat);
        assert_eq!(sorted(streamed), sorted(batch), "seed {seed}, repeat");
    }
}

#[test]
fn streaming_equals_offline_on_white_noise() {
    // Every sample a reversal: the stack works at every step.
    let mut rng = Rng(99);
    let h: Vec<f64> = (0..50_000).map(|_| rng.next() - 0.5).collect();
    assert_eq!(
        stream(&h, spec(Residue::Half)).0,
        rainflow(&h, Residue::Half)
    );
    assert_eq!(
        sorted(stream(&h, spec(Residue::Repeat)).0),
        sorted(rainflow(&h, Residue::Repeat))
    );
}

#[test]
fn peaks_and_valleys_drop_plateaus_and_monotone_points() {
    let h = [1.0, 1.0, 2.0, 3.0, 3.0, 1.0, 0.0, 0.0, 4.0, 4.0];
    assert_eq!(peaks_and_valleys(&h), vec![1.0, 3.0, 0.0, 4.0]);
    assert_eq!(peaks_and_valleys(&[2.0, 2.0]), vec![2.0]);
    assert!(peaks_and_valleys(&[]).is_empty());
}

// --- sine: n cycles, damage n / N(2S) ------------------------------------------------

/// mean + amp cos(2 pi i / per_period + phase), i = 0..=n_periods per_period, rounded to
/// whole Pa so that every period has exactly the same samples (rounding noise in the
/// peaks would otherwise make nearly equal ranges compare at random).
fn sampled(n_periods: usize, per_period: usize, amp: f64, mean: f64, phase: f64) -> Vec<f64> {
    let samples = n_periods * per_period;
    (0..=samples)
        .map(|i| {
            let th = 2.0 * std::f64::consts::PI * (i % per_period) as f64 / per_period as f64;
            (mean + amp * (th + phase).cos()).round()
        })
        .collect()
}

#[test]
fn sine_of_amplitude_s_gives_n_cycles_of_range_2s_and_damage_n_over_n2s() {
    let (amp, n) = (30e6, 50);
    let sp = spec(Residue::Repeat);
    let n_2s = sp.curve.cycles_to_failure(2.0 * amp);
    // Starting at a peak (cos): both residue rules give n full-cycle equivalents of 2S.
    // Starting at zero (sin) the window is n whole periods, which `repeat` closes exactly.
    let cases = [
        (Residue::Half, 0.0),
        (Residue::Repeat, 0.0),
        (Residue::Repeat, -std::f64::consts::FRAC_PI_2),
    ];
    for (residue, phase) in cases {
        let h = sampled(n, 64, amp, 320e6, phase);
        let (cycles, summary) = stream(&h, spec(residue));
        let total: f64 = cycles.iter().map(|c| c.count).sum();
        assert!(
            (total - n as f64).abs() < 1e-12,
            "{residue:?} {phase}: {total} cycles"
        );
        for c in &cycles {
            assert!((c.range - 2.0 * amp).abs() < 1e-6 * amp, "{c:?}");
            assert!((c.mean - 320e6).abs() < 1e-6 * amp, "{c:?}");
        }
        let want = n as f64 / n_2s;
        let got = summary.fatigue_damage.unwrap();
        assert!(
            (got / want - 1.0).abs() < 1e-9,
            "damage {got} vs n / N(2S) = {want}"
        );
        assert!((summary.fatigue_life_events.unwrap() * want - 1.0).abs() < 1e-9);
    }
    // The ASTM half-cycle rule on the sine starting at zero keeps the two quarter swings
    // at the ends as half cycles of range S: n - 1/2 cycles of 2S and two halves of S.
    let h = sampled(n, 64, amp, 320e6, -std::f64::consts::FRAC_PI_2);
    let hist = histogram(&stream(&h, spec(Residue::Half)).0);
    assert_eq!(hist.len(), 2);
    assert!((hist[0].0 - amp).abs() < 1e-6 * amp && hist[0].1 == 1.0);
    assert!((hist[1].0 - 2.0 * amp).abs() < 1e-6 * amp && hist[1].1 == n as f64 - 0.5);
}

#[test]
fn stack_holds_only_the_residue() {
    // A steady signal closes a cycle every period: the stack stays a few deep however long
    // it runs.
    for residue in [Residue::Half, Residue::Repeat] {
        let h = sampled(5000, 20, 10e6, 300e6, 0.3);
        let (_, s) = stream(&h, spec(residue));
        assert!(
            s.fatigue_stack_depth <= 5,
            "{residue:?}: {}",
            s.fatigue_stack_depth
        );
    }
    // A ring-down never closes a cycle: its whole residue (every reversal) stays, as the
    // standard requires (a later larger swing would pair with it). A fixed-size stack
    // (the GPU's) must detect this overflow.
    let h: Vec<f64> = (0..=2000)
        .map(|i| {
            300e6
                + 20e6 * (-(i as f64) / 500.0).exp() * (i as f64 * 0.1 * std::f64::consts::PI).cos()
        })
        .collect();
    let reversals = peaks_and_valleys(&h).len();
    let (_, s) = stream(&h, spec(Residue::Half));
    assert_eq!(s.fatigue_stack_depth, reversals);
}

// --- S-N, Miner, Goodman, endurance ---------------------------------------------------

#[test]
fn basquin_curve_through_its_anchor_and_slope() {
    let c = SnCurve {
        exponent: 4.0,
        reference_range: 100e6,
        reference_cycles: 3.4e6,
        endurance_limit: None,
        mean_correction: MeanCorrection::None,
    };
    // DNV-OS-E301 six / multi-strand rope: N = 3.4e14 S^-4 with S in MPa.
    for s_mpa in [20.0, 50.0, 100.0, 300.0] {
        let want = 3.4e14 * f64::powf(s_mpa, -4.0);
        assert!((c.cycles_to_failure(s_mpa * 1e6) / want - 1.0).abs() < 1e-12);
        let cyc = Cycle::between(0.0, s_mpa * 1e6, 1.0);
        assert!((c.damage(&cyc, 1770e6).unwrap() * want - 1.0).abs() < 1e-12);
    }
}

#[test]
fn endurance_limit_and_goodman() {
    let mut c = SnCurve::from_params(&Params::paper().fatigue);
    c.endurance_limit = Some(10e6);
    let small = Cycle::between(300e6, 309e6, 1.0);
    assert_eq!(c.damage(&small, 1770e6), Some(0.0));
    assert_eq!(c.cycles_to_failure(10e6), f64::INFINITY);
    c.endurance_limit = None;
    c.mean_correction = MeanCorrection::Goodman;
    // Mean 885 MPa = R / 2 doubles the equivalent range: damage x 2^m.
    let cyc = Cycle::between(875e6, 895e6, 1.0);
    let plain = SnCurve {
        mean_correction: MeanCorrection::None,
        ..c
    };
    let ratio = c.damage(&cyc, 1770e6).unwrap() / plain.damage(&cyc, 1770e6).unwrap();
    assert!((ratio - 16.0).abs() < 1e-9, "{ratio}");
    // At or above the breaking strength the correction is undefined, never infinite.
    assert_eq!(c.damage(&Cycle::between(1770e6, 1780e6, 1.0), 1770e6), None);
    // A compressive mean earns no credit.
    let comp = Cycle::between(-20e6, 0.0, 1.0);
    assert_eq!(c.damage(&comp, 1770e6), plain.damage(&comp, 1770e6));
}

#[test]
fn zero_and_undefined_damage_leave_the_life_columns_empty() {
    let mut sp = spec(Residue::Half);
    sp.curve.endurance_limit = Some(1e9);
    let h = sampled(10, 32, 1e6, 300e6, 0.0);
    let (_, s) = stream(&h, sp);
    assert_eq!(s.fatigue_damage, Some(0.0));
    assert_eq!(s.fatigue_life_events, None);
    let mut sp = spec(Residue::Half);
    sp.curve.mean_correction = MeanCorrection::Goodman;
    sp.strength = [200e6; 4];
    let (_, s) = stream(&h, sp);
    assert_eq!(s.fatigue_damage, None);
    assert_eq!(s.fatigue_life_events, None);
    assert!(s.fatigue_sections.iter().all(|x| x.damage.is_none()));
}

#[test]
fn steady_runs_report_damage_per_second_and_hours() {
    let mut sp = spec(Residue::Repeat);
    sp.steady = true;
    let mut c = Counter::new();
    c.reset(1, sp);
    let h = sampled(40, 50, 25e6, 300e6, 0.0);
    for &s in &h {
        c.observe(&[s; 4]);
    }
    // 40 periods over 8 s.
    let s = c.finish(8.0);
    let d = s.fatigue_damage.unwrap();
    assert!((s.fatigue_damage_rate.unwrap() - d / 8.0).abs() < 1e-12 * d);
    assert!((s.fatigue_life_hours.unwrap() - 8.0 / d / 3600.0).abs() < 1e-9 * 8.0 / d);
}

#[test]
fn static_offset_moves_the_mean_not_the_range() {
    let mut c = Counter::new();
    let mut sp = spec(Residue::Repeat);
    sp.curve.mean_correction = MeanCorrection::Goodman;
    c.reset(1, sp);
    c.set_static(&[100e6, 200e6, 300e6, 400e6]);
    c.record();
    for &s in &sampled(5, 40, 10e6, 0.0, 0.0) {
        c.observe(&[s; 4]);
    }
    c.finish(1.0);
    let rec = c.take_recorded();
    for (si, section) in RopeSection::ALL.into_iter().enumerate() {
        let mine: Vec<_> = rec.iter().filter(|r| r.section == section).collect();
        assert_eq!(mine.len(), 5);
        for r in mine {
            assert!((r.cycle.mean - 100e6 * (si + 1) as f64).abs() < 1.0);
            assert!((r.cycle.range - 20e6).abs() < 1.0);
        }
    }
}

/// A steady window of whole periods defaults to the repeating residue: on a periodic
/// stress history of n whole periods (two reversal pairs per period, starting anywhere in
/// the period) it counts a whole number of cycles per period, the same in every window
/// length, where the half-cycle rule leaves a fraction (the residue's half cycles) that
/// biases a damage rate by up to about half a cycle per window.
#[test]
fn steady_runs_default_to_the_repeat_residue_whole_cycles_per_period() {
    let p = Params::paper();
    assert_eq!(p.fatigue.residue, None);
    assert_eq!(
        FatigueSpec::for_window(&p, true, true).residue,
        Residue::Repeat
    );
    assert_eq!(FatigueSpec::new(&p, true).residue, Residue::Half);
    assert_eq!(FatigueSpec::new(&p, false).residue, Residue::Half);
    let mut q = p;
    q.fatigue.residue = Some(Residue::Half);
    assert_eq!(
        FatigueSpec::for_window(&q, true, true).residue,
        Residue::Half
    );

    let per = 96;
    // 300 MPa + 20 cos(th + 1.1) + 12 cos(3 th + 0.4) MPa: per period one large cycle and
    // two small ones, whole Pa so every period holds the same samples.
    let history = |periods: usize| -> Vec<f64> {
        (0..=periods * per)
            .map(|i| {
                let th = 2.0 * std::f64::consts::PI * (i % per) as f64 / per as f64;
                (300e6 + 20e6 * (th + 1.1).cos() + 12e6 * (3.0 * th + 0.4).cos()).round()
            })
            .collect()
    };
    let per_period = |periods: usize, sp: FatigueSpec| {
        let (cycles, _) = stream(&history(periods), sp);
        cycles.iter().map(|c| c.count).sum::<f64>() / periods as f64
    };
    let steady = FatigueSpec::for_window(&p, true, true);
    let one = per_period(1, steady);
    assert_eq!(one.fract(), 0.0, "{one} cycles in one period");
    assert!(one >= 2.0, "{one}");
    for periods in [7, 20, 31] {
        let got = per_period(periods, steady);
        assert_eq!(got, one, "{periods} periods: {got} cycles per period");
    }
    // The half-cycle rule on the same windows: not a whole number per period, and the
    // excess shrinks as 1 / window.
    let half = FatigueSpec::new(&p, false);
    let (h7, h31) = (per_period(7, half), per_period(31, half));
    assert!(h7.fract() != 0.0 && h31.fract() != 0.0, "{h7} {h31}");
    assert!((h31 - one).abs() < (h7 - one).abs(), "{h7} {h31} vs {one}");
}

/// The default on a real steady run: a window of 25 whole eccentric periods closes the
/// residue as repeating and counts exactly 25 cycles in each section's worst segment; the
/// default 8 s window (25.46 periods) is no whole number of periods, so its residue
/// stays half cycles (closing it as repeating would join two ends of different phase).
#[test]
fn a_steady_run_of_whole_periods_counts_whole_cycles() {
    use crate::excitation::Scenario;
    use crate::simulate::{with_scenario, Prepared};
    let mut p = with_scenario(&Params::paper(), Some(Scenario::Eccentric));
    let period = std::f64::consts::TAU * p.sheave.radius / p.run.speed;
    let run = |p: &Params| {
        let prep = Prepared::new(p).unwrap();
        (prep.window().fatigue.residue, prep.run().fatigue.unwrap())
    };
    let (residue, f) = run(&p);
    assert_eq!(residue, Residue::Half);
    assert!(f.fatigue_sections.iter().any(|s| s.cycles.fract() != 0.0));
    p.sim.duration = p.sim.settle + 25.0 * period;
    let (residue, f) = run(&p);
    assert_eq!(residue, Residue::Repeat);
    for s in &f.fatigue_sections {
        assert_eq!(s.cycles, 25.0, "{s:?}");
    }
    assert!(f.fatigue_damage_rate.is_some());
}
