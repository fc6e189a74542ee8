//! `columns.json`: the name, unit, meaning and kind of every column of `variants.csv`.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::rows::MetricSet;
use crate::error::Error;
use crate::metrics::Metrics;

/// One column of `variants.csv` in `columns.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ColumnInfo {
    pub name: String,
    /// SI unit as printed ("" for a number without unit, a count or text).
    pub unit: String,
    pub meaning: String,
    /// id, key (a swept parameter), scenario, metric, error or check.
    pub kind: String,
}

/// `columns.json`: every column of `variants.csv`, in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Columns {
    pub columns: Vec<ColumnInfo>,
}

/// The columns of a sweep with these swept keys and metric columns.
pub fn columns(keys: &[String], set: MetricSet) -> Columns {
    let c = |name: &str, unit: &str, meaning: &str, kind: &str| ColumnInfo {
        name: name.into(),
        unit: unit.into(),
        meaning: meaning.into(),
        kind: kind.into(),
    };
    let mut v = vec![c(
        "id",
        "",
        "variant number: design point x scenarios + scenario index (the scenario varies fastest)",
        "id",
    )];
    for k in keys {
        let spec = crate::params::keys::lookup(k).ok();
        v.push(c(
            k,
            spec.map_or("", |s| s.unit),
            &spec.map_or(String::new(), |s| format!("swept parameter: {}", s.doc)),
            "key",
        ));
    }
    v.push(c(
        "scenario",
        "",
        "the excitation switched on: eccentric, braking, rail or combined",
        "scenario",
    ));
    for m in &Metrics::COLUMNS[..set.count()] {
        v.push(c(m.name, m.unit, m.meaning, "metric"));
    }
    v.push(c(
        "error",
        "",
        "why the variant has no metrics (empty when it ran)",
        "error",
    ));
    v.push(c(
        "check",
        "",
        "16 hex digits of SHA-256 over the sweep identity and the row's text before it: elevib resume and merge refuse a row whose check does not match",
        "check",
    ));
    Columns { columns: v }
}

pub fn write_columns(dir: &Path, keys: &[String], set: MetricSet) -> Result<(), Error> {
    let text = serde_json::to_string_pretty(&columns(keys, set))
        .map_err(|e| Error::serialising("columns.json", e))?;
    crate::io::write_atomic(&dir.join("columns.json"), text.as_bytes())
}
