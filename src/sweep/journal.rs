//! A run's journal `variants.partial` ([`crate::io::journal`] frames): its header
//! record, one record per batch of rows with their counts, and reading it back with every
//! row verified (a torn tail dropped on resume, damage in the middle refused).

use std::path::Path;

use super::folder::JOURNAL;
use super::identity::{Identity, RESULTS_FORMAT};
use super::results::manifest::Manifest;
use super::results::rows::ParsedRow;
use super::shard::Shard;
use super::spec::SweepSpec;
use crate::error::{Error, FolderError};
use crate::io::journal::{self, JournalReader, JournalWriter, Scan};

/// The journal's first record: the results format, identity, shard and keys it holds
/// rows of.
fn journal_header(identity: &Identity, shard: Option<Shard>, keys: &[String]) -> String {
    format!(
        "elevib sweep journal, results format {RESULTS_FORMAT}\nidentity={}\nshard={}\nkeys={}\n",
        identity.sha256,
        Shard::of(shard),
        keys.join(",")
    )
}

/// The meta text of a batch's record.
pub fn batch_meta(rows: usize, computed: u64, copied: u64) -> String {
    format!("rows={rows} computed={computed} copied={copied}")
}

fn parse_meta(meta: &str) -> Option<(u64, u64, u64)> {
    let mut rows = None;
    let mut computed = None;
    let mut copied = None;
    for part in meta.split(' ') {
        let (k, v) = part.split_once('=')?;
        let v: u64 = v.parse().ok()?;
        match k {
            "rows" => rows = Some(v),
            "computed" => computed = Some(v),
            "copied" => copied = Some(v),
            _ => return None,
        }
    }
    Some((rows?, computed?, copied?))
}

/// Totals of a journal read back.
#[derive(Debug, Default)]
pub struct JournalTotals {
    pub rows: u64,
    pub computed: u64,
    pub copied: u64,
    /// A torn tail found (and, when asked, dropped), in words.
    pub torn: Option<String>,
    /// No usable journal (absent, or not even its header is whole).
    pub fresh: bool,
}

/// Reads the journal, verifying its header and every row (against `design`'s points when
/// given), calling `each` with every row line (with its newline). A torn tail is dropped
/// when `truncate_torn`, an error otherwise; damage in the middle is always an error.
pub fn read_journal(
    dir: &Path,
    manifest: &Manifest,
    design: Option<&SweepSpec>,
    truncate_torn: bool,
    mut each: impl FnMut(&str, &ParsedRow<'_>) -> Result<(), Error>,
) -> Result<JournalTotals, Error> {
    let path = dir.join(JOURNAL);
    if !path.exists() {
        return Ok(JournalTotals {
            fresh: true,
            ..Default::default()
        });
    }
    let mut reader = JournalReader::open(&path)?;
    let mut totals = JournalTotals::default();
    let mut verifier = manifest.row_verifier(path.display().to_string(), design);
    let damaged = |problem: String| -> Error {
        FolderError::Damaged {
            file: path.display().to_string(),
            problem,
        }
        .into()
    };
    let want_header = journal_header(&manifest.identity, manifest.shard, &manifest.keys);
    let mut first = true;
    let mut line_no = 0u64;
    loop {
        match reader.next_record()? {
            Scan::Record(rec) => {
                line_no += 1;
                if first {
                    first = false;
                    if rec.meta != "header" || rec.payload != want_header.as_bytes() {
                        return Err(damaged(
                            "the journal belongs to another sweep or shard; use --force to start over"
                                .into(),
                        ));
                    }
                    line_no += rec.payload.iter().filter(|&&b| b == b'\n').count() as u64;
                    continue;
                }
                let bad = |why: &str| {
                    damaged(format!(
                        "record at byte {}: {why}; use --force to start over",
                        rec.offset
                    ))
                };
                let (rows, computed, copied) =
                    parse_meta(&rec.meta).ok_or_else(|| bad("malformed record header"))?;
                let text = std::str::from_utf8(&rec.payload).map_err(|_| bad("not text"))?;
                let mut n = 0u64;
                for line in text.split_inclusive('\n') {
                    line_no += 1;
                    let body = line
                        .strip_suffix('\n')
                        .ok_or_else(|| bad("a row cut short"))?;
                    let row = verifier.verify(body, line_no)?;
                    each(line, &row)?;
                    n += 1;
                }
                if n != rows {
                    return Err(bad(&format!("holds {n} rows, its header says {rows}")));
                }
                totals.rows += rows;
                totals.computed += computed;
                totals.copied += copied;
            }
            Scan::End => break,
            Scan::Torn { offset, why } => {
                let what = format!(
                    "{} bytes of an unfinished write at the end of {} ({why})",
                    std::fs::metadata(&path)
                        .map(|m| m.len().saturating_sub(offset))
                        .unwrap_or(0),
                    path.display()
                );
                if !truncate_torn {
                    return Err(damaged(format!("{what}: resume the sweep")));
                }
                if first {
                    // Not even the header is whole: start the journal afresh.
                    let _ = std::fs::remove_file(&path);
                    return Ok(JournalTotals {
                        fresh: true,
                        torn: Some(what),
                        ..Default::default()
                    });
                }
                journal::truncate(&path, offset)?;
                totals.torn = Some(what);
                break;
            }
            Scan::Damaged { offset, next, why } => {
                return Err(damaged(format!(
                    "the record at byte {offset} is damaged ({why}) but a whole record follows at byte {next}: the file was changed after elevib wrote it; use --force to start over"
                )));
            }
        }
    }
    if first {
        totals.fresh = true;
    }
    Ok(totals)
}

/// Opens the journal of a run of `spec`: a new one with its header when `fresh`, else
/// the verified one found there, to append to.
pub fn open(
    dir: &Path,
    fresh: bool,
    spec: &SweepSpec,
    shard: Option<Shard>,
) -> Result<JournalWriter, Error> {
    let path = dir.join(JOURNAL);
    if fresh {
        JournalWriter::create(
            &path,
            "header",
            journal_header(&spec.identity, shard, &spec.keys()).as_bytes(),
        )
    } else {
        JournalWriter::append_to(&path)
    }
}
