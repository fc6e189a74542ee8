//! Growing a complete results folder to its doubled design (`until_ci`): the rows it
//! holds are the first rows of the doubled design, id for id and under the same
//! identity, so they go back into a fresh journal, the manifest takes the new size and
//! is marked unfinished, and `--resume` integrates only the new variants.

use std::path::Path;

use super::journal::{self, batch_meta};
use super::results::manifest::Manifest;
use super::results::read::for_each_row;
use super::results::summary::read_summary;
use super::spec::SweepSpec;
use crate::error::{Error, FolderError};
use crate::io::lock::DirLock;

/// Rows per journal record when a folder is turned back into a journal.
const ROWS_PER_RECORD: usize = 4096;

/// Turns the complete folder `dir` of `grown` doubled once less into an unfinished run of
/// `grown`, holding every row it had.
pub fn extend(dir: &Path, grown: &SweepSpec) -> Result<(), Error> {
    let _lock = DirLock::acquire(dir)?;
    let mut m = Manifest::read(dir)?;
    let refuse = |why: String| {
        Err(Error::from(FolderError::Damaged {
            file: dir.display().to_string(),
            problem: format!("cannot grow the design: {why}"),
        }))
    };
    if !m.complete {
        return refuse("the run there is not complete; finish it with --resume first".into());
    }
    if let Some(s) = m.shard {
        return refuse(format!(
            "it holds shard {s}; until_ci grows a whole sweep, not a shard"
        ));
    }
    let diffs = m.identity.differences(&grown.identity);
    if !diffs.is_empty() {
        return refuse(format!("it holds another sweep ({})", diffs.join("; ")));
    }
    if m.keys != grown.keys()
        || m.doublings + 1 != grown.doublings
        || m.variants_total >= grown.len()
    {
        return refuse(format!(
            "it holds {} variants of design doubling {}, not the first rows of {} variants at doubling {}",
            m.variants_total,
            m.doublings,
            grown.len(),
            grown.doublings
        ));
    }
    let (computed, copied) = read_summary(dir)
        .map(|s| (s.computed, s.copied))
        .unwrap_or((m.variants_total, 0));
    let mut w = journal::open(dir, true, grown, None)?;
    let total = m.variants_total;
    let mut chunk = String::new();
    let (mut rows, mut seen) = (0usize, 0u64);
    // The folder's counts of integrated and copied rows go with its last record.
    // The rows of the design before it grew: checked against the manifest, not the design.
    for_each_row(dir, &m, None, |line, _| {
        chunk.push_str(line);
        rows += 1;
        seen += 1;
        if rows == ROWS_PER_RECORD || seen == total {
            let (c, k) = if seen == total {
                (computed, copied)
            } else {
                (0, 0)
            };
            w.append(&batch_meta(rows, c, k), chunk.as_bytes())?;
            chunk.clear();
            rows = 0;
        }
        Ok(())
    })?;
    w.sync()?;
    m.variants_total = grown.len();
    m.doublings = grown.doublings;
    m.complete = false;
    m.write(dir)
}
