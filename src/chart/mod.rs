//! SVG charts (plotters, SVG backend only): a small line / point chart with optional
//! shaded spans, notes, log axes and a colour bar, and a heat map over two grid axes;
//! used by the reproduction report, the trip plot, the sweep plots and the sensitivity
//! bars. It knows nothing of what it draws.
//!
//! Ticks are round numbers (decades on a log axis), as many as fit without touching, in
//! an engineering format (`1.05e11`, never `-0`). The legend sits in its own column right
//! of the plotting area, so it never covers a point; envelope lines are black (solid
//! upper, dashed lower), never a series colour, and drawn under the points.
//!
//! Files, each importing only those before it: `ticks`, `style`, `series`, `decimate`,
//! `bar` (the colour bar), `svg` (the chart), `heat` (the heat map).

mod bar;
mod decimate;
mod heat;
mod series;
mod style;
mod svg;
mod ticks;

pub use decimate::decimate;
pub use heat::{write_heat_map, HeatMap};
pub use series::{Chart, ChartOptions, ColourBar, Series, Span};
pub(crate) use style::colour;
pub use style::{scale_colour, Style, ENVELOPE_COLOUR, PALETTE};
pub(crate) use svg::draw_err;
pub use svg::{write_chart, write_chart_with, write_chart_with_notes, write_chart_with_spans};
pub use ticks::{format_value, Scale};
