//! The view of any sweep's results folder: the envelope plots of `variants.csv`
//! (`elevib plot DIR`, and the end of `elevib sweep`) and the results page `index.html`
//! around them, every number labelled with its column's unit and meaning.
//!
//! A sweep's plots come from one streamed pass over `variants.csv` ([`SweepScan::read`]:
//! one reused `csv::StringRecord`, columns by index, no per-row allocation) that keeps, per
//! scenario and metric:
//! - for every swept key, the envelope over every successful row ([`EnvelopeAcc`]: exact
//!   per distinct value up to [`MAX_ENVELOPE_POINTS`], else per bin of the axis range,
//!   which comes from `manifest.json`'s `axis_ranges` or, without a usable manifest, from
//!   a first pass over the file);
//! - for the scatter, at most [`MAX_PLOT_POINTS`] rows: those whose scattered id is
//!   smallest, a sample that depends on the ids only (not on order, threads or shards).
//!
//! A plot that shows a sample says so in its legend ("5000 of 1000000 variants shown"), and
//! always draws the envelope, which bounds every row, shown or not.
//!
//! - for the heat maps, per pair of keys with few values (grid axes), each metric's
//!   largest value in every pair of levels ([`MAX_MAP_LEVELS`] per key at most).
//!
//! Files, each importing only those before it: `order` (the reading order of metrics and
//! their short names), `columns` (what each column means, from `columns.json`),
//! `envelope`, `sample`, `grid` (the heat maps' cells), `scan` (the streamed pass),
//! `plots` (one scenario's envelope plots, through [`crate::chart`]), `maps` (its heat
//! maps), `draw` (every scenario's plots and maps), `html` (text and numbers in HTML),
//! `sensitivity` (the page's sensitivity section), `page` (`index.html`).

mod columns;
mod decisions;
mod draw;
mod envelope;
mod grid;
mod html;
mod maps;
mod order;
mod page;
mod plots;
mod sample;
mod scan;
mod sensitivity;

pub use columns::{display_unit, ColumnInfo, Columns};
pub use draw::{plot_sweep, plot_sweep_detailed, plot_sweep_with};
pub use envelope::{envelope, EnvelopeAcc, Polyline, ENVELOPE_BINS, MAX_ENVELOPE_POINTS};
pub use grid::{MAX_MAP_AXES, MAX_MAP_LEVELS};
pub use html::escape;
pub use order::{in_reading_order, short_label, topic, Topic};
pub use page::{results_page, results_page_with, write_page, ResultsPage};
pub use plots::{PlotOptions, SweepMap, SweepPlot, SweepPlots};
pub use sample::MAX_PLOT_POINTS;
pub use scan::{ScanHeld, SweepScan, MAX_SCENARIOS, SWEEP_METRICS};
