//! How a design combines its axes into points (grid, LHS, Sobol, Saltelli, Morris, eFAST
//! search curves, finite differences, fractional factorial) and the limits each method's
//! size is held to.

use super::sobol::JOE_KUO;

/// How the axes are combined into points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Full factorial, last axis fastest.
    Grid,
    /// Latin hypercube with `count` strata per axis.
    Lhs { count: usize, seed: u64 },
    /// Owen-scrambled Sobol sequence, first `count` points.
    Sobol { count: usize, seed: u64 },
    /// Saltelli (2010) cross-sampling for Sobol indices: `count` base points,
    /// `k + 2` points each (`2k + 2` with `second_order`); see the module docs.
    Saltelli {
        count: usize,
        seed: u64,
        second_order: bool,
    },
    /// Morris (1991) elementary-effects trajectories: `trajectories` of `k + 1`
    /// points on a `levels`-level grid; `candidates = Some(M)` keeps the most
    /// spread `trajectories` of `M` drawn (Campolongo 2007).
    Morris {
        trajectories: usize,
        levels: usize,
        seed: u64,
        candidates: Option<usize>,
    },
    /// eFAST search curves (Saltelli, Tarantola & Chan 1999): `resamples` replicates of
    /// one curve of `n` points per factor, interference factor `m`; the row order is
    /// [`super::fast`]'s.
    Fast {
        n: usize,
        m: usize,
        resamples: usize,
        seed: u64,
    },
    /// Finite differences for DGSM: `count` Owen-scrambled Sobol base points, each
    /// followed by one point per factor moved by `step` of its unit range; the row order
    /// is [`super::finite_diff`]'s.
    FiniteDiff { count: usize, step: f64, seed: u64 },
    /// Two-level fractional factorial (a Hadamard foldover of `2K` rows, `K` the power
    /// of two at or above the factor count); the row order is [`super::ff`]'s.
    Ff,
}

impl Method {
    /// The name used in sweep files (`method = "..."`).
    pub fn name(&self) -> &'static str {
        match self {
            Method::Grid => "grid",
            Method::Lhs { .. } => "lhs",
            Method::Sobol { .. } => "sobol",
            Method::Saltelli { .. } => "saltelli",
            Method::Morris { .. } => "morris",
            Method::Fast { .. } => "fast",
            Method::FiniteDiff { .. } => "finite_diff",
            Method::Ff => "ff",
        }
    }

    /// True for the designs made for one sensitivity method (Saltelli, Morris, eFAST,
    /// finite differences, fractional factorial): their analysis runs at the end of the
    /// sweep. Grid, LHS and Sobol samples are analysed by the given-data methods on
    /// request.
    pub fn is_sensitivity(&self) -> bool {
        matches!(
            self,
            Method::Saltelli { .. }
                | Method::Morris { .. }
                | Method::Fast { .. }
                | Method::FiniteDiff { .. }
                | Method::Ff
        )
    }

    /// The same design with twice the sampling units, whose first rows are exactly this
    /// design's rows with the same ids: Saltelli and finite differences double their base
    /// points (point `j` of the Sobol sequence does not depend on the count), eFAST its
    /// replicates (replicate `r`'s curves depend only on `r`; doubling `n` instead would
    /// move every point). `None` for the designs that do not extend.
    pub fn doubled(&self) -> Option<Method> {
        let double = |v: usize| v.checked_mul(2);
        Some(match *self {
            Method::Saltelli {
                count,
                seed,
                second_order,
            } => Method::Saltelli {
                count: double(count)?,
                seed,
                second_order,
            },
            Method::Fast {
                n,
                m,
                resamples,
                seed,
            } => Method::Fast {
                n,
                m,
                resamples: double(resamples)?,
                seed,
            },
            Method::FiniteDiff { count, step, seed } => Method::FiniteDiff {
                count: double(count)?,
                step,
                seed,
            },
            _ => return None,
        })
    }
}

/// Morris step in unit space for `levels` grid levels: `p / (2 (p - 1))`.
pub fn morris_delta(levels: usize) -> f64 {
    levels as f64 / (2.0 * (levels as f64 - 1.0))
}

/// Most axes a Sobol design may have (size of the embedded direction table).
pub const MAX_SOBOL_AXES: usize = 1 + JOE_KUO.len();
/// Most points a Sobol design may have (the sequence is 32-bit).
pub const MAX_SOBOL_COUNT: u64 = 1 << 32;
/// Most `count * axes` entries of the precomputed LHS permutation table
/// (`u32` each: 640 MiB), i.e. 1e7 points with 16 axes.
pub const MAX_LHS_CELLS: u64 = 160_000_000;
/// Most factors a Saltelli design may have (its Sobol points have `2k` dimensions).
pub const MAX_SALTELLI_FACTORS: usize = MAX_SOBOL_AXES / 2;
/// Most distance evaluations (candidate pairs x point pairs x factors) a Morris
/// spread optimisation may take (about a minute on two cores at the limit).
pub const MAX_MORRIS_OPTIMISE_WORK: u64 = 20_000_000_000;
/// Most points of a Morris design (its trajectories are held in memory).
pub const MAX_MORRIS_POINTS: u64 = 100_000_000;
