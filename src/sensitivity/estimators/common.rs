//! What the estimators share: the typed error, the bootstrap settings, the design
//! matrix view, the result table and the input checks.

use serde::Serialize;
use thiserror::Error;

use crate::sensitivity::Estimate;

/// Why an estimator cannot run; each message says what to do instead.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EstimatorError {
    #[error("{method}: the design matrix holds {values} values, which is not a whole number of rows of {factors} factors")]
    Shape {
        method: &'static str,
        values: usize,
        factors: usize,
    },
    #[error("{method}: the design matrix has {inputs} rows but {outputs} outputs were given: pass exactly one output per row")]
    Lengths {
        method: &'static str,
        inputs: usize,
        outputs: usize,
    },
    #[error("{method} needs at least {need} rows, got {got}: {hint}")]
    TooFewRows {
        method: &'static str,
        need: usize,
        got: usize,
        hint: String,
    },
    #[error("{method}: the output is constant ({value}) over all {rows} rows, so no factor changes it and there is no variance to apportion; check that the output column is the one meant")]
    ConstantOutput {
        method: &'static str,
        value: f64,
        rows: usize,
    },
    #[error("{method}: the {what} at row {row} is not finite: leave failed or empty rows out before the analysis")]
    NonFinite {
        method: &'static str,
        what: &'static str,
        row: usize,
    },
    #[error("{method}: {key} = {value} is not valid: {valid}")]
    Parameter {
        method: &'static str,
        key: &'static str,
        value: String,
        valid: String,
    },
    #[error("{method}: the rows are not a {design} design: {reason}")]
    Layout {
        method: &'static str,
        design: &'static str,
        reason: String,
    },
}

impl From<EstimatorError> for crate::error::Error {
    fn from(e: EstimatorError) -> Self {
        crate::error::Error::Input(Box::new(e))
    }
}

/// Resampling settings shared by every estimator here.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bootstrap {
    /// Number of resamples (0: point estimates only, no intervals).
    pub resamples: usize,
    /// Confidence level of the intervals, in (0, 1).
    pub confidence: f64,
    /// Seed of the resampling streams.
    pub seed: u64,
}

impl Default for Bootstrap {
    fn default() -> Bootstrap {
        Bootstrap {
            resamples: 1000,
            confidence: 0.95,
            seed: 0,
        }
    }
}

impl Bootstrap {
    /// Checks the level and the resample count.
    pub fn validate(&self, method: &'static str) -> Result<(), EstimatorError> {
        if !(self.confidence > 0.0 && self.confidence < 1.0) {
            return Err(EstimatorError::Parameter {
                method,
                key: "confidence",
                value: self.confidence.to_string(),
                valid: "use a level in (0, 1), e.g. 0.95".into(),
            });
        }
        if self.resamples > crate::sensitivity::MAX_BOOTSTRAP {
            return Err(EstimatorError::Parameter {
                method,
                key: "resamples",
                value: self.resamples.to_string(),
                valid: format!(
                    "use at most {} (1000 is usual; 0 for no intervals)",
                    crate::sensitivity::MAX_BOOTSTRAP
                ),
            });
        }
        Ok(())
    }

    /// The same settings as the Sobol / Morris analysis takes them.
    pub(crate) fn settings(&self) -> crate::sensitivity::Settings {
        crate::sensitivity::Settings {
            metrics: Vec::new(),
            bootstrap: self.resamples,
            confidence: self.confidence,
            seed: self.seed,
        }
    }
}

/// A row-major design matrix: `data[row * factors + i]` is factor `i` of row `row`.
#[derive(Debug, Clone, Copy)]
pub struct Inputs<'a> {
    data: &'a [f64],
    factors: usize,
}

impl<'a> Inputs<'a> {
    /// Checks that `data` is a whole number of rows of `factors` values.
    pub fn new(
        method: &'static str,
        data: &'a [f64],
        factors: usize,
    ) -> Result<Inputs<'a>, EstimatorError> {
        if factors == 0 || !data.len().is_multiple_of(factors) {
            return Err(EstimatorError::Shape {
                method,
                values: data.len(),
                factors,
            });
        }
        Ok(Inputs { data, factors })
    }

    pub fn rows(&self) -> usize {
        self.data.len() / self.factors
    }

    pub fn factors(&self) -> usize {
        self.factors
    }

    pub fn row(&self, r: usize) -> &'a [f64] {
        &self.data[r * self.factors..(r + 1) * self.factors]
    }

    /// Factor `i` over all rows.
    pub fn column(&self, i: usize) -> Vec<f64> {
        self.data
            .iter()
            .skip(i)
            .step_by(self.factors)
            .copied()
            .collect()
    }
}

/// What a row of an [`IndexTable`] is about.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Term {
    /// Factor `i` (a column of the design matrix).
    Factor { factor: usize },
    /// The pair of factors `a < b`.
    Pair { a: usize, b: usize },
    /// Group `g` of a [`groups::Groups`].
    Group { group: usize },
    /// Bin `bin` of factor `factor`, covering `[lo, hi]` in the factor's coordinates.
    Bin {
        factor: usize,
        bin: usize,
        lo: f64,
        hi: f64,
    },
}

/// The indices of one output by one method: one row per term, one column per index.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IndexTable {
    /// The method, as the CLI names it (`"rbd-fast"`, `"delta"`, ...).
    pub method: &'static str,
    /// Rows of the design matrix used.
    pub rows: usize,
    /// Index names, e.g. `["S1", "ST"]`.
    pub columns: Vec<&'static str>,
    pub terms: Vec<Term>,
    /// `values[t][c]`: index `columns[c]` of `terms[t]` (NaN where undefined).
    pub values: Vec<Vec<Estimate>>,
    /// Caveats worth printing beside the table (skipped slices, merged bins, ...).
    pub notes: Vec<String>,
}

impl IndexTable {
    /// The estimate of column `name` for `term`, if both exist.
    pub fn get(&self, term: Term, name: &str) -> Option<Estimate> {
        let c = self.columns.iter().position(|&n| n == name)?;
        let t = self.terms.iter().position(|&x| x == term)?;
        Some(self.values[t][c])
    }

    /// The estimate of column `name` for factor `i`.
    pub fn factor(&self, i: usize, name: &str) -> Option<Estimate> {
        self.get(Term::Factor { factor: i }, name)
    }
}

/// Checks the pairing of inputs and outputs, the row count and that everything is finite.
pub(crate) fn check_xy(
    method: &'static str,
    x: &Inputs,
    y: &[f64],
    need: usize,
    hint: &str,
) -> Result<(), EstimatorError> {
    if x.rows() != y.len() {
        return Err(EstimatorError::Lengths {
            method,
            inputs: x.rows(),
            outputs: y.len(),
        });
    }
    check_rows(method, y.len(), need, hint)?;
    if let Some(p) = x.data.iter().position(|v| !v.is_finite()) {
        return Err(EstimatorError::NonFinite {
            method,
            what: "input",
            row: p / x.factors,
        });
    }
    check_output(method, y)
}

pub(crate) fn check_rows(
    method: &'static str,
    got: usize,
    need: usize,
    hint: &str,
) -> Result<(), EstimatorError> {
    if got < need {
        return Err(EstimatorError::TooFewRows {
            method,
            need,
            got,
            hint: hint.to_string(),
        });
    }
    Ok(())
}

/// Every output finite and not all equal.
pub(crate) fn check_output(method: &'static str, y: &[f64]) -> Result<(), EstimatorError> {
    if let Some(row) = y.iter().position(|v| !v.is_finite()) {
        return Err(EstimatorError::NonFinite {
            method,
            what: "output",
            row,
        });
    }
    if let Some(&first) = y.first() {
        if y.iter().all(|&v| v == first) {
            return Err(EstimatorError::ConstantOutput {
                method,
                value: first,
                rows: y.len(),
            });
        }
    }
    Ok(())
}

/// Row indices in ascending order of `col`, ties in row order (a stable sort: the
/// ordinal ranks of `scipy.stats.rankdata(method="ordinal")`).
pub(crate) fn sort_order(col: &[f64]) -> Vec<u32> {
    let mut idx: Vec<u32> = (0..col.len() as u32).collect();
    idx.sort_by(|&a, &b| col[a as usize].total_cmp(&col[b as usize]));
    idx
}

/// Quantile `q` of sorted values as numpy's default (`method="linear"`) computes it,
/// including its two-sided interpolation, so bin edges equal numpy's bit for bit.
pub(crate) fn numpy_quantile(sorted: &[f64], q: f64) -> f64 {
    let n = sorted.len();
    if n == 0 {
        return f64::NAN;
    }
    let virt = (n - 1) as f64 * q;
    let lo = (virt.floor().max(0.0) as usize).min(n - 1);
    let hi = (lo + 1).min(n - 1);
    let t = virt - virt.floor();
    let (a, b) = (sorted[lo], sorted[hi]);
    let d = b - a;
    if t >= 0.5 {
        b - d * (1.0 - t)
    } else {
        a + d * t
    }
}

/// Estimates from point values and (optionally) their intervals.
pub(crate) fn estimates(point: &[f64], ci: Option<&[[f64; 2]]>) -> Vec<Estimate> {
    point
        .iter()
        .enumerate()
        .map(|(c, &value)| Estimate {
            value,
            ci: ci.map(|v| v[c]),
        })
        .collect()
}
