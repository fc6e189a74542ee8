//! One streamed pass over a sweep's `variants.csv` that keeps what its plots need, per
//! scenario and metric: the row count, the envelope along every swept key, the sample and
//! the heat maps' cells, and which columns hold a value in any row; in memory bounded by
//! the number of columns and scenarios. A results folder (one with
//! a `manifest.json`) is read through the sweep's verified reader, so an edited row is
//! refused, never drawn; a bare CSV is drawn as it is and said to be unverified.

use std::path::{Path, PathBuf};

use super::envelope::EnvelopeAcc;
use super::grid::GridAcc;
use super::sample::{scatter, Sample};
use crate::chart::PALETTE;
use crate::error::{Error, UsageError};
use crate::excitation::Scenario;
use crate::metrics::Metrics;
use crate::sweep::results::rows::header_line;
use crate::sweep::results::{for_each_row, Manifest, VerifiedRows};

/// Metrics plotted against every swept key, in reading order: ride (ISO 18738 Wk
/// peak-to-peak first), rope stress, fatigue. (`ride_*`: trips only; a metric without
/// values in a scenario draws no plot.)
pub const SWEEP_METRICS: &[&str] = &[
    "acc_wk_max_pp",
    "acc_wk_a95_pp",
    "ride_cruise_wk_max_pp",
    "ride_acc_max",
    "ride_jerk_max",
    "acc_pp",
    "acc_peak",
    "stress_max_mpa",
    "fatigue_damage",
];

/// The most distinct `scenario` values a file may hold (a sweep has at most one per
/// scenario; this bounds the memory of a file that is not a sweep's).
pub const MAX_SCENARIOS: usize = 16;

fn csv_err(path: &Path, what: &str, e: csv::Error) -> Error {
    // A damaged file is bad input; only a failing read is an I/O error.
    if e.is_io_error() {
        Error::io(
            format!("{what} {}", path.display()),
            std::io::Error::other(e.to_string()),
        )
    } else {
        Error::from(UsageError::File {
            place: format!("{what} {}", path.display()),
            problem: e.to_string(),
        })
    }
}

/// The distinct values of one swept key, up to one more than the palette has colours,
/// and its extent.
#[derive(Debug, Clone)]
pub(super) struct Distinct {
    /// Sorted; at most `PALETTE.len() + 1` (more than that only tells "more").
    pub(super) values: Vec<f64>,
    pub(super) lo: f64,
    pub(super) hi: f64,
}

impl Distinct {
    fn new() -> Distinct {
        Distinct {
            values: Vec::new(),
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
        }
    }

    fn add(&mut self, v: f64) {
        self.lo = self.lo.min(v);
        self.hi = self.hi.max(v);
        if self.values.len() <= PALETTE.len() {
            if let Err(i) = self.values.binary_search_by(|x| x.total_cmp(&v)) {
                self.values.insert(i, v);
            }
        }
    }

    pub(super) fn varies(&self) -> bool {
        self.lo < self.hi
    }

    /// The values when there are at most as many as colours.
    pub(super) fn exact(&self) -> Option<&[f64]> {
        (self.values.len() <= PALETTE.len()).then_some(&self.values[..])
    }
}

/// One metric of one scenario: its row count, envelope along every swept key and sample.
#[derive(Debug, Clone)]
pub(super) struct MetricAcc {
    pub(super) count: u64,
    pub(super) envelopes: Vec<EnvelopeAcc>,
    pub(super) sample: Sample,
}

/// The successful rows of one scenario.
#[derive(Debug, Clone)]
pub(super) struct GroupAcc {
    pub(super) scenario: String,
    pub(super) rows: u64,
    pub(super) axes: Vec<Distinct>,
    pub(super) metrics: Vec<MetricAcc>,
    /// The heat maps' cells (metrics in the order of `metrics`).
    pub(super) grid: GridAcc,
}

/// How big a [`SweepScan`]'s state is: every number here is bounded by constants and the
/// number of columns, whatever the number of rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ScanHeld {
    /// Data rows read (failed and skipped ones included).
    pub rows: u64,
    /// Scenario groups.
    pub scenarios: usize,
    /// The most points one (scenario, metric) keeps for its plots.
    pub points_max: usize,
    /// All points kept, over every scenario and metric.
    pub points_total: usize,
    /// The most slots one envelope holds.
    pub envelope_slots_max: usize,
    /// The most distinct values one swept key's tracker holds.
    pub distinct_max: usize,
    /// Whether the bins' axis ranges came from `manifest.json` (else a first pass).
    pub ranges_from_manifest: bool,
    /// Whether every row was verified against the folder's manifest (a bare CSV is not).
    pub rows_verified: bool,
    /// The most distinct values one key's heat-map levels hold.
    pub map_levels_max: usize,
    /// The most cells one heat map holds.
    pub map_cells_max: usize,
}

/// The streamed state of one `variants.csv`: what its plots need, in memory bounded by
/// the number of columns and scenarios (see [`ScanHeld`]).
#[derive(Debug, Clone)]
pub struct SweepScan {
    pub(super) csv: PathBuf,
    /// Swept keys: (column, name).
    pub(super) axes: Vec<(usize, String)>,
    /// The plotted metrics the file has: (column, name).
    pub(super) metrics: Vec<(usize, &'static str)>,
    pub(super) groups: Vec<GroupAcc>,
    rows: u64,
    ranges_from_manifest: bool,
    rows_verified: bool,
    /// Every column of the header, and whether any row has a value in it.
    header: Vec<String>,
    filled: Vec<bool>,
}

/// The columns of a `variants.csv`, by index.
struct Layout {
    header: Vec<String>,
    axes: Vec<(usize, String)>,
    metrics: Vec<(usize, &'static str)>,
    id: Option<usize>,
    error: Option<usize>,
    scenario: Option<usize>,
}

impl Layout {
    fn of(header: &csv::StringRecord) -> Layout {
        let is_metric = |h: &str| Metrics::column(h).is_some();
        Layout {
            header: header.iter().map(str::to_string).collect(),
            axes: header
                .iter()
                .enumerate()
                .filter(|(_, h)| {
                    !matches!(*h, "id" | "error" | "scenario" | "check") && !is_metric(h)
                })
                .map(|(i, h)| (i, h.to_string()))
                .collect(),
            metrics: SWEEP_METRICS
                .iter()
                .filter_map(|&m| header.iter().position(|h| h == m).map(|i| (i, m)))
                .collect(),
            id: header.iter().position(|h| h == "id"),
            error: header.iter().position(|h| h == "error"),
            scenario: header.iter().position(|h| h == "scenario"),
        }
    }

    /// A finite number in column `c`, if any.
    fn num(rec: &csv::StringRecord, c: usize) -> Option<f64> {
        rec.get(c)
            .and_then(|s| s.trim().parse::<f64>().ok())
            .filter(|v| v.is_finite())
    }

    /// Reads a successful row's swept values into `out`; false for a failed row or one
    /// with a missing swept value (it is left out of every plot).
    fn axes_of(&self, rec: &csv::StringRecord, out: &mut [f64]) -> bool {
        if self
            .error
            .is_some_and(|c| rec.get(c).is_some_and(|s| !s.trim().is_empty()))
        {
            return false;
        }
        for (o, (c, _)) in out.iter_mut().zip(&self.axes) {
            match Layout::num(rec, *c) {
                Some(v) => *o = v,
                None => return false,
            }
        }
        true
    }
}

fn open(csv_path: &Path) -> Result<(csv::Reader<std::fs::File>, Layout), Error> {
    let mut rdr = csv::Reader::from_path(csv_path).map_err(|e| csv_err(csv_path, "reading", e))?;
    let header = rdr
        .headers()
        .map_err(|e| csv_err(csv_path, "reading the header of", e))?;
    let layout = Layout::of(header);
    Ok((rdr, layout))
}

/// The axis ranges of `manifest.json` when it is a verified manifest of these keys with
/// finite ranges.
fn manifest_ranges(dir: &Path, keys: &[String]) -> Option<Vec<[f64; 2]>> {
    let m = Manifest::read(dir).ok()?;
    (m.keys == keys
        && m.axis_ranges.len() == keys.len()
        && m.axis_ranges
            .iter()
            .all(|[a, b]| a.is_finite() && b.is_finite() && a <= b))
    .then_some(m.axis_ranges)
}

/// A first pass over the successful rows: each swept key's `[min, max]`.
fn scanned_ranges(csv_path: &Path) -> Result<Vec<[f64; 2]>, Error> {
    let (mut rdr, layout) = open(csv_path)?;
    let mut ranges = vec![[f64::INFINITY, f64::NEG_INFINITY]; layout.axes.len()];
    let mut values = vec![0.0; layout.axes.len()];
    let mut rec = csv::StringRecord::new();
    while rdr
        .read_record(&mut rec)
        .map_err(|e| csv_err(csv_path, "reading", e))?
    {
        if layout.axes_of(&rec, &mut values) {
            for (r, &v) in ranges.iter_mut().zip(&values) {
                *r = [r[0].min(v), r[1].max(v)];
            }
        }
    }
    Ok(ranges)
}

impl SweepScan {
    /// Streams `dir/variants.csv` (twice when `dir/manifest.json` cannot give the axis
    /// ranges of a bare CSV) and keeps what its plots need. A folder with a manifest is
    /// read through [`VerifiedRows`]: an edited manifest or row is refused by line.
    pub fn read(dir: &Path) -> Result<SweepScan, Error> {
        if dir.join("manifest.json").exists() {
            let m = Manifest::read(dir)?;
            return SweepScan::read_verified(dir, &m);
        }
        SweepScan::read_bare(dir)
    }

    fn new(
        csv: PathBuf,
        axes: Vec<(usize, String)>,
        metrics: Vec<(usize, &'static str)>,
        ranges_from_manifest: bool,
        rows_verified: bool,
        header: Vec<String>,
    ) -> SweepScan {
        SweepScan {
            csv,
            axes,
            metrics,
            groups: Vec::new(),
            rows: 0,
            ranges_from_manifest,
            rows_verified,
            filled: vec![false; header.len()],
            header,
        }
    }

    /// One successful row: its id, scenario, swept values and the plotted metrics'
    /// values (`metric(k)` for the k-th of `self.metrics`, finite or `None`).
    fn add(
        &mut self,
        id: u64,
        scenario: &str,
        values: &[f64],
        ranges: &[[f64; 2]],
        metric: impl Fn(usize) -> Option<f64>,
    ) -> Result<(), Error> {
        let key = scatter(id);
        let g = self.group(scenario, ranges)?;
        g.rows += 1;
        for (d, &v) in g.axes.iter_mut().zip(values) {
            d.add(v);
        }
        let ys: Vec<Option<f64>> = (0..g.metrics.len()).map(&metric).collect();
        for (m, y) in g.metrics.iter_mut().zip(&ys) {
            let Some(y) = *y else {
                continue;
            };
            m.count += 1;
            for (e, &x) in m.envelopes.iter_mut().zip(values) {
                e.add(x, y);
            }
            m.sample.offer(key, id, y, values);
        }
        g.grid.add(values, &ys);
        Ok(())
    }

    /// The rows of a results folder, each verified against its manifest.
    fn read_verified(dir: &Path, m: &Manifest) -> Result<SweepScan, Error> {
        if m.keys.is_empty() {
            return Err(Error::from(UsageError::NothingToPlot {
                file: dir.display().to_string(),
                problem: " has no swept keys: there is nothing to plot against".into(),
            }));
        }
        let names: Vec<&str> = m.metric_set().names().collect();
        let first_metric = 1 + m.keys.len() + 1;
        let metrics: Vec<(usize, &'static str)> = SWEEP_METRICS
            .iter()
            .filter_map(|&s| {
                names
                    .iter()
                    .position(|n| *n == s)
                    .map(|i| (first_metric + i, s))
            })
            .collect();
        let axes = m
            .keys
            .iter()
            .enumerate()
            .map(|(i, k)| (1 + i, k.clone()))
            .collect();
        let (ranges, from_manifest) = match manifest_ranges(dir, &m.keys) {
            Some(r) => (r, true),
            None => (
                vec![[f64::INFINITY, f64::NEG_INFINITY]; m.keys.len()],
                false,
            ),
        };
        let header: Vec<String> = header_line(&m.keys, m.metric_set())
            .trim_end()
            .split(',')
            .map(str::to_string)
            .collect();
        let mut scan = SweepScan::new(
            dir.join("variants.csv"),
            axes,
            metrics,
            from_manifest,
            true,
            header,
        );
        let mut ranges = ranges;
        if !from_manifest {
            for_each_row(dir, m, None, |_, r| {
                if r.error.is_empty() {
                    for (g, &v) in ranges.iter_mut().zip(&r.values) {
                        *g = [g[0].min(v), g[1].max(v)];
                    }
                }
                Ok(())
            })?;
        }
        let cols: Vec<usize> = scan.metrics.iter().map(|(c, _)| c - first_metric).collect();
        let mut rows = VerifiedRows::open(dir, m, None)?;
        while let Some((_, r)) = rows.next_row()? {
            scan.rows += 1;
            for (i, v) in r.metrics.iter().enumerate() {
                if v.is_some() {
                    scan.filled[first_metric + i] = true;
                }
            }
            if !r.error.is_empty() {
                continue;
            }
            let metric = |k: usize| r.metrics[cols[k]];
            scan.add(r.id, r.scenario.name(), &r.values, &ranges, metric)?;
        }
        rows.finish()?;
        scan.groups.sort_by(|a, b| a.scenario.cmp(&b.scenario));
        Ok(scan)
    }

    /// A CSV without a manifest: drawn as it is, its rows unverified.
    fn read_bare(dir: &Path) -> Result<SweepScan, Error> {
        let csv_path = dir.join("variants.csv");
        let (mut rdr, layout) = open(&csv_path)?;
        if layout.axes.is_empty() {
            return Err(Error::from(UsageError::NothingToPlot {
                file: csv_path.display().to_string(),
                problem: " has no swept-key columns (expected id,<keys...>,<metrics...>,error)"
                    .into(),
            }));
        }
        let ranges = scanned_ranges(&csv_path)?;
        let mut scan = SweepScan::new(
            csv_path,
            layout.axes.clone(),
            layout.metrics.clone(),
            false,
            false,
            layout.header.clone(),
        );
        let mut values = vec![0.0; layout.axes.len()];
        // The columns without a value so far: checked on every row until one has one.
        let mut unfilled: Vec<usize> = (0..layout.header.len()).collect();
        let mut rec = csv::StringRecord::new();
        while rdr
            .read_record(&mut rec)
            .map_err(|e| csv_err(&scan.csv, "reading", e))?
        {
            let ordinal = scan.rows;
            scan.rows += 1;
            unfilled.retain(|&c| {
                let empty = rec.get(c).is_none_or(|s| s.trim().is_empty());
                if !empty {
                    scan.filled[c] = true;
                }
                empty
            });
            if !layout.axes_of(&rec, &mut values) {
                continue;
            }
            let scenario = layout.scenario.and_then(|c| rec.get(c)).unwrap_or("");
            // Rows without a readable id are keyed by their place in the file.
            let id = layout
                .id
                .and_then(|c| rec.get(c))
                .and_then(|s| s.trim().parse::<u64>().ok())
                .unwrap_or(ordinal);
            let metric = |k: usize| Layout::num(&rec, layout.metrics[k].0);
            scan.add(id, scenario, &values, &ranges, metric)?;
        }
        scan.groups.sort_by(|a, b| a.scenario.cmp(&b.scenario));
        Ok(scan)
    }

    /// The group of `scenario`, made on its first row.
    fn group(&mut self, scenario: &str, ranges: &[[f64; 2]]) -> Result<&mut GroupAcc, Error> {
        let i = match self.groups.iter().position(|g| g.scenario == scenario) {
            Some(i) => i,
            None => {
                if self.groups.len() >= MAX_SCENARIOS {
                    return Err(Error::from(UsageError::NothingToPlot { file: self.csv.display().to_string(), problem: format!(": the scenario column holds more than {MAX_SCENARIOS} distinct values (\"{}\" is one more); a sweep's has one per scenario ({})", scenario.chars().take(40).collect::<String>(), Scenario::NAMES.join(", ")) }));
                }
                self.groups.push(GroupAcc {
                    scenario: scenario.to_string(),
                    rows: 0,
                    axes: vec![Distinct::new(); self.axes.len()],
                    metrics: self
                        .metrics
                        .iter()
                        .map(|_| MetricAcc {
                            count: 0,
                            envelopes: ranges.iter().map(|&r| EnvelopeAcc::new(r)).collect(),
                            sample: Sample::default(),
                        })
                        .collect(),
                    grid: GridAcc::new(self.axes.len(), self.metrics.len()),
                });
                self.groups.len() - 1
            }
        };
        Ok(&mut self.groups[i])
    }

    /// The size of what the scan holds.
    pub fn held(&self) -> ScanHeld {
        let metrics = || self.groups.iter().flat_map(|g| g.metrics.iter());
        ScanHeld {
            rows: self.rows,
            scenarios: self.groups.len(),
            points_max: metrics().map(|m| m.sample.len()).max().unwrap_or(0),
            points_total: metrics().map(|m| m.sample.len()).sum(),
            envelope_slots_max: metrics()
                .flat_map(|m| m.envelopes.iter())
                .map(EnvelopeAcc::slots)
                .max()
                .unwrap_or(0),
            distinct_max: self
                .groups
                .iter()
                .flat_map(|g| g.axes.iter())
                .map(|d| d.values.len())
                .max()
                .unwrap_or(0),
            ranges_from_manifest: self.ranges_from_manifest,
            rows_verified: self.rows_verified,
            map_levels_max: self
                .groups
                .iter()
                .flat_map(|g| g.grid.levels.iter())
                .map(|l| l.len())
                .max()
                .unwrap_or(0),
            map_cells_max: self
                .groups
                .iter()
                .map(|g| g.grid.cells_max())
                .max()
                .unwrap_or(0),
        }
    }

    /// The metric columns (as [`crate::metrics::Metrics::column`] knows them) without a
    /// value in any row of the file, in file order: a trip's `ride_*` columns off a trip,
    /// a steady run's columns in a sweep of events.
    pub fn empty_metric_columns(&self) -> Vec<String> {
        self.header
            .iter()
            .zip(&self.filled)
            .filter(|(h, filled)| !**filled && Metrics::column(h).is_some())
            .map(|(h, _)| h.clone())
            .collect()
    }

    /// The envelope of `metric` against swept key `key` over the successful rows of
    /// `scenario`, if the file has them.
    pub fn envelope(&self, scenario: &str, metric: &str, key: &str) -> Option<&EnvelopeAcc> {
        let g = self.groups.iter().find(|g| g.scenario == scenario)?;
        let m = self.metrics.iter().position(|(_, n)| *n == metric)?;
        let k = self.axes.iter().position(|(_, n)| n == key)?;
        Some(&g.metrics[m].envelopes[k])
    }
}
