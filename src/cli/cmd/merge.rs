//! `elevib merge`: the shard folders of one sweep merged into one results folder.

use anyhow::Result;

use crate::cli::args::MergeArgs;
use crate::cli::page::results_page;

pub fn run(a: MergeArgs) -> Result<()> {
    let MergeArgs { dirs, out, force } = a;
    let s = elevib::sweep::merge(&dirs, &out, force)?;
    outln!(
        "merged {} shards: {} variants ({} failed), every row verified -> {}",
        dirs.len(),
        s.variants,
        s.failed,
        out.display()
    );
    results_page(&out)
}
