//! Axis ticks and their labels: round steps (1, 2 or 5 x 10^k) on a linear axis, decades
//! on a log axis, as many as fit without their labels touching, written in an
//! engineering format (`350`, `0.25`, `1.05e11`, `1e-12`; never `-0`).

/// How an axis maps its values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scale {
    #[default]
    Linear,
    /// Base-10 logarithmic; only positive values can be drawn.
    Log,
}

impl Scale {
    /// A value in drawing coordinates (its log10 on a log axis; `NaN` where it cannot be
    /// drawn).
    pub fn to_coord(self, v: f64) -> f64 {
        match self {
            Scale::Linear => v,
            Scale::Log if v > 0.0 => v.log10(),
            Scale::Log => f64::NAN,
        }
    }
}

/// Tick labels: character width as a fraction of the font size (digits are 0.56 em in
/// Arial / Liberation Sans, 0.64 em in DejaVu Sans; the wider one, so labels never touch).
pub(crate) const CHAR_EM: f64 = 0.65;

/// An axis in drawing coordinates: its extent, ticks and their labels.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Axis {
    pub(crate) lo: f64,
    pub(crate) hi: f64,
    pub(crate) ticks: Vec<f64>,
    /// Lighter grid lines between the ticks.
    pub(crate) minor: Vec<f64>,
    pub(crate) labels: Vec<String>,
}

impl Axis {
    /// The label of the tick nearest `coord` (the mesh asks by coordinate).
    pub(crate) fn label_at(&self, coord: f64) -> String {
        self.ticks
            .iter()
            .zip(&self.labels)
            .min_by(|a, b| (a.0 - coord).abs().total_cmp(&(b.0 - coord).abs()))
            .map(|(_, l)| l.clone())
            .unwrap_or_default()
    }

    /// The longest label, in characters.
    pub(crate) fn label_chars(&self) -> usize {
        self.labels
            .iter()
            .map(|l| l.chars().count())
            .max()
            .unwrap_or(0)
    }
}

/// The ticks of `[lo, hi]` (drawing coordinates, `lo < hi`) on `scale`: the most ticks,
/// up to `max_ticks`, whose labels `fits` accepts (the caller knows the room and the
/// font; it is handed each candidate set of labels, densest first).
pub(crate) fn axis(
    (lo, hi): (f64, f64),
    scale: Scale,
    max_ticks: usize,
    fits: impl Fn(&[String]) -> bool,
) -> Axis {
    let mut n = max_ticks.max(2);
    loop {
        let a = match scale {
            Scale::Linear => linear(lo, hi, n),
            Scale::Log => log(lo, hi, n),
        };
        if n <= 2 || fits(&a.labels) {
            return a;
        }
        n -= 1;
    }
}

/// The round step (1, 2 or 5 x 10^k) that cuts `span` into at most `n` parts.
fn round_step(span: f64, n: usize) -> f64 {
    let raw = span / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|&s| s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * mag)
}

/// Multiples of `step` in `[lo, hi]`, computed from their index (no accumulated
/// rounding) and with zero exact.
fn multiples(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

fn linear(lo: f64, hi: f64, n: usize) -> Axis {
    if !lo.is_finite() || !hi.is_finite() || hi <= lo {
        return Axis {
            lo,
            hi,
            ticks: vec![lo],
            minor: Vec::new(),
            labels: vec![format_value(lo)],
        };
    }
    let step = round_step(hi - lo, n);
    let ticks = multiples(lo, hi, step);
    let minor = multiples(lo, hi, step / 5.0);
    let labels = ticks.iter().map(|&t| format_tick(t, step)).collect();
    Axis {
        lo,
        hi,
        ticks,
        minor,
        labels,
    }
}

/// A log axis (coordinates are log10 of the values): every k-th decade, k as small as
/// `n` allows; with less than two decades inside, round linear steps of the values.
fn log(lo: f64, hi: f64, n: usize) -> Axis {
    let (d0, d1) = ((lo - 1e-9).ceil() as i64, (hi + 1e-9).floor() as i64);
    let decades = (d1 - d0 + 1).max(0) as usize;
    if decades < 2 {
        let (a, b) = (10f64.powf(lo), 10f64.powf(hi));
        let step = round_step(b - a, n);
        let values: Vec<f64> = multiples(a, b, step)
            .into_iter()
            .filter(|&v| v > 0.0)
            .collect();
        return Axis {
            lo,
            hi,
            ticks: values.iter().map(|v| v.log10()).collect(),
            minor: Vec::new(),
            labels: values.iter().map(|&v| format_tick(v, step)).collect(),
        };
    }
    let every = decades.div_ceil(n.max(1)).max(1) as i64;
    let exps: Vec<i64> = (d0..=d1).filter(|e| e.rem_euclid(every) == 0).collect();
    // Lines at 2..9 x 10^k when every decade is labelled; else one per decade.
    let minor = if every == 1 {
        (d0 - 1..=d1)
            .flat_map(|e| (2..10).map(move |m| e as f64 + (m as f64).log10()))
            .filter(|&c| c >= lo && c <= hi)
            .collect()
    } else {
        (d0..=d1).map(|e| e as f64).collect()
    };
    Axis {
        lo,
        hi,
        ticks: exps.iter().map(|&e| e as f64).collect(),
        minor,
        labels: exps.iter().map(|&e| decade(e)).collect(),
    }
}

/// `10^e` as a label: plain from 0.001 to 10000, else `1e-12`.
fn decade(e: i64) -> String {
    match e {
        -3..=-1 => format!("{:.*}", (-e) as usize, 10f64.powi(e as i32)),
        0..=4 => format!("{}", 10i64.pow(e as u32)),
        _ => format!("1e{e}"),
    }
}

/// A tick at a multiple of `step`: as many decimals as the step needs, scientific
/// (`1.05e11`, `2.0e-6`) for large or small magnitudes, `0` for zero.
pub(crate) fn format_tick(v: f64, step: f64) -> String {
    if v == 0.0 || v.abs() < step.abs() * 1e-6 {
        return "0".into();
    }
    let a = v.abs();
    let step_exp = step.abs().log10().floor() as i32;
    if (1e-3..1e5).contains(&a) {
        let decimals = (-step_exp).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        let exp = a.log10().floor() as i32;
        let decimals = (exp - step_exp).max(1) as usize;
        format!("{v:.decimals$e}")
    }
}

/// A single value with four significant digits, in the same style as the ticks (a heat
/// map's cell, a colour bar's ends): `424.9`, `0.0446`, `1.102e-6`.
pub fn format_value(v: f64) -> String {
    if !v.is_finite() {
        return "-".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{v:.3e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(lo: f64, hi: f64, scale: Scale, n: usize) -> Vec<String> {
        axis((lo, hi), scale, n, |_| true).labels
    }

    #[test]
    fn linear_ticks_are_round_and_never_negative_zero() {
        assert_eq!(
            labels(-0.62, 0.62, Scale::Linear, 10),
            ["-0.6", "-0.4", "-0.2", "0", "0.2", "0.4", "0.6"]
        );
        assert_eq!(
            labels(336.0, 431.0, Scale::Linear, 10),
            ["340", "350", "360", "370", "380", "390", "400", "410", "420", "430"]
        );
        // Rounding that would print "-0.0" prints "0".
        assert_eq!(format_tick(-1e-17, 0.2), "0");
        assert_eq!(
            labels(0.98e11, 1.37e11, Scale::Linear, 8),
            [
                "1.00e11", "1.05e11", "1.10e11", "1.15e11", "1.20e11", "1.25e11", "1.30e11",
                "1.35e11"
            ]
        );
        assert_eq!(
            labels(0.0, 1.2e-5, Scale::Linear, 6),
            ["0", "2.0e-6", "4.0e-6", "6.0e-6", "8.0e-6", "1.0e-5", "1.2e-5"]
        );
    }

    #[test]
    fn log_ticks_are_decades_and_thin_out_to_fit() {
        // 1e-15 .. 1e-6: ten decades, every one labelled when ten fit.
        let a = axis((-15.2, -5.8), Scale::Log, 10, |_| true);
        assert_eq!(a.labels.first().map(String::as_str), Some("1e-15"));
        assert_eq!(a.labels.len(), 10);
        assert_eq!(a.ticks, (-15..=-6).map(f64::from).collect::<Vec<_>>());
        // At most five: every second decade.
        let b = axis((-15.2, -5.8), Scale::Log, 5, |_| true);
        assert!(b.labels.len() <= 5 && b.labels.len() >= 4, "{:?}", b.labels);
        assert_eq!(
            labels(-3.0, 4.0, Scale::Log, 10),
            ["0.001", "0.01", "0.1", "1", "10", "100", "1000", "10000"]
        );
    }

    #[test]
    fn ticks_drop_until_their_labels_fit() {
        let a = axis((0.0, 1e11), Scale::Linear, 12, |l| l.len() <= 5);
        assert!(a.labels.len() <= 5, "{:?}", a.labels);
    }

    #[test]
    fn values_keep_four_significant_digits() {
        assert_eq!(format_value(424.9145), "424.9");
        assert_eq!(format_value(0.125), "0.125");
        assert_eq!(format_value(1.102e-6), "1.102e-6");
        assert_eq!(format_value(-0.0), "0");
        assert_eq!(format_value(2.0), "2");
    }
}
