//! What `--dry-run` shows of a sweep besides its counts and budget: the first variants
//! as text, and the bound on the deduplicated work it counts.

use super::shard::Shard;
use super::spec::SweepSpec;

/// The dry run counts the deduplicated work of shards up to this size.
pub const DRY_RUN_COUNT_LIMIT: u64 = 2_000_000;

/// The first `count` variants as text, for `--dry-run`.
pub fn describe(spec: &SweepSpec, shard: Option<Shard>, count: usize) -> Vec<String> {
    let keys = spec.keys();
    Shard::of(shard)
        .ids(spec.len())
        .take(count)
        .filter_map(|id| {
            let (vals, sc) = spec.point(id)?;
            let kv: Vec<String> = keys
                .iter()
                .zip(&vals)
                .map(|(k, v)| format!("{k}={v}"))
                .collect();
            Some(format!("{id}: {} scenario={}", kv.join(" "), sc.name()))
        })
        .collect()
}
