//! The methods beside Sobol and Morris on a design's samples: which rows each may use
//! (a failed or empty row drops what it belongs to: itself for the given-data methods,
//! its curve's replicate for eFAST, its base point for DGSM, the whole analysis for the
//! fractional factorial), the estimator call, and its table under the factors' names.
//!
//! The given-data methods (RBD-FAST, delta, PAWN, HDMR, regional sensitivity) read the
//! design's values as `variants.csv` holds them, so the same rows analysed elsewhere
//! give the same numbers; DGSM reads unit coordinates (its measure is per unit range).

use super::estimators::{
    delta, dgsm, fast, ff, hdmr, pawn, rbd_fast, rsa, Bootstrap, EstimatorError, IndexTable,
    Inputs, Term,
};
use super::indices::{
    BinRow, Estimate, Exclusions, Indices, OutputAnalysis, Split, TableResult, TermKind, TermRow,
};
use super::method::AnalysisMethod;
use super::samples::Samples;
use crate::error::{Error, UsageError};
use crate::limits::Limit;
use crate::sweep::analysis::Settings;
use crate::sweep::design::Design;

/// The design's values of every point, row-major (`points x factors`): what the
/// given-data methods read.
pub fn design_values(design: &Design) -> Vec<f64> {
    let k = design.axes().len();
    let n = usize::try_from(design.len()).unwrap_or(0);
    let mut out = vec![0.0; n * k];
    let mut cursor = design.cursor();
    for (p, row) in out.chunks_exact_mut(k.max(1)).enumerate() {
        cursor.point_into(p as u64, row);
    }
    out
}

/// One output of one scenario, with what the analysis of it may read.
pub struct Output<'a> {
    pub design: &'a Design,
    pub samples: &'a Samples,
    /// `y[p]`: the output at design point `p` (NaN where empty).
    pub y: &'a [f64],
    pub name: &'a str,
    /// The design's values ([`design_values`]).
    pub x: &'a [f64],
}

impl Output<'_> {
    /// Whether point `p` has a usable value, and if not why (counted into `ex`).
    fn usable(&self, p: usize, ex: &mut Exclusions) -> bool {
        if self.samples.missing[p] {
            ex.missing += 1;
        } else if self.samples.failed[p] {
            ex.failed += 1;
        } else if !self.y[p].is_finite() {
            ex.empty += 1;
        } else {
            return true;
        }
        false
    }

    /// True when none of the points `rows` is missing, failed or empty.
    fn complete(&self, rows: std::ops::Range<usize>) -> bool {
        rows.into_iter()
            .all(|p| !self.samples.missing[p] && !self.samples.failed[p] && self.y[p].is_finite())
    }

    /// The reason a unit of `rows` is dropped, counted once into `ex`.
    fn count_unit(&self, rows: std::ops::Range<usize>, ex: &mut Exclusions) {
        let mut e = Exclusions::default();
        for p in rows {
            self.usable(p, &mut e);
        }
        if e.missing > 0 {
            ex.missing += 1;
        } else if e.failed > 0 {
            ex.failed += 1;
        } else {
            ex.empty += 1;
        }
    }

    fn factor_names(&self) -> Vec<String> {
        self.design.keys().iter().map(|k| k.to_string()).collect()
    }
}

/// An estimate as the report keeps it: `None` for an undefined value, no interval
/// where a bound is undefined (JSON has no NaN).
fn kept(e: Estimate) -> Option<Estimate> {
    e.value.is_finite().then(|| Estimate {
        value: e.value,
        ci: e.ci.filter(|c| c.iter().all(|v| v.is_finite())),
    })
}

/// An estimator's table under the factors' names (`names`: factors, then any dummies).
fn named(t: IndexTable, names: &[String], real: usize) -> TableResult {
    let name = |i: usize| {
        names
            .get(i)
            .cloned()
            .unwrap_or_else(|| format!("dummy_{}", i - real))
    };
    let terms = t
        .terms
        .iter()
        .zip(t.values)
        .map(|(term, values)| {
            let (name, kind) = match *term {
                Term::Factor { factor } if factor >= real => (name(factor), TermKind::Dummy),
                Term::Factor { factor } => (name(factor), TermKind::Factor),
                Term::Pair { a, b } => (format!("{} x {}", name(a), name(b)), TermKind::Pair),
                Term::Group { group } => (name(group), TermKind::Group),
                Term::Bin { factor, bin, .. } => {
                    (format!("{} bin {bin}", name(factor)), TermKind::Factor)
                }
            };
            TermRow {
                name,
                kind,
                values: values.into_iter().map(kept).collect(),
            }
        })
        .collect();
    TableResult {
        rows: t.rows,
        columns: t.columns.iter().map(|c| c.to_string()).collect(),
        terms,
        notes: t.notes,
        split: None,
    }
}

fn boot(settings: &Settings) -> Bootstrap {
    Bootstrap {
        resamples: settings.bootstrap,
        confidence: settings.confidence,
        seed: settings.seed,
    }
}

/// The analysis of `out` by `method`, a method with a table (not Sobol or Morris, not
/// regional sensitivity: see [`regional`]). An estimator's refusal is an error when
/// `strict` (the user named this output), else the result's note.
pub fn analyse(
    out: &Output,
    method: AnalysisMethod,
    settings: &Settings,
    strict: bool,
) -> Result<OutputAnalysis, Error> {
    let names = out.factor_names();
    let k = names.len();
    let b = boot(settings);
    let mut ex = Exclusions::default();
    let result: Result<(TableResult, usize), EstimatorError> = match method {
        AnalysisMethod::Fast => {
            let Some(plan) = out.design.fast_plan() else {
                method.check_design(out.design.method())?;
                return Err(Error::from(UsageError::Argument {
                    what: "fast".into(),
                    problem: "not an eFAST design".into(),
                }));
            };
            let curves = plan.resamples * k;
            ex.units = curves;
            let usable: Vec<bool> = (0..curves)
                .map(|c| {
                    let rows = c * plan.n..(c + 1) * plan.n;
                    let ok = out.complete(rows.clone());
                    if !ok {
                        out.count_unit(rows, &mut ex);
                    }
                    ok
                })
                .collect();
            let used = usable.iter().filter(|&&u| u).count();
            fast::analyse_curves(&plan, out.y, Some(&usable), &b)
                .map(|t| (named(t, &names, k), used))
        }
        AnalysisMethod::Dgsm => {
            let Some((count, per, _)) = out.design.finite_diff_shape() else {
                method.check_design(out.design.method())?;
                return Err(Error::from(UsageError::Argument {
                    what: "dgsm".into(),
                    problem: "not a finite_diff design".into(),
                }));
            };
            let count = count as usize;
            ex.units = count;
            let mut x = Vec::new();
            let mut y = Vec::new();
            let mut cursor = out.design.cursor();
            let mut u = vec![0.0; k];
            for j in 0..count {
                let rows = j * per..(j + 1) * per;
                if !out.complete(rows.clone()) {
                    out.count_unit(rows, &mut ex);
                    continue;
                }
                for p in rows {
                    cursor.unit_into(p as u64, &mut u);
                    x.extend_from_slice(&u);
                    y.push(out.y[p]);
                }
            }
            let used = y.len() / per;
            Inputs::new("dgsm", &x, k)
                .and_then(|inputs| dgsm::analyse(&inputs, &y, &vec![1.0; k], &b))
                .map(|t| (named(t, &names, k), used))
        }
        AnalysisMethod::Ff => {
            let Some(plan) = out.design.ff_plan() else {
                method.check_design(out.design.method())?;
                return Err(Error::from(UsageError::Argument {
                    what: "ff".into(),
                    problem: "not a fractional-factorial design".into(),
                }));
            };
            ex.units = plan.rows();
            let bad = (0..plan.rows())
                .filter(|&p| !out.usable(p, &mut ex))
                .count();
            if bad > 0 {
                Err(EstimatorError::Layout {
                    method: "ff",
                    design: "ff",
                    reason: format!(
                        "{bad} of its {} rows have no value of {}; a saturated design needs every row (fix the failed variants and run the sweep again with --resume)",
                        plan.rows(),
                        out.name
                    ),
                })
            } else {
                ff::analyse(&plan, out.y, true).map(|t| (named(t, &names, k), plan.rows()))
            }
        }
        AnalysisMethod::RbdFast
        | AnalysisMethod::Delta
        | AnalysisMethod::Pawn
        | AnalysisMethod::Hdmr => {
            let n = out.y.len();
            ex.units = n;
            let mut x = Vec::with_capacity(out.x.len());
            let mut y = Vec::with_capacity(n);
            for p in 0..n {
                if out.usable(p, &mut ex) {
                    x.extend_from_slice(&out.x[p * k..(p + 1) * k]);
                    y.push(out.y[p]);
                }
            }
            let used = y.len();
            let name = method.name();
            Inputs::new(name, &x, k)
                .and_then(|inputs| match method {
                    AnalysisMethod::RbdFast => {
                        rbd_fast::analyse(&inputs, &y, &Default::default(), &b)
                    }
                    AnalysisMethod::Delta => delta::analyse(&inputs, &y, &b),
                    AnalysisMethod::Pawn => pawn::analyse(&inputs, &y, &Default::default(), &b),
                    _ => hdmr::analyse(&inputs, &y, &Default::default(), &b),
                })
                .map(|t| (named(t, &names, k), used))
        }
        AnalysisMethod::Sobol | AnalysisMethod::Morris | AnalysisMethod::Rsa => {
            return Err(Error::from(UsageError::Argument {
                what: method.name().into(),
                problem: "not a table method".into(),
            }))
        }
    };
    finish(out.name, method, ex, result, strict)
}

/// The analysis from an estimator's result: its table, or (not `strict`) its refusal as
/// the note.
fn finish(
    name: &str,
    method: AnalysisMethod,
    ex: Exclusions,
    result: Result<(TableResult, usize), EstimatorError>,
    strict: bool,
) -> Result<OutputAnalysis, Error> {
    let mut a = OutputAnalysis {
        output: name.to_string(),
        method: Some(method),
        exclusions: ex,
        indices: None,
        note: None,
    };
    match result {
        Ok((t, _)) => a.indices = Indices::of_table(method, t),
        Err(e) if strict => {
            return Err(Error::from(UsageError::Argument {
                what: name.to_string(),
                problem: format!("{e}{}", exclusion_hint(&ex)),
            }))
        }
        Err(e) => a.note = Some(e.to_string()),
    }
    Ok(a)
}

/// What the exclusions add to an estimator's refusal.
fn exclusion_hint(ex: &Exclusions) -> String {
    if ex.total() == 0 {
        return String::new();
    }
    format!(
        " ({} of {} units left out: {} failed, {} empty, {} missing)",
        ex.total(),
        ex.units,
        ex.failed,
        ex.empty,
        ex.missing
    )
}

/// Regional sensitivity of the rows of `out` (whose output is `limit`'s metric) against
/// `limit`: per factor the KS and CvM distances between passing and failing rows and
/// the pass fraction in each of 10 equal-count bins of the factor.
pub fn regional(out: &Output, limit: &Limit, settings: &Settings) -> Result<OutputAnalysis, Error> {
    let names = out.factor_names();
    let k = names.len();
    let n = out.y.len();
    let mut ex = Exclusions {
        units: n,
        ..Exclusions::default()
    };
    let mut x = Vec::with_capacity(out.x.len());
    let mut pass = Vec::with_capacity(n);
    for p in 0..n {
        if out.usable(p, &mut ex) {
            x.extend_from_slice(&out.x[p * k..(p + 1) * k]);
            pass.push(limit.passes_value(out.y[p]) == Some(true));
        }
    }
    let opts = rsa::RsaOptions::default();
    let result = Inputs::new("rsa", &x, k)
        .and_then(|inputs| rsa::analyse(&inputs, &pass, &opts, &boot(settings)));
    let r = match result {
        Ok(r) => r,
        Err(e) => {
            return Err(Error::from(UsageError::FlagValue {
                flag: "--limit".into(),
                value: format!("\"{limit}\""),
                problem: format!("{e}{}", exclusion_hint(&ex)),
            }))
        }
    };
    let bins = r
        .bins
        .terms
        .iter()
        .zip(&r.bins.values)
        .filter_map(|(term, v)| match *term {
            Term::Bin {
                factor,
                bin,
                lo,
                hi,
            } => Some(BinRow {
                factor: names[factor].clone(),
                bin,
                lo,
                hi,
                rows: v.get(1).map_or(0, |e| e.value as usize),
                pass_fraction: v.first().copied().and_then(kept),
            }),
            _ => None,
        })
        .collect();
    let mut t = named(r.separation, &names, k);
    t.split = Some(Split {
        limit: limit.clone(),
        text: limit.to_string(),
        rows: r.rows,
        passing: r.passing,
        bins,
    });
    Ok(OutputAnalysis {
        output: limit.metric.clone(),
        method: Some(AnalysisMethod::Rsa),
        exclusions: ex,
        indices: Some(Indices::Rsa(t)),
        note: None,
    })
}
