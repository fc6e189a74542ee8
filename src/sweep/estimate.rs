//! The work a whole sweep (or shard) is estimated to cost, from the per-model and
//! per-variant costs of [`crate::budget`], and the sweep budgets checked before a run.
//!
//! The estimate covers every variant: its probes are spread over the whole shard
//! (the first, middle and last variant and a hashed sample, so no period of alternating
//! values hides from them), each variant's own `sim.duration` and fixed `sim.dt` scale
//! its integration exactly, and the one-variant budget is checked at the design's worst
//! corner (longest duration, smallest fixed step, most segments).

use super::shard::Shard;
use super::spec::SweepSpec;
use crate::budget::{
    prepare_advice, prepare_seconds, run_seconds, show_seconds, typical_prepare_seconds,
    typical_run_seconds, MAX_WITHOUT_YES, PREPARE_BUDGET_S, RUN_ADVICE, RUN_BUDGET_S,
    SWEEP_BUDGET_S,
};
use crate::error::{Error, SimError, UsageError};
use crate::params::Params;
use crate::simulate::Prepared;

/// Variants probed (prepared) for a sweep's estimate, at most, and the preparation time
/// the probes may take together, s.
const PROBES: usize = 24;
const PROBE_BUDGET_S: f64 = 0.5;
/// Up to this many variants the estimate reads every variant's own duration, step and
/// segment count, and counts the deduplicated work; beyond, a sample of
/// [`SAMPLED_VARIANTS`] stands for them.
const EVERY_VARIANT: u64 = 200_000;
const SAMPLED_VARIANTS: u64 = 100_000;

/// What a sweep (or shard) is estimated to cost.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepEstimate {
    pub variants: u64,
    /// The largest `hoistway.segments` of the design.
    pub max_segments: u64,
    /// The bound of preparing the largest model of the design.
    pub prepare_s: f64,
    /// The bound of the longest integration of one variant: the largest of the probes'
    /// and of the design's worst corner.
    pub run_s: f64,
    /// The typical integration of a variant (the probes' mean).
    pub mean_run_s: f64,
    /// Every computed variant prepared and integrated at typical costs, copies free.
    pub total_s: f64,
}

/// The design's `[min, max]` of an axis `key`, if it is one.
fn axis_span(spec: &SweepSpec, key: &str) -> Option<[f64; 2]> {
    spec.design
        .axes()
        .iter()
        .find(|a| a.key == key)
        .map(|a| a.values.span())
}

/// The largest segment count any variant of the sweep has.
fn max_segments(spec: &SweepSpec) -> u64 {
    let base = u64::from(spec.base.hoistway.segments);
    axis_span(spec, "hoistway.segments").map_or(base, |s| s[1] as u64)
}

/// A hashed position in `0..len` (splitmix64): probes no period of the design aligns with.
fn hashed(i: u64, len: u64) -> u64 {
    let mut z = i.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    (z ^ (z >> 31)) % len.max(1)
}

/// One probed variant: its duration, step, integration bound and typical integration.
struct Probe {
    duration: f64,
    dt: f64,
    run_s: f64,
    typical_s: f64,
}

/// The probes of a shard: positions first, middle, last and hashed ones, prepared.
fn probes(
    spec: &SweepSpec,
    shard: Shard,
    variants: u64,
    count: usize,
) -> (Vec<Probe>, Vec<Params>) {
    let mut at = vec![0, variants / 2, variants.saturating_sub(1)];
    at.extend((0..count.saturating_sub(3) as u64).map(|i| hashed(i, variants)));
    at.truncate(count.max(1));
    at.sort_unstable();
    at.dedup();
    let mut out = Vec::new();
    let mut params = Vec::new();
    for i in at {
        let Some((vals, sc)) = spec.point(shard.id(i)) else {
            continue;
        };
        let Ok(p) = spec.params(&vals, sc) else {
            continue;
        };
        if let Ok(prep) = Prepared::new(&p) {
            out.push(Probe {
                duration: p.sim.duration,
                dt: prep.grid.dt,
                run_s: run_seconds(&prep),
                typical_s: typical_run_seconds(&prep),
            });
            params.push(p);
        }
    }
    (out, params)
}

/// The longest integration a variant of the design can have: the most expensive probe
/// moved to the design's longest `sim.duration`, smallest fixed `sim.dt` and most
/// segments (prepared where it can be, else scaled).
fn worst_corner(spec: &SweepSpec, probes: &[Probe], params: &[Params]) -> f64 {
    let Some((i, worst)) = probes
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.run_s.total_cmp(&b.1.run_s))
    else {
        return 0.0;
    };
    let mut p = params[i];
    let duration = axis_span(spec, "sim.duration").map(|s| s[1]);
    let dt = axis_span(spec, "sim.dt").map(|s| s[0]);
    if let Some(d) = duration {
        let _ = p.set_f64("sim.duration", d);
    }
    if let Some(d) = dt {
        let _ = p.set_f64("sim.dt", d);
    }
    if let Some(n) = axis_span(spec, "hoistway.segments").map(|s| s[1]) {
        let _ = p.set_f64("hoistway.segments", n);
    }
    let scaled = worst.run_s
        * duration.map_or(1.0, |d| d / worst.duration).max(1.0)
        * dt.map_or(1.0, |d| worst.dt / d).max(1.0);
    match Prepared::new(&p) {
        Ok(prep) => run_seconds(&prep).max(worst.run_s),
        Err(_) => scaled,
    }
}

/// The index of axis `key` among the design's keys.
fn key_index(spec: &SweepSpec, key: &str) -> Option<usize> {
    spec.design.keys().iter().position(|k| *k == key)
}

/// Σ over the shard's variants (all of them, or a sample scaled up) of each one's
/// preparation and integration: its own duration and fixed step scale the probes' mean
/// cost per simulated second.
fn total_over_variants(spec: &SweepSpec, shard: Shard, variants: u64, probes: &[Probe]) -> f64 {
    let n = probes.len().max(1) as f64;
    let per_s = probes.iter().map(|p| p.typical_s / p.duration).sum::<f64>() / n;
    let per_s_dt = probes
        .iter()
        .map(|p| p.typical_s / p.duration * p.dt)
        .sum::<f64>()
        / n;
    let (kd, kt, ks) = (
        key_index(spec, "sim.duration"),
        key_index(spec, "sim.dt"),
        key_index(spec, "hoistway.segments"),
    );
    let base = &spec.base;
    let cost = |vals: &[f64]| {
        let duration = kd.map_or(base.sim.duration, |k| vals[k]);
        let run = match kt {
            Some(k) => duration * per_s_dt / vals[k],
            None => duration * per_s,
        };
        let segments = ks.map_or(u64::from(base.hoistway.segments), |k| vals[k] as u64);
        typical_prepare_seconds(segments) + run
    };
    if kd.is_none() && kt.is_none() && ks.is_none() {
        return variants as f64 * cost(&[]);
    }
    let (picks, scale) = if variants <= EVERY_VARIANT {
        (variants, 1.0)
    } else {
        (SAMPLED_VARIANTS, variants as f64 / SAMPLED_VARIANTS as f64)
    };
    let mut sum = 0.0;
    for j in 0..picks {
        let i = if scale > 1.0 { hashed(j, variants) } else { j };
        if let Some((vals, _)) = spec.point(shard.id(i)) {
            sum += cost(&vals);
        }
    }
    sum * scale
}

/// Estimates a sweep's cost (see the module's docs); `dedupe`: identical variants are
/// integrated once (counted when the shard is small enough to count).
pub fn estimate_sweep(spec: &SweepSpec, shard: Option<Shard>, dedupe: bool) -> SweepEstimate {
    let shard_of = Shard::of(shard);
    let variants = shard_of.len(spec.len());
    let max_segments = max_segments(spec);
    let prepare_s = prepare_seconds(max_segments);
    let mut e = SweepEstimate {
        variants,
        max_segments,
        prepare_s,
        run_s: 0.0,
        mean_run_s: 0.0,
        total_s: variants as f64 * prepare_s,
    };
    if variants == 0 || prepare_s > PREPARE_BUDGET_S {
        return e;
    }
    let count = ((PROBE_BUDGET_S / prepare_s) as usize).clamp(1, PROBES);
    let (probes, params) = probes(spec, shard_of, variants, count);
    if probes.is_empty() {
        return e;
    }
    e.run_s = worst_corner(spec, &probes, &params)
        .max(probes.iter().map(|p| p.run_s).fold(0.0, f64::max));
    e.mean_run_s = probes.iter().map(|p| p.typical_s).sum::<f64>() / probes.len() as f64;
    let total = total_over_variants(spec, shard_of, variants, &probes);
    let computed = if dedupe {
        crate::sweep::dedupe::count(spec, shard, EVERY_VARIANT)
            .map_or(1.0, |(c, k)| c as f64 / (c + k).max(1) as f64)
    } else {
        1.0
    };
    e.total_s = total * computed;
    e
}

/// Refuses a sweep of more than [`MAX_WITHOUT_YES`] variants (without `--yes`).
pub fn check_sweep_size(total: u64) -> Result<(), Error> {
    if total > MAX_WITHOUT_YES {
        return Err(UsageError::Needs {
            flag: "--yes".into(),
            needs: format!(
                "is needed for a sweep of {total} variants (more than {MAX_WITHOUT_YES}); pass it to run the sweep anyway"
            ),
        }
        .into());
    }
    Ok(())
}

/// Refuses a sweep over any budget (without `--yes`).
pub fn check_sweep(
    spec: &SweepSpec,
    shard: Option<Shard>,
    dedupe: bool,
) -> Result<SweepEstimate, Error> {
    let e = estimate_sweep(spec, shard, dedupe);
    if e.prepare_s > PREPARE_BUDGET_S {
        return Err(SimError::OverBudget {
            what: format!(
                "preparing one model with hoistway.segments = {} ({} DOFs)",
                e.max_segments,
                4 * e.max_segments + 6
            ),
            estimate: show_seconds(e.prepare_s),
            budget: show_seconds(PREPARE_BUDGET_S),
            advice: prepare_advice(),
        }
        .into());
    }
    if e.run_s > RUN_BUDGET_S {
        return Err(SimError::OverBudget {
            what: "integrating one variant (the design's longest)".into(),
            estimate: show_seconds(e.run_s),
            budget: show_seconds(RUN_BUDGET_S),
            advice: RUN_ADVICE.into(),
        }
        .into());
    }
    if e.total_s > SWEEP_BUDGET_S {
        return Err(SimError::OverBudget {
            what: format!(
                "the sweep ({} variants, {} each on average)",
                e.variants,
                show_seconds(e.total_s / e.variants.max(1) as f64)
            ),
            estimate: format!("{} of CPU time", show_seconds(e.total_s)),
            budget: show_seconds(SWEEP_BUDGET_S),
            advice: "use fewer variants, shard it (--shard K/N: the budget is per shard), or set sim.f_cut / shorten sim.duration".into(),
        }
        .into());
    }
    Ok(e)
}
