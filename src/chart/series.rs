//! What a chart shows: its title, axis labels and named series of (x, y) points, and
//! what may go with them: shaded spans of x, notes, log axes, a colour bar.

use plotters::style::RGBColor;

use super::style::Style;
use super::ticks::Scale;

/// One named series of (x, y) points. A series with an empty name has no legend entry.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub style: Style,
    /// Its own colour (a level of a colour scale); `None`: the next palette colour.
    pub colour: Option<RGBColor>,
}

impl Series {
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>, style: Style) -> Series {
        Series {
            name: name.into(),
            points,
            style,
            colour: None,
        }
    }

    /// The series drawn in `colour` instead of the next palette colour.
    pub fn with_colour(mut self, colour: RGBColor) -> Series {
        self.colour = Some(colour);
        self
    }
}

/// A chart: title, axis labels and series.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
}

/// A shaded span of x (a time region, say) drawn behind a chart's series, with its
/// edges as lines and its label in the legend.
#[derive(Debug, Clone, PartialEq)]
pub struct Span {
    pub x0: f64,
    pub x1: f64,
    pub label: String,
}

/// A colour bar in the legend column: what the colour of points means, from `lo` (the
/// scale's first colour) to `hi` (its last).
#[derive(Debug, Clone, PartialEq)]
pub struct ColourBar {
    pub label: String,
    pub lo: f64,
    pub hi: f64,
    pub scale: Scale,
}

/// What a chart may carry beyond its series (all empty or linear by default).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ChartOptions {
    /// Shaded spans of x behind the series.
    pub spans: Vec<Span>,
    /// Lines of text under the legend (what the points are, say).
    pub notes: Vec<String>,
    pub x_scale: Scale,
    pub y_scale: Scale,
    pub colour_bar: Option<ColourBar>,
    /// The SVG's `<desc>`: what the axes mean in full, for a reader of the file alone
    /// (the axis labels themselves stay short).
    pub description: Vec<String>,
}
