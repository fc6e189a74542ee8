//! The percentile bootstrap both methods share: resamples of the units as counts from a
//! stream that depends on (seed, resample) only, weighted means of per-unit terms, and
//! the intervals' quantiles.

use crate::sweep::analysis::Settings;
use crate::sweep::design::{hash, SplitMix64};

const DOMAIN_BOOTSTRAP: u64 = 0x424F_4F54_5354_5250; // "BOOTSTRP"

/// Resample `b` of `n` units as counts: how often each unit is drawn in `n` draws with
/// replacement, from a stream that depends only on (seed, b), so the intervals do not
/// depend on the thread count.
pub fn resample_counts(seed: u64, b: u64, n: usize, counts: &mut Vec<u32>) {
    let mut rng = SplitMix64(hash(&[DOMAIN_BOOTSTRAP, seed, b]));
    counts.clear();
    counts.resize(n, 0);
    for _ in 0..n {
        counts[rng.below(n as u64) as usize] += 1;
    }
}

/// Every estimator here is a smooth function of the means of a few per-unit terms
/// (`terms[j * m + c]`: term `c` of unit `j`), so a resample is a weighted column mean
/// (one sequential pass, no gathering) followed by `finish`. Returns `finish` of the
/// plain means (the point estimate) and of the means over the first `half` units.
pub fn weighted_means(
    terms: &[f64],
    m: usize,
    counts: Option<&[u32]>,
    units: usize,
    out: &mut [f64],
) {
    out.iter_mut().for_each(|o| *o = 0.0);
    let mut total = 0.0;
    for (j, row) in terms.chunks_exact(m).take(units).enumerate() {
        let w = counts.map_or(1.0, |c| f64::from(c[j]));
        if w == 0.0 {
            continue;
        }
        total += w;
        for (o, t) in out.iter_mut().zip(row) {
            *o += w * t;
        }
    }
    out.iter_mut().for_each(|o| *o /= total);
}

/// Percentile intervals of `finish(means)` over `settings.bootstrap` resamples of the
/// `terms.len() / m` units (in parallel; `None` without bootstrap). `finish` writes
/// `components` values (NaN where undefined; those resamples are left out).
pub fn bootstrap_terms<F>(
    terms: &[f64],
    m: usize,
    components: usize,
    settings: &Settings,
    finish: F,
) -> Option<Vec<[f64; 2]>>
where
    F: Fn(&[f64], &mut Vec<f64>) + Sync,
{
    use rayon::prelude::*;
    let n = terms.len() / m.max(1);
    if settings.bootstrap == 0 || n == 0 {
        return None;
    }
    // Resamples in blocks: one pass over the terms serves BLOCK resamples, so the
    // terms are streamed from memory BLOCK times less often (large N is memory bound).
    const BLOCK: usize = 8;
    let total = settings.bootstrap;
    let draws: Vec<Vec<f64>> = (0..total.div_ceil(BLOCK))
        .into_par_iter()
        .flat_map_iter(|blk| {
            let ids: Vec<u64> = (blk * BLOCK..((blk + 1) * BLOCK).min(total))
                .map(|b| b as u64)
                .collect();
            let nb = ids.len();
            let mut counts = Vec::with_capacity(n);
            let mut weights = vec![0u32; n * nb];
            for (bi, &b) in ids.iter().enumerate() {
                resample_counts(settings.seed, b, n, &mut counts);
                for (j, &c) in counts.iter().enumerate() {
                    weights[j * nb + bi] = c;
                }
            }
            let mut acc = vec![0.0; nb * m];
            for (row, w) in terms.chunks_exact(m).zip(weights.chunks_exact(nb)) {
                for (a, &wi) in acc.chunks_exact_mut(m).zip(w) {
                    if wi == 0 {
                        continue;
                    }
                    let wf = f64::from(wi);
                    for (o, t) in a.iter_mut().zip(row) {
                        *o += wf * t;
                    }
                }
            }
            // Each resample has n draws in all.
            acc.chunks_exact(m)
                .map(|a| {
                    let means: Vec<f64> = a.iter().map(|v| v / n as f64).collect();
                    let mut out = Vec::with_capacity(components);
                    finish(&means, &mut out);
                    out
                })
                .collect::<Vec<_>>()
        })
        .collect();
    let alpha = 1.0 - settings.confidence;
    let mut column = Vec::with_capacity(draws.len());
    Some(
        (0..components)
            .map(|c| {
                column.clear();
                column.extend(
                    draws
                        .iter()
                        .filter_map(|d| d.get(c).copied())
                        .filter(|v| v.is_finite()),
                );
                column.sort_by(f64::total_cmp);
                [
                    quantile(&column, alpha / 2.0),
                    quantile(&column, 1.0 - alpha / 2.0),
                ]
            })
            .collect(),
    )
}

/// Quantile `p` of sorted values, linear between order statistics (Hyndman & Fan
/// type 7, numpy's default); NaN for no values.
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let h = (n - 1) as f64 * p.clamp(0.0, 1.0);
            let lo = h.floor() as usize;
            let hi = (lo + 1).min(n - 1);
            sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
        }
    }
}
