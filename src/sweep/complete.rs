//! The end of a run: the journal streamed into `variants.csv` (every row verified, the
//! summary accumulated on the way), then `columns.json`, `summary.json` and the manifest
//! marked complete, then the journal removed; and `--resume` of a folder that is already
//! complete (verified, a missing summary or columns file restored).

use std::io::BufRead;
use std::path::Path;

use super::folder::JOURNAL;
use super::journal::read_journal;
use super::progress::Reporter;
use super::results::columns::{columns, write_columns, Columns};
use super::results::manifest::Manifest;
use super::results::rows::{header_line, ParsedRow};
use super::results::summary::{read_summary, write_summary, RunInfo, Summary};
use super::results::summary_builder::SummaryBuilder;
use super::shard::Shard;
use crate::error::Error;

/// Streams verified rows into `variants.csv` and writes the summary, columns and the
/// complete manifest, then removes the journal.
pub fn finish_folder(dir: &Path, manifest: &mut Manifest, run: RunInfo) -> Result<Summary, Error> {
    let mut out = crate::io::AtomicFile::create(&dir.join("variants.csv"))?;
    out.write(header_line(&manifest.keys).as_bytes())?;
    let mut builder = SummaryBuilder::new(&manifest.sweep, &manifest.keys, &manifest.axis_ranges);
    let totals = read_journal(dir, manifest, false, |line, row| {
        builder.add(row);
        out.write(line.as_bytes())
    })?;
    let expected = Shard::of(manifest.shard).len(manifest.variants_total);
    if totals.rows != expected {
        return Err(Error::Usage(format!(
            "{}: the journal holds {} of the shard's {expected} rows",
            dir.display(),
            totals.rows
        )));
    }
    out.commit()?;
    let summary = builder.finish(totals.computed, totals.copied, run);
    write_columns(dir, &manifest.keys)?;
    write_summary(dir, &summary)?;
    let dt = builder.range_of("dt");
    manifest.dt_min = dt.map(|d| d.0);
    manifest.dt_max = dt.map(|d| d.1);
    manifest.complete = true;
    manifest.write(dir)?;
    match std::fs::remove_file(dir.join(JOURNAL)) {
        Ok(()) => {
            crate::io::sync_dir(dir);
            crate::io::failpoint::point();
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => {
            return Err(Error::io(
                format!("removing {}", dir.join(JOURNAL).display()),
                e,
            ))
        }
    }
    Ok(summary)
}

/// Streams the rows of a finished `variants.csv`, verifying each against the manifest.
pub(super) fn read_final(
    dir: &Path,
    manifest: &Manifest,
    mut each: impl FnMut(&str, &ParsedRow<'_>) -> Result<(), Error>,
) -> Result<u64, Error> {
    let path = dir.join("variants.csv");
    let f = std::fs::File::open(&path).map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound {
            Error::Usage(format!("{} has no variants.csv", dir.display()))
        } else {
            Error::io(format!("opening {}", path.display()), e)
        }
    })?;
    let mut r = std::io::BufReader::with_capacity(1 << 16, f);
    let mut line = String::new();
    let read = |r: &mut std::io::BufReader<std::fs::File>, line: &mut String| {
        line.clear();
        r.read_line(line)
            .map_err(|e| Error::io(format!("reading {}", path.display()), e))
    };
    read(&mut r, &mut line)?;
    if line != header_line(&manifest.keys) {
        return Err(Error::Usage(format!(
            "{}: the header is not this sweep's ({})",
            path.display(),
            line.trim_end().chars().take(80).collect::<String>()
        )));
    }
    let mut v = manifest.row_verifier(path.display().to_string());
    let mut line_no = 1;
    while read(&mut r, &mut line)? > 0 {
        line_no += 1;
        let body = line
            .strip_suffix('\n')
            .ok_or_else(|| Error::Usage(format!("{} line {line_no}: cut short", path.display())))?;
        let row = v.verify(body, line_no)?;
        each(&line, &row)?;
    }
    v.finish()?;
    Ok(v.count)
}

/// `--resume` of a complete folder: verify it, restore a missing summary or columns
/// file, clear leftovers of an interrupted final write.
pub fn verify_complete(
    dir: &Path,
    manifest: &Manifest,
    rep: &mut dyn Reporter,
) -> Result<Summary, Error> {
    let mut builder = SummaryBuilder::new(&manifest.sweep, &manifest.keys, &manifest.axis_ranges);
    let rows = read_final(dir, manifest, |_, row| {
        builder.add(row);
        Ok(())
    })?;
    let summary = match read_summary(dir) {
        Ok(s) if s.variants == rows && s.failed == builder.failed() => s,
        _ => {
            let s = builder.finish(rows - builder.failed(), 0, RunInfo::none());
            write_summary(dir, &s)?;
            s
        }
    };
    if columns(&manifest.keys)
        != std::fs::read_to_string(dir.join("columns.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or(Columns { columns: vec![] })
    {
        write_columns(dir, &manifest.keys)?;
    }
    let _ = std::fs::remove_file(dir.join(JOURNAL));
    rep.note(&format!(
        "{} is already complete: {rows} rows verified, nothing to run",
        dir.display()
    ));
    Ok(summary)
}
