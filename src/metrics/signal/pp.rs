//! ISO 18738-1 peak-to-peak values between zero crossings ([`HalfCyclePp`]), with the
//! hysteresis band the CPU accumulator, the ride report and the shader share
//! ([`PP_HYSTERESIS`]).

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

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn rel_err(got: f64, want: f64) -> f64 {
        ((got - want) / want).abs()
    }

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
}
