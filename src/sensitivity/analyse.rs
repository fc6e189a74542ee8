//! Runs the requested methods (by default the design's own: Sobol for Saltelli, Morris
//! screening for Morris, eFAST, DGSM, the fractional factorial; the given-data methods
//! for a sample) over every output of a design's samples, and regional sensitivity
//! against each limit.

use super::indices::OutputAnalysis;
use super::method::AnalysisMethod;
use super::samples::Samples;
use super::tables::{self, design_values, Output};
use super::{morris, sobol};
use crate::error::{Error, UsageError};
use crate::limits::Limit;
use crate::sweep::analysis::Settings;
use crate::sweep::design::Design;

/// What to analyse, beside the resampling settings.
#[derive(Debug, Clone, Default)]
pub struct Request {
    /// Methods (empty: the design's own, see [`AnalysisMethod::defaults_for`]).
    pub methods: Vec<AnalysisMethod>,
    /// Regional sensitivity against each (its metric must be among the outputs).
    pub limits: Vec<Limit>,
    /// The outputs were listed (not the default list): one without a single value is
    /// analysed (and says so) instead of left out.
    pub keep_empty: bool,
    /// An estimator's refusal is an error (the user named both the output and the
    /// method), not a note in the report.
    pub strict: bool,
    /// Outputs read only for the limits: not analysed by the other methods.
    pub limit_only: Vec<String>,
}

impl Request {
    /// The methods in force, each checked against the design; a limit adds regional
    /// sensitivity, which without a limit is refused.
    pub fn methods_for(&self, design: &Design) -> Result<Vec<AnalysisMethod>, Error> {
        let mut m = if self.methods.is_empty() {
            AnalysisMethod::defaults_for(design.method())
        } else {
            self.methods.clone()
        };
        for method in &m {
            method.check_design(design.method())?;
        }
        if !self.limits.is_empty() && !m.contains(&AnalysisMethod::Rsa) {
            m.push(AnalysisMethod::Rsa);
        }
        if m.contains(&AnalysisMethod::Rsa) && self.limits.is_empty() {
            return Err(Error::from(UsageError::Needs { flag: "--method rsa".into(), needs: "splits the rows by a limit: add --limit \"METRIC<=VALUE\" (or >=), e.g. --limit \"acc_wk_max_pp<=0.25\"".into() }));
        }
        Ok(m)
    }
}

/// Analyses every output of `samples` on `design` by the design's own methods.
pub fn analyse(
    design: &Design,
    samples: &Samples,
    settings: &Settings,
) -> Result<Vec<OutputAnalysis>, Error> {
    analyse_request(
        design,
        samples,
        settings,
        &Request {
            keep_empty: true,
            strict: true,
            ..Request::default()
        },
    )
}

/// Analyses the outputs of `samples` on `design` as `request` asks: per output, one
/// analysis per method (in the request's order), then one per limit.
pub fn analyse_request(
    design: &Design,
    samples: &Samples,
    settings: &Settings,
    request: &Request,
) -> Result<Vec<OutputAnalysis>, Error> {
    settings.validate()?;
    let expected = usize::try_from(design.len()).unwrap_or(usize::MAX);
    if samples.failed.len() != expected {
        return Err(Error::from(UsageError::Argument {
            what: "analyse".into(),
            problem: format!(
                "the samples hold {} points but the design has {expected}",
                samples.failed.len()
            ),
        }));
    }
    let methods = request.methods_for(design)?;
    let needs_values = methods.iter().any(|m| m.needs_design().is_none());
    let x = if needs_values {
        design_values(design)
    } else {
        Vec::new()
    };
    let mut out = Vec::new();
    for (y, name) in samples.values.iter().zip(&samples.names) {
        let limit_only = request.limit_only.contains(name);
        if !limit_only && !request.keep_empty && !y.iter().any(|v| v.is_finite()) {
            continue;
        }
        let o = Output {
            design,
            samples,
            y,
            name,
            x: &x,
        };
        for &m in methods.iter().filter(|_| !limit_only) {
            out.push(match m {
                AnalysisMethod::Sobol => sobol::analyse_output(design, samples, y, name, settings),
                AnalysisMethod::Morris => {
                    morris::analyse_output(design, samples, y, name, settings)
                }
                AnalysisMethod::Rsa => continue,
                _ => tables::analyse(&o, m, settings, request.strict)?,
            });
        }
        // Regional sensitivity beside the metric's other results.
        for limit in request.limits.iter().filter(|l| l.metric == *name) {
            out.push(tables::regional(&o, limit, settings)?);
        }
    }
    if let Some(limit) = request
        .limits
        .iter()
        .find(|l| !samples.names.contains(&l.metric))
    {
        return Err(Error::from(UsageError::FlagValue {
            flag: "--limit".into(),
            value: format!("\"{limit}\""),
            problem: format!("{} is not among the columns read", limit.metric),
        }));
    }
    Ok(out)
}
