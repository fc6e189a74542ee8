//! Across the methods of one output: a ranking of the factors, where the methods
//! disagree, and which factors can be fixed.
//!
//! Each method ranks the factors by its own measure of importance (Sobol and eFAST
//! `ST`, Morris `mu*`, RBD-FAST `S1`, delta, PAWN's median KS, DGSM's bound, HDMR `ST`,
//! the fractional factorial's `|ME|`). The ranking is by the mean of those ranks; two
//! methods disagree on a pair of factors when each puts a different one of them above
//! the other with intervals that do not overlap (a reversal inside the intervals is
//! sampling noise, not a disagreement). A factor can be fixed when every method here
//! that bounds its total effect puts it below the threshold, the upper end of the
//! interval where there is one: Sobol and eFAST `ST` and the DGSM bound on `ST`. The
//! given-data methods do not bound the total effect (RBD-FAST and first-order HDMR
//! measure first orders; delta and PAWN distances have a positive noise floor that does
//! not shrink to a threshold's scale at sweep sizes), so a report of those alone leaves
//! the question open and says which design would answer it.

use serde::{Deserialize, Serialize};

use super::indices::{Estimate, Indices, OutputAnalysis};
use super::method::AnalysisMethod;

/// Default threshold of "can be fixed" (`--fix-below`).
pub const FIX_BELOW: f64 = 0.01;

/// One method's measure of importance, as ranked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Measure {
    pub method: String,
    pub index: String,
}

/// One factor's place.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RankRow {
    pub factor: String,
    /// Place in the ranking (1: most important).
    pub rank: usize,
    pub mean_rank: f64,
    /// Its rank by each measure (as [`OutputSummary::measures`]); `None` where undefined.
    pub ranks: Vec<Option<usize>>,
    /// No method puts the next factor of the ranking significantly above this one.
    pub stable: bool,
}

/// A factor that can be fixed, and the measures that say so.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fixable {
    pub factor: String,
    /// e.g. `sobol ST <= 0.004`.
    pub by: Vec<String>,
}

/// The comparison of the methods on one (scenario, metric).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OutputSummary {
    pub scenario: String,
    pub metric: String,
    pub measures: Vec<Measure>,
    pub ranking: Vec<RankRow>,
    pub disagreements: Vec<String>,
    /// The measures that judge a total effect here (empty: none can say what is fixable).
    pub fixing_measures: Vec<String>,
    pub fixable: Vec<Fixable>,
}

/// The summary section of a report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub fix_below: f64,
    pub outputs: Vec<OutputSummary>,
}

/// The measure a method ranks by, and whether it bounds the total effect.
fn measure_of(method: AnalysisMethod) -> Option<(&'static str, bool)> {
    Some(match method {
        AnalysisMethod::Sobol | AnalysisMethod::Fast => ("ST", true),
        AnalysisMethod::Morris => ("mu_star", false),
        AnalysisMethod::RbdFast => ("S1", false),
        AnalysisMethod::Delta => ("delta", false),
        AnalysisMethod::Pawn => ("median", false),
        AnalysisMethod::Dgsm => ("dgsm", true),
        AnalysisMethod::Hdmr => ("ST", false),
        AnalysisMethod::Ff => ("ME", false),
        AnalysisMethod::Rsa => return None,
    })
}

/// Factor name -> estimate of the measure, from one analysis.
fn values(a: &OutputAnalysis, method: AnalysisMethod) -> Option<Vec<(String, Option<Estimate>)>> {
    let (index, _) = measure_of(method)?;
    Some(match a.indices.as_ref()? {
        Indices::Sobol(r) => r
            .factors
            .iter()
            .map(|f| (f.factor.clone(), Some(f.st)))
            .collect(),
        Indices::Morris(r) => r
            .factors
            .iter()
            .map(|f| (f.factor.clone(), Some(f.mu_star)))
            .collect(),
        other => {
            let t = other.table()?;
            let c = t.columns.iter().position(|c| c == index)?;
            t.factors()
                .map(|row| {
                    let e = row.values.get(c).copied().flatten();
                    // A main effect ranks by its size, whatever its sign.
                    let e = if method == AnalysisMethod::Ff {
                        e.map(|e| Estimate {
                            value: e.value.abs(),
                            ci: None,
                        })
                    } else {
                        e
                    };
                    (row.name.clone(), e)
                })
                .collect()
        }
    })
}

fn lo(e: &Estimate) -> f64 {
    e.ci.map_or(e.value, |c| c[0])
}

fn hi(e: &Estimate) -> f64 {
    e.ci.map_or(e.value, |c| c[1])
}

/// The comparison of `analyses` (one output, each by a different method).
pub fn summarise(
    scenario: &str,
    metric: &str,
    analyses: &[(AnalysisMethod, &OutputAnalysis)],
    fix_below: f64,
) -> Option<OutputSummary> {
    let mut measures = Vec::new();
    let mut columns: Vec<Vec<(String, Option<Estimate>)>> = Vec::new();
    let mut totals = Vec::new();
    for &(m, a) in analyses {
        let (Some((index, total)), Some(v)) = (measure_of(m), values(a, m)) else {
            continue;
        };
        measures.push(Measure {
            method: m.name().into(),
            index: index.into(),
        });
        totals.push(total);
        columns.push(v);
    }
    let factors: Vec<String> = columns.first()?.iter().map(|(f, _)| f.clone()).collect();
    let get = |c: usize, f: &str| -> Option<Estimate> {
        columns[c]
            .iter()
            .find(|(n, _)| n == f)
            .and_then(|(_, e)| *e)
            .filter(|e| e.value.is_finite())
    };
    // Ranks per measure (1 = largest).
    let ranks: Vec<Vec<Option<usize>>> = factors
        .iter()
        .map(|f| {
            (0..columns.len())
                .map(|c| {
                    let v = get(c, f)?.value;
                    Some(
                        1 + factors
                            .iter()
                            .filter(|g| get(c, g).is_some_and(|e| e.value > v))
                            .count(),
                    )
                })
                .collect()
        })
        .collect();
    let mean_rank: Vec<f64> = ranks
        .iter()
        .map(|r| {
            let d: Vec<f64> = r.iter().flatten().map(|&x| x as f64).collect();
            if d.is_empty() {
                f64::INFINITY
            } else {
                d.iter().sum::<f64>() / d.len() as f64
            }
        })
        .collect();
    let mut order: Vec<usize> = (0..factors.len()).collect();
    order.sort_by(|&a, &b| mean_rank[a].total_cmp(&mean_rank[b]).then(a.cmp(&b)));
    // Significantly above: `a`'s interval wholly above `b`'s under measure `c`.
    let above = |c: usize, a: &str, b: &str| match (get(c, a), get(c, b)) {
        (Some(x), Some(y)) if x.ci.is_some() && y.ci.is_some() => lo(&x) > hi(&y),
        _ => false,
    };
    let name_of = |c: usize| format!("{} {}", measures[c].method, measures[c].index);
    let mut disagreements = Vec::new();
    let mut disputed = vec![false; factors.len()];
    for (ia, a) in factors.iter().enumerate() {
        for (ib, b) in factors.iter().enumerate().skip(ia + 1) {
            let up: Vec<usize> = (0..columns.len()).filter(|&c| above(c, a, b)).collect();
            let down: Vec<usize> = (0..columns.len()).filter(|&c| above(c, b, a)).collect();
            if up.is_empty() || down.is_empty() {
                continue;
            }
            disputed[ia] = true;
            disputed[ib] = true;
            let list = |v: &[usize]| v.iter().map(|&c| name_of(c)).collect::<Vec<_>>().join(", ");
            disagreements.push(format!(
                "`{a}` above `{b}` by {}, below it by {}",
                list(&up),
                list(&down)
            ));
        }
    }
    let ranking = order
        .iter()
        .enumerate()
        .map(|(place, &i)| {
            let next = order.get(place + 1);
            let reversed = next
                .is_some_and(|&j| (0..columns.len()).any(|c| above(c, &factors[j], &factors[i])));
            RankRow {
                factor: factors[i].clone(),
                rank: place + 1,
                mean_rank: mean_rank[i],
                ranks: ranks[i].clone(),
                stable: !reversed && !disputed[i],
            }
        })
        .collect();
    let fixing: Vec<usize> = (0..columns.len()).filter(|&c| totals[c]).collect();
    let fixable = if fixing.is_empty() {
        Vec::new()
    } else {
        factors
            .iter()
            .filter_map(|f| {
                let by: Option<Vec<String>> = fixing
                    .iter()
                    .map(|&c| {
                        let e = get(c, f)?;
                        (hi(&e) < fix_below).then(|| {
                            format!(
                                "{} {} <= {}",
                                measures[c].method,
                                measures[c].index,
                                super::report::idx(hi(&e))
                            )
                        })
                    })
                    .collect();
                Some(Fixable {
                    factor: f.clone(),
                    by: by?,
                })
            })
            .collect()
    };
    let fixing_measures = fixing.iter().map(|&c| name_of(c)).collect();
    Some(OutputSummary {
        scenario: scenario.to_string(),
        metric: metric.to_string(),
        measures,
        ranking,
        disagreements,
        fixing_measures,
        fixable,
    })
}
