//! The row format of `variants.csv`: the header, one row per variant in shortest
//! round-trip numbers, the quoted error cell, and the `check` every row ends in (a short
//! hash keyed by the sweep identity over the row's bytes, id included), written and
//! parsed here; which metric columns a file has ([`MetricSet`]).

use std::fmt::{self, Write as _};

use crate::error::{shown, RowProblem};
use crate::excitation::Scenario;
use crate::io::hash::hex;
use crate::metrics::Metrics;

/// Hex digits of a row's `check`.
pub const CHECK_HEX: usize = 16;
/// Errors longer than this are cut in the CSV (the full text is in no file anyway).
const MAX_ERROR_CHARS: usize = 2000;

/// The metric columns a results file has: every column of [`Metrics::COLUMNS`], or all
/// but the ride report's (`ride_*`, the last ones, which have values on a trip only), so a
/// sweep without a travel scenario carries no columns that are empty in every row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MetricSet {
    All,
    NoRide,
}

impl MetricSet {
    /// The set of a sweep that has (or lacks) a travel scenario.
    pub fn with_trip(trip: bool) -> MetricSet {
        if trip {
            MetricSet::All
        } else {
            MetricSet::NoRide
        }
    }

    /// The set of a sweep of these scenarios.
    pub fn of(scenarios: &[Scenario]) -> MetricSet {
        MetricSet::with_trip(scenarios.contains(&Scenario::Travel))
    }

    /// How many metric columns the file has (the first ones of [`Metrics::COLUMNS`]).
    pub fn count(self) -> usize {
        match self {
            MetricSet::All => Metrics::COUNT,
            MetricSet::NoRide => Metrics::COUNT - crate::metrics::RIDE_COUNT,
        }
    }

    /// The names of the file's metric columns, in order.
    pub fn names(self) -> impl Iterator<Item = &'static str> {
        Metrics::names().take(self.count())
    }
}

/// The CSV header for a sweep with these swept keys and metric columns.
pub fn header(keys: &[String], set: MetricSet) -> Vec<String> {
    let mut h = vec!["id".to_string()];
    h.extend(keys.iter().cloned());
    h.push("scenario".into());
    h.extend(set.names().map(str::to_string));
    h.push("error".into());
    h.push("check".into());
    h
}

/// The header line with its newline.
pub fn header_line(keys: &[String], set: MetricSet) -> String {
    let mut s = header(keys, set).join(",");
    s.push('\n');
    s
}

/// The check of a row: SHA-256 over the identity and the row's text before `,check`.
pub fn row_check(identity_sha256: &str, body: &str) -> String {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    h.update(b"elevib-row\n");
    h.update(identity_sha256.as_bytes());
    h.update(b"\n");
    h.update(body.as_bytes());
    hex(&h.finalize()[..CHECK_HEX / 2])
}

/// The CSV text of an error: quoted, no quotes or line breaks inside, bounded length.
fn error_cell(e: &str) -> String {
    if e.is_empty() {
        return String::new();
    }
    let clean: String = e
        .chars()
        .map(|c| match c {
            '"' => '\'',
            c if c.is_control() => ' ',
            c => c,
        })
        .take(MAX_ERROR_CHARS)
        .collect();
    format!("\"{clean}\"")
}

/// [`push_result`] of a result whose error is text (a row written by hand).
pub fn push_row(
    out: &mut String,
    identity_sha256: &str,
    set: MetricSet,
    id: u64,
    values: &[f64],
    scenario: Scenario,
    result: &Result<Metrics, String>,
) {
    let result = result.as_ref().map_err(|e| e as &dyn fmt::Display);
    push_result(out, identity_sha256, set, id, values, scenario, result);
}

/// Appends one CSV row (with its check and a newline) to `out`: the variant's metrics
/// (the columns of `set`), or the text of why it has none in the error cell. Numbers in
/// shortest round-trip form so the bytes do not depend on thread count or platform
/// formatting.
pub fn push_result(
    out: &mut String,
    identity_sha256: &str,
    set: MetricSet,
    id: u64,
    values: &[f64],
    scenario: Scenario,
    result: Result<&Metrics, &dyn fmt::Display>,
) {
    let start = out.len();
    let _ = write!(out, "{id}");
    for v in values {
        let _ = write!(out, ",{v}");
    }
    let _ = write!(out, ",{}", scenario.name());
    match result {
        Ok(m) => {
            for v in m.values().iter().take(set.count()) {
                out.push(',');
                if let Some(v) = v {
                    let _ = write!(out, "{v}");
                }
            }
            out.push(',');
        }
        Err(e) => {
            for _ in 0..set.count() {
                out.push(',');
            }
            out.push(',');
            out.push_str(&error_cell(&e.to_string()));
        }
    }
    let check = row_check(identity_sha256, &out[start..]);
    out.push(',');
    out.push_str(&check);
    out.push('\n');
}

/// One row read back.
#[derive(Debug, Clone, PartialEq)]
pub struct ParsedRow<'a> {
    pub id: u64,
    pub values: Vec<f64>,
    pub scenario: Scenario,
    pub metrics: [Option<f64>; Metrics::COUNT],
    /// The error text without its quotes ("" for a successful variant).
    pub error: &'a str,
}

/// Parses a row (without its newline) and verifies its check; says what is wrong.
pub fn parse_row<'a>(
    line: &'a str,
    nkeys: usize,
    set: MetricSet,
    identity_sha256: &str,
) -> Result<ParsedRow<'a>, String> {
    parse(line, nkeys, set, identity_sha256).map_err(|p| p.to_string())
}

/// A number of a row: finite (a row never holds NaN or infinity).
fn finite(s: &str) -> Option<f64> {
    s.parse::<f64>().ok().filter(|v| v.is_finite())
}

/// [`parse_row`] with the problem typed; the metrics a file of `set` lacks read as empty.
pub fn parse<'a>(
    line: &'a str,
    nkeys: usize,
    set: MetricSet,
    identity_sha256: &str,
) -> Result<ParsedRow<'a>, RowProblem> {
    let (body, check) = line.rsplit_once(',').ok_or(RowProblem::NoCheck)?;
    let id_text = body.split(',').next().unwrap_or("");
    if check.len() != CHECK_HEX || row_check(identity_sha256, body) != check {
        let id = if id_text.bytes().all(|b| b.is_ascii_digit()) && !id_text.is_empty() {
            id_text
        } else {
            "?"
        };
        return Err(RowProblem::Check { id: shown(id) });
    }
    let fields = 1 + nkeys + 1 + set.count();
    let mut parts = body.splitn(fields + 1, ',');
    let bad = |what: &str| RowProblem::Malformed(what.to_string());
    let id: u64 = parts
        .next()
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| bad("id"))?;
    let mut values = Vec::with_capacity(nkeys);
    for _ in 0..nkeys {
        values.push(
            parts
                .next()
                .and_then(finite)
                .ok_or_else(|| bad("swept value"))?,
        );
    }
    let scenario = parts
        .next()
        .and_then(Scenario::parse)
        .ok_or_else(|| bad("scenario"))?;
    let mut metrics = [None; Metrics::COUNT];
    for m in metrics.iter_mut().take(set.count()) {
        let c = parts.next().ok_or_else(|| bad("too few columns"))?;
        if !c.is_empty() {
            *m = Some(finite(c).ok_or_else(|| bad("metric"))?);
        }
    }
    let error = parts.next().ok_or_else(|| bad("no error column"))?;
    let error = match error.strip_prefix('"').and_then(|e| e.strip_suffix('"')) {
        Some(inner) => inner,
        None if error.is_empty() => "",
        None => return Err(bad("unquoted error")),
    };
    if error.contains('"') {
        return Err(bad("quote inside the error"));
    }
    Ok(ParsedRow {
        id,
        values,
        scenario,
        metrics,
        error,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::identity::Identity;

    fn identity() -> Identity {
        Identity::new("s".repeat(64), Vec::new(), &crate::Params::paper())
    }

    #[test]
    fn a_row_round_trips_and_any_changed_byte_fails_its_check() {
        let id = identity();
        let mut s = String::new();
        push_row(
            &mut s,
            &id.sha256,
            MetricSet::NoRide,
            7,
            &[0.5, 2.0],
            Scenario::Rail,
            &Err("bad, \"quoted\"\nerror".into()),
        );
        let line = s.trim_end();
        let r = parse_row(line, 2, MetricSet::NoRide, &id.sha256).unwrap();
        assert_eq!((r.id, r.values.clone()), (7, vec![0.5, 2.0]));
        assert_eq!(r.error, "bad, 'quoted' error");
        assert_eq!(r.scenario, Scenario::Rail);
        for i in 0..line.len() - CHECK_HEX - 1 {
            let mut b = line.as_bytes().to_vec();
            b[i] = if b[i] == b'9' { b'8' } else { b'9' };
            let t = String::from_utf8_lossy(&b).into_owned();
            assert!(
                parse_row(&t, 2, MetricSet::NoRide, &id.sha256).is_err(),
                "byte {i}: {t}"
            );
        }
        // Another sweep's identity does not accept it either.
        let other = Identity::new("t".repeat(64), Vec::new(), &crate::Params::paper());
        assert!(parse_row(line, 2, MetricSet::NoRide, &other.sha256)
            .unwrap_err()
            .contains("check"));
    }
}
