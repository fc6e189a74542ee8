//! Design of experiments for sweeps: turns sweep axes into design points by
//! full-factorial grid, Latin hypercube (LHS), Owen-scrambled Sobol sampling, the
//! Saltelli (2010) cross-sampling scheme for Sobol indices, Morris (1991)
//! one-at-a-time trajectories (optionally spread-optimised, Campolongo 2007), eFAST
//! search curves, finite differences for DGSM and a two-level fractional factorial, with
//! uniform or normal / lognormal / triangular factors, optionally in groups. Owns axis
//! validation, point counts, random access to point `id` for sharding, and the structure
//! (which row is A, B, AB_i; which factor a Morris step moves; which curve a row is on)
//! that `crate::sensitivity` reads.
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
//! * **Distributions** ([`AxisValues::Dist`], sampled methods only) map the unit
//!   coordinate `u` by the inverse CDF: normal and lognormal through
//!   `statrs`' `erfc_inv` (and `libm`'s `erfc` for the truncation), optionally
//!   truncated to `[min, max]` (then `u` spans only the CDF mass between the
//!   bounds), triangular in closed form. For an
//!   unbounded normal `u` is kept inside `[2^-53, 1 - 2^-53]` so that the value
//!   is finite (at most 8.2 standard deviations out); a Morris design needs
//!   bounded factors (its levels include `u = 0` and `u = 1`).
//! * **Saltelli** (`count = N` base points, `k` factors): base point `j` is point
//!   `j` of the scrambled Sobol sequence in `2k` dimensions (same direction
//!   numbers and scramble keys as a `2k`-axis Sobol design with that seed):
//!   its first `k` coordinates are row `j` of matrix A, the last `k` row `j` of
//!   B. Each base point gives `k + 2` consecutive points (`2k + 2` with
//!   `second_order`) in SALib's order: `A`, `AB_1 .. AB_k` (A with column `i`
//!   taken from B), then `BA_1 .. BA_k` (B with column `i` from A) when second
//!   order, then `B`. So `k <= MAX_SOBOL_AXES / 2 = 16`, and `N` should be a
//!   power of two (the first `2^m` Sobol points are a net; other counts lose the
//!   balance: [`Design::warnings`] says so).
//! * **Morris** (`trajectories = r`, `levels = p`): step `delta = p / (2 (p - 1))`
//!   in unit space; trajectory `t` is `k + 1` consecutive points, each moving one
//!   factor (in a random order, up or down) by `delta` from a random start on the
//!   grid `{0, 1/(p-1), ..}` below `1 - delta` (SALib's construction, B* of Morris
//!   1991). With `optimise = M`, `M` candidate trajectories are drawn and the `r`
//!   with the largest spread (Campolongo et al. 2007: the root of the sum of
//!   squared pairwise trajectory distances, each the sum of the point-to-point
//!   Euclidean distances) are kept, found by a greedy start and pairwise exchange
//!   (a local optimum, as in Ruano et al. 2012, not the exhaustive search).
//! * **eFAST** (`n` points per curve, interference factor `m`, `resamples`
//!   replicates): replicate `r`, factor `i`'s curve, point `j` is row
//!   `(r k + i) n + j`, SALib's `fast_sampler` layout replicate by replicate; see
//!   [`fast`] for the frequencies and phases.
//! * **Finite differences** (`count = N` base points, `step = h`): base point `j` (the
//!   `j`-th point of the scrambled Sobol sequence of a `sobol` design with that seed)
//!   is row `j (k + 1)`, then one row per factor `i` with `u_i` moved to `u_i + h` (or
//!   `u_i - h` past 1), in unit coordinates; see [`finite_diff`].
//! * **Fractional factorial**: `2K` rows of a Sylvester-Hadamard matrix and its
//!   negation, `K` the power of two `>= k` (the dummy columns are not swept); level
//!   `+1` is unit coordinate 1 (a range's `max`, a list's last value, a bounded
//!   distribution's upper bound), `-1` is 0; see [`ff`].
//! * **Groups** ([`Groups`], Saltelli and Morris only): a grouped Saltelli base point
//!   has `G + 2` rows (`2G + 2` with second order), `AB_g` taking every column of group
//!   `g` from B; a grouped Morris trajectory has `G + 1` points, each step moving all
//!   members of one group (each by `delta` in its own direction), the groups in a
//!   random order. Ungrouped designs are the grouped ones with one factor per group.
//! * **Extension**: [`Method::doubled`] doubles a Saltelli or finite-difference design's
//!   base points, or an eFAST design's replicates, keeping every earlier row and its id.
//!
//! # Files
//!
//! Each file imports only files above it in this list; this one declares them and
//! re-exports their public items. `dist` (distributions), `axis` (axes and the maps onto
//! their values), `error` ([`DesignError`]), `random` (SplitMix64), `sobol` (direction
//! numbers, Owen scramble), `method` ([`Method`] and the size limits), `sampler_error`,
//! `groups` ([`Groups`]), `fast`, `ff` and `finite_diff` (the reference samplers of
//! those designs), `morris` (trajectories, spread), `validate` (point counts), `points`
//! ([`Design`], [`Cursor`]).

mod axis;
mod dist;
mod error;
pub mod fast;
pub mod ff;
pub mod finite_diff;
mod groups;
mod method;
mod morris;
mod points;
mod random;
pub mod sampler_error;
mod sobol;
mod validate;

pub use axis::{Axis, AxisValues, Spacing};
pub use dist::{normal_cdf, normal_quantile, short, Distribution};
pub use error::DesignError;
pub use groups::Groups;
pub use method::{
    morris_delta, Method, MAX_LHS_CELLS, MAX_MORRIS_OPTIMISE_WORK, MAX_MORRIS_POINTS,
    MAX_SALTELLI_FACTORS, MAX_SOBOL_AXES, MAX_SOBOL_COUNT,
};
pub use morris::{morris_spread, Trajectory};
pub use points::{Cursor, Design, SaltelliRow};
pub(crate) use random::{hash, SplitMix64};
pub use validate::{point_count, validate};

#[cfg(test)]
mod tests;
