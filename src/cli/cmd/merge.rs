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
    } = a;
    let opts = elevib::sweep::MergeOptions {
        force,
        accept_build,
        sweep,
    };
    let s = elevib::sweep::merge(&dirs, &out, &opts)?;
    outln!(
        "merged {} shards: {} variants ({} failed), every row verified -> {}",
        dirs.len(),
        s.variants,
        s.failed,
        out.display()
    );
    results_page(&out)
}
