//! `elevib merge`: the shard folders of one sweep merged into one results folder.

use anyhow::Result;

use crate::cli::args::MergeArgs;
use crate::cli::page::results_page;

pub fn run(a: MergeArgs) -> Result<()> {
    let MergeArgs {
        dirs,
        out,
        force,
        accept_build,
        sweep,
        limits,
        objective,
    } = a;
    let (limits, objective) =
        crate::cli::plan::limits_and_objective(&limits, objective.as_deref())?;
    let opts = elevib::sweep::MergeOptions {
        force,
        accept_build,
        sweep,
        limits,
        objective,
    };
    let s = elevib::sweep::merge(&dirs, &out, &opts)?;
    outln!(
        "merged {} shards: {} variants ({} failed), every row verified -> {}",
        dirs.len(),
        s.variants,
        s.failed,
        out.display()
    );
    if let Some(d) = &s.decisions {
        for line in d.verdict_lines().iter().chain(&d.extreme_lines()) {
            outln!("  {line}");
        }
    }
    results_page(&out)
}
