//! The ISO 18738-1 ride report of one trip, from the sampled vertical (z) acceleration of
//! the car, profile plus vibration, as a ride-quality analyser records it: maximum
//! acceleration, deceleration and jerk after the 10 Hz low-pass, the boundaries of the
//! constant-speed region, and the Wk-weighted peak-to-peak vibration (max and A95) in
//! that region and over the whole trip. Pure signal processing on a record: it knows
//! nothing of the model (docs/model.md section 9 states every definition and its source).

use serde::Serialize;

use super::signal::{HalfCyclePp, WkFilter, PP_HYSTERESIS, WK_MIN_SAMPLE_RATE};
use crate::error::{Error, ParamError, UsageError};
use crate::params::{A95Rank, Lowpass, Ride};

/// -3 dB corner of the low-pass applied before acceleration, deceleration and jerk are
/// read, Hz (ISO 18738-1).
pub const LOWPASS_HZ: f64 = 10.0;

/// Jerk is the derivative of the low-passed acceleration averaged over this window, s
/// (centred), i.e. the acceleration difference across the window divided by its length.
pub const JERK_WINDOW_S: f64 = 0.5;

/// Levels of an acceleration edge, as fractions of that phase's peak, between which the
/// edge is fitted by a straight line; the boundary is where the line reaches zero.
pub const EDGE_LOW: f64 = 0.2;
pub const EDGE_HIGH: f64 = 0.8;

/// Length of the running median that separates the profile's acceleration from the
/// vibration before the boundaries are located, s. A running median leaves a monotonic
/// stretch of a signal exactly as it is (so the constant-jerk edges of a profile keep
/// their feet) and removes an oscillation it spans several periods of (the vibration).
pub const BOUNDARY_MEDIAN_S: f64 = 2.0;

/// Sampling rate the boundaries are located at, Hz (the 10 Hz low-passed signal carries
/// nothing above 50 Hz worth a millisecond grid here).
const BOUNDARY_RATE_HZ: f64 = 100.0;

/// The ride report of one trip (SI units; times from the start of the record).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RideReport {
    /// Largest acceleration in the direction of travel, m/s^2 (after the zero-phase
    /// 10 Hz low-pass by default; an instrument's is causal, `ride.lowpass = causal`).
    pub acc_max: f64,
    /// Largest deceleration (acceleration against the direction of travel), m/s^2.
    pub dec_max: f64,
    /// Largest |jerk|, m/s^3: the low-passed acceleration's difference across a centred
    /// [`JERK_WINDOW_S`], so a constant-jerk phase shorter than that reads its mean over
    /// the window (a 0.4 s phase reads 80 % of its jerk).
    pub jerk_max: f64,
    /// Start and end of motion (the feet of the first and last acceleration edges), s.
    pub trip_start_s: Option<f64>,
    pub trip_end_s: Option<f64>,
    /// Boundaries of the constant-speed region, s (the feet of the profile's edges found
    /// through a running median; a tool that takes 95 % of the top speed starts earlier
    /// and ends later); `None` when the trip never runs at constant speed.
    pub cruise_start_s: Option<f64>,
    pub cruise_end_s: Option<f64>,
    /// Wk-weighted z vibration in the constant-speed region: largest peak-to-peak and
    /// A95 (nearest rank, the ceil(0.95 n)-th smallest of n half-cycle values; one rank
    /// higher with `ride.a95_rank = next`), m/s^2.
    pub cruise_wk_max_pp: Option<f64>,
    pub cruise_wk_a95_pp: Option<f64>,
    /// The same from the start to the end of motion (the whole record when no motion
    /// boundary is found), m/s^2.
    pub trip_wk_max_pp: f64,
    pub trip_wk_a95_pp: f64,
}

/// The processed signals behind a [`RideReport`], one value per input sample.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RideSignals {
    /// 10 Hz low-passed z acceleration, m/s^2.
    pub acc: Vec<f64>,
    /// Jerk, m/s^3.
    pub jerk: Vec<f64>,
    /// Wk-weighted z acceleration, m/s^2.
    pub wk: Vec<f64>,
}

/// Coefficients `[b0, b1, b2, a1, a2]` of a 2nd-order Butterworth low-pass at `fc` Hz by
/// the bilinear transform prewarped at `fc` (a two-line design; a filter crate would add
/// a dependency for one biquad, as `WkFilter` already argues).
fn butterworth2(fc: f64, dt: f64) -> [f64; 5] {
    let k = (std::f64::consts::PI * fc * dt).tan();
    let norm = 1.0 / (1.0 + std::f64::consts::SQRT_2 * k + k * k);
    let b0 = k * k * norm;
    [
        b0,
        2.0 * b0,
        b0,
        2.0 * (k * k - 1.0) * norm,
        (1.0 - std::f64::consts::SQRT_2 * k + k * k) * norm,
    ]
}

/// One pass of a unit-DC-gain biquad (direct form II transposed) over `x`, starting in
/// the steady state of its first sample (the car is at rest before the record).
fn biquad_pass(c: &[f64; 5], x: impl Iterator<Item = f64>, first: f64) -> Vec<f64> {
    let [b0, b1, b2, a1, a2] = *c;
    let (mut s1, mut s2) = ((1.0 - b0) * first, (b2 - a2) * first);
    x.map(|u| {
        let y = b0 * u + s1;
        s1 = b1 * u - a1 * y + s2;
        s2 = b2 * u - a2 * y;
        y
    })
    .collect()
}

/// The 10 Hz low-pass: a 2nd-order Butterworth run forwards and backwards (zero phase, so
/// no boundary is delayed), its corner raised so that the pair is -3 dB at
/// [`LOWPASS_HZ`]: |H|^2 = 1 / (1 + (f / fc)^4) = 1 / sqrt(2) at 10 Hz.
pub fn lowpass(x: &[f64], dt: f64) -> Vec<f64> {
    if x.is_empty() {
        return Vec::new();
    }
    let fc = LOWPASS_HZ / (std::f64::consts::SQRT_2 - 1.0).powf(0.25);
    let c = butterworth2(fc, dt);
    let forward = biquad_pass(&c, x.iter().copied(), x[0]);
    let last = forward[forward.len() - 1];
    let mut back = biquad_pass(&c, forward.iter().rev().copied(), last);
    back.reverse();
    back
}

/// The 10 Hz low-pass as an instrument runs it: one forward pass of the 2nd-order
/// Butterworth with its corner at [`LOWPASS_HZ`] (-3 dB there, -12 dB/octave above),
/// from the steady state of the first sample. Causal, so it lags: sqrt(2) / (2 pi 10 Hz)
/// = 22.5 ms at low frequency.
pub fn lowpass_causal(x: &[f64], dt: f64) -> Vec<f64> {
    match x.first() {
        Some(&first) => biquad_pass(&butterworth2(LOWPASS_HZ, dt), x.iter().copied(), first),
        None => Vec::new(),
    }
}

/// Jerk from the low-passed acceleration: the centred difference across
/// [`JERK_WINDOW_S`] (the window's mean derivative). Before the first and after the last
/// sample the car is at rest, so the record is held at its end values there.
pub fn jerk(acc: &[f64], dt: f64) -> Vec<f64> {
    let n = acc.len();
    let m = ((0.5 * JERK_WINDOW_S / dt).round() as usize).max(1);
    let span = 2.0 * m as f64 * dt;
    (0..n)
        .map(|i| (acc[(i + m).min(n - 1)] - acc[i.saturating_sub(m)]) / span)
        .collect()
}

/// Where the least-squares line through (i dt, y_i), i in `range`, reaches zero.
fn line_zero(y: &[f64], range: std::ops::RangeInclusive<usize>, dt: f64) -> Option<f64> {
    let (i0, i1) = (*range.start(), *range.end());
    if i1 <= i0 || i1 >= y.len() {
        return None;
    }
    let count = (i1 - i0 + 1) as f64;
    let t_mean = 0.5 * (i0 + i1) as f64 * dt;
    let y_mean = y[i0..=i1].iter().sum::<f64>() / count;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (i, &v) in y.iter().enumerate().take(i1 + 1).skip(i0) {
        let dt_i = i as f64 * dt - t_mean;
        sxy += dt_i * (v - y_mean);
        sxx += dt_i * dt_i;
    }
    let slope = sxy / sxx;
    let t = t_mean - y_mean / slope;
    (slope != 0.0 && t.is_finite()).then_some(t)
}

/// The foot of the edge between a phase of `y` and rest; `phase` is the index of the
/// phase's maximum and its level (> 0). Searching `forward` (the falling edge after the
/// maximum) or backward (the rising edge before it), the samples from the last one at
/// [`EDGE_HIGH`] of the level or above to the first one at [`EDGE_LOW`] or below are
/// fitted by a line, exact for the constant-jerk edge of a profile.
fn edge_foot(y: &[f64], phase: (usize, f64), forward: bool, dt: f64) -> Option<f64> {
    let (ip, yp) = phase;
    let (lo, hi) = (EDGE_LOW * yp, EDGE_HIGH * yp);
    let range = if forward {
        let i_lo = (ip + 1..y.len()).find(|&i| y[i] <= lo)?;
        let i_hi = (ip..i_lo).rev().find(|&i| y[i] >= hi)?;
        i_hi..=i_lo
    } else {
        let i_lo = (0..ip).rev().find(|&i| y[i] <= lo)?;
        let i_hi = (i_lo + 1..=ip).find(|&i| y[i] >= hi)?;
        i_lo..=i_hi
    };
    line_zero(y, range, dt)
}

/// Running median of `x` over `2 half + 1` samples, the record held at its end values
/// beyond its ends (the car is at rest before and after).
fn running_median(x: &[f64], half: usize) -> Vec<f64> {
    let n = x.len();
    let mut window = Vec::with_capacity(2 * half + 1);
    (0..n)
        .map(|i| {
            window.clear();
            window.extend(
                (i as isize - half as isize..=(i + half) as isize)
                    .map(|k| x[k.clamp(0, n as isize - 1) as usize]),
            );
            *window.select_nth_unstable_by(half, f64::total_cmp).1
        })
        .collect()
}

/// A phase of the median-filtered acceleration `y` (the positive lobe holding its
/// maximum): the index of that maximum and the phase's level, the median of the samples
/// above half the maximum (the plateau of a jerk-limited profile; the maximum itself
/// still carries what the running median left of the vibration).
fn plateau(y: &[f64]) -> (usize, f64) {
    let (ip, peak) = y
        .iter()
        .copied()
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |b, c| if c.1 > b.1 { c } else { b });
    // No positive lobe (or NaN): no phase.
    if peak.is_nan() || peak <= 0.0 {
        return (ip, peak);
    }
    let below = |i: &usize| y[*i] < 0.5 * peak;
    let first = (0..ip).rev().find(below).map_or(0, |i| i + 1);
    let last = (ip..y.len()).find(below).unwrap_or(y.len());
    let mut lobe: Vec<f64> = y[first..last]
        .iter()
        .copied()
        .filter(|v| *v >= 0.5 * peak)
        .collect();
    let mid = lobe.len() / 2;
    let level = *lobe.select_nth_unstable_by(mid, f64::total_cmp).1;
    (ip, level)
}

/// Max P-P and A95 of the samples of `wk` in [t0, t1], by the shared half-cycle rule,
/// the A95 at `rank`.
fn peak_to_peak(wk: &[f64], t0: f64, t1: f64, dt: f64, rank: A95Rank) -> (f64, f64) {
    let i0 = (t0 / dt).ceil().max(0.0) as usize;
    let i1 = ((t1 / dt).floor().max(0.0) as usize).min(wk.len().saturating_sub(1));
    let mut pp = HalfCyclePp::with_band(PP_HYSTERESIS);
    for &x in wk.get(i0..=i1).unwrap_or(&[]) {
        pp.push(x);
    }
    let s = pp.finish_ranked(match rank {
        A95Rank::Nearest => 0,
        A95Rank::Next => 1,
    });
    (s.max_pp, s.a95_pp)
}

/// The Wk weighting at step `dt`, or why that step cannot carry the ride report.
pub fn wk_filter(dt: f64) -> Result<WkFilter, Error> {
    WkFilter::new(dt).ok_or_else(|| {
        ParamError::Invalid {
            key: "sim.dt".into(),
            value: dt.to_string(),
            valid: format!(
                "a step of at most {} s on a trip: the ride report's Wk weighting needs {} samples per second",
                1.0 / WK_MIN_SAMPLE_RATE,
                WK_MIN_SAMPLE_RATE
            ),
        }
        .into()
    })
}

/// The ride report of a trip recorded as `acc_z` (car z acceleration, profile plus
/// vibration, physically up, m/s^2) sampled every `dt` s from rest (at or before the start
/// of motion) to after the stop; `direction` is +1 for an upward trip, -1 for a downward
/// one. Times in the report count from the first sample. elevib's default choices
/// (zero-phase low-pass, nearest-rank A95); [`ride_report_with`] takes the others.
pub fn ride_report(
    acc_z: &[f64],
    dt: f64,
    direction: f64,
) -> Result<(RideReport, RideSignals), Error> {
    ride_report_with(acc_z, dt, direction, &Ride::default())
}

/// [`ride_report`] with the choices `opts` (`ride.*`): the low-pass and the A95 rank.
pub fn ride_report_with(
    acc_z: &[f64],
    dt: f64,
    direction: f64,
    opts: &Ride,
) -> Result<(RideReport, RideSignals), Error> {
    let mut wk_filter = wk_filter(dt)?;
    if acc_z.len() < 2 || acc_z.iter().any(|a| !a.is_finite()) {
        return Err(Error::from(UsageError::Argument {
            what: "ride report".into(),
            problem: format!(
                "need at least 2 finite acceleration samples (got {}, finite: {})",
                acc_z.len(),
                acc_z.iter().all(|a| a.is_finite())
            ),
        }));
    }
    if direction != 1.0 && direction != -1.0 {
        return Err(Error::from(UsageError::Argument {
            what: "ride report".into(),
            problem: format!("direction = {direction} must be +1 (up) or -1 (down)"),
        }));
    }
    let acc = match opts.lowpass {
        Lowpass::ZeroPhase => lowpass(acc_z, dt),
        Lowpass::Causal => lowpass_causal(acc_z, dt),
    };
    let jerk = jerk(&acc, dt);
    let wk: Vec<f64> = acc_z.iter().map(|&a| wk_filter.step(a)).collect();

    // The profile's acceleration along the direction of travel (positive while speeding
    // up), freed of the vibration by a running median on a 100 Hz grid.
    let stride = ((1.0 / (BOUNDARY_RATE_HZ * dt)).round() as usize).max(1);
    let dt_b = stride as f64 * dt;
    let coarse: Vec<f64> = acc.iter().step_by(stride).map(|a| direction * a).collect();
    let half = ((0.5 * BOUNDARY_MEDIAN_S / dt_b).round() as usize).max(1);
    let along = running_median(&coarse, half);
    let against: Vec<f64> = along.iter().map(|a| -a).collect();
    let (acc_peak, dec_peak) = (plateau(&along), plateau(&against));
    let extreme = |sign: f64| acc.iter().fold(0.0_f64, |m, a| m.max(sign * direction * a));
    let (acc_max, dec_max) = (extreme(1.0), extreme(-1.0));
    let jerk_max = jerk.iter().fold(0.0_f64, |m, j| m.max(j.abs()));
    // A rest-to-rest trip speeds up first; anything else has no profile edges to find.
    let moving = acc_peak.1 > 0.0 && dec_peak.1 > 0.0 && acc_peak.0 < dec_peak.0;
    let foot = |y: &[f64], peak, forward| {
        if moving {
            edge_foot(y, peak, forward, dt_b)
        } else {
            None
        }
    };
    let trip_start = foot(&along, acc_peak, false);
    let cruise_start = foot(&along, acc_peak, true);
    let cruise_end = foot(&against, dec_peak, false);
    let trip_end = foot(&against, dec_peak, true);
    let cruise = match (cruise_start, cruise_end) {
        (Some(a), Some(b)) if b > a => Some((a, b)),
        _ => None,
    };
    let (cruise_pp, cruise_a95) = match cruise {
        Some((a, b)) => {
            let (m, q) = peak_to_peak(&wk, a, b, dt, opts.a95_rank);
            (Some(m), Some(q))
        }
        None => (None, None),
    };
    let record_end = (acc_z.len() - 1) as f64 * dt;
    let (trip_pp, trip_a95) = peak_to_peak(
        &wk,
        trip_start.unwrap_or(0.0),
        trip_end.unwrap_or(record_end),
        dt,
        opts.a95_rank,
    );
    let report = RideReport {
        acc_max,
        dec_max,
        jerk_max,
        trip_start_s: trip_start,
        trip_end_s: trip_end,
        cruise_start_s: cruise.map(|c| c.0),
        cruise_end_s: cruise.map(|c| c.1),
        cruise_wk_max_pp: cruise_pp,
        cruise_wk_a95_pp: cruise_a95,
        trip_wk_max_pp: trip_pp,
        trip_wk_a95_pp: trip_a95,
    };
    Ok((report, RideSignals { acc, jerk, wk }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Steady-state gain of the zero-phase low-pass for a sine at f Hz.
    fn gain(f: f64) -> f64 {
        let dt = 1e-3;
        let x: Vec<f64> = (0..20_000)
            .map(|i| (2.0 * PI * f * i as f64 * dt).sin())
            .collect();
        let y = lowpass(&x, dt);
        // Middle of the record: both passes have settled.
        let mid = &y[8_000..12_000];
        mid.iter().fold(0.0_f64, |m, v| m.max(v.abs()))
    }

    #[test]
    fn lowpass_is_minus_3_db_at_10_hz_and_passes_dc() {
        assert!((gain(10.0) - 0.5f64.sqrt()).abs() < 2e-3, "{}", gain(10.0));
        assert!((gain(1.0) - 1.0).abs() < 1e-3);
        // Butterworth^2: 1 / (1 + (f / fc)^4) with fc = 12.46 Hz.
        let fc = LOWPASS_HZ / (2f64.sqrt() - 1.0).powf(0.25);
        let want = 1.0 / (1.0 + (40.0 / fc).powi(4));
        assert!(
            (gain(40.0) / want - 1.0).abs() < 0.05,
            "{} vs {want}",
            gain(40.0)
        );
        let c = lowpass(&[2.5; 100], 1e-3);
        assert!(c.iter().all(|v| (v - 2.5).abs() < 1e-12));
    }

    #[test]
    fn line_zero_and_jerk_of_a_ramp_are_exact() {
        let dt = 1e-3;
        let y: Vec<f64> = (0..1000).map(|i| 3.0 - 1.5 * i as f64 * dt).collect();
        let t = line_zero(&y, 100..=900, dt).unwrap();
        assert!((t - 2.0).abs() < 1e-12);
        let j = jerk(&y, dt);
        assert!((j[500] + 1.5).abs() < 1e-12);
    }

    #[test]
    fn causal_lowpass_is_minus_3_db_at_10_hz_and_lags_by_its_group_delay() {
        let dt = 1e-3;
        let gain = |f: f64| {
            let x: Vec<f64> = (0..20_000)
                .map(|i| (2.0 * PI * f * i as f64 * dt).sin())
                .collect();
            let y = lowpass_causal(&x, dt);
            y[10_000..].iter().fold(0.0_f64, |m, v| m.max(v.abs()))
        };
        assert!((gain(10.0) - 0.5f64.sqrt()).abs() < 2e-3, "{}", gain(10.0));
        assert!((gain(1.0) - 1.0).abs() < 1e-3);
        // Butterworth: 1 / sqrt(1 + (f / 10)^4) at 40 Hz = 0.0624.
        assert!((gain(40.0) / (1.0 / 257f64.sqrt()) - 1.0).abs() < 0.05);
        // A ramp comes out late by the DC group delay sqrt(2) / (2 pi fc) = 22.508 ms
        // (the bilinear design's own: 22.503 ms at 1 kHz); the zero-phase pair does not lag.
        let ramp: Vec<f64> = (0..4000).map(|i| i as f64 * dt).collect();
        let lag = ramp[3000] - lowpass_causal(&ramp, dt)[3000];
        assert!(
            (lag - 2f64.sqrt() / (2.0 * PI * LOWPASS_HZ)).abs() < 1e-5,
            "{lag}"
        );
        assert!((ramp[2000] - lowpass(&ramp, dt)[2000]).abs() < 1e-9);
        let c = lowpass_causal(&[2.5; 100], dt);
        assert!(c.iter().all(|v| (v - 2.5).abs() < 1e-12));
    }

    /// The ride options on a trip: the causal filter moves the boundaries by its delay and
    /// barely changes the levels; the other A95 rank reads the same or higher.
    #[test]
    fn ride_options_on_a_profile_trip() {
        let dt = 1e-3;
        let pr = crate::travel::Profile::new(60.0, 6.0, 1.0, 1.5).unwrap();
        let n = ((pr.duration + 2.0) / dt) as usize;
        let acc: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 * dt;
                let tp = t - 1.0;
                let a = if (0.0..=pr.duration).contains(&tp) {
                    pr.at(tp).2
                } else {
                    0.0
                };
                a + 0.05 * (2.0 * PI * 3.18 * t).sin() + 0.02 * (2.0 * PI * 7.3 * t).sin()
            })
            .collect();
        let (d, _) = ride_report(&acc, dt, 1.0).unwrap();
        let causal = Ride {
            lowpass: Lowpass::Causal,
            ..Ride::default()
        };
        let (c, _) = ride_report_with(&acc, dt, 1.0, &causal).unwrap();
        let delay = 2f64.sqrt() / (2.0 * PI * LOWPASS_HZ);
        // Each boundary comes later by about the delay (the vibration moves each fit by a
        // few ms: 23 / 25 / 16 / 23 ms here), on average by the delay.
        let mut mean = 0.0;
        for (a, b) in [
            (d.trip_start_s, c.trip_start_s),
            (d.cruise_start_s, c.cruise_start_s),
            (d.cruise_end_s, c.cruise_end_s),
            (d.trip_end_s, c.trip_end_s),
        ] {
            let shift = b.unwrap() - a.unwrap();
            assert!((shift - delay).abs() < 8e-3, "{shift} vs {delay}");
            mean += 0.25 * shift;
        }
        assert!((mean - delay).abs() < 2e-3, "{mean} vs {delay}");
        assert!((c.acc_max / d.acc_max - 1.0).abs() < 0.02, "{c:?} {d:?}");
        assert!((c.jerk_max / d.jerk_max - 1.0).abs() < 0.05, "{c:?} {d:?}");
        // The Wk path does not use the low-pass.
        assert_eq!(c.trip_wk_max_pp, d.trip_wk_max_pp);
        let next = Ride {
            a95_rank: A95Rank::Next,
            ..Ride::default()
        };
        let (x, _) = ride_report_with(&acc, dt, 1.0, &next).unwrap();
        assert!(x.trip_wk_a95_pp >= d.trip_wk_a95_pp);
        assert!(x.cruise_wk_a95_pp.unwrap() >= d.cruise_wk_a95_pp.unwrap());
        assert!(x.trip_wk_a95_pp <= x.trip_wk_max_pp);
        assert_eq!(x.trip_wk_max_pp, d.trip_wk_max_pp);
        assert_eq!(x.cruise_start_s, d.cruise_start_s);
    }

    #[test]
    fn a_too_coarse_step_is_refused_with_the_limit() {
        let e = ride_report(&[0.0; 100], 0.02, 1.0).unwrap_err();
        let text = e.to_string();
        assert!(text.contains("sim.dt") && text.contains("0.01"), "{text}");
        assert_eq!(e.exit_code(), 2);
    }
}
