//! Judging a finished folder again with other limits or another objective (`elevib plot
//! --limit`): the sweep file's `[limits]` and objective, the built-in rope check and the
//! given ones, written into `summary.json`'s `decisions` (the page reads them there).

use std::path::Path;

use super::results::{read_summary, write_summary, Manifest};
use super::spec::SweepSpec;
use crate::decisions::{judge_dir, Criteria, Decisions, Objective};
use crate::error::Error;
use crate::limits::Limit;

/// Judges the rows of results folder `dir` against its sweep file's limits, the built-in
/// check and `limits`, by `objective` (else the file's), and records the verdicts in its
/// `summary.json`. The caller holds the folder's lock. Without the sweep file (moved,
/// edited) the file's own limits are left out: the second value says whether it was found.
pub fn judge_again(
    dir: &Path,
    limits: &[Limit],
    objective: Option<Objective>,
) -> Result<(Decisions, bool), Error> {
    let manifest = Manifest::read(dir)?;
    let spec = manifest
        .sweep_path(dir)
        .map(|p| SweepSpec::load(&p))
        .transpose()?;
    let (file_limits, file_objective) = match &spec {
        Some(s) => (s.limits.clone(), s.objective.clone()),
        None => (Vec::new(), None),
    };
    let criteria = Criteria::new(&file_limits, limits, objective.or(file_objective));
    let decisions = judge_dir(dir, &criteria)?;
    let mut summary = read_summary(dir)?;
    summary.decisions = Some(decisions.clone());
    write_summary(dir, &summary)?;
    Ok((decisions, spec.is_some()))
}
