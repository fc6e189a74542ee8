//! The online accumulator of `summary.json`: rows in id order in, envelopes overall and
//! along each axis (exact per value, binned by [`super::axis_bins`] when dense) out, in
//! memory bounded by the number of axes, scenarios and metrics, never by the rows.

use std::collections::BTreeMap;

use super::axis_bins::{bin_centre, bin_of, AXIS_BINS, MAX_AXIS_POINTS};
use super::rows::ParsedRow;
use super::summary::{AxisEnvelope, AxisPoint, Envelope, FirstError, RunInfo, Summary};
use crate::metrics::Metrics;

/// Metrics whose envelopes are reported along each axis.
pub const AXIS_METRICS: &[&str] = &[
    "stress_max_mpa",
    "stress_min_mpa",
    "stress_dyn_pp_mpa",
    "acc_peak",
    "acc_pp",
    "acc_wk_max_pp",
    "fatigue_damage",
    "safety_factor_code",
    // Trips only (the other scenarios leave these cells empty).
    "ride_acc_max",
    "ride_jerk_max",
    "ride_cruise_wk_max_pp",
];

#[derive(Debug, Clone, Copy, PartialEq)]
struct Env {
    min: f64,
    max: f64,
    min_id: u64,
    max_id: u64,
    count: u64,
}

impl Env {
    fn new(v: f64, id: u64) -> Env {
        Env {
            min: v,
            max: v,
            min_id: id,
            max_id: id,
            count: 1,
        }
    }

    fn add(&mut self, v: f64, id: u64) {
        self.merge(&Env::new(v, id));
    }

    /// Ties go to the smaller id, which is what adding rows in id order gives.
    fn merge(&mut self, o: &Env) {
        if o.min < self.min || (o.min == self.min && o.min_id < self.min_id) {
            self.min = o.min;
            self.min_id = o.min_id;
        }
        if o.max > self.max || (o.max == self.max && o.max_id < self.max_id) {
            self.max = o.max;
            self.max_id = o.max_id;
        }
        self.count += o.count;
    }
}

fn merge_opt(a: &mut Option<Env>, b: &Option<Env>) {
    match (a.as_mut(), b) {
        (Some(x), Some(y)) => x.merge(y),
        (None, Some(y)) => *a = Some(*y),
        _ => {}
    }
}

#[derive(Debug, Clone, PartialEq)]
struct PointAcc {
    value: f64,
    count: u64,
    metrics: [Option<Env>; AXIS_METRICS.len()],
}

impl PointAcc {
    fn new(value: f64) -> PointAcc {
        PointAcc {
            value,
            count: 0,
            metrics: [None; AXIS_METRICS.len()],
        }
    }

    fn merge(&mut self, o: &PointAcc) {
        self.count += o.count;
        for (a, b) in self.metrics.iter_mut().zip(&o.metrics) {
            merge_opt(a, b);
        }
    }
}

/// `f64` ordered by `total_cmp`, as a map key.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Ordered(f64);
impl Eq for Ordered {}
impl PartialOrd for Ordered {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Ordered {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&o.0)
    }
}

/// One axis curve for one scenario: exact points while there are at most
/// [`MAX_AXIS_POINTS`] distinct values, then [`AXIS_BINS`] bins over the design's range
/// (the exact points merged into them, so the result does not depend on when it
/// switched).
#[derive(Debug, Clone)]
enum Curve {
    Exact(BTreeMap<Ordered, PointAcc>),
    Binned(Vec<PointAcc>),
}

impl Curve {
    fn point(&mut self, v: f64, range: [f64; 2]) -> &mut PointAcc {
        if let Curve::Exact(map) = self {
            if map.len() >= MAX_AXIS_POINTS && !map.contains_key(&Ordered(v)) {
                *self = Curve::Binned(binned(map, range));
            }
        }
        match self {
            Curve::Exact(map) => map.entry(Ordered(v)).or_insert_with(|| PointAcc::new(v)),
            Curve::Binned(bins) => &mut bins[bin_of(v, range)],
        }
    }

    fn len(&self) -> usize {
        match self {
            Curve::Exact(m) => m.len(),
            Curve::Binned(b) => b.len(),
        }
    }

    fn points(&self) -> Vec<PointAcc> {
        match self {
            Curve::Exact(m) => m.values().cloned().collect(),
            Curve::Binned(b) => b.iter().filter(|p| p.count > 0).cloned().collect(),
        }
    }
}

fn binned(map: &BTreeMap<Ordered, PointAcc>, range: [f64; 2]) -> Vec<PointAcc> {
    let mut bins: Vec<PointAcc> = (0..AXIS_BINS)
        .map(|g| PointAcc::new(bin_centre(g, range)))
        .collect();
    for p in map.values() {
        bins[bin_of(p.value, range)].merge(p);
    }
    bins
}

/// Accumulates `summary.json` from rows in id order, in memory bounded by the number of
/// axes, scenarios and metrics (never by the number of rows).
#[derive(Debug, Clone)]
pub struct SummaryBuilder {
    name: String,
    keys: Vec<String>,
    ranges: Vec<[f64; 2]>,
    variants: u64,
    failed: u64,
    first_error: Option<FirstError>,
    metrics: [Option<Env>; Metrics::COUNT],
    /// Per axis: scenario name -> curve.
    axes: Vec<BTreeMap<&'static str, Curve>>,
}

impl SummaryBuilder {
    /// `ranges`: the design's `[min, max]` of each axis (the bins of a dense axis).
    pub fn new(name: &str, keys: &[String], ranges: &[[f64; 2]]) -> SummaryBuilder {
        SummaryBuilder {
            name: name.to_string(),
            keys: keys.to_vec(),
            ranges: ranges.to_vec(),
            variants: 0,
            failed: 0,
            first_error: None,
            metrics: [None; Metrics::COUNT],
            axes: vec![BTreeMap::new(); keys.len()],
        }
    }

    /// Adds one row (rows must come in id order for the tie rule).
    pub fn add(&mut self, row: &ParsedRow<'_>) {
        self.variants += 1;
        if !row.error.is_empty() {
            self.failed += 1;
            if self.first_error.is_none() {
                self.first_error = Some(FirstError {
                    id: row.id,
                    error: row.error.to_string(),
                });
            }
        }
        for (env, v) in self.metrics.iter_mut().zip(&row.metrics) {
            if let Some(v) = *v {
                match env {
                    Some(e) => e.add(v, row.id),
                    None => *env = Some(Env::new(v, row.id)),
                }
            }
        }
        let mut axis_cols: [Option<usize>; AXIS_METRICS.len()] = [None; AXIS_METRICS.len()];
        for (c, m) in axis_cols.iter_mut().zip(AXIS_METRICS) {
            *c = Metrics::names().position(|n| n == *m);
        }
        for (ai, per) in self.axes.iter_mut().enumerate() {
            let curve = per
                .entry(row.scenario.name())
                .or_insert_with(|| Curve::Exact(BTreeMap::new()));
            if !row.error.is_empty() {
                continue;
            }
            let (Some(&v), Some(&range)) = (row.values.get(ai), self.ranges.get(ai)) else {
                continue;
            };
            let p = curve.point(v, range);
            p.count += 1;
            for (slot, col) in p.metrics.iter_mut().zip(axis_cols) {
                if let Some(x) = col.and_then(|c| row.metrics[c]) {
                    match slot {
                        Some(e) => e.add(x, row.id),
                        None => *slot = Some(Env::new(x, row.id)),
                    }
                }
            }
        }
    }

    /// Rows added so far.
    pub fn rows(&self) -> u64 {
        self.variants
    }

    /// Axis points held in memory (bounded: axes x scenarios x 64).
    pub fn points_held(&self) -> usize {
        self.axes
            .iter()
            .flat_map(|per| per.values())
            .map(Curve::len)
            .sum()
    }

    /// The smallest and largest value of metric `name` so far.
    pub fn range_of(&self, name: &str) -> Option<(f64, f64)> {
        let i = Metrics::names().position(|n| n == name)?;
        self.metrics[i].map(|e| (e.min, e.max))
    }

    /// Rows with an error so far.
    pub fn failed(&self) -> u64 {
        self.failed
    }

    /// `computed` and `copied` come from the run (see [`Summary`]).
    pub fn finish(&self, computed: u64, copied: u64, run: RunInfo) -> Summary {
        let unit = |name: &str| Metrics::column(name).map_or("", |c| c.unit).to_string();
        let metrics = Metrics::names()
            .zip(&self.metrics)
            .filter_map(|(name, e)| {
                e.map(|e| {
                    (
                        name.to_string(),
                        Envelope {
                            min: e.min,
                            max: e.max,
                            min_id: e.min_id,
                            max_id: e.max_id,
                            count: e.count,
                            unit: unit(name),
                        },
                    )
                })
            })
            .collect();
        let mut axes = BTreeMap::new();
        for (key, per) in self.keys.iter().zip(&self.axes) {
            let mut out = BTreeMap::new();
            for (sc, curve) in per {
                let acc = curve.points();
                let mut points: Vec<AxisPoint> = acc
                    .iter()
                    .map(|p| AxisPoint {
                        value: p.value,
                        count: p.count,
                        metrics: AXIS_METRICS
                            .iter()
                            .zip(&p.metrics)
                            .filter_map(|(m, e)| {
                                e.map(|e| {
                                    (
                                        m.to_string(),
                                        AxisEnvelope {
                                            min: e.min,
                                            max: e.max,
                                            min_id: e.min_id,
                                            max_id: e.max_id,
                                            unit: unit(m),
                                        },
                                    )
                                })
                            })
                            .collect(),
                        slope_of_max: BTreeMap::new(),
                    })
                    .collect();
                for i in 0..points.len().saturating_sub(1) {
                    let dv = points[i + 1].value - points[i].value;
                    for m in AXIS_METRICS {
                        let (Some(a), Some(b)) =
                            (points[i].metrics.get(*m), points[i + 1].metrics.get(*m))
                        else {
                            continue;
                        };
                        let s = (b.max - a.max) / dv;
                        points[i].slope_of_max.insert(m.to_string(), s);
                    }
                }
                out.insert(sc.to_string(), points);
            }
            axes.insert(key.clone(), out);
        }
        Summary {
            name: self.name.clone(),
            variants: self.variants,
            failed: self.failed,
            computed,
            copied,
            first_error: self.first_error.clone(),
            run,
            decisions: None,
            metrics,
            axes,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::excitation::Scenario;

    fn parsed(id: u64, v: f64, stress: f64) -> (u64, Vec<f64>, [Option<f64>; Metrics::COUNT]) {
        let mut m = [None; Metrics::COUNT];
        let i = Metrics::names()
            .position(|n| n == "stress_max_mpa")
            .unwrap();
        m[i] = Some(stress);
        (id, vec![v], m)
    }

    #[test]
    fn summaries_bin_dense_axes_over_the_design_range_whatever_the_order_of_values() {
        // 100 distinct values: binned into 20 over [0, 1]; the envelopes equal a direct
        // computation per bin, and the exact-then-binned switch loses nothing.
        let keys = vec!["car.load".to_string()];
        let mut b = SummaryBuilder::new("t", &keys, &[[0.0, 1.0]]);
        let mut direct = vec![(f64::INFINITY, f64::NEG_INFINITY, 0u64); AXIS_BINS];
        for id in 0..1000u64 {
            let v = ((id * 37) % 100) as f64 / 99.0;
            let stress = 300.0 + (id as f64 * 0.7).sin() * 10.0;
            let (i, vals, m) = parsed(id, v, stress);
            b.add(&ParsedRow {
                id: i,
                values: vals,
                scenario: Scenario::Eccentric,
                metrics: m,
                error: "",
            });
            let g = ((v * 20.0) as usize).min(19);
            direct[g].0 = direct[g].0.min(stress);
            direct[g].1 = direct[g].1.max(stress);
            direct[g].2 += 1;
        }
        assert!(b.points_held() <= AXIS_BINS);
        let s = b.finish(
            1000,
            0,
            RunInfo {
                backend: "t".into(),
                threads: 1,
                wall_s: 0.0,
                variants_per_s: 0.0,
                variant_steps_per_s: 0.0,
                cpu_s: None,
                estimated_cpu_s: None,
                accelerator: None,
            },
        );
        let pts = &s.axes["car.load"]["eccentric"];
        assert_eq!(pts.len(), AXIS_BINS);
        for (p, d) in pts.iter().zip(&direct) {
            let e = &p.metrics["stress_max_mpa"];
            assert_eq!((e.min, e.max, p.count), (d.0, d.1, d.2));
            assert_eq!(e.unit, "MPa");
        }
        assert_eq!(s.metrics["stress_max_mpa"].count, 1000);
    }
}
