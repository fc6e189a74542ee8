//! `elevib query`: a results folder's rows filtered (`--where`), ordered (`--sort`,
//! `--top`) or reduced to the non-dominated designs of two metrics (`--pareto`), printed
//! as a table with units, CSV or JSON, all in one streamed pass over `variants.csv`.
//!
//! Files, each importing only those before it: `rows` (the streamed reader), `filter`
//! (conditions and keys), `select` (the pass), `format` (the printers).

pub mod filter;
pub mod format;
pub mod rows;
pub mod select;

pub use filter::{Cmp, Condition, Key};
pub use format::{columns, Format, Printer};
pub use rows::{Layout, RowView, Rows};
pub use select::{run, Counts, Query, MAX_SORTED};
