//! Axis and method validation, point counts: why a set of axes and a method do not
//! make a design, said with the axis and the value.

use std::collections::HashMap;

use super::axis::{Axis, AxisValues, Spacing};
use super::dist::{truncated_normal, Distribution};
use super::error::DesignError;
use super::fast::FastPlan;
use super::ff::FfPlan;
use super::finite_diff::check_step;
use super::groups::Groups;
use super::method::{
    Method, MAX_LHS_CELLS, MAX_MORRIS_OPTIMISE_WORK, MAX_MORRIS_POINTS, MAX_SALTELLI_FACTORS,
    MAX_SOBOL_AXES, MAX_SOBOL_COUNT,
};

/// Validate axes for a method without generating anything.
pub fn validate(axes: &[Axis], method: &Method) -> Result<(), DesignError> {
    point_count(axes, method).map(|_| ())
}

/// Number of points without generating them.
pub fn point_count(axes: &[Axis], method: &Method) -> Result<u64, DesignError> {
    point_count_grouped(axes, method, None)
}

/// Number of points of a design whose factors may be grouped (Saltelli, Morris only).
pub(super) fn point_count_grouped(
    axes: &[Axis],
    method: &Method,
    groups: Option<&Groups>,
) -> Result<u64, DesignError> {
    check_axes(axes, method, groups)?;
    // What a Saltelli base point or a Morris step moves: a factor, or a group.
    let units = groups.map_or(axes.len(), Groups::count);
    match *method {
        Method::Grid => grid_count(axes),
        Method::Lhs { count, .. } => {
            let count = nonzero_count(count, method)?;
            let dims = axes.len() as u64;
            if count.saturating_mul(dims) > MAX_LHS_CELLS {
                return Err(DesignError::CountTooLarge {
                    method: method.name(),
                    count,
                    axes: axes.len(),
                    max: MAX_LHS_CELLS / dims,
                });
            }
            // The permutation table: one u32 per point and axis.
            within_memory(
                method.name(),
                || format!("the permutation table of count = {count} x {dims} axes"),
                count * dims * 4,
                "lower count, or use method = \"sobol\" (no table)",
            )?;
            Ok(count)
        }
        Method::Sobol { count, .. } => {
            let count = nonzero_count(count, method)?;
            if let Some(axis) = axes.get(MAX_SOBOL_AXES) {
                return Err(DesignError::TooManySobolAxes {
                    key: axis.key.clone(),
                    dimension: MAX_SOBOL_AXES + 1,
                    max: MAX_SOBOL_AXES,
                });
            }
            if count > MAX_SOBOL_COUNT {
                return Err(DesignError::CountTooLarge {
                    method: method.name(),
                    count,
                    axes: axes.len(),
                    max: MAX_SOBOL_COUNT,
                });
            }
            Ok(count)
        }
        Method::Saltelli {
            count,
            second_order,
            ..
        } => {
            let k = axes.len();
            if k < 2 {
                return Err(DesignError::TooFewFactors {
                    method: method.name(),
                    found: k,
                });
            }
            if 2 * k > MAX_SOBOL_AXES {
                return Err(DesignError::TooManySaltelliFactors {
                    found: k,
                    dimension: 2 * k,
                    max_dims: MAX_SOBOL_AXES,
                    max: MAX_SALTELLI_FACTORS,
                });
            }
            let count = nonzero_count(count, method)?;
            let rows = saltelli_rows(units, second_order) as u64;
            let max = MAX_SOBOL_COUNT.min(u64::MAX / rows);
            if count > max {
                return Err(DesignError::CountTooLarge {
                    method: method.name(),
                    count,
                    axes: k,
                    max,
                });
            }
            Ok(count * rows)
        }
        Method::Morris {
            trajectories,
            levels,
            candidates,
            ..
        } => morris_count(axes, method, units, trajectories, levels, candidates),
        Method::Fast {
            n,
            m,
            resamples,
            seed,
        } => {
            let factors = two_factors(axes, method)?;
            let plan = FastPlan {
                n,
                m,
                factors,
                resamples,
                seed,
            };
            plan.validate()?;
            Ok(plan.rows() as u64)
        }
        Method::FiniteDiff { count, step, .. } => {
            let k = two_factors(axes, method)?;
            check_step(step)?;
            let count = nonzero_count(count, method)?;
            if let Some(axis) = axes.get(MAX_SOBOL_AXES) {
                return Err(DesignError::TooManySobolAxes {
                    key: axis.key.clone(),
                    dimension: MAX_SOBOL_AXES + 1,
                    max: MAX_SOBOL_AXES,
                });
            }
            let per = k as u64 + 1;
            let max = MAX_SOBOL_COUNT.min(MAX_FINITE_DIFF_POINTS / per);
            if count > max {
                return Err(DesignError::CountTooLarge {
                    method: method.name(),
                    count,
                    axes: k,
                    max,
                });
            }
            Ok(count * per)
        }
        Method::Ff => {
            let k = two_factors(axes, method)?;
            Ok(FfPlan::new(k)?.rows() as u64)
        }
    }
}

/// Unique, non-empty keys, each axis valid for `method`, and groups only where they apply.
fn check_axes(axes: &[Axis], method: &Method, groups: Option<&Groups>) -> Result<(), DesignError> {
    if axes.is_empty() {
        return Err(DesignError::NoAxes);
    }
    let mut seen: HashMap<&str, usize> = HashMap::with_capacity(axes.len());
    for (index, axis) in axes.iter().enumerate() {
        if axis.key.trim().is_empty() {
            return Err(DesignError::EmptyKey { index });
        }
        if let Some(&first) = seen.get(axis.key.as_str()) {
            return Err(DesignError::DuplicateKey {
                key: axis.key.clone(),
                first,
                second: index,
            });
        }
        seen.insert(&axis.key, index);
        validate_axis(axis, method)?;
    }
    if let Some(g) = groups {
        if !matches!(method, Method::Saltelli { .. } | Method::Morris { .. }) {
            return Err(DesignError::GroupsNotSupported {
                key: axes[0].key.clone(),
                method: method.name(),
            });
        }
        if g.factors() != axes.len() || g.count() < 2 {
            return Err(super::sampler_error::SamplerError::parameter(
                "groups",
                "groups",
                g.count(),
                format!(
                    "give {} axes at least 2 groups between them (one group has all the variance)",
                    axes.len()
                ),
            )
            .into());
        }
    }
    Ok(())
}

/// Points of a Morris design of `units` factors (or groups) per step.
fn morris_count(
    axes: &[Axis],
    method: &Method,
    units: usize,
    trajectories: usize,
    levels: usize,
    candidates: Option<usize>,
) -> Result<u64, DesignError> {
    let k = axes.len();
    if k < 2 {
        return Err(DesignError::TooFewFactors {
            method: method.name(),
            found: k,
        });
    }
    if levels < 2 {
        return Err(DesignError::MorrisLevels { levels });
    }
    if trajectories < 2 {
        return Err(DesignError::MorrisTrajectories { trajectories });
    }
    let per = units as u64 + 1;
    let max = MAX_MORRIS_POINTS / per;
    if trajectories as u64 > max {
        return Err(DesignError::MorrisTooManyTrajectories {
            trajectories: trajectories as u64,
            axes: k,
            max,
        });
    }
    // Each trajectory held: start levels, directions, order and ranks per factor.
    let each = 25 * k as u64 + 128;
    within_memory(
        method.name(),
        || format!("the list of trajectories = {trajectories} over {k} factors"),
        (trajectories as u64).saturating_mul(each),
        "lower trajectories",
    )?;
    if let Some(m) = candidates {
        if m < trajectories {
            return Err(DesignError::MorrisCandidates {
                candidates: m,
                trajectories,
            });
        }
        let pairs = (m as u128) * (m as u128 - 1) / 2;
        let work = pairs * u128::from(per * per) * k as u128;
        if work > u128::from(MAX_MORRIS_OPTIMISE_WORK) {
            return Err(DesignError::MorrisOptimiseTooLarge {
                candidates: m,
                factors: k,
                work: u64::try_from(work).unwrap_or(u64::MAX),
                max: MAX_MORRIS_OPTIMISE_WORK,
            });
        }
        // Every candidate's points and the m x m table of their distances.
        let m64 = m as u64;
        let bytes = m64
            .saturating_mul(per * k as u64 * 8 + 24 + each)
            .saturating_add(m64.saturating_mul(m64).saturating_mul(8));
        within_memory(
            method.name(),
            || format!("choosing among optimise = {m} candidates (their m x m distances)"),
            bytes,
            "lower optimise (SALib's optimal trajectories choose among a few hundred to a few thousand)",
        )?;
    }
    Ok(trajectories as u64 * per)
}

/// Refuses a design whose table of `bytes` is over [`crate::budget::memory_budget`].
fn within_memory(
    method: &'static str,
    what: impl FnOnce() -> String,
    bytes: u64,
    advice: &str,
) -> Result<(), DesignError> {
    let budget = crate::budget::memory_budget();
    if bytes <= budget {
        return Ok(());
    }
    Err(DesignError::OverMemory {
        method,
        what: what(),
        needed: crate::budget::show_bytes(bytes as f64),
        budget: crate::budget::show_bytes(budget as f64),
        advice: advice.to_string(),
    })
}

/// Most points of a finite-difference design.
const MAX_FINITE_DIFF_POINTS: u64 = 1 << 40;

/// The factor count of a sensitivity design, at least 2.
fn two_factors(axes: &[Axis], method: &Method) -> Result<usize, DesignError> {
    if axes.len() < 2 {
        return Err(DesignError::TooFewFactors {
            method: method.name(),
            found: axes.len(),
        });
    }
    Ok(axes.len())
}

/// Points per Saltelli base point: `k + 2`, or `2k + 2` with second order.
pub(super) fn saltelli_rows(k: usize, second_order: bool) -> usize {
    if second_order {
        2 * k + 2
    } else {
        k + 2
    }
}

pub(super) fn nonzero_count(count: usize, method: &Method) -> Result<u64, DesignError> {
    if count == 0 {
        return Err(DesignError::ZeroCount {
            method: method.name(),
        });
    }
    // usize is at most 64 bits on every Rust target.
    Ok(count as u64)
}

pub(super) fn validate_axis(axis: &Axis, method: &Method) -> Result<(), DesignError> {
    let grid = matches!(method, Method::Grid);
    let morris = matches!(method, Method::Morris { .. });
    let key = || axis.key.clone();
    match &axis.values {
        AxisValues::Dist(dist) => {
            if grid {
                return Err(DesignError::DistOnGrid {
                    key: key(),
                    dist: dist.name(),
                });
            }
            validate_dist(&axis.key, dist)?;
            if morris && !dist.is_bounded() {
                return Err(DesignError::MorrisUnbounded {
                    key: key(),
                    dist: dist.name(),
                });
            }
            if matches!(method, Method::Ff) && !dist.is_bounded() {
                return Err(DesignError::FfUnbounded {
                    key: key(),
                    dist: dist.name(),
                });
            }
        }
        AxisValues::List(values) => {
            if values.is_empty() {
                return Err(DesignError::EmptyList { key: key() });
            }
            if let Some((i, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(DesignError::NonFinite {
                    key: key(),
                    field: format!("list entry #{i}"),
                    value,
                });
            }
            // Sort indices rather than values so the error can name both entries.
            let mut order: Vec<usize> = (0..values.len()).collect();
            order.sort_by(|&a, &b| values[a].total_cmp(&values[b]).then(a.cmp(&b)));
            if let Some(pair) = order.windows(2).find(|w| values[w[0]] == values[w[1]]) {
                let (first, second) = (pair[0].min(pair[1]), pair[0].max(pair[1]));
                return Err(DesignError::DuplicateListValue {
                    key: key(),
                    value: values[first],
                    first,
                    second,
                });
            }
        }
        &AxisValues::Range {
            min,
            max,
            steps,
            spacing,
        } => {
            for (field, value) in [("min", min), ("max", max)] {
                if !value.is_finite() {
                    return Err(DesignError::NonFinite {
                        key: key(),
                        field: field.to_string(),
                        value,
                    });
                }
            }
            if min > max {
                return Err(DesignError::InvertedRange {
                    key: key(),
                    min,
                    max,
                });
            }
            if !(max - min).is_finite() {
                return Err(DesignError::SpanOverflow {
                    key: key(),
                    min,
                    max,
                });
            }
            if spacing == Spacing::Log && min <= 0.0 {
                return Err(DesignError::LogNonPositive { key: key(), min });
            }
            if grid {
                match steps {
                    0 => return Err(DesignError::ZeroSteps { key: key() }),
                    1 if min != max => {
                        return Err(DesignError::SingleStepSpan {
                            key: key(),
                            min,
                            max,
                        })
                    }
                    s if s > 1 && min == max => {
                        return Err(DesignError::DegenerateRange {
                            key: key(),
                            value: min,
                            steps,
                        })
                    }
                    _ => {}
                }
            }
        }
    }
    Ok(())
}

/// Least share of its tail's CDF value a truncated normal / lognormal may keep
/// between its bounds (below it the inverse CDF has no digits left to resolve the
/// interval; bounds beyond ~38 sd underflow to no mass at all).
pub(super) const MIN_TRUNCATED_MASS: f64 = 1e-9;

pub(super) fn validate_dist(key: &str, dist: &Distribution) -> Result<(), DesignError> {
    let name = dist.name();
    let bad = |field: &'static str, value: f64, valid: &'static str| DesignError::DistParam {
        key: key.to_string(),
        dist: name,
        field,
        value,
        valid,
    };
    let finite = |field: &'static str, value: f64| {
        if value.is_finite() {
            Ok(())
        } else {
            Err(bad(field, value, "it must be a finite number"))
        }
    };
    let bounds = |min: Option<f64>, max: Option<f64>| -> Result<(), DesignError> {
        if let Some(v) = min {
            finite("min", v)?;
        }
        if let Some(v) = max {
            finite("max", v)?;
        }
        if let (Some(lo), Some(hi)) = (min, max) {
            if lo >= hi {
                return Err(bad("min", lo, "the truncation needs min < max"));
            }
        }
        Ok(())
    };
    match *dist {
        Distribution::Normal { mean, sd, min, max } => {
            finite("mean", mean)?;
            finite("sd", sd)?;
            if sd <= 0.0 {
                return Err(bad("sd", sd, "the standard deviation must be > 0"));
            }
            bounds(min, max)?;
        }
        Distribution::LogNormal {
            median,
            sigma,
            min,
            max,
        } => {
            finite("median", median)?;
            finite("sigma", sigma)?;
            if median <= 0.0 {
                return Err(bad("median", median, "a lognormal median must be > 0"));
            }
            if sigma <= 0.0 {
                return Err(bad(
                    "sigma",
                    sigma,
                    "sigma (standard deviation of ln x) must be > 0",
                ));
            }
            bounds(min, max)?;
            if let Some(lo) = min.filter(|&lo| lo < 0.0) {
                return Err(bad("min", lo, "a lognormal is positive: use min >= 0"));
            }
        }
        Distribution::Triangular { min, mode, max } => {
            finite("min", min)?;
            finite("mode", mode)?;
            finite("max", max)?;
            if min >= max {
                return Err(bad("min", min, "a triangular distribution needs min < max"));
            }
            if !(min..=max).contains(&mode) {
                return Err(bad("mode", mode, "the mode must lie in [min, max]"));
            }
        }
    }
    if let Some((_, mass)) = truncated_normal(dist) {
        if mass < MIN_TRUNCATED_MASS {
            let (field, value) = match *dist {
                Distribution::Normal { min, max, .. }
                | Distribution::LogNormal { min, max, .. } => min
                    .map(|v| ("min", v))
                    .or(max.map(|v| ("max", v)))
                    .unwrap_or(("min", f64::NAN)),
                Distribution::Triangular { min, .. } => ("min", min),
            };
            return Err(bad(
                field,
                value,
                "the truncation bounds keep too little of the distribution to sample (bounds beyond ~38 sd, or closer than 1e-9 of the tail's mass); move them towards the centre",
            ));
        }
    }
    Ok(())
}

/// Values per axis on a grid.
pub(super) fn grid_len(values: &AxisValues) -> u64 {
    match values {
        AxisValues::List(v) => v.len() as u64,
        AxisValues::Range { steps, .. } => *steps as u64,
        // Rejected for grids by validation.
        AxisValues::Dist(_) => 0,
    }
}

pub(super) fn grid_count(axes: &[Axis]) -> Result<u64, DesignError> {
    axes.iter().try_fold(1u64, |so_far, axis| {
        let len = grid_len(&axis.values);
        so_far
            .checked_mul(len)
            .ok_or_else(|| DesignError::GridTooLarge {
                key: axis.key.clone(),
                so_far,
                len,
            })
    })
}
