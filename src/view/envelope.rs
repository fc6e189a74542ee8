//! The envelope of a metric along one swept key, in bounded memory: exact per distinct
//! value up to [`MAX_ENVELOPE_POINTS`], else per bin of the axis range.

use crate::sweep::results::axis_bins;

/// At most this many distinct axis values get their own envelope point; more are binned
/// (the one binning rule, the summary's: [`axis_bins`]).
pub const MAX_ENVELOPE_POINTS: usize = axis_bins::MAX_AXIS_POINTS;
/// Bins over the axis range of an axis with more distinct values.
pub const ENVELOPE_BINS: usize = axis_bins::AXIS_BINS;

/// Vertices of a line, in drawing order.
pub type Polyline = Vec<(f64, f64)>;

/// The upper and lower envelope of `pts` along x, as polylines, binned over the points'
/// own x range ([`EnvelopeAcc`] over points held in memory).
pub fn envelope(pts: &[(f64, f64)]) -> (Polyline, Polyline) {
    let finite = || {
        pts.iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
    };
    let (lo, hi) = finite().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
        (a.min(p.0), b.max(p.0))
    });
    let mut acc = EnvelopeAcc::new([lo, hi]);
    for (x, y) in finite() {
        acc.add(x, y);
    }
    acc.lines()
}

/// The x and y extent of the points in one envelope slot.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Slot {
    x_lo: f64,
    x_hi: f64,
    lo: f64,
    hi: f64,
}

impl Slot {
    const EMPTY: Slot = Slot {
        x_lo: f64::INFINITY,
        x_hi: f64::NEG_INFINITY,
        lo: f64::INFINITY,
        hi: f64::NEG_INFINITY,
    };

    fn add(&mut self, x: f64, y: f64) {
        self.x_lo = self.x_lo.min(x);
        self.x_hi = self.x_hi.max(x);
        self.lo = self.lo.min(y);
        self.hi = self.hi.max(y);
    }

    fn merge(&mut self, o: &Slot) {
        self.x_lo = self.x_lo.min(o.x_lo);
        self.x_hi = self.x_hi.max(o.x_hi);
        self.lo = self.lo.min(o.lo);
        self.hi = self.hi.max(o.hi);
    }

    fn is_empty(&self) -> bool {
        self.lo > self.hi
    }
}

/// The envelope of a stream of (x, y) points, in bounded memory. With at most
/// [`MAX_ENVELOPE_POINTS`] distinct x values (a grid), one vertex per value, through the
/// largest and smallest y there. With more (LHS, Sobol, a dense grid), x is cut into
/// [`ENVELOPE_BINS`] equal bins of `range` and each bin's extreme is drawn as a step over
/// the whole bin, so no point lies above the upper or below the lower line (a line through
/// bin centres would cut below points near a bin edge). The exact values seen before the
/// switch are merged into the bins, so the result does not depend on when it switched.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvelopeAcc {
    range: [f64; 2],
    /// Sorted by x, one per distinct value, while not binned.
    exact: Vec<Slot>,
    /// [`ENVELOPE_BINS`] slots once binned, else empty.
    bins: Vec<Slot>,
}

impl EnvelopeAcc {
    /// `range`: the `[min, max]` the bins of a dense axis cut. Points outside it are kept
    /// (in the edge bins, whose steps then reach them), so a wrong range never loses one.
    pub fn new(range: [f64; 2]) -> EnvelopeAcc {
        EnvelopeAcc {
            range,
            exact: Vec::new(),
            bins: Vec::new(),
        }
    }

    fn bin_of(&self, x: f64) -> usize {
        axis_bins::bin_of(x, self.range)
    }

    /// Adds a point (both coordinates finite; the caller skips others).
    pub fn add(&mut self, x: f64, y: f64) {
        if self.bins.is_empty() {
            match self.exact.binary_search_by(|s| s.x_lo.total_cmp(&x)) {
                Ok(i) => return self.exact[i].add(x, y),
                Err(i) if self.exact.len() < MAX_ENVELOPE_POINTS => {
                    let mut s = Slot::EMPTY;
                    s.add(x, y);
                    return self.exact.insert(i, s);
                }
                Err(_) => {
                    self.bins = vec![Slot::EMPTY; ENVELOPE_BINS];
                    for s in std::mem::take(&mut self.exact) {
                        let b = self.bin_of(s.x_lo);
                        self.bins[b].merge(&s);
                    }
                }
            }
        }
        let b = self.bin_of(x);
        self.bins[b].add(x, y);
    }

    /// Slots held: distinct values, or [`ENVELOPE_BINS`] once binned (never more).
    pub fn slots(&self) -> usize {
        self.exact.len() + self.bins.len()
    }

    /// Whether the points took more than [`MAX_ENVELOPE_POINTS`] distinct x values.
    pub fn binned(&self) -> bool {
        !self.bins.is_empty()
    }

    /// The upper and lower envelope as polylines.
    pub fn lines(&self) -> (Polyline, Polyline) {
        if !self.binned() {
            return (
                self.exact.iter().map(|s| (s.x_lo, s.hi)).collect(),
                self.exact.iter().map(|s| (s.x_lo, s.lo)).collect(),
            );
        }
        let [lo, hi] = self.range;
        let width = (hi - lo) / ENVELOPE_BINS as f64;
        let edge = |i: usize| {
            if i == ENVELOPE_BINS {
                hi
            } else {
                lo + i as f64 * width
            }
        };
        let (mut upper, mut lower) = (Vec::new(), Vec::new());
        for (i, s) in self.bins.iter().enumerate().filter(|(_, s)| !s.is_empty()) {
            // The bin's edges, widened to its own points (outside the range, or a hair
            // off an edge by rounding).
            let (a, b) = (edge(i).min(s.x_lo), edge(i + 1).max(s.x_hi));
            upper.extend([(a, s.hi), (b, s.hi)]);
            lower.extend([(a, s.lo), (b, s.lo)]);
        }
        (upper, lower)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The polyline's value at x (the largest where a vertical step sits at x).
    pub(crate) fn at(line: &[(f64, f64)], x: f64, upper: bool) -> f64 {
        let mut best: Option<f64> = None;
        for w in line.windows(2) {
            let ((xa, ya), (xb, yb)) = (w[0], w[1]);
            if x >= xa.min(xb) && x <= xa.max(xb) {
                let y = if xb == xa {
                    if upper {
                        ya.max(yb)
                    } else {
                        ya.min(yb)
                    }
                } else {
                    ya + (yb - ya) * (x - xa) / (xb - xa)
                };
                best = Some(match best {
                    None => y,
                    Some(b) if upper => b.max(y),
                    Some(b) => b.min(y),
                });
            }
        }
        best.unwrap_or(if upper {
            f64::NEG_INFINITY
        } else {
            f64::INFINITY
        })
    }

    /// Scattered points (LHS-like: every x distinct) with a steep trend and noise.
    fn scattered(n: usize) -> Vec<(f64, f64)> {
        let mut s = 0x9E37_79B9_7F4A_7C15_u64;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| {
                let x = next();
                (x, 10.0 * x * x + next())
            })
            .collect()
    }

    fn assert_bounds(upper: &[(f64, f64)], lower: &[(f64, f64)], pts: &[(f64, f64)]) {
        for &(x, y) in pts {
            assert!(
                y <= at(upper, x, true) + 1e-12,
                "({x}, {y}) above the envelope"
            );
            assert!(
                y >= at(lower, x, false) - 1e-12,
                "({x}, {y}) below the envelope"
            );
        }
    }

    #[test]
    fn binned_envelope_bounds_every_point() {
        let pts = scattered(1000);
        let (upper, lower) = envelope(&pts);
        assert!(
            upper.len() >= 2 * ENVELOPE_BINS - 2,
            "binned: {}",
            upper.len()
        );
        assert_bounds(&upper, &lower, &pts);
    }

    #[test]
    fn grid_envelope_goes_through_the_extremes_at_each_value() {
        let pts = [(0.0, 1.0), (0.0, 3.0), (1.0, 2.0), (1.0, -1.0), (2.0, 5.0)];
        let (upper, lower) = envelope(&pts);
        assert_eq!(upper, vec![(0.0, 3.0), (1.0, 2.0), (2.0, 5.0)]);
        assert_eq!(lower, vec![(0.0, 1.0), (1.0, -1.0), (2.0, 5.0)]);
    }

    /// The switch from exact values to bins happens on the 65th distinct value; the bins
    /// are the same whatever came first, and equal to binning from the start (computed
    /// here independently: each bin's extremes by a direct scan).
    #[test]
    fn streamed_envelope_does_not_depend_on_the_order_of_rows() {
        let pts = scattered(3000);
        let range = [0.0, 1.0];
        let feed = |order: &mut dyn Iterator<Item = &(f64, f64)>| {
            let mut acc = EnvelopeAcc::new(range);
            for &(x, y) in order {
                acc.add(x, y);
            }
            acc
        };
        let a = feed(&mut pts.iter());
        let b = feed(&mut pts.iter().rev());
        assert!(a.binned() && a.slots() == ENVELOPE_BINS);
        assert_eq!(a.lines().0.len(), 2 * ENVELOPE_BINS);
        assert_eq!(a.lines(), b.lines());
        // Every bin holds points here, so chunk i is bin i.
        let (upper, lower) = a.lines();
        for (i, (u, l)) in upper.chunks(2).zip(lower.chunks(2)).enumerate() {
            let ys = || {
                pts.iter()
                    .filter(move |p| {
                        ((p.0 * ENVELOPE_BINS as f64) as usize).min(ENVELOPE_BINS - 1) == i
                    })
                    .map(|p| p.1)
            };
            assert_eq!(u[0].1, ys().fold(f64::NEG_INFINITY, f64::max), "bin {i}");
            assert_eq!(l[0].1, ys().fold(f64::INFINITY, f64::min), "bin {i}");
            assert_eq!((u[0].1, l[1].1), (u[1].1, l[0].1));
        }
    }

    /// A range that misses some points (a wrong manifest, an unbounded distribution's
    /// 0.1 % tails) loses none: the edge steps reach them.
    #[test]
    fn points_outside_the_range_stay_under_the_envelope() {
        let pts: Vec<(f64, f64)> = scattered(500)
            .into_iter()
            .map(|(x, y)| (4.0 * x - 1.5, y))
            .collect();
        let mut acc = EnvelopeAcc::new([0.0, 1.0]);
        for &(x, y) in &pts {
            acc.add(x, y);
        }
        let (upper, lower) = acc.lines();
        assert_bounds(&upper, &lower, &pts);
        // A degenerate range too.
        let mut acc = EnvelopeAcc::new([0.5, 0.5]);
        for &(x, y) in &pts {
            acc.add(x, y);
        }
        let (upper, lower) = acc.lines();
        assert_bounds(&upper, &lower, &pts);
    }
}
