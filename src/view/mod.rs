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
//! Files, each importing only those before it: `columns` (what each column means),
//! `envelope`, `sample`, `scan` (the streamed pass), `plots` (the SVGs, through
//! [`crate::chart`]), `html` (text and numbers in HTML), `page` (`index.html`).

mod columns;
mod decisions;
mod envelope;
mod html;
mod page;
mod plots;
mod sample;
mod scan;

pub use columns::{ColumnInfo, Columns};
pub use envelope::{envelope, EnvelopeAcc, Polyline, ENVELOPE_BINS, MAX_ENVELOPE_POINTS};
pub use html::escape;
pub use page::{results_page, write_page, ResultsPage};
pub use plots::{plot_sweep, plot_sweep_detailed, SweepPlot, SweepPlots};
pub use sample::MAX_PLOT_POINTS;
pub use scan::{ScanHeld, SweepScan, MAX_SCENARIOS, SWEEP_METRICS};
