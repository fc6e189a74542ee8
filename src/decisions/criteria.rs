//! What a sweep's designs are judged by: limits on metrics (a sweep file's `[limits]`
//! table, `--limit` on the command line, and the EN 81 rope check built in) and the
//! objective that picks the best design of those that pass.
//!
//! ```toml
//! objective = "min stress_max_mpa"       # or "max safety_factor_min"; a bare name minimises
//! [limits]
//! acc_wk_max_pp = { max = 0.25 }         # m/s^2: passes at or below
//! safety_factor_min = { min = 12 }       # passes at or above (both bounds may be given)
//! ```

use serde::{Deserialize, Serialize};

use crate::error::{shown, Error, UsageError};
use crate::limits::{Limit, Op};
use crate::metrics::Metrics;

/// Where a limit came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    SweepFile,
    CommandLine,
    /// The EN 81-20/-50 rope safety factor check every design must pass.
    BuiltIn,
}

impl Source {
    pub fn label(&self) -> &'static str {
        match self {
            Source::SweepFile => "sweep file",
            Source::CommandLine => "--limit",
            Source::BuiltIn => "built in: EN 81-20/-50 rope safety factor",
        }
    }
}

/// A limit and where it came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Criterion {
    #[serde(flatten)]
    pub limit: Limit,
    pub source: Source,
}

/// Which way the objective is better.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sense {
    Min,
    Max,
}

/// The metric the best passing design minimises or maximises (over its scenarios: a
/// design's value is its worst scenario's).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Objective {
    pub metric: String,
    pub sense: Sense,
}

impl std::fmt::Display for Objective {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = match self.sense {
            Sense::Min => "min",
            Sense::Max => "max",
        };
        write!(f, "{s} {}", self.metric)
    }
}

fn unknown_metric(place: &str, metric: &str) -> Error {
    let near = Metrics::names()
        .min_by_key(|c| strsim::levenshtein(c, metric))
        .unwrap_or("");
    Error::from(UsageError::Metric {
        place: Some(place.to_string()),
        name: metric.to_string(),
        near: near.to_string(),
        valid: Metrics::names().collect::<Vec<_>>().join(", "),
    })
}

impl Objective {
    /// `"min METRIC"`, `"max METRIC"` or a bare `METRIC` (minimised).
    pub fn parse(text: &str) -> Result<Objective, Error> {
        let words: Vec<&str> = text.split_whitespace().collect();
        let (sense, metric) = match words.as_slice() {
            [m] => (Sense::Min, *m),
            ["min", m] => (Sense::Min, *m),
            ["max", m] => (Sense::Max, *m),
            _ => return Err(Error::from(UsageError::Argument {
                what: format!("objective `{}`", shown(text)),
                problem:
                    "write METRIC, \"min METRIC\" or \"max METRIC\", e.g. \"min stress_max_mpa\""
                        .into(),
            })),
        };
        if Metrics::column(metric).is_none() {
            return Err(unknown_metric(&format!("objective `{text}`"), metric));
        }
        Ok(Objective {
            metric: metric.to_string(),
            sense,
        })
    }

    /// Whether `a` is better than `b`.
    pub fn better(&self, a: f64, b: f64) -> bool {
        match self.sense {
            Sense::Min => a < b,
            Sense::Max => a > b,
        }
    }
}

/// The limits a sweep is judged by and its objective.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Criteria {
    pub limits: Vec<Criterion>,
    pub objective: Objective,
}

/// The built-in limit: the EN 81-20/-50 rope check passes (`rope_code_ok` is 1).
pub fn rope_check() -> Criterion {
    Criterion {
        limit: Limit {
            metric: "rope_code_ok".into(),
            op: Op::AtLeast,
            value: 1.0,
        },
        source: Source::BuiltIn,
    }
}

impl Criteria {
    /// The sweep file's limits, then the command line's, then the built-in rope check; the
    /// objective given, else the first limit's metric (minimised for a `<=` limit,
    /// maximised for `>=`), else the largest rope stress, minimised.
    pub fn new(file: &[Limit], cli: &[Limit], objective: Option<Objective>) -> Criteria {
        let mut limits: Vec<Criterion> = file
            .iter()
            .map(|l| (l, Source::SweepFile))
            .chain(cli.iter().map(|l| (l, Source::CommandLine)))
            .map(|(l, source)| Criterion {
                limit: l.clone(),
                source,
            })
            .collect();
        let objective = objective.unwrap_or_else(|| match limits.first() {
            Some(c) => Objective {
                metric: c.limit.metric.clone(),
                sense: match c.limit.op {
                    Op::AtMost => Sense::Min,
                    Op::AtLeast => Sense::Max,
                },
            },
            None => Objective {
                metric: "stress_max_mpa".into(),
                sense: Sense::Min,
            },
        });
        limits.push(rope_check());
        Criteria { limits, objective }
    }

    /// Only the built-in rope check (a folder whose sweep named no limits).
    pub fn built_in() -> Criteria {
        Criteria::new(&[], &[], None)
    }
}

/// The limits of a sweep file's `[limits]` table (`origin` names the file in errors).
pub fn parse_limits_table(t: &toml::Table, origin: &str) -> Result<Vec<Limit>, Error> {
    let mut out = Vec::new();
    for (metric, bounds) in t {
        let place = format!("{origin}: [limits] {metric}");
        if Metrics::column(metric).is_none() {
            return Err(unknown_metric(&format!("{origin}: [limits]"), metric));
        }
        let Some(bounds) = bounds.as_table() else {
            return Err(Error::from(UsageError::Entry { key: place.clone(), value: bounds.to_string(), problem: format!("give a table of bounds, e.g. {metric} = {{ max = 0.25 }} (passes at or below) or {{ min = 12 }} (at or above)") }));
        };
        if bounds.is_empty() {
            return Err(Error::from(UsageError::Entry {
                key: place.clone(),
                value: "{}".into(),
                problem: "no bound; give max = VALUE and / or min = VALUE".into(),
            }));
        }
        for (k, v) in bounds {
            let op = match k.as_str() {
                "max" => Op::AtMost,
                "min" => Op::AtLeast,
                other => {
                    return Err(Error::from(UsageError::Key { place: place.clone(), key: shown(other), problem: "is not a bound; use max = VALUE (the metric must stay at or below it) or min = VALUE (at or above)".into() }))
                }
            };
            let value = match v {
                toml::Value::Float(f) if f.is_finite() => *f,
                toml::Value::Integer(i) => *i as f64,
                other => {
                    let unit = Metrics::column(metric).map_or("", |c| c.unit);
                    let unit = if unit.is_empty() {
                        "dimensionless"
                    } else {
                        unit
                    };
                    return Err(Error::from(UsageError::Entry {
                        key: format!("{place}.{k}"),
                        value: other.to_string(),
                        problem: format!(
                            "not a finite number; give the bound in the metric's unit ({unit})"
                        ),
                    }));
                }
            };
            out.push(Limit {
                metric: metric.clone(),
                op,
                value,
            });
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> toml::Table {
        text.parse().unwrap()
    }

    #[test]
    fn a_limits_table_gives_one_limit_per_bound() {
        let t = table("acc_wk_max_pp = { max = 0.25 }\nsafety_factor_min = { min = 12 }");
        let l = parse_limits_table(&t, "s.toml").unwrap();
        assert_eq!(l.len(), 2);
        assert_eq!(l[0].to_string(), "acc_wk_max_pp <= 0.25 m/s^2");
        assert_eq!(l[1].to_string(), "safety_factor_min >= 12");
        let c = Criteria::new(&l, &[], None);
        assert_eq!(c.limits.len(), 3);
        assert_eq!(c.limits[2].source, Source::BuiltIn);
        assert_eq!(c.objective.to_string(), "min acc_wk_max_pp");
    }

    #[test]
    fn bad_limits_name_the_key_the_value_and_what_is_valid() {
        let e = |text: &str| {
            parse_limits_table(&table(text), "s.toml")
                .unwrap_err()
                .to_string()
        };
        let m = e("acc_wk_max = { max = 0.25 }");
        assert!(
            m.contains("`acc_wk_max`") && m.contains("did you mean `acc_wk_max_pp`"),
            "{m}"
        );
        let m = e("acc_pp = { below = 1 }");
        assert!(
            m.contains("[limits] acc_pp") && m.contains("`below`") && m.contains("max = VALUE"),
            "{m}"
        );
        let m = e("stress_max_mpa = { max = \"lots\" }");
        assert!(
            m.contains("stress_max_mpa.max = \"lots\"") && m.contains("MPa"),
            "{m}"
        );
        let m = e("acc_pp = 0.5");
        assert!(
            m.contains("acc_pp = 0.5") && m.contains("{ max = 0.25 }"),
            "{m}"
        );
        let m = Objective::parse("smallest acc_pp").unwrap_err().to_string();
        assert!(m.contains("min METRIC"), "{m}");
        assert!(Objective::parse("max safety_factor_min").is_ok());
    }
}
