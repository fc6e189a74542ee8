//! The `columns.json` beside a time-history CSV: each column's name, unit and meaning, in
//! the same `{"columns": [...]}` form a sweep's `columns.json` has, so the CSV header
//! itself stays the plain names scripts read.

use std::path::{Path, PathBuf};

use crate::error::Error;

/// The description file of `csv`: `trip.csv` -> `trip.columns.json`.
pub fn columns_path(csv: &Path) -> PathBuf {
    let stem = csv
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    csv.with_file_name(format!("{stem}.columns.json"))
}

/// Writes [`columns_path`] of `csv` (atomically) from `(name, unit, meaning)` in column
/// order; returns its path.
pub fn write_columns_beside(
    csv: &Path,
    columns: &[(String, &str, String)],
) -> Result<PathBuf, Error> {
    let list: Vec<serde_json::Value> = columns
        .iter()
        .map(|(name, unit, meaning)| serde_json::json!({"name": name, "unit": unit, "meaning": meaning}))
        .collect();
    let text = serde_json::to_string_pretty(&serde_json::json!({ "columns": list }))
        .map_err(|e| Error::serialising("the columns file", e))?;
    let path = columns_path(csv);
    super::write_atomic(&path, text.as_bytes())?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_description_lies_beside_the_csv() {
        assert_eq!(
            columns_path(Path::new("out/trip.csv")),
            Path::new("out/trip.columns.json")
        );
        let dir = tempfile::tempdir().unwrap();
        let csv = dir.path().join("h.csv");
        let p = write_columns_beside(&csv, &[("t".into(), "s", "time".into())]).unwrap();
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
        assert_eq!(v["columns"][0]["unit"], "s");
    }
}
