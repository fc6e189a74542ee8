//! Global sensitivity analysis of a sampled design: Sobol indices from a Saltelli design
//! (first order S1, Saltelli et al. 2010; total ST, Jansen 1999; second order S2,
//! Saltelli 2002) and Morris screening (mu, mu*, sigma; Morris 1991, Campolongo et al.
//! 2007), each with percentile-bootstrap confidence intervals and a convergence column
//! (the indices from the first half of the base points or trajectories).
//!
//! The seam between a model and the estimators is [`Samples`]: the outputs of every design
//! point, columnar. A finished sweep folder gives them through [`read`] (its
//! `variants.csv`); a test function gives them through [`evaluate`]; both then go through
//! the same [`analyse`]. [`dir`] analyses a sweep folder and writes `sensitivity.json`,
//! `sensitivity.md` and the tornado / bar SVGs ([`plot`]).
//!
//! Failed design points (a sweep row with an `error`, or an empty / non-finite metric)
//! are never dropped silently: a Saltelli base point (all `k + 2` or `2k + 2` of its rows)
//! or a Morris trajectory that holds one is excluded whole, and the report says how many
//! and why.

//! Files, each importing only those before it (the settings of an analysis are
//! `sweep::analysis`, which a sweep file's `[sensitivity]` table fills): `samples`, `indices` (the
//! estimates of one output), `bootstrap`, `sobol` and `morris` (the estimators),
//! `analyse` (the dispatch by method), `read` (a sweep's `variants.csv`), `result` (what
//! `sensitivity.json` holds), `report` and `plot` (its markdown and SVGs), `dir` (a sweep
//! folder, end to end) and `bench`.

mod analyse;
pub mod bench;
mod bootstrap;
pub mod dir;
pub mod estimators;
mod indices;
pub mod method;
pub mod morris;
mod numbers;
pub mod plot;
mod plot_convergence;
pub mod read;
pub mod report;
mod report_tables;
pub mod result;
mod samples;
pub mod sobol;
pub mod summary;
pub mod tables;
pub mod until;

pub use crate::sweep::analysis::{check_metric, default_metrics, Settings, MAX_BOOTSTRAP};
pub use analyse::{analyse, analyse_request, Request};
pub use bootstrap::{bootstrap_terms, quantile, resample_counts, weighted_means};
pub use indices::{
    BinRow, Estimate, Exclusions, Indices, MorrisFactor, MorrisResult, OutputAnalysis, SobolFactor,
    SobolPair, SobolResult, Split, TableResult, TermKind, TermRow,
};
pub use method::AnalysisMethod;
pub use samples::{evaluate, Samples, FAILURES_SHOWN};

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_methods;
