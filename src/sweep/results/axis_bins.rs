//! The binning rule of a dense axis: at most [`MAX_AXIS_POINTS`] distinct values are kept
//! as they are, more are cut into [`AXIS_BINS`] equal bins of the axis range. One rule for
//! every envelope drawn or summarised along an axis.

/// At most this many distinct axis values are kept as they are; more are binned.
pub const MAX_AXIS_POINTS: usize = 64;
/// Bins over the design's range of an axis with more distinct values.
pub const AXIS_BINS: usize = 20;

/// The index of `v`'s bin among [`AXIS_BINS`] equal bins of `[lo, hi]`: below the range
/// (and NaN) is bin 0, above it the last bin, and an empty range has one bin.
pub fn bin_of(v: f64, [lo, hi]: [f64; 2]) -> usize {
    if hi > lo {
        let x = ((v - lo) / (hi - lo) * AXIS_BINS as f64).max(0.0);
        (x as usize).min(AXIS_BINS - 1)
    } else {
        0
    }
}

/// The centre of bin `g` of `[lo, hi]`.
pub fn bin_centre(g: usize, [lo, hi]: [f64; 2]) -> f64 {
    lo + (hi - lo) * (g as f64 + 0.5) / AXIS_BINS as f64
}
