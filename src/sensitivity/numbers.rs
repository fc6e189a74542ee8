//! How the sensitivity report writes numbers: metric values to four significant digits,
//! indices to three decimals, intervals in brackets. One place, so the tables, the
//! comparison and the terminal summary agree.

use super::indices::Estimate;

/// Four significant digits, plain for ordinary magnitudes.
pub fn sig(v: f64) -> String {
    if !v.is_finite() {
        return "-".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let mag = v.abs().log10().floor() as i32;
    if (-3..6).contains(&mag) {
        let decimals = (3 - mag).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.3e}")
    }
}

/// Three decimals, the form of every index.
pub(super) fn idx(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3}")
    } else {
        "-".into()
    }
}

/// An interval `[lo, hi]` in the form `f`, or `-` without one.
pub(super) fn ci(e: &Estimate, f: fn(f64) -> String) -> String {
    e.ci.map_or("-".into(), |[lo, hi]| format!("[{}, {}]", f(lo), f(hi)))
}
