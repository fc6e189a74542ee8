//! The colour bar of a continuous colour scale, drawn in a chart's legend column: its
//! label, the scale as a column of colour steps, and round ticks beside it.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::series::ColourBar;
use super::style::scale_colour;
use super::ticks::{axis, Axis, CHAR_EM};

/// Height and width of the bar, and the colour steps it is drawn with.
pub(crate) const BAR_HEIGHT: i32 = 200;
const BAR_WIDTH: i32 = 18;
const BAR_STEPS: usize = 48;
/// The font size of the bar's label and ticks.
const BAR_FONT: u32 = 14;

/// The bar's ends in drawing coordinates (log10 on a log scale), widened to a unit
/// around a single value.
fn bar_ends(bar: &ColourBar) -> (f64, f64) {
    let (lo, hi) = (bar.scale.to_coord(bar.lo), bar.scale.to_coord(bar.hi));
    if lo.is_finite() && hi.is_finite() && hi > lo {
        (lo, hi)
    } else {
        let v = if lo.is_finite() { lo } else { 0.0 };
        (v - 0.5, v + 0.5)
    }
}

/// The bar's ticks.
pub(crate) fn bar_axis(bar: &ColourBar) -> Axis {
    axis(bar_ends(bar), bar.scale, 6, |_| true)
}

/// Where `v` falls on the bar, 0 (its lo end) to 1 (its hi end).
fn bar_fraction(bar: &ColourBar, v: f64) -> f64 {
    let (lo, hi) = bar_ends(bar);
    (bar.scale.to_coord(v) - lo) / (hi - lo)
}

/// The width in pixels the bar needs in the legend column.
pub(crate) fn bar_width(bar: &ColourBar) -> u32 {
    let font = BAR_FONT as f64 * CHAR_EM;
    let label = bar.label.chars().count() as f64 * font;
    let ticks = 12.0 + BAR_WIDTH as f64 + bar_axis(bar).label_chars() as f64 * font;
    (label.max(ticks) + 16.0).ceil() as u32
}

/// The height in pixels the bar takes, label included.
pub(crate) fn bar_rows_height() -> i32 {
    BAR_HEIGHT + 36
}

/// Draws the bar with its top-left corner at `(x, y)` of `area`.
pub(crate) fn draw_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    bar: &ColourBar,
    (x, y): (i32, i32),
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let font = ("sans-serif", BAR_FONT).into_font();
    area.draw(&Text::new(bar.label.clone(), (x, y), font.clone()))
        .map_err(err)?;
    let top = y + 24;
    // The hi end at the top, as on a y axis.
    for s in 0..BAR_STEPS {
        let (a, b) = (
            top + BAR_HEIGHT * s as i32 / BAR_STEPS as i32,
            top + BAR_HEIGHT * (s as i32 + 1) / BAR_STEPS as i32,
        );
        let t = 1.0 - (s as f64 + 0.5) / BAR_STEPS as f64;
        area.draw(&Rectangle::new(
            [(x + 2, a), (x + 2 + BAR_WIDTH, b)],
            scale_colour(t).filled(),
        ))
        .map_err(err)?;
    }
    area.draw(&Rectangle::new(
        [(x + 2, top), (x + 2 + BAR_WIDTH, top + BAR_HEIGHT)],
        BLACK.mix(0.6).stroke_width(1),
    ))
    .map_err(err)?;
    let ax = bar_axis(bar);
    for (t, label) in ax.ticks.iter().zip(&ax.labels) {
        let f = (t - ax.lo) / (ax.hi - ax.lo);
        let ty = top + ((1.0 - f) * BAR_HEIGHT as f64).round() as i32;
        let x1 = x + 2 + BAR_WIDTH;
        area.draw(&PathElement::new(
            vec![(x1, ty), (x1 + 5, ty)],
            BLACK.stroke_width(1),
        ))
        .map_err(err)?;
        area.draw(&Text::new(label.clone(), (x1 + 8, ty - 7), font.clone()))
            .map_err(err)?;
    }
    Ok(())
}

impl ColourBar {
    /// The colour of value `v` on this bar (the ends' colours beyond them).
    pub fn colour_of(&self, v: f64) -> RGBColor {
        scale_colour(bar_fraction(self, v))
    }
}
