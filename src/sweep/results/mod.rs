//! Sweep results on disk and their verification: the row format of `variants.csv`
//! ([`rows`]: every row ends in a `check`, a short hash keyed by the sweep identity over
//! the row's bytes, so an edited, foreign or misplaced row is recognised and named, and
//! [`verify`] names it), `summary.json` ([`summary`], accumulated online in O(1) memory by
//! [`summary_builder`] with the binning rule of [`axis_bins`]), `columns.json`
//! ([`columns`]), `manifest.json` ([`manifest`]: provenance, the sweep identity and who
//! made which rows, with its own check) and [`read`]: the verified reader of a finished
//! folder's rows that every consumer of a folder uses.

pub mod axis_bins;
pub mod columns;
pub mod manifest;
pub mod read;
pub mod rows;
pub mod summary;
pub mod summary_builder;
pub mod verify;

pub use axis_bins::{AXIS_BINS, MAX_AXIS_POINTS};
pub use columns::{columns, write_columns, ColumnInfo, Columns};
pub use manifest::Manifest;
pub use read::{for_each_row, read_rows, Row, VerifiedRows};
pub use rows::{
    header, header_line, parse_row, push_result, push_row, row_check, MetricSet, ParsedRow,
};
pub use summary::{
    read_summary, write_summary, AcceleratorCounts, AxisEnvelope, AxisPoint, Envelope, FirstError,
    RunInfo, Summary,
};
pub use summary_builder::{SummaryBuilder, AXIS_METRICS};
pub use verify::RowVerifier;
