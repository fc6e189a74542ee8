//! One streamed pass over a folder's `variants.csv` that judges it: how many variants
//! pass each limit and all of them, how many design points pass in every scenario, the
//! best of those by the objective, and for every metric the variants at its worst and
//! best, with their scenario and swept values. Memory is bounded by the metrics and keys,
//! never by the rows.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::criteria::{Criteria, Criterion, Objective};
use super::order::{group_of, lower_is_worse, reading_order};
use crate::error::Error;
use crate::metrics::Metrics;
use crate::query::rows::{RowView, Rows};

/// One variant named by what it is: id, scenario, swept values and a metric's value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Design {
    pub id: u64,
    pub scenario: String,
    /// The swept keys' values, in [`Decisions::keys`] order.
    pub values: Vec<f64>,
    pub value: f64,
}

impl Design {
    fn of(row: &RowView<'_>, value: f64) -> Design {
        Design {
            id: row.id,
            scenario: row.scenario.to_string(),
            values: row.values.to_vec(),
            value,
        }
    }
}

/// How many variants pass one limit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LimitCount {
    #[serde(flatten)]
    pub criterion: Criterion,
    pub pass: u64,
    pub fail: u64,
    /// Variants that ran but have no value of the metric where it applies.
    pub no_value: u64,
}

/// A metric's worst and best variants.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Extreme {
    pub metric: String,
    pub unit: String,
    /// "ride", "stress and safety", "fatigue" or "bookkeeping".
    pub group: String,
    /// Variants with a value.
    pub count: u64,
    pub worst: Design,
    pub best: Design,
}

/// The best design point that passes every limit in every scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Best {
    /// Ids of the design point's variants (one per scenario).
    pub ids: Vec<u64>,
    pub values: Vec<f64>,
    /// The objective over its scenarios: the worst one's value, and that scenario.
    pub value: f64,
    pub scenario: String,
}

/// A sweep judged against its criteria (`summary.json`'s `decisions`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decisions {
    pub keys: Vec<String>,
    /// Variants that ran (no error).
    pub variants: u64,
    pub failed: u64,
    pub limits: Vec<LimitCount>,
    /// Variants that pass every limit that applies to them.
    pub pass_all: u64,
    /// Design points (a point's variants are its scenarios).
    pub designs: u64,
    /// Design points whose every variant ran and passes every limit.
    pub designs_pass_all: u64,
    pub objective: Objective,
    pub best: Option<Best>,
    /// Every metric with a value, in reading order (ride, stress and safety, fatigue,
    /// bookkeeping).
    pub extremes: Vec<Extreme>,
}

/// Whether metric `name` applies to a variant of `scenario`: the ride report's columns
/// belong to trips only.
fn applies(name: &str, scenario: &str) -> bool {
    !Metrics::is_ride_column(name) || scenario == "travel"
}

/// The design point being read (rows of one point are consecutive: scenario varies
/// fastest).
struct Point {
    ids: Vec<u64>,
    values: Vec<f64>,
    passes: bool,
    /// The objective's worst value over the point's scenarios, and where.
    objective: Option<(f64, String)>,
}

struct Pass<'c> {
    criteria: &'c Criteria,
    limit_cols: Vec<Option<usize>>,
    objective_col: Option<usize>,
    d: Decisions,
    /// Per metric of [`Metrics::COLUMNS`]: (count, worst, best).
    ext: Vec<Option<(u64, Design, Design)>>,
    point: Option<Point>,
}

impl Pass<'_> {
    fn close_point(&mut self) {
        let Some(p) = self.point.take() else {
            return;
        };
        self.d.designs += 1;
        if !p.passes {
            return;
        }
        self.d.designs_pass_all += 1;
        let Some((value, scenario)) = p.objective else {
            return;
        };
        let better = match &self.d.best {
            None => true,
            Some(b) => self.criteria.objective.better(value, b.value),
        };
        if better {
            self.d.best = Some(Best {
                ids: p.ids,
                values: p.values,
                value,
                scenario,
            });
        }
    }

    fn add(&mut self, row: &RowView<'_>) {
        let same_point = self.point.as_ref().is_some_and(|p| {
            p.values.len() == row.values.len()
                && p.values
                    .iter()
                    .zip(row.values)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
        });
        if !same_point {
            self.close_point();
            self.point = Some(Point {
                ids: Vec::new(),
                values: row.values.to_vec(),
                passes: true,
                objective: None,
            });
        }
        let ok = row.ok();
        let mut all = ok;
        if ok {
            self.d.variants += 1;
            for (count, col) in self.d.limits.iter_mut().zip(&self.limit_cols) {
                let metric = &count.criterion.limit.metric;
                if !applies(metric, row.scenario) {
                    continue;
                }
                match col
                    .and_then(|c| row.metric(c))
                    .and_then(|v| count.criterion.limit.passes_value(v))
                {
                    Some(true) => count.pass += 1,
                    Some(false) => {
                        count.fail += 1;
                        all = false;
                    }
                    None => {
                        count.no_value += 1;
                        all = false;
                    }
                }
            }
            if all {
                self.d.pass_all += 1;
            }
            for (i, slot) in self.ext.iter_mut().enumerate() {
                let Some(v) = row.metric(i) else {
                    continue;
                };
                let name = Metrics::COLUMNS[i].name;
                match slot {
                    None => *slot = Some((1, Design::of(row, v), Design::of(row, v))),
                    Some((n, worst, best)) => {
                        *n += 1;
                        // Strictly worse / better: on a tie the first id stays.
                        let (w, b) = if lower_is_worse(name) {
                            (v < worst.value, v > best.value)
                        } else {
                            (v > worst.value, v < best.value)
                        };
                        if w {
                            *worst = Design::of(row, v);
                        }
                        if b {
                            *best = Design::of(row, v);
                        }
                    }
                }
            }
        } else {
            self.d.failed += 1;
        }
        let objective = &self.criteria.objective;
        let value = self.objective_col.and_then(|c| row.metric(c));
        if let Some(p) = self.point.as_mut() {
            p.ids.push(row.id);
            p.passes &= all;
            if let Some(v) = value.filter(|_| ok) {
                let worse = match &p.objective {
                    None => true,
                    Some((w, _)) => objective.better(*w, v),
                };
                if worse {
                    p.objective = Some((v, row.scenario.to_string()));
                }
            }
        }
    }

    fn finish(mut self) -> Decisions {
        self.close_point();
        let mut d = self.d;
        for name in reading_order() {
            let Some(i) = Metrics::names().position(|n| n == name) else {
                continue;
            };
            if let Some((count, worst, best)) = self.ext[i].take() {
                d.extremes.push(Extreme {
                    metric: name.to_string(),
                    unit: Metrics::COLUMNS[i].unit.to_string(),
                    group: group_of(name).title().to_string(),
                    count,
                    worst,
                    best,
                });
            }
        }
        d
    }
}

/// Judges the rows of `dir/variants.csv` against `criteria` in one streamed pass.
pub fn judge_dir(dir: &Path, criteria: &Criteria) -> Result<Decisions, Error> {
    let mut rows = Rows::open(dir)?;
    let layout = rows.layout().clone();
    let mut pass = Pass {
        criteria,
        limit_cols: criteria
            .limits
            .iter()
            .map(|c| layout.metric(&c.limit.metric))
            .collect(),
        objective_col: layout.metric(&criteria.objective.metric),
        d: Decisions {
            keys: layout.keys.clone(),
            variants: 0,
            failed: 0,
            limits: criteria
                .limits
                .iter()
                .map(|c| LimitCount {
                    criterion: c.clone(),
                    pass: 0,
                    fail: 0,
                    no_value: 0,
                })
                .collect(),
            pass_all: 0,
            designs: 0,
            designs_pass_all: 0,
            objective: criteria.objective.clone(),
            best: None,
            extremes: Vec::new(),
        },
        ext: vec![None; Metrics::COUNT],
        point: None,
    };
    while let Some(row) = rows.next_row()? {
        pass.add(&row);
    }
    Ok(pass.finish())
}
