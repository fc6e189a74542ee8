//! The end of a run: the journal streamed into `variants.csv` (every row verified against
//! the design, the summary accumulated on the way), then `columns.json`, `summary.json`
//! and the manifest marked complete with the run's counts, then the journal removed; and
//! `--resume` of a folder that is already complete (verified, a missing summary or
//! columns file restored from the rows and the manifest).

use std::path::Path;

use super::folder::JOURNAL;
use super::journal::read_journal;
use super::progress::Reporter;
use super::results::columns::{columns, write_columns, Columns};
use super::results::manifest::Manifest;
use super::results::read::for_each_row;
use super::results::rows::header_line;
use super::results::summary::{read_summary, write_summary, RunInfo, Summary};
use super::results::summary_builder::SummaryBuilder;
use super::shard::Shard;
use super::spec::SweepSpec;
use crate::error::{Error, FolderError};

/// Streams verified rows into `variants.csv` and writes the summary, columns and the
/// complete manifest, then removes the journal.
pub fn finish_folder(
    dir: &Path,
    manifest: &mut Manifest,
    spec: &SweepSpec,
    run: RunInfo,
) -> Result<Summary, Error> {
    let mut out = crate::io::AtomicFile::create(&dir.join("variants.csv"))?;
    out.write(header_line(&manifest.keys, manifest.metric_set()).as_bytes())?;
    let mut builder = SummaryBuilder::new(&manifest.sweep, &manifest.keys, &manifest.axis_ranges);
    let totals = read_journal(dir, manifest, Some(spec), false, |line, row| {
        builder.add(row);
        out.write(line.as_bytes())
    })?;
    let expected = Shard::of(manifest.shard).len(manifest.variants_total);
    if totals.rows != expected {
        return Err(FolderError::Damaged {
            file: dir.join(JOURNAL).display().to_string(),
            problem: format!("holds {} of the shard's {expected} rows", totals.rows),
        }
        .into());
    }
    out.commit()?;
    let summary = builder.finish(totals.computed, totals.copied, run);
    write_columns(dir, &manifest.keys, manifest.metric_set())?;
    write_summary(dir, &summary)?;
    let dt = builder.range_of("dt");
    manifest.dt_min = dt.map(|d| d.0);
    manifest.dt_max = dt.map(|d| d.1);
    manifest.computed = Some(totals.computed);
    manifest.copied = Some(totals.copied);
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

/// The summary of a complete folder rebuilt from its verified rows: the counts of the
/// run from the manifest (or, from an elevib that did not record them, every row that
/// ran counted as integrated), and a backend that says it was restored.
fn restored_summary(manifest: &Manifest, builder: &SummaryBuilder, rows: u64) -> Summary {
    let ran = rows - builder.failed();
    let (computed, copied) = match (manifest.computed, manifest.copied) {
        (Some(c), Some(k)) => (c, k),
        _ => (ran, 0),
    };
    let run = RunInfo {
        backend: format!(
            "{} (summary.json restored from variants.csv)",
            manifest.backend
        ),
        threads: manifest.threads,
        ..RunInfo::none()
    };
    builder.finish(computed, copied, run)
}

/// `--resume` of a complete folder: verify it against the design, restore a missing
/// summary or columns file, clear leftovers of an interrupted final write.
pub fn verify_complete(
    dir: &Path,
    manifest: &Manifest,
    spec: &SweepSpec,
    rep: &mut dyn Reporter,
) -> Result<Summary, Error> {
    let mut builder = SummaryBuilder::new(&manifest.sweep, &manifest.keys, &manifest.axis_ranges);
    let rows = for_each_row(dir, manifest, Some(spec), |_, row| {
        builder.add(row);
        Ok(())
    })?;
    let summary = match read_summary(dir) {
        Ok(s) if s.variants == rows && s.failed == builder.failed() => s,
        _ => {
            let s = restored_summary(manifest, &builder, rows);
            write_summary(dir, &s)?;
            s
        }
    };
    if columns(&manifest.keys, manifest.metric_set())
        != std::fs::read_to_string(dir.join("columns.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or(Columns { columns: vec![] })
    {
        write_columns(dir, &manifest.keys, manifest.metric_set())?;
    }
    let _ = std::fs::remove_file(dir.join(JOURNAL));
    rep.note(&format!(
        "{} is already complete: {rows} rows verified, nothing to run",
        dir.display()
    ));
    Ok(summary)
}
