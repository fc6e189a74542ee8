//! How `elevib query` prints its rows: a table with units (numbers to four significant
//! digits, fixed widths so rows print as they come), CSV (the cells as the file holds
//! them) or JSON (an array of objects, numbers as numbers, empty cells as null).

use std::io::Write;

use super::rows::Layout;
use crate::error::{Error, UsageError};
use crate::metrics::Metrics;

/// Output format of `elevib query`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Table,
    Csv,
    Json,
}

impl Format {
    pub fn parse(s: &str) -> Result<Format, Error> {
        match s {
            "table" => Ok(Format::Table),
            "csv" => Ok(Format::Csv),
            "json" => Ok(Format::Json),
            other => Err(UsageError::FlagValue {
                flag: "--format".into(),
                value: other.to_string(),
                problem: "valid formats are table (with units), csv, json".into(),
            }
            .into()),
        }
    }
}

/// Metrics a table shows after the columns the query names.
const TABLE_METRICS: &[&str] = &["acc_wk_max_pp", "stress_max_mpa", "safety_factor_min"];

/// The columns to print: `given` when the user named them, else for a table the id, the
/// swept keys, the scenario, the columns the query names (`named`) and the headline
/// metrics; for CSV and JSON every column.
pub fn columns(
    layout: &Layout,
    format: Format,
    given: Option<&[String]>,
    named: &[String],
) -> Result<Vec<usize>, Error> {
    let find = |n: &str| {
        layout.column(n).ok_or_else(|| {
            Error::from(UsageError::Column {
                what: "--columns".into(),
                name: n.to_string(),
                near: None,
                valid: layout.header.join(", "),
            })
        })
    };
    if let Some(g) = given {
        return g.iter().map(|n| find(n)).collect();
    }
    if format != Format::Table {
        return Ok((0..layout.header.len()).collect());
    }
    let mut names: Vec<&str> = vec!["id"];
    names.extend(layout.keys.iter().map(String::as_str));
    names.push("scenario");
    names.extend(named.iter().map(String::as_str));
    names.extend(TABLE_METRICS.iter().copied());
    let mut cols = Vec::new();
    for n in names {
        if let Some(c) = layout.column(n) {
            if !cols.contains(&c) {
                cols.push(c);
            }
        }
    }
    Ok(cols)
}

fn unit_of(name: &str) -> &'static str {
    Metrics::column(name)
        .map(|c| c.unit)
        .or_else(|| crate::params::keys::lookup(name).ok().map(|s| s.unit))
        .unwrap_or("")
}

/// Writes rows in one format.
pub struct Printer<W: Write> {
    out: W,
    format: Format,
    cols: Vec<usize>,
    names: Vec<String>,
    widths: Vec<usize>,
    rows: u64,
}

/// The context of a [`Printer`]'s write errors (its output failed, not the file read).
pub const WRITING: &str = "writing the query's rows";

fn io(e: std::io::Error) -> Error {
    Error::io(WRITING, e)
}

impl<W: Write> Printer<W> {
    pub fn new(out: W, format: Format, layout: &Layout, cols: Vec<usize>) -> Printer<W> {
        let names: Vec<String> = cols.iter().map(|&c| layout.header[c].clone()).collect();
        let widths = names
            .iter()
            .map(|n| match n.as_str() {
                "scenario" => n.len().max(9),
                "error" => n.len().max(30),
                _ => n.len().max(10),
            })
            .collect();
        Printer {
            out,
            format,
            cols,
            names,
            widths,
            rows: 0,
        }
    }

    /// The header (table: names, then units in parentheses; CSV: names; JSON: `[`).
    pub fn header(&mut self) -> Result<(), Error> {
        match self.format {
            Format::Table => {
                let names: Vec<String> = self
                    .names
                    .iter()
                    .zip(&self.widths)
                    .map(|(n, w)| format!("{n:>w$}"))
                    .collect();
                let units: Vec<String> = self
                    .names
                    .iter()
                    .zip(&self.widths)
                    .map(|(n, w)| match unit_of(n) {
                        "" => format!("{:>w$}", ""),
                        u => format!("{:>w$}", format!("({u})")),
                    })
                    .collect();
                writeln!(self.out, "{}", names.join(" ")).map_err(io)?;
                writeln!(self.out, "{}", units.join(" ").trim_end()).map_err(io)?;
            }
            Format::Csv => writeln!(self.out, "{}", self.names.join(",")).map_err(io)?,
            Format::Json => write!(self.out, "[").map_err(io)?,
        }
        Ok(())
    }

    pub fn row(&mut self, record: &csv::StringRecord) -> Result<(), Error> {
        let cells = self.cols.iter().map(|&c| record.get(c).unwrap_or(""));
        match self.format {
            Format::Table => {
                let line: Vec<String> = cells
                    .zip(&self.widths)
                    .zip(&self.names)
                    .map(|((t, w), n)| {
                        let shown = match t.parse::<f64>() {
                            Ok(v) if n != "id" && n != "steps" => crate::decisions::text::num(v),
                            _ => t.to_string(),
                        };
                        format!("{shown:>w$}")
                    })
                    .collect();
                writeln!(self.out, "{}", line.join(" ")).map_err(io)?;
            }
            Format::Csv => {
                let line: Vec<String> = cells
                    .map(|t| {
                        if t.contains([',', '"', '\n']) {
                            format!("\"{}\"", t.replace('"', "\"\""))
                        } else {
                            t.to_string()
                        }
                    })
                    .collect();
                writeln!(self.out, "{}", line.join(",")).map_err(io)?;
            }
            Format::Json => {
                // Members in column order (a serde_json map would sort them).
                let mut members = Vec::with_capacity(self.names.len());
                for (t, n) in cells.zip(&self.names) {
                    let v = if t.is_empty() {
                        serde_json::Value::Null
                    } else if matches!(n.as_str(), "scenario" | "error" | "check") {
                        serde_json::Value::String(t.to_string())
                    } else {
                        match t.parse::<f64>().ok().and_then(serde_json::Number::from_f64) {
                            Some(x) if n == "id" => t
                                .parse::<u64>()
                                .map_or(serde_json::Value::Number(x), |i| i.into()),
                            Some(x) => serde_json::Value::Number(x),
                            None => serde_json::Value::String(t.to_string()),
                        }
                    };
                    members.push(format!("{}:{v}", serde_json::Value::String(n.clone())));
                }
                let sep = if self.rows == 0 { "\n" } else { ",\n" };
                write!(self.out, "{sep}{{{}}}", members.join(",")).map_err(io)?;
            }
        }
        self.rows += 1;
        Ok(())
    }

    /// Closes the JSON array; flushes.
    pub fn finish(mut self) -> Result<W, Error> {
        if self.format == Format::Json {
            writeln!(self.out, "\n]").map_err(io)?;
        }
        self.out.flush().map_err(io)?;
        Ok(self.out)
    }
}
