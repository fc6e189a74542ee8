//! A finished `variants.csv` read into memory, every row verified against the folder's
//! manifest, for analyses of a finished sweep (the sweep itself streams).

use std::path::Path;

use super::manifest::Manifest;
use super::rows::header_line;
use crate::error::Error;
use crate::excitation::Scenario;
use crate::metrics::Metrics;

/// One finished variant, for readers that want rows in memory (analyses of a finished
/// sweep); the sweep itself streams.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub id: u64,
    pub values: Vec<f64>,
    pub scenario: Scenario,
    /// Metric values in `Metrics::COLUMNS` order (`None` = empty cell).
    pub metrics: Vec<Option<f64>>,
    pub error: String,
}

impl Row {
    pub fn metric(&self, name: &str) -> Option<f64> {
        let i = Metrics::names().position(|n| n == name)?;
        self.metrics.get(i).copied().flatten()
    }
}

/// Reads a finished `variants.csv` of a results folder into memory, verifying every row
/// against the folder's manifest.
pub fn read_rows(dir: &Path) -> Result<Vec<Row>, Error> {
    let m = Manifest::read(dir)?;
    let path = dir.join("variants.csv");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| Error::io(format!("reading {}", path.display()), e))?;
    let mut lines = text.lines();
    if lines.next() != Some(header_line(&m.keys).trim_end()) {
        return Err(Error::Usage(format!(
            "{}: the header is not this sweep's",
            path.display()
        )));
    }
    let mut v = m.row_verifier(path.display().to_string());
    let mut rows = Vec::new();
    for (i, line) in lines.enumerate() {
        let r = v.verify(line, i as u64 + 2)?;
        rows.push(Row {
            id: r.id,
            values: r.values,
            scenario: r.scenario,
            metrics: r.metrics.to_vec(),
            error: r.error.to_string(),
        });
    }
    v.finish()?;
    Ok(rows)
}
