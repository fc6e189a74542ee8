//! Limits on a metric, as a user writes them (`acc_wk_max_pp<=0.25`): parsed against the
//! metric columns, evaluated on one row of metrics, and shown with the metric's unit.
//! The regional sensitivity analysis splits a sweep's rows by them; anything that
//! judges a row against a limit takes this type.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::metrics::Metrics;

/// How a metric must compare with its limit value to pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Op {
    /// `metric <= value` passes.
    #[serde(rename = "<=")]
    AtMost,
    /// `metric >= value` passes.
    #[serde(rename = ">=")]
    AtLeast,
}

impl Op {
    pub fn symbol(&self) -> &'static str {
        match self {
            Op::AtMost => "<=",
            Op::AtLeast => ">=",
        }
    }
}

/// A limit on one metric column: a row passes when `metric op value`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Limit {
    /// A column of [`Metrics::COLUMNS`].
    pub metric: String,
    pub op: Op,
    /// In the metric's unit (the unit of its CSV column).
    pub value: f64,
}

/// Why a limit's text is not a limit; each message quotes the text and says what is valid.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LimitError {
    #[error("limit `{text}`: no comparison; write METRIC<=VALUE or METRIC>=VALUE, e.g. acc_wk_max_pp<=0.25")]
    NoOperator { text: String },
    #[error("limit `{text}`: `{op}` is not a comparison a limit takes; use <= (the metric must stay at or below the value) or >= (at or above)")]
    StrictOperator { text: String, op: String },
    #[error("limit `{text}`: unknown metric `{metric}`; did you mean `{near}`? (valid: {valid})")]
    UnknownMetric {
        text: String,
        metric: String,
        near: &'static str,
        valid: String,
    },
    #[error("limit `{text}`: `{value}` is not a finite number; give the limit in the metric's unit ({unit}), e.g. {example}")]
    BadValue {
        text: String,
        value: String,
        unit: String,
        example: String,
    },
}

impl From<LimitError> for crate::error::Error {
    fn from(e: LimitError) -> Self {
        crate::error::Error::Input(Box::new(e))
    }
}

/// The values a row holds, by metric name (a row of a sweep, one run's metrics).
pub trait MetricRow {
    /// The value of column `metric`, `None` where the row has none.
    fn metric(&self, metric: &str) -> Option<f64>;
}

impl MetricRow for Metrics {
    fn metric(&self, metric: &str) -> Option<f64> {
        let i = Metrics::COLUMNS.iter().position(|c| c.name == metric)?;
        self.values()[i]
    }
}

impl<F: Fn(&str) -> Option<f64>> MetricRow for F {
    fn metric(&self, metric: &str) -> Option<f64> {
        self(metric)
    }
}

/// Longest text a message quotes.
const SHOWN: usize = 80;

fn shown(text: &str) -> String {
    let t: String = text.chars().take(SHOWN).collect();
    if text.chars().count() > SHOWN {
        format!("{t}...")
    } else {
        t
    }
}

impl Limit {
    /// Parses `METRIC<=VALUE` or `METRIC>=VALUE` (spaces allowed around each part).
    pub fn parse(text: &str) -> Result<Limit, LimitError> {
        let quoted = shown(text.trim());
        let (at, op) = match (text.find("<="), text.find(">=")) {
            (Some(i), None) => (i, Op::AtMost),
            (None, Some(i)) => (i, Op::AtLeast),
            (Some(a), Some(b)) => (a.min(b), if a < b { Op::AtMost } else { Op::AtLeast }),
            (None, None) => {
                return Err(match text.find(['<', '>', '=']) {
                    Some(i) => LimitError::StrictOperator {
                        text: quoted,
                        op: text[i..]
                            .chars()
                            .take_while(|c| "<>=!".contains(*c))
                            .collect(),
                    },
                    None => LimitError::NoOperator { text: quoted },
                })
            }
        };
        let metric = text[..at].trim();
        let rest = text[at + 2..].trim();
        let Some(col) = Metrics::column(metric) else {
            let near = Metrics::COLUMNS
                .iter()
                .min_by_key(|c| strsim::levenshtein(c.name, metric))
                .map_or("", |c| c.name);
            return Err(LimitError::UnknownMetric {
                text: quoted,
                metric: shown(metric),
                near,
                valid: Metrics::names().collect::<Vec<_>>().join(", "),
            });
        };
        let value: Option<f64> = rest.parse().ok().filter(|v: &f64| v.is_finite());
        let Some(value) = value else {
            return Err(LimitError::BadValue {
                text: quoted,
                value: shown(rest),
                unit: if col.unit.is_empty() {
                    "dimensionless".into()
                } else {
                    col.unit.to_string()
                },
                example: format!("{}{}0.25", col.name, op.symbol()),
            });
        };
        Ok(Limit {
            metric: col.name.to_string(),
            op,
            value,
        })
    }

    /// Whether `value` of the metric passes; `None` for a value that is not finite.
    pub fn passes_value(&self, value: f64) -> Option<bool> {
        if !value.is_finite() {
            return None;
        }
        Some(match self.op {
            Op::AtMost => value <= self.value,
            Op::AtLeast => value >= self.value,
        })
    }

    /// Whether `row` passes; `None` when it has no finite value of the metric.
    pub fn passes(&self, row: &impl MetricRow) -> Option<bool> {
        self.passes_value(row.metric(&self.metric)?)
    }

    /// The metric's unit (`""` for a dimensionless one).
    pub fn unit(&self) -> &'static str {
        Metrics::column(&self.metric).map_or("", |c| c.unit)
    }
}

impl std::fmt::Display for Limit {
    /// `acc_wk_max_pp <= 0.25 m/s^2` (the metric's unit, none when dimensionless).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {} {}", self.metric, self.op.symbol(), self.value)?;
        match self.unit() {
            "" => Ok(()),
            u => write!(f, " {u}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_both_comparisons_with_or_without_spaces() {
        let l = Limit::parse("acc_wk_max_pp<=0.25").unwrap();
        assert_eq!(
            l,
            Limit {
                metric: "acc_wk_max_pp".into(),
                op: Op::AtMost,
                value: 0.25
            }
        );
        let g = Limit::parse("  safety_factor_min >= 12 ").unwrap();
        assert_eq!(g.op, Op::AtLeast);
        assert_eq!(g.value, 12.0);
        assert_eq!(g.to_string(), "safety_factor_min >= 12");
        assert_eq!(
            Limit::parse("stress_max_mpa<=400").unwrap().to_string(),
            "stress_max_mpa <= 400 MPa"
        );
    }

    #[test]
    fn evaluates_a_row_and_leaves_missing_values_undecided() {
        let l = Limit::parse("stress_max_mpa<=400").unwrap();
        assert_eq!(l.passes_value(399.0), Some(true));
        assert_eq!(l.passes_value(400.0), Some(true));
        assert_eq!(l.passes_value(400.5), Some(false));
        assert_eq!(l.passes_value(f64::NAN), None);
        let row = |m: &str| (m == "stress_max_mpa").then_some(350.0);
        assert_eq!(l.passes(&row), Some(true));
        let other = Limit::parse("acc_pp>=1").unwrap();
        assert_eq!(other.passes(&row), None);
    }

    #[test]
    fn errors_quote_the_text_and_say_what_is_valid() {
        let e = Limit::parse("acc_wk_max_pp 0.25").unwrap_err().to_string();
        assert!(
            e.contains("`acc_wk_max_pp 0.25`") && e.contains("METRIC<=VALUE"),
            "{e}"
        );
        let e = Limit::parse("acc_wk_max_pp<0.25").unwrap_err().to_string();
        assert!(e.contains("`<`") && e.contains("use <="), "{e}");
        let e = Limit::parse("acc_wk_max<=0.25").unwrap_err().to_string();
        assert!(e.contains("did you mean `acc_wk_max_pp`"), "{e}");
        let e = Limit::parse("stress_max_mpa<=lots")
            .unwrap_err()
            .to_string();
        assert!(e.contains("`lots`") && e.contains("MPa"), "{e}");
        let e = Limit::parse("stress_max_mpa<=inf").unwrap_err().to_string();
        assert!(e.contains("not a finite number"), "{e}");
    }
}
