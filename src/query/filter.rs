//! What `elevib query` selects and orders by: conditions on a column (`--where
//! "safety_factor_min >= 12"`), a sort key with its direction, and a pair of metrics whose
//! non-dominated designs are wanted; each parsed against the file's columns, with errors
//! that name the text, the column and what is valid.

use super::rows::Layout;
use crate::error::{shown, Error, UsageError};

/// A comparison of `--where`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cmp {
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
}

impl Cmp {
    /// Longest first, so `<=` is not read as `<`.
    const ALL: [(&'static str, Cmp); 7] = [
        ("<=", Cmp::Le),
        (">=", Cmp::Ge),
        ("==", Cmp::Eq),
        ("!=", Cmp::Ne),
        ("<", Cmp::Lt),
        (">", Cmp::Gt),
        ("=", Cmp::Eq),
    ];

    fn holds<T: PartialOrd>(&self, a: &T, b: &T) -> bool {
        match self {
            Cmp::Lt => a < b,
            Cmp::Le => a <= b,
            Cmp::Gt => a > b,
            Cmp::Ge => a >= b,
            Cmp::Eq => a == b,
            Cmp::Ne => a != b,
        }
    }
}

/// What a condition compares with.
#[derive(Debug, Clone, PartialEq)]
enum Operand {
    Number(f64),
    Text(String),
}

/// One `--where` condition, resolved to a file column.
#[derive(Debug, Clone, PartialEq)]
pub struct Condition {
    pub column: String,
    col: usize,
    cmp: Cmp,
    operand: Operand,
}

/// Columns that hold text, not numbers.
const TEXT_COLUMNS: &[&str] = &["scenario", "error", "check"];

fn column_of(layout: &Layout, name: &str, what: &str) -> Result<usize, Error> {
    layout.column(name).ok_or_else(|| {
        let near = layout
            .header
            .iter()
            .min_by_key(|c| strsim::levenshtein(c, name))
            .map_or("", String::as_str);
        Error::from(UsageError::Column {
            what: what.to_string(),
            name: name.to_string(),
            near: Some(near.to_string()),
            valid: layout.header.join(", "),
        })
    })
}

fn numeric_column(layout: &Layout, name: &str, what: &str) -> Result<usize, Error> {
    let col = column_of(layout, name, what)?;
    if TEXT_COLUMNS.contains(&name) {
        return Err(UsageError::ColumnUse {
            what: what.to_string(),
            column: name.to_string(),
            problem: "holds text; sort and compare by a number column (a swept key or a metric)"
                .into(),
        }
        .into());
    }
    Ok(col)
}

impl Condition {
    /// Parses `COLUMN OP VALUE` (OP one of <=, >=, <, >, ==, !=), e.g.
    /// `safety_factor_min >= 12` or `scenario == rail`.
    pub fn parse(text: &str, layout: &Layout) -> Result<Condition, Error> {
        let what = format!("--where `{}`", shown(text));
        let found = text.char_indices().find_map(|(i, _)| {
            Cmp::ALL
                .iter()
                .find(|(s, _)| text[i..].starts_with(s))
                .map(|(s, c)| (i, s.len(), *c))
        });
        let Some((at, len, cmp)) = found else {
            return Err(UsageError::FlagValue {
                flag: "--where".into(),
                value: format!("`{text}`"),
                problem: "no comparison; write COLUMN OP VALUE with OP one of <=, >=, <, >, ==, !=, e.g. \"safety_factor_min >= 12\"".into(),
            }
            .into());
        };
        let column = text[..at].trim().to_string();
        let value = text[at + len..].trim();
        let col = column_of(layout, &column, &what)?;
        let operand = if TEXT_COLUMNS.contains(&column.as_str()) {
            if !matches!(cmp, Cmp::Eq | Cmp::Ne) {
                return Err(UsageError::ColumnUse {
                    what,
                    column,
                    problem: "holds text; compare it with == or !=".into(),
                }
                .into());
            }
            Operand::Text(value.to_string())
        } else {
            match value.parse::<f64>() {
                Ok(v) if v.is_finite() => Operand::Number(v),
                _ => {
                    return Err(UsageError::ColumnValue {
                        unit: unit_note(&column),
                        what,
                        column,
                        value: value.to_string(),
                    }
                    .into())
                }
            }
        };
        Ok(Condition {
            column,
            col,
            cmp,
            operand,
        })
    }

    /// Whether the row's cells satisfy the condition (an empty cell never does).
    pub fn holds(&self, record: &csv::StringRecord) -> bool {
        let cell = record.get(self.col).unwrap_or("");
        match &self.operand {
            Operand::Text(t) => self.cmp.holds(&cell, &t.as_str()),
            Operand::Number(v) => cell.parse::<f64>().is_ok_and(|x| self.cmp.holds(&x, v)),
        }
    }
}

fn unit_note(column: &str) -> String {
    let unit = crate::metrics::Metrics::column(column)
        .map(|c| c.unit)
        .or_else(|| crate::params::keys::lookup(column).ok().map(|s| s.unit))
        .unwrap_or("");
    if unit.is_empty() {
        String::new()
    } else {
        format!(", in {unit}")
    }
}

/// A sort key or a pareto metric, with its direction.
#[derive(Debug, Clone, PartialEq)]
pub struct Key {
    pub column: String,
    pub col: usize,
    /// Larger first (sort) or larger is better (pareto).
    pub desc: bool,
}

impl Key {
    /// `COLUMN`, `COLUMN:asc` or `COLUMN:desc` (for pareto, `:min` / `:max` too).
    pub fn parse(text: &str, layout: &Layout, what: &str) -> Result<Key, Error> {
        let (name, dir) = match text.rsplit_once(':') {
            Some((n, d)) => (n.trim(), d.trim()),
            None => (text.trim(), "asc"),
        };
        let desc = match dir {
            "asc" | "min" => false,
            "desc" | "max" => true,
            other => {
                return Err(UsageError::FlagValue {
                    flag: what.to_string(),
                    value: format!("`{}`", shown(text)),
                    problem: format!("`{}` is not a direction; use COLUMN:asc (smallest first, the default) or COLUMN:desc", shown(other)),
                }
                .into())
            }
        };
        let col = numeric_column(layout, name, &format!("{what} `{}`", shown(text)))?;
        Ok(Key {
            column: name.to_string(),
            col,
            desc,
        })
    }

    /// The row's value, turned so that smaller is first / better (`None`: no number).
    pub fn rank(&self, record: &csv::StringRecord) -> Option<f64> {
        let v: f64 = record.get(self.col)?.parse().ok()?;
        v.is_finite().then_some(if self.desc { -v } else { v })
    }
}
