//! Reading a finished results folder: [`VerifiedRows`], the one reader of a folder's
//! `variants.csv` that every consumer uses (resume, merge, plots, analyses), streaming
//! its rows with each one verified against the folder's manifest (check, id, shard and,
//! given the design, swept values and scenario), and [`read_rows`], all of them in memory.

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

use super::manifest::Manifest;
use super::rows::{header_line, ParsedRow};
use super::verify::RowVerifier;
use crate::error::{Error, FolderError};
use crate::excitation::Scenario;
use crate::metrics::Metrics;
use crate::sweep::spec::SweepSpec;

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

/// The rows of a folder's `variants.csv`, one at a time, each verified: a row that was
/// edited, does not belong to the folder's shard, comes twice or out of order, or (given
/// the design) is not the design's point at its id is refused by line; [`finish`] checks
/// that none is missing. Memory: one line.
///
/// [`finish`]: VerifiedRows::finish
pub struct VerifiedRows<'a> {
    r: BufReader<File>,
    line: String,
    line_no: u64,
    v: RowVerifier<'a>,
    path: PathBuf,
}

impl<'a> VerifiedRows<'a> {
    /// Opens `dir/variants.csv` of the folder `manifest` describes and checks its header.
    pub fn open(
        dir: &Path,
        manifest: &Manifest,
        design: Option<&'a SweepSpec>,
    ) -> Result<VerifiedRows<'a>, Error> {
        let path = dir.join("variants.csv");
        let f = File::open(&path).map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                Error::from(FolderError::Lacks {
                    dir: dir.display().to_string(),
                    file: "variants.csv",
                    hint: "",
                })
            } else {
                Error::io(format!("opening {}", path.display()), e)
            }
        })?;
        let mut rows = VerifiedRows {
            r: BufReader::with_capacity(1 << 16, f),
            line: String::new(),
            line_no: 0,
            v: manifest.row_verifier(path.display().to_string(), design),
            path,
        };
        if !rows.read_line()? || rows.line != header_line(&manifest.keys, manifest.metric_set()) {
            return Err(FolderError::Damaged {
                file: rows.path.display().to_string(),
                problem: format!(
                    "the header is not this sweep's ({})",
                    crate::error::shown(rows.line.trim_end())
                ),
            }
            .into());
        }
        Ok(rows)
    }

    fn read_line(&mut self) -> Result<bool, Error> {
        self.line.clear();
        let got = self
            .r
            .read_line(&mut self.line)
            .map_err(|e| Error::io(format!("reading {}", self.path.display()), e))?;
        self.line_no += 1;
        Ok(got > 0)
    }

    /// The next row with its line (newline included), or `None` at the end of the file.
    pub fn next_row(&mut self) -> Result<Option<(&str, ParsedRow<'_>)>, Error> {
        if !self.read_line()? {
            return Ok(None);
        }
        let Some(body) = self.line.strip_suffix('\n') else {
            return Err(FolderError::Row {
                file: self.path.display().to_string(),
                line: self.line_no,
                problem: crate::error::RowProblem::CutShort,
            }
            .into());
        };
        let row = self.v.verify(body, self.line_no)?;
        Ok(Some((&self.line, row)))
    }

    /// The line number of the row [`next_row`](Self::next_row) returned last.
    pub fn line_no(&self) -> u64 {
        self.line_no
    }

    /// The file read.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// After the last row: every row of the shard was there. Returns their count.
    pub fn finish(&self) -> Result<u64, Error> {
        self.v.finish()?;
        Ok(self.v.count)
    }
}

/// Streams every row of a finished folder through `each`, verified (see
/// [`VerifiedRows`]), and returns the row count.
pub fn for_each_row(
    dir: &Path,
    manifest: &Manifest,
    design: Option<&SweepSpec>,
    mut each: impl FnMut(&str, &ParsedRow<'_>) -> Result<(), Error>,
) -> Result<u64, Error> {
    let mut rows = VerifiedRows::open(dir, manifest, design)?;
    while let Some((line, row)) = rows.next_row()? {
        each(line, &row)?;
    }
    rows.finish()
}

/// Reads a finished `variants.csv` of a results folder into memory, verifying every row
/// against the folder's manifest.
pub fn read_rows(dir: &Path) -> Result<Vec<Row>, Error> {
    let m = Manifest::read(dir)?;
    let mut rows = Vec::new();
    for_each_row(dir, &m, None, |_, r| {
        rows.push(Row {
            id: r.id,
            values: r.values.clone(),
            scenario: r.scenario,
            metrics: r.metrics.to_vec(),
            error: r.error.to_string(),
        });
        Ok(())
    })?;
    Ok(rows)
}
