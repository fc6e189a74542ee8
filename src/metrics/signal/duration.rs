//! The vibration (settling) duration after an event: when the deviation from the final
//! level falls below a fraction of its peak for good.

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
mod tests {
    use super::*;
    use std::f64::consts::PI;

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
}
