//! The per-segment stress envelope: the running largest and smallest stress of each rope
//! segment over a run's window ([`Envelope`]). The accumulator keeps one of the dynamic
//! stress and, where the static stress moves with the car (a trip), one of the total.

use crate::integrate::observer::Rows;
use crate::reduced::layout::OUT_STRESS;

/// Widens the extremes (`hi`, `lo`) by the sample `v`; a NaN sample leaves them as they
/// are, as `f64::max` / `f64::min` do (a select each, which vectorises).
#[inline(always)]
pub(crate) fn widen(hi: &mut f64, lo: &mut f64, v: f64) {
    *hi = if v > *hi { v } else { *hi };
    *lo = if v < *lo { v } else { *lo };
}

/// The largest and smallest value of each segment so far, Pa (-inf / +inf before the
/// first sample); reused across runs (allocation only on growth).
#[derive(Debug, Clone, Default)]
pub struct Envelope {
    max: Vec<f64>,
    min: Vec<f64>,
}

impl Envelope {
    /// Empties the envelope for `segments` values per sample.
    pub fn reset(&mut self, segments: usize) {
        self.max.clear();
        self.max.resize(segments, f64::NEG_INFINITY);
        self.min.clear();
        self.min.resize(segments, f64::INFINITY);
    }

    /// Values per sample (segments).
    pub fn segments(&self) -> usize {
        self.max.len()
    }

    /// Segment k's (largest, smallest) value.
    pub fn get(&self, k: usize) -> (f64, f64) {
        (self.max[k], self.min[k])
    }

    /// The running maxima and minima, for a pass that widens them itself (the fatigue
    /// counter's, alongside its own work on the same samples).
    pub fn extremes_mut(&mut self) -> (&mut [f64], &mut [f64]) {
        (&mut self.max, &mut self.min)
    }

    /// Widens the envelope by one sample per segment, four segments at a time (fixed
    /// groups vectorise without the run-time overlap checks a slice loop gets). A NaN
    /// sample leaves the envelope as it is, as `f64::max` / `f64::min` do.
    #[inline(always)]
    pub fn widen(&mut self, y: &[f64]) {
        let (max, min) = (&mut self.max[..], &mut self.min[..]);
        let n = max.len().min(min.len()).min(y.len());
        let (max4, max_r) = max[..n].as_chunks_mut::<4>();
        let (min4, min_r) = min[..n].as_chunks_mut::<4>();
        let (y4, y_r) = y[..n].as_chunks::<4>();
        for ((mx, mn), v) in max4.iter_mut().zip(min4).zip(y4) {
            for k in 0..4 {
                widen(&mut mx[k], &mut mn[k], v[k]);
            }
        }
        for ((mx, mn), &v) in max_r.iter_mut().zip(min_r).zip(y_r) {
            *mx = mx.max(v);
            *mn = mn.min(v);
        }
    }

    /// [`Envelope::widen`] by the stresses of `rows` from row `from` on, four segments at
    /// a time across the rows.
    #[inline(always)]
    pub fn widen_rows(&mut self, rows: Rows<'_>, from: usize) {
        let n = self.max.len().min(self.min.len());
        if !n.is_multiple_of(4) || OUT_STRESS + n > rows.outputs() {
            for y in rows.iter().skip(from) {
                self.widen(&y[OUT_STRESS.min(y.len())..]);
            }
            return;
        }
        let (max4, min4) = (
            self.max.as_chunks_mut::<4>().0,
            self.min.as_chunks_mut::<4>().0,
        );
        for (g, (mx, mn)) in max4.iter_mut().zip(min4).enumerate() {
            let (mut hi, mut lo) = (*mx, *mn);
            let at = OUT_STRESS + 4 * g;
            for y in rows.from(from).iter() {
                let Some(v) = y[at..].first_chunk::<4>() else {
                    break;
                };
                for k in 0..4 {
                    widen(&mut hi[k], &mut lo[k], v[k]);
                }
            }
            (*mx, *mn) = (hi, lo);
        }
    }

    /// Widens the envelope of the total stress by one sample of the dynamic stress `y`:
    /// the maximum by `top + y` (the static stress at each segment's upper end), the
    /// minimum by `bottom + y` (at its lower end).
    #[inline]
    pub fn widen_total(&mut self, y: &[f64], top: &[f64], bottom: &[f64]) {
        let parts = self.max.iter_mut().zip(self.min.iter_mut());
        for ((hi, lo), ((&d, &t), &b)) in parts.zip(y.iter().zip(top).zip(bottom)) {
            let (up, down) = (t + d, b + d);
            *hi = if up > *hi { up } else { *hi };
            *lo = if down < *lo { down } else { *lo };
        }
    }
}
