//! What the columns of a results folder mean (name, unit, meaning): the folder's own
//! `columns.json` when the sweep wrote one, else the same descriptions a sweep writes
//! there ([`crate::sweep::results::columns`], from `Metrics::COLUMNS` and the parameter
//! registry), so the page never words a column two ways. Plots and the results page
//! label every number through this.

use std::path::Path;

use serde::Deserialize;

use super::order::short_label;
use crate::params::keys;

/// One column's unit and meaning.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
pub struct ColumnInfo {
    pub name: String,
    /// As printed; `""` for a dimensionless number, a count or text.
    #[serde(default)]
    pub unit: String,
    #[serde(default)]
    pub meaning: String,
}

/// `columns.json` as a sweep writes it (`{"columns": [...]}`) or as a bare list.
#[derive(Deserialize)]
#[serde(untagged)]
enum ColumnsFile {
    Wrapped { columns: Vec<ColumnInfo> },
    List(Vec<ColumnInfo>),
}

/// The column descriptions of one results folder.
#[derive(Debug, Clone, Default)]
pub struct Columns {
    from_file: Vec<ColumnInfo>,
    /// Whether `columns.json` was there and readable.
    pub has_file: bool,
}

/// An axis label longer than this many characters is replaced by the key's name.
const AXIS_LABEL_CHARS: usize = 40;

impl Columns {
    /// Reads `dir/columns.json`; a missing or unreadable file leaves only the built-in
    /// descriptions.
    pub fn read(dir: &Path) -> Columns {
        let file: Option<ColumnsFile> = std::fs::read_to_string(dir.join("columns.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok());
        match file {
            Some(ColumnsFile::Wrapped { columns: from_file } | ColumnsFile::List(from_file)) => {
                Columns {
                    from_file,
                    has_file: true,
                }
            }
            None => Columns::default(),
        }
    }

    /// The description of `name`: the file's, else the one a sweep writes into
    /// `columns.json` for such a column (a metric, a swept key, `id`, `scenario`,
    /// `error`, `check`).
    pub fn get(&self, name: &str) -> Option<ColumnInfo> {
        if let Some(c) = self.from_file.iter().find(|c| c.name == name) {
            return Some(c.clone());
        }
        crate::sweep::results::columns(&[name.to_string()], crate::sweep::results::MetricSet::All)
            .columns
            .into_iter()
            .find(|c| c.name == name && !c.meaning.is_empty())
            .map(|c| ColumnInfo {
                name: c.name,
                unit: c.unit,
                meaning: c.meaning,
            })
    }

    /// The unit of `name` as printed (`""` when unknown or dimensionless).
    pub fn unit(&self, name: &str) -> String {
        self.get(name).map(|c| c.unit).unwrap_or_default()
    }

    /// The long label of a column: its meaning (or its name) and unit, `(-)` for a
    /// dimensionless quantity. For the page and the SVG's description, not the axis.
    pub fn axis_label(&self, name: &str) -> String {
        match self.get(name) {
            Some(c) => {
                let what = if c.meaning.is_empty() {
                    name.to_string()
                } else {
                    c.meaning
                };
                format!("{what} ({})", unit_or_dash(&c.unit))
            }
            None => name.to_string(),
        }
    }

    /// A short axis label with the unit `unit` (the column's, or a prefixed one when the
    /// values are scaled): a metric's short name, a swept key's registry label when it is
    /// short (`load ratio (-)`, `v, rated speed (m/s)`), else the key itself.
    pub fn short_axis_label(&self, name: &str, unit: &str) -> String {
        let what = short_label(name).map(str::to_string).or_else(|| {
            keys::lookup(name)
                .ok()
                .map(|s| s.label())
                .filter(|l| l.chars().count() <= AXIS_LABEL_CHARS)
        });
        format!(
            "{} ({})",
            what.as_deref().unwrap_or(name),
            unit_or_dash(unit)
        )
    }

    /// The columns the file describes, in its order (empty without a file).
    pub fn file_entries(&self) -> &[ColumnInfo] {
        &self.from_file
    }
}

fn unit_or_dash(u: &str) -> &str {
    if u.is_empty() {
        "-"
    } else {
        u
    }
}

/// Units an SI prefix may scale (a stiffness of 4.08e6 N/m reads as 4.08 MN/m).
const PREFIXABLE: &[&str] = &["Pa", "N/m", "N s/m", "N"];

/// How to show values of `unit` whose largest magnitude is `max_abs`: the factor to
/// multiply them by and the unit to print (`1e-9`, `GPa` for 1.2e11 Pa). Values below
/// 1e4 and units without a clean prefix stay as they are.
pub fn display_unit(unit: &str, max_abs: f64) -> (f64, String) {
    if !PREFIXABLE.contains(&unit) || !max_abs.is_finite() || max_abs < 1e4 {
        return (1.0, unit.to_string());
    }
    let (factor, prefix) = if max_abs >= 1e9 {
        (1e-9, "G")
    } else if max_abs >= 1e6 {
        (1e-6, "M")
    } else {
        (1e-3, "k")
    };
    (factor, format!("{prefix}{unit}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn large_stiffnesses_and_moduli_get_a_prefix() {
        assert_eq!(display_unit("Pa", 1.3524e11), (1e-9, "GPa".into()));
        assert_eq!(display_unit("N/m", 4.896e6), (1e-6, "MN/m".into()));
        assert_eq!(display_unit("N/m", 900.0), (1.0, "N/m".into()));
        assert_eq!(display_unit("kg", 1.5e4), (1.0, "kg".into()));
        assert_eq!(display_unit("m/s", f64::NAN), (1.0, "m/s".into()));
    }

    #[test]
    fn the_sweep_files_wrapped_list_is_read() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("columns.json"),
            r#"{"columns":[{"name":"check","unit":"","meaning":"CHECK-MEANING","kind":"check"}]}"#,
        )
        .unwrap();
        let c = Columns::read(dir.path());
        assert!(c.has_file);
        assert_eq!(c.get("check").unwrap().meaning, "CHECK-MEANING");
        // Without a file, the same words a sweep writes.
        let none = Columns::read(&dir.path().join("missing"));
        let written = crate::sweep::results::columns(
            &["car.load".into()],
            crate::sweep::results::MetricSet::All,
        );
        for w in written.columns {
            assert_eq!(none.get(&w.name).map(|c| c.meaning), Some(w.meaning));
        }
    }
}
