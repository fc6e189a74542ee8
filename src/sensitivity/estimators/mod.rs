//! The estimators beside Sobol and Morris, as pure functions of a design matrix and one
//! output column: eFAST, RBD-FAST, delta (with its S1), PAWN, DGSM, fractional factorial,
//! HDMR and regional sensitivity, plus grouped Sobol / Morris indices. Owns the shared
//! result table, the typed error and the two resampling schemes they use.
//!
//! # Conventions
//!
//! * Inputs are row-major `rows x factors` ([`Inputs`]); outputs one value per row. Unit
//!   coordinates `[0, 1]` or physical ones give the same indices everywhere except DGSM,
//!   whose derivative is per unit of the coordinates given (see [`dgsm`]).
//! * Every interval is a percentile interval of a seeded, deterministic resampling: the
//!   same seed gives the same bounds whatever the thread count. Which resampling each
//!   method uses, and why, is said in its module: the ordinary bootstrap of units
//!   (DGSM base points, Sobol base points, Morris trajectories, eFAST curves), the Poisson
//!   bootstrap of cell counts (delta, PAWN, RSA: statistics of counts in fixed cells) and
//!   the m-out-of-n bootstrap (RBD-FAST, HDMR) when `m < n`.

pub mod bench;
mod cdf;
mod common;
pub mod delta;
pub mod dgsm;
pub mod fast;
pub mod ff;
pub mod groups;
pub mod hdmr;
pub mod pawn;
pub mod rbd_fast;
mod resample;
pub mod rsa;

#[cfg(test)]
mod tests;

pub use super::Estimate;
pub(crate) use common::{
    check_output, check_rows, check_xy, estimates, numpy_quantile, sort_order,
};
pub use common::{Bootstrap, EstimatorError, IndexTable, Inputs, Term};
