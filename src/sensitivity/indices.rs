//! What the estimators give for one output: Sobol indices, Morris statistics or the
//! table of another method (eFAST, RBD-FAST, delta, PAWN, DGSM, ff, HDMR, regional
//! sensitivity), each value with its bootstrap interval, and which units (base points,
//! trajectories, curves, rows) were left out and why.

use serde::{Deserialize, Serialize};

use super::method::AnalysisMethod;
use super::samples::Samples;

/// A point estimate with its bootstrap interval (absent without bootstrap).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    pub value: f64,
    /// `[lo, hi]` at the analysis' confidence level (percentile bootstrap).
    pub ci: Option<[f64; 2]>,
}

/// Sobol indices of one factor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SobolFactor {
    pub factor: String,
    /// First order (Saltelli et al. 2010).
    pub s1: Estimate,
    /// Total (Jansen 1999).
    pub st: Estimate,
    /// S1 and ST from the first N/2 base points (the convergence column).
    pub s1_half: Option<f64>,
    pub st_half: Option<f64>,
}

/// A second-order index.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SobolPair {
    pub a: String,
    pub b: String,
    pub s2: Estimate,
}

/// Sobol indices of one output.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SobolResult {
    /// Base points used (after exclusions) and of those, how many are in the first N/2.
    pub base_points: usize,
    pub half_base_points: usize,
    /// Mean and variance of the output over the A and B rows used.
    pub mean: f64,
    pub variance: f64,
    pub factors: Vec<SobolFactor>,
    /// Empty unless the design has second order rows.
    pub pairs: Vec<SobolPair>,
    /// Sum of S1: 1 for an additive model; 1 - sum is the share of interactions.
    pub sum_s1: Estimate,
}

/// Morris statistics of one factor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MorrisFactor {
    pub factor: String,
    /// Mean elementary effect (output units per full range of the factor).
    pub mu: f64,
    /// Mean absolute elementary effect, with its bootstrap interval.
    pub mu_star: Estimate,
    /// Standard deviation of the elementary effects (non-linearity / interaction).
    pub sigma: f64,
    /// mu* from the first half of the trajectories.
    pub mu_star_half: Option<f64>,
}

/// Morris statistics of one output.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MorrisResult {
    /// Trajectories used (after exclusions), and of those in the first half.
    pub trajectories: usize,
    pub half_trajectories: usize,
    /// The unit step p / (2 (p - 1)).
    pub delta: f64,
    pub factors: Vec<MorrisFactor>,
}

/// What a row of a [`TableResult`] is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TermKind {
    Factor,
    /// Two factors (or groups) together.
    Pair,
    Group,
    /// A padding column of a fractional factorial (it measures what the design aliases).
    Dummy,
}

/// One row of a [`TableResult`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TermRow {
    /// The factor's key, `a x b` for a pair, a group's name, `dummy_j`.
    pub name: String,
    pub kind: TermKind,
    /// One per column; `None` where the index is undefined.
    pub values: Vec<Option<Estimate>>,
}

/// The pass fraction of the rows in one bin of a factor (regional sensitivity).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BinRow {
    pub factor: String,
    pub bin: usize,
    /// The bin's ends, in the factor's unit.
    pub lo: f64,
    pub hi: f64,
    pub rows: usize,
    pub pass_fraction: Option<Estimate>,
}

/// The split of a regional sensitivity analysis: a limit and what passes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Split {
    pub limit: crate::limits::Limit,
    /// The limit as shown (`acc_wk_max_pp <= 0.25 m/s^2`).
    pub text: String,
    pub rows: usize,
    pub passing: usize,
    pub bins: Vec<BinRow>,
}

/// The indices of one output by a method beside Sobol and Morris: one row per term,
/// one column per index (the method's own names, e.g. `S1`, `ST`, `delta`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TableResult {
    /// Design rows the estimator read.
    pub rows: usize,
    pub columns: Vec<String>,
    pub terms: Vec<TermRow>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
    /// Regional sensitivity only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub split: Option<Split>,
}

impl TableResult {
    /// The estimate in column `column` of the term called `name`.
    pub fn get(&self, name: &str, column: &str) -> Option<Estimate> {
        let c = self.columns.iter().position(|n| n == column)?;
        let t = self.terms.iter().find(|t| t.name == name)?;
        t.values.get(c).copied().flatten()
    }

    /// The rows about single factors (or groups), in design order.
    pub fn factors(&self) -> impl Iterator<Item = &TermRow> {
        self.terms
            .iter()
            .filter(|t| matches!(t.kind, TermKind::Factor | TermKind::Group))
    }
}

/// Indices of one output by one method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "lowercase")]
pub enum Indices {
    Sobol(SobolResult),
    Morris(MorrisResult),
    Fast(TableResult),
    #[serde(rename = "rbd-fast")]
    RbdFast(TableResult),
    Delta(TableResult),
    Pawn(TableResult),
    Dgsm(TableResult),
    Ff(TableResult),
    Hdmr(TableResult),
    Rsa(TableResult),
}

impl Indices {
    /// The table of a method beside Sobol and Morris.
    pub fn table(&self) -> Option<&TableResult> {
        match self {
            Indices::Sobol(_) | Indices::Morris(_) => None,
            Indices::Fast(t)
            | Indices::RbdFast(t)
            | Indices::Delta(t)
            | Indices::Pawn(t)
            | Indices::Dgsm(t)
            | Indices::Ff(t)
            | Indices::Hdmr(t)
            | Indices::Rsa(t) => Some(t),
        }
    }

    /// The method's table wrapped as that method's indices (`None` for Sobol / Morris,
    /// which have their own results).
    pub fn of_table(method: AnalysisMethod, t: TableResult) -> Option<Indices> {
        Some(match method {
            AnalysisMethod::Fast => Indices::Fast(t),
            AnalysisMethod::RbdFast => Indices::RbdFast(t),
            AnalysisMethod::Delta => Indices::Delta(t),
            AnalysisMethod::Pawn => Indices::Pawn(t),
            AnalysisMethod::Dgsm => Indices::Dgsm(t),
            AnalysisMethod::Ff => Indices::Ff(t),
            AnalysisMethod::Hdmr => Indices::Hdmr(t),
            AnalysisMethod::Rsa => Indices::Rsa(t),
            AnalysisMethod::Sobol | AnalysisMethod::Morris => return None,
        })
    }
}

/// Why base points (Saltelli) or trajectories (Morris) were left out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Exclusions {
    /// Units (base points or trajectories) in the design.
    pub units: usize,
    /// Excluded because a row of theirs failed (its `error` column).
    pub failed: usize,
    /// Excluded because a row had an empty or non-finite value of this output.
    pub empty: usize,
    /// Excluded because a row is absent from the results.
    pub missing: usize,
}

impl Exclusions {
    pub fn total(&self) -> usize {
        self.failed + self.empty + self.missing
    }
}

/// The analysis of one output by one method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OutputAnalysis {
    pub output: String,
    /// The method; left out of the JSON for Sobol and Morris, whose results carry it in
    /// their `indices` (and a report without it is its design's own method).
    #[serde(default, skip_serializing_if = "is_design_method")]
    pub method: Option<AnalysisMethod>,
    pub exclusions: Exclusions,
    /// `None` when nothing could be estimated; `note` says why.
    pub indices: Option<Indices>,
    pub note: Option<String>,
}

fn is_design_method(m: &Option<AnalysisMethod>) -> bool {
    matches!(
        m,
        None | Some(AnalysisMethod::Sobol) | Some(AnalysisMethod::Morris)
    )
}

impl OutputAnalysis {
    /// The analysis of `output` by `method` before estimation: its exclusions, no
    /// indices yet, and a note when fewer than 2 of `total` units (base points,
    /// trajectories) are usable.
    pub(super) fn start(
        output: &str,
        method: AnalysisMethod,
        exclusions: Exclusions,
        used: usize,
        total: usize,
    ) -> Self {
        let unit = method.unit_name();
        let note = (used < 2)
            .then(|| format!("only {used} of {total} {unit} are usable; at least 2 are needed"));
        OutputAnalysis {
            output: output.to_string(),
            method: Some(method),
            exclusions,
            indices: None,
            note,
        }
    }

    /// The method, `design_default` where the JSON it was read from left it out.
    pub fn method_or(&self, design_default: AnalysisMethod) -> AnalysisMethod {
        self.method.unwrap_or(match self.indices {
            Some(Indices::Sobol(_)) => AnalysisMethod::Sobol,
            Some(Indices::Morris(_)) => AnalysisMethod::Morris,
            _ => design_default,
        })
    }
}

/// Why a unit (base point / trajectory) with these rows is excluded, if it is.
pub(super) fn exclusion_of(
    samples: &Samples,
    y: &[f64],
    rows: std::ops::Range<usize>,
) -> Option<fn(&mut Exclusions)> {
    let mut reason: Option<fn(&mut Exclusions)> = None;
    for p in rows {
        if samples.missing[p] {
            return Some(|e| e.missing += 1);
        }
        if samples.failed[p] {
            reason = Some(|e| e.failed += 1);
        } else if !y[p].is_finite() && reason.is_none() {
            reason = Some(|e| e.empty += 1);
        }
    }
    reason
}
