//! Design of experiments for sweeps: turns sweep axes into design points by
//! full-factorial grid, Latin hypercube (LHS) or Owen-scrambled Sobol sampling.
//! Owns axis validation, point counts and random access to point `id` for sharding.
//!
//! # Conventions
//!
//! * **Grid order** is row-major: the *last* axis varies fastest, exactly like
//!   nested `for` loops written in axis order. Grid ends are exact: the first
//!   value of a range is `min` and the last is `max`, bit for bit.
//! * **Constant ranges**: a grid range with `steps == 1` is allowed only when
//!   `min == max` (one value); `steps == 1` with `min != max` is rejected because
//!   it is unclear which end was meant. `min == max` with `steps > 1` is rejected
//!   (it would repeat one value). For LHS/Sobol `steps` is ignored and
//!   `min == max` is a constant axis.
//! * **List axes with LHS/Sobol** are sampled as categoricals: the unit
//!   coordinate `u` in `[0, 1)` picks entry `floor(u * len)`, so every entry is
//!   equally likely and LHS keeps each entry's share within one point of
//!   `count / len`. List values must be finite and distinct.
//! * **Sobol** uses Joe & Kuo direction numbers (new-joe-kuo-6.21201, Gray-code
//!   order, at most [`MAX_SOBOL_AXES`] axes and [`MAX_SOBOL_COUNT`] points) with a
//!   seeded nested-uniform (Owen) scramble. Point `i` is the `i`-th point of the
//!   scrambled sequence and **no point is skipped**: scrambling moves the origin
//!   away from 0, and skipping would break the net property of the first `2^k`
//!   points.
//! * **LHS** uses one Fisher-Yates permutation per axis, precomputed in
//!   [`Design::new`] as `u32` (memory `4 * count * axes` bytes, capped at
//!   [`MAX_LHS_CELLS`] entries, i.e. 640 MiB: 1e7 points with 16 axes), and a
//!   random offset inside each stratum that is hashed from `(seed, axis, id)`.
//! * **Randomness** is hand-written SplitMix64 (Steele, Lea & Flood 2014) so the
//!   same seed gives byte-identical unit points on every platform and release;
//!   linear and list values are exact IEEE arithmetic on them, log values also
//!   depend on the platform's `ln`/`exp` (last-bit differences are possible).
//! * Unit coordinates map to `[min, max]` linearly, or uniformly in `ln` space
//!   for [`Spacing::Log`]; results are clamped to `[min, max]` so rounding can
//!   never step outside the range.

use std::collections::HashMap;

/// How a [`AxisValues::Range`] is spread between its ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spacing {
    /// Equal differences between neighbours.
    Linear,
    /// Equal ratios between neighbours (uniform in `ln`); needs `min > 0`.
    Log,
}

/// The values an axis takes.
#[derive(Debug, Clone, PartialEq)]
pub enum AxisValues {
    /// Explicit values, used as given (order kept). For LHS/Sobol: a categorical.
    List(Vec<f64>),
    /// For Grid: `steps` points including both ends. For LHS/Sobol: the
    /// continuous interval `[min, max]` (`steps` ignored, may be 0).
    Range {
        min: f64,
        max: f64,
        steps: usize,
        spacing: Spacing,
    },
}

/// One swept parameter: its key (e.g. `"rope.stiffness"`) and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub key: String,
    pub values: AxisValues,
}

impl Axis {
    /// Axis with explicit values.
    pub fn list(key: impl Into<String>, values: Vec<f64>) -> Axis {
        Axis {
            key: key.into(),
            values: AxisValues::List(values),
        }
    }

    /// Axis over `[min, max]`.
    pub fn range(
        key: impl Into<String>,
        min: f64,
        max: f64,
        steps: usize,
        spacing: Spacing,
    ) -> Axis {
        Axis {
            key: key.into(),
            values: AxisValues::Range {
                min,
                max,
                steps,
                spacing,
            },
        }
    }
}

/// How the axes are combined into points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Full factorial, last axis fastest.
    Grid,
    /// Latin hypercube with `count` strata per axis.
    Lhs { count: usize, seed: u64 },
    /// Owen-scrambled Sobol sequence, first `count` points.
    Sobol { count: usize, seed: u64 },
}

impl Method {
    fn name(&self) -> &'static str {
        match self {
            Method::Grid => "grid",
            Method::Lhs { .. } => "lhs",
            Method::Sobol { .. } => "sobol",
        }
    }
}

/// Most axes a Sobol design may have (size of the embedded direction table).
pub const MAX_SOBOL_AXES: usize = 1 + JOE_KUO.len();
/// Most points a Sobol design may have (the sequence is 32-bit).
pub const MAX_SOBOL_COUNT: u64 = 1 << 32;
/// Most `count * axes` entries of the precomputed LHS permutation table
/// (`u32` each: 640 MiB), i.e. 1e7 points with 16 axes.
pub const MAX_LHS_CELLS: u64 = 160_000_000;

/// Why a set of axes and a method do not make a design.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DesignError {
    #[error("the design has no axes; add at least one axis to sweep")]
    NoAxes,
    #[error("axis #{index} has an empty key; every axis needs a non-empty, unique key")]
    EmptyKey { index: usize },
    #[error(
        "axis `{key}` is defined twice (axes #{first} and #{second}); axis keys must be unique"
    )]
    DuplicateKey {
        key: String,
        first: usize,
        second: usize,
    },
    #[error("axis `{key}`: the value list is empty; give at least one value")]
    EmptyList { key: String },
    #[error(
        "axis `{key}`: {field} is {value}; values must be finite numbers (not NaN or infinite)"
    )]
    NonFinite {
        key: String,
        field: String,
        value: f64,
    },
    #[error(
        "axis `{key}`: value {value} is listed twice (entries #{first} and #{second}); list values must be distinct"
    )]
    DuplicateListValue {
        key: String,
        value: f64,
        first: usize,
        second: usize,
    },
    #[error("axis `{key}`: range is inverted (min {min} > max {max}); use min <= max")]
    InvertedRange { key: String, min: f64, max: f64 },
    #[error("axis `{key}`: max - min ({max} - {min}) overflows f64; use a narrower range")]
    SpanOverflow { key: String, min: f64, max: f64 },
    #[error(
        "axis `{key}`: log spacing needs min > 0, got min = {min}; use a positive min or linear spacing"
    )]
    LogNonPositive { key: String, min: f64 },
    #[error(
        "axis `{key}`: steps = 0; a grid range needs steps >= 2 (or steps = 1 with min == max)"
    )]
    ZeroSteps { key: String },
    #[error(
        "axis `{key}`: steps = 1 but min ({min}) != max ({max}); use steps >= 2 to span the range, or min == max for a single value"
    )]
    SingleStepSpan { key: String, min: f64, max: f64 },
    #[error(
        "axis `{key}`: min == max == {value} with steps = {steps} repeats one value; use steps = 1 or widen the range"
    )]
    DegenerateRange {
        key: String,
        value: f64,
        steps: usize,
    },
    #[error("{method}: count = 0; count must be at least 1")]
    ZeroCount { method: &'static str },
    #[error(
        "{method}: count = {count} is too large for {axes} axes; at most {max} points are supported"
    )]
    CountTooLarge {
        method: &'static str,
        count: u64,
        axes: usize,
        max: u64,
    },
    #[error(
        "grid: the point count overflows u64 at axis `{key}` ({so_far} points so far x {len} values); use fewer steps or axes"
    )]
    GridTooLarge { key: String, so_far: u64, len: u64 },
    #[error(
        "sobol: axis `{key}` would be dimension {dimension}, but at most {max} axes are supported; use lhs or fewer axes"
    )]
    TooManySobolAxes {
        key: String,
        dimension: usize,
        max: usize,
    },
    #[error("lhs: cannot allocate the permutation table ({cells} entries); use a smaller count")]
    Allocation { cells: u64 },
}

/// Validate axes for a method without generating anything.
pub fn validate(axes: &[Axis], method: &Method) -> Result<(), DesignError> {
    point_count(axes, method).map(|_| ())
}

/// Number of points without generating them.
pub fn point_count(axes: &[Axis], method: &Method) -> Result<u64, DesignError> {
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
        validate_axis(axis, matches!(method, Method::Grid))?;
    }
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
    }
}

fn nonzero_count(count: usize, method: &Method) -> Result<u64, DesignError> {
    if count == 0 {
        return Err(DesignError::ZeroCount {
            method: method.name(),
        });
    }
    // usize is at most 64 bits on every Rust target.
    Ok(count as u64)
}

fn validate_axis(axis: &Axis, grid: bool) -> Result<(), DesignError> {
    let key = || axis.key.clone();
    match &axis.values {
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

/// Values per axis on a grid.
fn grid_len(values: &AxisValues) -> u64 {
    match values {
        AxisValues::List(v) => v.len() as u64,
        AxisValues::Range { steps, .. } => *steps as u64,
    }
}

fn grid_count(axes: &[Axis]) -> Result<u64, DesignError> {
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

/// A validated design that hands out points by id.
#[derive(Debug, Clone)]
pub struct Design {
    axes: Vec<Axis>,
    method: Method,
    len: u64,
    sampler: Sampler,
}

#[derive(Debug, Clone)]
enum Sampler {
    Grid {
        lens: Vec<u64>,
    },
    Lhs {
        seed: u64,
        /// Stratum of point `id` on axis `d` is `perms[d * len + id]`.
        perms: Vec<u32>,
    },
    Sobol {
        dirs: Vec<[u32; 32]>,
        /// Per-axis scramble keys derived from the seed.
        keys: Vec<u64>,
    },
}

impl Design {
    /// Validate and precompute (LHS permutations, Sobol direction numbers).
    pub fn new(axes: Vec<Axis>, method: Method) -> Result<Design, DesignError> {
        let len = point_count(&axes, &method)?;
        let sampler = match method {
            Method::Grid => Sampler::Grid {
                lens: axes.iter().map(|a| grid_len(&a.values)).collect(),
            },
            Method::Lhs { seed, .. } => Sampler::Lhs {
                seed,
                perms: lhs_permutations(seed, len, axes.len())?,
            },
            Method::Sobol { seed, .. } => {
                let mut dirs = Vec::with_capacity(axes.len());
                for (d, axis) in axes.iter().enumerate() {
                    dirs.push(direction_numbers(d).ok_or_else(|| {
                        DesignError::TooManySobolAxes {
                            key: axis.key.clone(),
                            dimension: d + 1,
                            max: MAX_SOBOL_AXES,
                        }
                    })?);
                }
                let keys = (0..axes.len() as u64)
                    .map(|d| hash(&[DOMAIN_SOBOL, seed, d]))
                    .collect();
                Sampler::Sobol { dirs, keys }
            }
        };
        Ok(Design {
            axes,
            method,
            len,
            sampler,
        })
    }

    /// Number of points.
    pub fn len(&self) -> u64 {
        self.len
    }

    /// True when there are no points (never, for a validated design).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Axis keys in axis order (the order of values in every point).
    pub fn keys(&self) -> Vec<&str> {
        self.axes.iter().map(|a| a.key.as_str()).collect()
    }

    /// The axes as given.
    pub fn axes(&self) -> &[Axis] {
        &self.axes
    }

    /// The method as given.
    pub fn method(&self) -> &Method {
        &self.method
    }

    /// Point `id` (0-based): one value per axis, in axis order; `None` if
    /// `id >= len`. O(axes) for Grid and LHS, O(axes * 32) for Sobol.
    pub fn point(&self, id: u64) -> Option<Vec<f64>> {
        if id >= self.len {
            return None;
        }
        if let Sampler::Grid { lens } = &self.sampler {
            let mut point = vec![0.0; self.axes.len()];
            let mut rest = id;
            // Last axis fastest: peel mixed-radix digits from the back.
            for ((slot, axis), &len) in point.iter_mut().zip(&self.axes).zip(lens).rev() {
                *slot = grid_value(&axis.values, rest % len, len);
                rest /= len;
            }
            return Some(point);
        }
        let unit = self.unit_point(id)?;
        Some(
            unit.iter()
                .zip(&self.axes)
                .map(|(&u, axis)| map_unit(&axis.values, u))
                .collect(),
        )
    }

    /// LHS/Sobol coordinates in `[0, 1)` before mapping onto the axes.
    fn unit_point(&self, id: u64) -> Option<Vec<f64>> {
        if id >= self.len {
            return None;
        }
        match &self.sampler {
            Sampler::Grid { .. } => None,
            Sampler::Lhs { seed, perms } => {
                let n = self.len;
                let mut out = Vec::with_capacity(self.axes.len());
                for d in 0..self.axes.len() as u64 {
                    let cell = usize::try_from(d * n + id).ok()?;
                    let stratum = f64::from(*perms.get(cell)?);
                    let offset = unit_f64(hash(&[DOMAIN_LHS_OFFSET, *seed, d, id]));
                    out.push(in_stratum(stratum, offset, n as f64));
                }
                Some(out)
            }
            Sampler::Sobol { dirs, keys } => {
                let index = u32::try_from(id).ok()?;
                Some(
                    dirs.iter()
                        .zip(keys)
                        .map(|(dir, &key)| unit_f64(owen_scramble(sobol_u32(dir, index), key)))
                        .collect(),
                )
            }
        }
    }
}

/// `(stratum + offset) / n`, kept inside `[stratum/n, (stratum+1)/n)` as
/// computed in f64, which rounding of the sum could otherwise leave.
fn in_stratum(stratum: f64, offset: f64, n: f64) -> f64 {
    let lo = stratum / n;
    let hi = (stratum + 1.0) / n;
    let u = (stratum + offset) / n;
    if u >= hi {
        // hi > 0, so the next float down is its bit pattern minus one.
        f64::from_bits(hi.to_bits() - 1).max(lo)
    } else {
        u.max(lo)
    }
}

/// Clamp without `f64::clamp`, which panics on bad bounds.
fn clamp(v: f64, min: f64, max: f64) -> f64 {
    v.max(min).min(max)
}

/// Value `i` of `len` on a grid axis (`len >= 1`, `i < len`).
fn grid_value(values: &AxisValues, i: u64, len: u64) -> f64 {
    match values {
        // NaN only for an out-of-range index, which `Design::point` never passes.
        AxisValues::List(v) => usize::try_from(i)
            .ok()
            .and_then(|i| v.get(i))
            .copied()
            .unwrap_or(f64::NAN),
        &AxisValues::Range {
            min, max, spacing, ..
        } => {
            // Ends are set, not computed, so they are exact.
            if i == 0 || len <= 1 {
                return min;
            }
            if i + 1 == len {
                return max;
            }
            let (i, last) = (i as f64, (len - 1) as f64);
            match spacing {
                Spacing::Linear => {
                    let span = max - min;
                    let scaled = span * i;
                    // span * i can overflow for spans near f64::MAX.
                    let step = if scaled.is_finite() {
                        scaled / last
                    } else {
                        span * (i / last)
                    };
                    clamp(min + step, min, max)
                }
                Spacing::Log => {
                    let (lmin, lmax) = (min.ln(), max.ln());
                    clamp((lmin + (lmax - lmin) * i / last).exp(), min, max)
                }
            }
        }
    }
}

/// Map a unit coordinate `u` in `[0, 1)` onto an axis (LHS/Sobol).
fn map_unit(values: &AxisValues, u: f64) -> f64 {
    match values {
        AxisValues::List(v) => {
            let last = v.len().saturating_sub(1);
            // `as` saturates and truncates toward zero: floor for u >= 0.
            let idx = ((u * v.len() as f64) as usize).min(last);
            // NaN only for an empty list, which validation rejects.
            v.get(idx).copied().unwrap_or(f64::NAN)
        }
        &AxisValues::Range {
            min, max, spacing, ..
        } => match spacing {
            Spacing::Linear => clamp(min + (max - min) * u, min, max),
            Spacing::Log => {
                let (lmin, lmax) = (min.ln(), max.ln());
                clamp((lmin + (lmax - lmin) * u).exp(), min, max)
            }
        },
    }
}

// ---------------------------------------------------------------------------
// Randomness. Everything is derived from SplitMix64 so that a seed means the
// same points forever; `rand`'s streams are not promised stable.

const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;
// Domain tags keep the LHS and Sobol streams independent for one seed.
const DOMAIN_LHS_PERM: u64 = 0x4C48_535F_5045_524D; // "LHS_PERM"
const DOMAIN_LHS_OFFSET: u64 = 0x4C48_535F_4F46_4653; // "LHS_OFFS"
const DOMAIN_SOBOL: u64 = 0x534F_424F_4C5F_4F57; // "SOBOL_OW"

/// SplitMix64 finaliser: a bijective 64-bit mixer.
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Hash of a few words, for counter-based draws (random access by id).
fn hash(words: &[u64]) -> u64 {
    words.iter().fold(0x6A09_E667_F3BC_C908, |h, &w| {
        mix64(h ^ mix64(w.wrapping_add(GOLDEN)))
    })
}

/// SplitMix64 stream (Steele, Lea & Flood 2014): state += golden, output mixed.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(GOLDEN);
        mix64(self.0)
    }

    /// Unbiased integer in `[0, n)` (`n > 0`), Lemire's multiply-and-reject.
    fn below(&mut self, n: u64) -> u64 {
        let mut m = u128::from(self.next_u64()) * u128::from(n);
        if (m as u64) < n {
            let threshold = n.wrapping_neg() % n;
            while (m as u64) < threshold {
                m = u128::from(self.next_u64()) * u128::from(n);
            }
        }
        (m >> 64) as u64
    }
}

/// Top 53 bits as a float in `[0, 1)`.
fn unit_f64(bits: u64) -> f64 {
    (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// One Fisher-Yates permutation of `0..n` per axis, laid out axis after axis.
fn lhs_permutations(seed: u64, n: u64, dims: usize) -> Result<Vec<u32>, DesignError> {
    let cells = n.saturating_mul(dims as u64);
    let alloc = DesignError::Allocation { cells };
    let (n_usize, cells_usize) = match (usize::try_from(n), usize::try_from(cells)) {
        (Ok(a), Ok(b)) => (a, b),
        _ => return Err(alloc),
    };
    let n_u32 = u32::try_from(n).map_err(|_| alloc.clone())?;
    let mut perms = Vec::new();
    perms.try_reserve_exact(cells_usize).map_err(|_| alloc)?;
    for d in 0..dims as u64 {
        let start = perms.len();
        perms.extend(0..n_u32);
        let perm = &mut perms[start..start + n_usize];
        let mut rng = SplitMix64(hash(&[DOMAIN_LHS_PERM, seed, d]));
        for i in (1..n_usize).rev() {
            // j <= i < n fits usize because n does.
            let j = rng.below(i as u64 + 1) as usize;
            perm.swap(i, j);
        }
    }
    Ok(perms)
}

// ---------------------------------------------------------------------------
// Sobol sequence.
//
// The table below is from Joe & Kuo, new-joe-kuo-6.21201 (dimensions 2..=32),
// https://web.maths.unsw.edu.au/~fkuo/sobol/, under this licence:
//
// Copyright (c) 2008, Frances Y. Kuo and Stephen Joe
// All rights reserved.
//
// Redistribution and use in source and binary forms, with or without
// modification, are permitted provided that the following conditions are
// met:
//
//   * Redistributions of source code must retain the above copyright
//     notice, this list of conditions and the following disclaimer.
//
//   * Redistributions in binary form must reproduce the above copyright
//     notice, this list of conditions and the following disclaimer in the
//     documentation and/or other materials provided with the
//     distribution.
//
//   * Neither the names of the copyright holders nor the names of the
//     University of New South Wales and the University of Waikato
//     and its contributors may be used to endorse or promote products
//     derived from this software without specific prior written
//     permission.
//
// THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS ``AS IS'' AND ANY
// EXPRESS OR IMPLIED WARRANTIES, INCLUDING, BUT NOT LIMITED TO, THE
// IMPLIED WARRANTIES OF MERCHANTABILITY AND FITNESS FOR A PARTICULAR
// PURPOSE ARE DISCLAIMED. IN NO EVENT SHALL THE COPYRIGHT HOLDERS BE
// LIABLE FOR ANY DIRECT, INDIRECT, INCIDENTAL, SPECIAL, EXEMPLARY, OR
// CONSEQUENTIAL DAMAGES (INCLUDING, BUT NOT LIMITED TO, PROCUREMENT OF
// SUBSTITUTE GOODS OR SERVICES; LOSS OF USE, DATA, OR PROFITS; OR
// BUSINESS INTERRUPTION) HOWEVER CAUSED AND ON ANY THEORY OF LIABILITY,
// WHETHER IN CONTRACT, STRICT LIABILITY, OR TORT (INCLUDING NEGLIGENCE
// OR OTHERWISE) ARISING IN ANY WAY OUT OF THE USE OF THIS SOFTWARE, EVEN
// IF ADVISED OF THE POSSIBILITY OF SUCH DAMAGE.

/// `(s, a, m_1..m_s)` per dimension: degree, polynomial coefficients, initial
/// direction integers.
const JOE_KUO: [(u32, u32, &[u32]); 31] = [
    (1, 0, &[1]),                        // d = 2
    (2, 1, &[1, 3]),                     // d = 3
    (3, 1, &[1, 3, 1]),                  // d = 4
    (3, 2, &[1, 1, 1]),                  // d = 5
    (4, 1, &[1, 1, 3, 3]),               // d = 6
    (4, 4, &[1, 3, 5, 13]),              // d = 7
    (5, 2, &[1, 1, 5, 5, 17]),           // d = 8
    (5, 4, &[1, 1, 5, 5, 5]),            // d = 9
    (5, 7, &[1, 1, 7, 11, 19]),          // d = 10
    (5, 11, &[1, 1, 5, 1, 1]),           // d = 11
    (5, 13, &[1, 1, 1, 3, 11]),          // d = 12
    (5, 14, &[1, 3, 5, 5, 31]),          // d = 13
    (6, 1, &[1, 3, 3, 9, 7, 49]),        // d = 14
    (6, 13, &[1, 1, 1, 15, 21, 21]),     // d = 15
    (6, 16, &[1, 3, 1, 13, 27, 49]),     // d = 16
    (6, 19, &[1, 1, 1, 15, 7, 5]),       // d = 17
    (6, 22, &[1, 3, 1, 15, 13, 25]),     // d = 18
    (6, 25, &[1, 1, 5, 5, 19, 61]),      // d = 19
    (7, 1, &[1, 3, 7, 11, 23, 15, 103]), // d = 20
    (7, 4, &[1, 3, 7, 13, 13, 15, 69]),  // d = 21
    (7, 7, &[1, 1, 3, 13, 7, 35, 63]),   // d = 22
    (7, 8, &[1, 3, 5, 9, 1, 25, 53]),    // d = 23
    (7, 14, &[1, 3, 1, 13, 9, 35, 107]), // d = 24
    (7, 19, &[1, 3, 1, 5, 27, 61, 31]),  // d = 25
    (7, 21, &[1, 1, 5, 11, 19, 41, 61]), // d = 26
    (7, 28, &[1, 3, 5, 3, 3, 13, 69]),   // d = 27
    (7, 31, &[1, 1, 7, 13, 1, 19, 1]),   // d = 28
    (7, 32, &[1, 3, 7, 5, 13, 19, 59]),  // d = 29
    (7, 37, &[1, 1, 3, 9, 25, 29, 41]),  // d = 30
    (7, 41, &[1, 3, 5, 13, 23, 1, 55]),  // d = 31
    (7, 42, &[1, 3, 7, 3, 13, 59, 17]),  // d = 32
];

/// 32-bit direction numbers `v_1..v_32` (MSB-aligned) of 0-based dimension
/// `dim`; `None` past the table.
fn direction_numbers(dim: usize) -> Option<[u32; 32]> {
    let mut v = [0u32; 32];
    if dim == 0 {
        // The first dimension is van der Corput: all m_k = 1.
        for (k, vk) in v.iter_mut().enumerate() {
            *vk = 1 << (31 - k);
        }
        return Some(v);
    }
    let &(s, a, m) = JOE_KUO.get(dim - 1)?;
    let s = s as usize;
    for (k, (vk, &mk)) in v.iter_mut().zip(m).enumerate() {
        *vk = mk << (31 - k);
    }
    // Joe & Kuo's recurrence from the primitive polynomial of degree s.
    for k in s..32 {
        let mut x = v[k - s] ^ (v[k - s] >> s);
        for j in 1..s {
            if (a >> (s - 1 - j)) & 1 == 1 {
                x ^= v[k - j];
            }
        }
        v[k] = x;
    }
    Some(v)
}

/// Unscrambled Sobol point `index` in one dimension, as a 32-bit fraction.
/// Gray-code order (Antonov & Saleev), so it matches Joe & Kuo and SciPy.
fn sobol_u32(dirs: &[u32; 32], index: u32) -> u32 {
    let gray = index ^ (index >> 1);
    dirs.iter()
        .enumerate()
        .filter(|&(k, _)| (gray >> k) & 1 == 1)
        .fold(0, |x, (_, &v)| x ^ v)
}

/// Nested uniform (Owen) scramble of a 32-bit Sobol fraction, widened to 64
/// bits: digit `j` is flipped by a hash of `key`, `j` and the `j` digits above
/// it, which is exactly Owen's random tree of digit permutations in base 2 and
/// so keeps every (t, m, s)-net property of the unscrambled points.
fn owen_scramble(x: u32, key: u64) -> u64 {
    let flip = |depth: u64, prefix: u64| mix64(key ^ mix64(((depth << 32) | prefix) ^ GOLDEN));
    let mut flips = 0u64;
    for depth in 0..32u32 {
        let prefix = x.checked_shr(32 - depth).unwrap_or(0);
        flips |= (flip(u64::from(depth), u64::from(prefix)) >> 63) << (63 - depth);
    }
    // Below digit 32 each point is alone in its interval (< 2^32 points), so
    // the deeper nested flips reduce to random bits hashed from all 32 digits.
    let fill = flip(32, u64::from(x)) >> 32;
    ((u64::from(x) << 32) ^ flips) | fill
}

#[cfg(test)]
#[path = "design_tests.rs"]
mod tests;
