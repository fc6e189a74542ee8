//! A sweep run until its answer is sure (`until_ci`): run the design, analyse it by its
//! own method, and while an interval it reports is wider than the target, double the
//! design (every row kept, see [`crate::sweep::extend`]), resume and analyse again, up to
//! a budget of variants. The convergence is each followed index (S1 and ST of Sobol or
//! eFAST, the DGSM bound) at every size the design passed through, all computed from the
//! final folder (a prefix of the rows is the smaller design), so it is the same however
//! often the run was interrupted.

use std::path::PathBuf;

use super::analyse::{analyse_request, Request};
use super::dir::{analyse_dir, settings, DirOptions, Report};
use super::indices::{Indices, OutputAnalysis};
use super::read::read_variants;
use super::result::{Convergence, ConvergencePoint, ConvergenceStep};
use super::samples::Samples;
use crate::error::{Error, UsageError};
use crate::sweep::progress::Reporter;
use crate::sweep::results::summary::Summary;
use crate::sweep::spec::{SweepSpec, Until};
use crate::sweep::SweepOptions;

/// What a run until the intervals are narrow gives.
pub struct UntilRun {
    pub summary: Summary,
    /// The sweep as it ended (its design doubled [`SweepSpec::doublings`] times).
    pub spec: SweepSpec,
    pub report: Report,
    pub files: Vec<PathBuf>,
}

/// Runs `spec` into `opts.out`, doubling and resuming until every followed interval is
/// narrower than `until.ci` or the next size would pass `until.budget` variants; then
/// writes the report (with its convergence) as `analysis` asks.
pub fn run_until(
    spec: &SweepSpec,
    until: Until,
    opts: &SweepOptions,
    analysis: &DirOptions,
    rep: &mut dyn Reporter,
) -> Result<UntilRun, Error> {
    if spec.design.doubled().is_none() {
        return Err(Error::from(UsageError::Argument { what: "--until-ci".into(), problem: format!("a {} design does not grow keeping its rows; use method = \"saltelli\", \"fast\" or \"finite_diff\"", spec.design.method().name()) }));
    }
    if opts.shard.is_some() {
        return Err(Error::from(UsageError::Needs {
            flag: "--until-ci".into(),
            needs: "grows a whole sweep; run it without --shard".into(),
        }));
    }
    if settings(spec, analysis)?.bootstrap == 0 {
        return Err(Error::from(UsageError::Needs {
            flag: "--until-ci".into(),
            needs: "needs intervals: set bootstrap above 0 (1000 is usual)".into(),
        }));
    }
    let base = SweepSpec {
        doublings: 0,
        ..spec.clone()
    };
    let found = crate::sweep::folder::doublings_found(spec, opts)?.unwrap_or(0);
    let mut spec = base.doubled(found.max(spec.doublings))?;
    if let Some(b) = until.budget {
        if spec.len() > b {
            return Err(Error::from(UsageError::FlagValue { flag: "--until-budget".into(), value: b.to_string(), problem: format!("the design already has {} variants; raise the budget or start from a smaller count", spec.len()) }));
        }
    }
    let mut run_opts = opts.clone();
    let (summary, convergence) = loop {
        let summary = crate::sweep::run(&spec, &run_opts, rep)?;
        let steps = history(&opts.out, &base, &spec, analysis)?;
        let widest = steps.last().and_then(|s| s.widest).unwrap_or(f64::INFINITY);
        let stop = |why: String, reached| Convergence {
            target: until.ci,
            budget: until.budget,
            reached,
            stopped: why,
            steps: steps.clone(),
        };
        if widest < until.ci {
            break (
                summary,
                stop(
                    format!("every interval is narrower at {} variants", spec.len()),
                    true,
                ),
            );
        }
        let next = spec.doubled(1)?;
        if until.budget.is_some_and(|b| next.len() > b) {
            let why = format!(
                "the budget of {} variants stops it at {} (doubling needs {}); the widest interval is {}",
                until.budget.unwrap_or(0),
                spec.len(),
                next.len(),
                super::numbers::idx(widest)
            );
            rep.warning(&format!("--until-ci: {why}"));
            break (summary, stop(why, false));
        }
        rep.note(&format!(
            "until-ci: the widest interval is {} (target {}) at {} variants; doubling to {}",
            super::numbers::idx(widest),
            crate::sweep::design::short(until.ci),
            spec.len(),
            next.len()
        ));
        crate::sweep::extend::extend(&opts.out, &next)?;
        spec = next;
        run_opts.resume = true;
        run_opts.force = false;
    };
    let analysis = DirOptions {
        convergence: Some(convergence),
        ..analysis.clone()
    };
    let (report, files) = analyse_dir(&opts.out, Some(&spec), &analysis)?;
    Ok(UntilRun {
        summary,
        spec,
        report,
        files,
    })
}

/// The first `points` design points of `s` (a smaller design's samples).
fn prefix(s: &Samples, points: usize) -> Samples {
    Samples {
        names: s.names.clone(),
        values: s.values.iter().map(|v| v[..points].to_vec()).collect(),
        failed: s.failed[..points].to_vec(),
        missing: s.missing[..points].to_vec(),
        failures: s
            .failures
            .iter()
            .filter(|(id, _)| (*id as usize) < points)
            .cloned()
            .collect(),
    }
}

/// The followed indices of one analysis: `(factor, index, value, lo, hi)`.
fn followed(a: &OutputAnalysis) -> Vec<(String, &'static str, f64, [f64; 2])> {
    let mut out = Vec::new();
    match &a.indices {
        Some(Indices::Sobol(r)) => {
            for f in &r.factors {
                for (name, e) in [("S1", f.s1), ("ST", f.st)] {
                    if let Some(ci) = e.ci.filter(|_| e.value.is_finite()) {
                        out.push((f.factor.clone(), name, e.value, ci));
                    }
                }
            }
        }
        Some(other) => {
            let Some(t) = other.table() else { return out };
            for row in t.factors() {
                for (c, name) in t.columns.iter().enumerate() {
                    let keep = match name.as_str() {
                        "S1" => "S1",
                        "ST" => "ST",
                        "dgsm" => "dgsm",
                        _ => continue,
                    };
                    if let Some(e) = row.values.get(c).copied().flatten() {
                        if let Some(ci) = e.ci {
                            out.push((row.name.clone(), keep, e.value, ci));
                        }
                    }
                }
            }
        }
        None => {}
    }
    out
}

/// The convergence of the folder of `spec` (grown from `base`): each size the design
/// passed through, analysed from its prefix of the rows.
fn history(
    dir: &std::path::Path,
    base: &SweepSpec,
    spec: &SweepSpec,
    analysis: &DirOptions,
) -> Result<Vec<ConvergenceStep>, Error> {
    let settings = settings(spec, analysis)?;
    let metrics = settings.metric_names(spec.metric_set());
    let (samples, _) = read_variants(&dir.join("variants.csv"), spec, &metrics, analysis.scenario)?;
    let request = Request {
        keep_empty: false,
        strict: false,
        ..Request::default()
    };
    let mut steps = Vec::new();
    for j in 0..=spec.doublings {
        let stage = base.doubled(j)?;
        let points = usize::try_from(stage.design.len()).unwrap_or(usize::MAX);
        let mut indices = Vec::new();
        for (sc, s) in spec.scenarios.iter().zip(&samples) {
            let Some(s) = s else { continue };
            let part = prefix(s, points);
            for a in analyse_request(&stage.design, &part, &settings, &request)? {
                for (factor, index, value, [lo, hi]) in followed(&a) {
                    indices.push(ConvergencePoint {
                        scenario: sc.name().to_string(),
                        metric: a.output.clone(),
                        factor,
                        index: index.to_string(),
                        value,
                        lo,
                        hi,
                    });
                }
            }
        }
        let widest = indices
            .iter()
            .max_by(|a, b| (a.hi - a.lo).total_cmp(&(b.hi - b.lo)));
        let widest_at = widest.map_or(
            "no interval yet (one replicate, or no usable index)".to_string(),
            |p| {
                format!(
                    "{} of `{}`, {} ({})",
                    p.index, p.factor, p.metric, p.scenario
                )
            },
        );
        let widest = widest.map(|p| p.hi - p.lo);
        let units = match *stage.design.method() {
            crate::sweep::design::Method::Fast { resamples, .. } => resamples as u64,
            crate::sweep::design::Method::Saltelli { count, .. }
            | crate::sweep::design::Method::FiniteDiff { count, .. } => count as u64,
            _ => stage.design.len(),
        };
        steps.push(ConvergenceStep {
            units,
            points: stage.design.len(),
            widest,
            widest_at,
            indices,
        });
    }
    Ok(steps)
}
