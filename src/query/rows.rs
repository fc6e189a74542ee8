//! The rows of a results folder's `variants.csv`, streamed through one reused record: the
//! layout read from the header (id, the swept keys, scenario, the metric columns, error,
//! check), each row's numbers parsed once into reused buffers, so a pass over 1e7 rows
//! holds one row at a time.

use std::path::{Path, PathBuf};

use crate::error::{Error, FolderError, RowProblem};
use crate::metrics::Metrics;

/// Where each kind of column sits in a `variants.csv` header.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Every column name, in file order.
    pub header: Vec<String>,
    /// The swept keys (the columns between `id` and `scenario`).
    pub keys: Vec<String>,
    scenario: usize,
    error: Option<usize>,
    /// Column of each metric of [`Metrics::COLUMNS`] (`None`: not in this file).
    metric_cols: Vec<Option<usize>>,
}

impl Layout {
    fn of(header: Vec<String>, path: &Path) -> Result<Layout, Error> {
        let not_ours = |what: &str| {
            Error::from(FolderError::Damaged {
                file: path.display().to_string(),
                problem: format!("not a sweep's variants.csv ({what})"),
            })
        };
        if header.first().map(String::as_str) != Some("id") {
            return Err(not_ours("the first column is not `id`"));
        }
        let scenario = header
            .iter()
            .position(|c| c == "scenario")
            .ok_or_else(|| not_ours("no `scenario` column"))?;
        let metric_cols = Metrics::names()
            .map(|m| header.iter().position(|c| c == m))
            .collect();
        Ok(Layout {
            keys: header[1..scenario].to_vec(),
            scenario,
            error: header.iter().position(|c| c == "error"),
            metric_cols,
            header,
        })
    }

    /// Index of column `name` in the file.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|c| c == name)
    }

    /// Position of metric `name` in [`Metrics::COLUMNS`] when the file has it.
    pub fn metric(&self, name: &str) -> Option<usize> {
        let i = Metrics::names().position(|m| m == name)?;
        self.metric_cols[i].map(|_| i)
    }
}

/// One row, borrowed from the reader until the next one.
#[derive(Debug)]
pub struct RowView<'a> {
    pub id: u64,
    /// The swept keys' values, in [`Layout::keys`] order.
    pub values: &'a [f64],
    pub scenario: &'a str,
    /// In [`Metrics::COLUMNS`] order; `None` for an empty cell or a column the file lacks.
    pub metrics: &'a [Option<f64>],
    /// `""` for a variant that ran.
    pub error: &'a str,
    /// The raw cells, in file order.
    pub record: &'a csv::StringRecord,
}

impl RowView<'_> {
    /// The value of metric `name` (by [`Metrics::COLUMNS`] position).
    pub fn metric(&self, i: usize) -> Option<f64> {
        self.metrics.get(i).copied().flatten()
    }

    /// Whether the variant ran (its error cell is empty).
    pub fn ok(&self) -> bool {
        self.error.is_empty()
    }

    /// The number in file column `col` (`None`: empty or not a number).
    pub fn number(&self, col: usize) -> Option<f64> {
        self.record.get(col).and_then(|t| t.parse().ok())
    }
}

/// A streamed reader of `DIR/variants.csv`.
pub struct Rows {
    path: PathBuf,
    reader: csv::Reader<std::fs::File>,
    layout: Layout,
    record: csv::StringRecord,
    values: Vec<f64>,
    metrics: Vec<Option<f64>>,
    line: u64,
}

impl Rows {
    /// Opens `dir/variants.csv` and reads its header.
    pub fn open(dir: &Path) -> Result<Rows, Error> {
        let path = dir.join("variants.csv");
        let mut reader = csv::Reader::from_path(&path).map_err(|e| match e.kind() {
            csv::ErrorKind::Io(io) if io.kind() == std::io::ErrorKind::NotFound => {
                Error::from(FolderError::Lacks {
                    dir: dir.display().to_string(),
                    file: "variants.csv",
                    hint: ": is it a sweep's results folder?",
                })
            }
            _ => Error::from(FolderError::Damaged {
                file: format!("opening {}", path.display()),
                problem: e.to_string(),
            }),
        })?;
        let header: Vec<String> = reader
            .headers()
            .map_err(|e| Error::damaged(&path, e))?
            .iter()
            .map(str::to_string)
            .collect();
        let layout = Layout::of(header, &path)?;
        Ok(Rows {
            values: vec![0.0; layout.keys.len()],
            metrics: vec![None; Metrics::COUNT],
            path,
            reader,
            layout,
            record: csv::StringRecord::new(),
            line: 1,
        })
    }

    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The next row, `None` at the end of the file; a cell that is not a number where
    /// one belongs is an error naming the line and column.
    pub fn next_row(&mut self) -> Result<Option<RowView<'_>>, Error> {
        let more = self
            .reader
            .read_record(&mut self.record)
            .map_err(|e| Error::damaged(&self.path, e))?;
        if !more {
            return Ok(None);
        }
        self.line += 1;
        let (path, line, rec) = (&self.path, self.line, &self.record);
        let bad = |col: &str, text: &str| {
            Error::from(FolderError::Row {
                file: path.display().to_string(),
                line,
                problem: RowProblem::NotNumber {
                    column: col.to_string(),
                    text: text.to_string(),
                },
            })
        };
        let id_text = rec.get(0).unwrap_or("");
        let id = id_text.parse().map_err(|_| bad("id", id_text))?;
        for (k, v) in self.values.iter_mut().enumerate() {
            let t = rec.get(k + 1).unwrap_or("");
            *v = t.parse().map_err(|_| bad(&self.layout.keys[k], t))?;
        }
        for (i, (m, col)) in self
            .metrics
            .iter_mut()
            .zip(&self.layout.metric_cols)
            .enumerate()
        {
            *m = match col.and_then(|c| rec.get(c)) {
                None | Some("") => None,
                Some(t) => Some(t.parse().map_err(|_| bad(Metrics::COLUMNS[i].name, t))?),
            };
        }
        Ok(Some(RowView {
            id,
            values: &self.values,
            scenario: rec.get(self.layout.scenario).unwrap_or(""),
            metrics: &self.metrics,
            error: self.layout.error.and_then(|c| rec.get(c)).unwrap_or(""),
            record: &self.record,
        }))
    }
}
