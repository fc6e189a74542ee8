//! Drawing a [`Chart`] as an SVG file (plotters' SVG backend, written in memory, then
//! atomically): the plotting area with round ticks that do not collide ([`super::ticks`]),
//! linear or log axes, then the legend in its own column to the right, so it never covers
//! a point. An envelope is a light band with thin lines drawn under the points, so the
//! points on its edge stay visible.

use std::path::Path;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::bar::{bar_rows_height, bar_width, draw_colour_bar};
use super::decimate::decimate;
use super::series::{Chart, ChartOptions, Series, Span};
use super::style::{Style, ENVELOPE_COLOUR, PALETTE};
use super::ticks::{axis, Axis, Scale, CHAR_EM};
use crate::error::Error;

/// The error of a failed drawing of `path`.
pub(crate) fn draw_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::io(
        format!("drawing {}", path.display()),
        std::io::Error::other(e.to_string()),
    )
}

/// The finite range of the points along one axis, padded a little.
fn range(points: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in points.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    let m = if span > 0.0 {
        span * pad
    } else {
        lo.abs().max(1.0) * 0.05
    };
    (lo - m, hi + m)
}

/// Width and height of the plotting part of a chart, pixels; the legend column is added
/// to the right of it.
pub(crate) const PLOT_SIZE: (u32, u32) = (900, 500);
/// Legend text: font size and the most characters shown per entry.
const LEGEND_FONT: u32 = 14;
const LEGEND_CHARS: usize = 44;
/// Font sizes of the title, the axis labels and the tick labels.
pub(crate) const TITLE_FONT: u32 = 20;
pub(crate) const DESC_FONT: u32 = 16;
pub(crate) const TICK_FONT: u32 = 14;
/// Margin around the plotting area and the height of the x tick and label area.
pub(crate) const MARGIN: u32 = 12;
pub(crate) const X_LABEL_AREA: u32 = 52;

/// plotters' SVG backend writes text at this fraction of the size asked for.
pub(crate) const SVG_FONT_SCALE: f64 = 1.0 / 1.24;

/// The width of `chars` characters of tick text, pixels.
pub(crate) fn tick_text_width(chars: usize) -> f64 {
    chars as f64 * TICK_FONT as f64 * SVG_FONT_SCALE * CHAR_EM
}

/// A legend entry's label, shortened to [`LEGEND_CHARS`].
fn legend_text(name: &str) -> String {
    if name.chars().count() <= LEGEND_CHARS {
        name.to_string()
    } else {
        let mut s: String = name.chars().take(LEGEND_CHARS - 3).collect();
        s.push_str("...");
        s
    }
}

/// The colour of the shaded spans.
const SPAN_SHADE: RGBColor = RGBColor(255, 200, 90);
/// How strongly the envelope's band and lines are drawn (their opacity).
const BAND_OPACITY: f64 = 0.07;
const ENVELOPE_OPACITY: f64 = 0.5;

/// Writes `chart` as an SVG file (written in memory, then atomically).
pub fn write_chart(path: &Path, chart: &Chart) -> Result<(), Error> {
    write_chart_with(path, chart, &ChartOptions::default())
}

/// [`write_chart`] with shaded `spans` behind the series.
pub fn write_chart_with_spans(path: &Path, chart: &Chart, spans: &[Span]) -> Result<(), Error> {
    let options = ChartOptions {
        spans: spans.to_vec(),
        ..ChartOptions::default()
    };
    write_chart_with(path, chart, &options)
}

/// [`write_chart`] with lines of text under the legend (what the points are, say), each
/// cut to the legend's width.
pub fn write_chart_with_notes(path: &Path, chart: &Chart, notes: &[String]) -> Result<(), Error> {
    let options = ChartOptions {
        notes: notes.to_vec(),
        ..ChartOptions::default()
    };
    write_chart_with(path, chart, &options)
}

/// The colour of legend notes.
const NOTE_COLOUR: RGBColor = RGBColor(68, 68, 68);

/// One axis of the plotting area: f64 coordinates mapped linearly, with our own ticks
/// (bold mesh lines and labels) and minor lines.
#[derive(Debug, Clone)]
pub(crate) struct TickedAxis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
    minor: Vec<f64>,
}

impl Ranged for TickedAxis {
    // The labels come from the mesh's formatter (the axis' own labels).
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let f = (v - self.lo) / (self.hi - self.lo);
        let len = (limit.1 - limit.0) as f64;
        if !f.is_finite() {
            return limit.0 + (limit.1 - limit.0) / 2;
        }
        limit.0 + (len * f + 1e-3).floor() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}
/// The plotting area's chart context: f64 axes with our ticks on the SVG backend.
type Ctx<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<TickedAxis, TickedAxis>>;
/// A part of the SVG's drawing area (the plot, the legend column).
type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// `axis` as plotters' coordinate with its ticks (bold lines) and minor lines.
pub(crate) fn ticked(a: &Axis) -> TickedAxis {
    TickedAxis {
        lo: a.lo,
        hi: a.hi,
        ticks: a.ticks.clone(),
        minor: a.minor.clone(),
    }
}

/// The ticks of both axes of a plotting area of `PLOT_SIZE`, the x ticks as many as fit
/// side by side, and the width of the y tick area they need.
pub(crate) fn plot_axes(
    x: (f64, f64),
    x_scale: Scale,
    y: (f64, f64),
    y_scale: Scale,
) -> (Axis, Axis, u32) {
    let y_axis = axis(y, y_scale, 10, |_| true);
    let y_area = y_label_area(&y_axis);
    let width = (PLOT_SIZE.0 - 2 * MARGIN - y_area) as f64;
    let x_axis = axis(x, x_scale, 10, |labels| x_labels_fit(labels, width));
    (x_axis, y_axis, y_area)
}

/// Whether `labels`, spread evenly over `width` pixels, leave a gap between neighbours.
pub(crate) fn x_labels_fit(labels: &[String], width: f64) -> bool {
    let widest = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0);
    labels.len() as f64 * (tick_text_width(widest) + 14.0) <= width
}

/// The width of the y label area: the rotated axis label and the widest tick label.
pub(crate) fn y_label_area(y: &Axis) -> u32 {
    (40.0 + tick_text_width(y.label_chars())).ceil() as u32
}

/// What the legend column lists: the named series (by index), the spans, a colour bar
/// and the notes.
struct Legend<'a> {
    entries: Vec<usize>,
    spans: &'a [&'a Span],
    options: &'a ChartOptions,
}

impl Legend<'_> {
    /// The column's width in pixels (0 when it lists nothing).
    fn width(&self, chart: &Chart) -> u32 {
        let notes = &self.options.notes;
        let bar = self.options.colour_bar.as_ref();
        if self.entries.is_empty() && self.spans.is_empty() && notes.is_empty() && bar.is_none() {
            return 0;
        }
        let chars = self
            .entries
            .iter()
            .map(|&i| legend_text(&chart.series[i].name).chars().count())
            .chain(
                self.spans
                    .iter()
                    .map(|s| legend_text(&s.label).chars().count()),
            )
            .chain(notes.iter().map(|n| legend_text(n).chars().count()))
            .max()
            .unwrap_or(0) as u32;
        // ~0.6 em per character of a sans-serif font, plus the marker and margins.
        let text = 48 + chars * LEGEND_FONT * 6 / 10;
        text.max(bar.map_or(0, bar_width))
    }
}

/// Each series' colour: its own, else palette colours in order, skipping the envelopes.
fn series_colours(chart: &Chart) -> Vec<RGBColor> {
    let mut next = 0;
    chart
        .series
        .iter()
        .map(|s| {
            if s.style.is_envelope() {
                ENVELOPE_COLOUR
            } else if let Some(c) = s.colour {
                c
            } else {
                next += 1;
                PALETTE[(next - 1) % PALETTE.len()]
            }
        })
        .collect()
}

/// The chart's series in drawing coordinates (log10 on a log axis); points that cannot
/// be drawn there (non-finite, or not positive on a log axis) are left out.
fn in_coords(chart: &Chart, options: &ChartOptions) -> Vec<Vec<(f64, f64)>> {
    let (xs, ys) = (options.x_scale, options.y_scale);
    chart
        .series
        .iter()
        .map(|s| {
            s.points
                .iter()
                .map(|&(x, y)| (xs.to_coord(x), ys.to_coord(y)))
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect()
        })
        .collect()
}

/// Draws `chart` with `options` as an SVG file (written in memory, then atomically).
pub fn write_chart_with(path: &Path, chart: &Chart, options: &ChartOptions) -> Result<(), Error> {
    let spans: Vec<Span> = options
        .spans
        .iter()
        .map(|s| Span {
            x0: options.x_scale.to_coord(s.x0),
            x1: options.x_scale.to_coord(s.x1),
            label: s.label.clone(),
        })
        .filter(|s| s.x0.is_finite() && s.x1.is_finite())
        .collect();
    let span_refs: Vec<&Span> = spans.iter().collect();
    let colours = series_colours(chart);
    let points = in_coords(chart, options);
    let legend = Legend {
        entries: (0..chart.series.len())
            .filter(|&i| !chart.series[i].name.is_empty())
            .collect(),
        spans: &span_refs,
        options,
    };
    let legend_w = legend.width(chart);
    let all = || points.iter().flatten();
    let (x_axis, y_axis, y_area) = plot_axes(
        range(all().map(|p| p.0), 0.03),
        options.x_scale,
        range(all().map(|p| p.1), 0.08),
        options.y_scale,
    );
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (PLOT_SIZE.0 + legend_w, PLOT_SIZE.1))
            .into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        let (plot_area, legend_area) = root.split_horizontally(PLOT_SIZE.0);
        let mut ctx = ChartBuilder::on(&plot_area)
            .caption(&chart.title, ("sans-serif", TITLE_FONT))
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(y_area)
            .build_cartesian_2d(ticked(&x_axis), ticked(&y_axis))
            .map_err(|e| draw_err(path, e))?;
        let x_fmt = |v: &f64| x_axis.label_at(*v);
        let y_fmt = |v: &f64| y_axis.label_at(*v);
        ctx.configure_mesh()
            .x_desc(chart.x_label.as_str())
            .y_desc(chart.y_label.as_str())
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .label_style(("sans-serif", TICK_FONT))
            .axis_desc_style(("sans-serif", DESC_FONT))
            .draw()
            .map_err(|e| draw_err(path, e))?;
        draw_spans(&mut ctx, &span_refs, (y_axis.lo, y_axis.hi)).map_err(|e| draw_err(path, e))?;
        draw_series(&mut ctx, chart, &points, &colours).map_err(|e| draw_err(path, e))?;
        draw_legend(&legend_area, chart, &colours, &legend).map_err(|e| draw_err(path, e))?;
        root.present().map_err(|e| draw_err(path, e))?;
    }
    let svg = with_description(&svg, &options.description);
    crate::io::write_atomic(path, svg.as_bytes())
}

/// `svg` with a `<desc>` element of `lines` right after its opening tag (none when
/// there are no lines).
pub(crate) fn with_description(svg: &str, lines: &[String]) -> String {
    if lines.is_empty() {
        return svg.to_string();
    }
    let Some(end) = svg
        .find("<svg")
        .and_then(|i| svg[i..].find('>').map(|j| i + j + 1))
    else {
        return svg.to_string();
    };
    let text = lines
        .iter()
        .map(|l| {
            l.replace('&', "&amp;")
                .replace('<', "&lt;")
                .replace('>', "&gt;")
        })
        .collect::<Vec<_>>()
        .join("\n");
    format!("{}\n<desc>{text}</desc>{}", &svg[..end], &svg[end..])
}

/// The plotters error of a drawing step, as text (the caller names the file).
type DrawResult = Result<(), String>;

/// The shaded spans over the full height `(y0, y1)`, each with its edges as lines.
fn draw_spans(ctx: &mut Ctx<'_, '_>, spans: &[&Span], (y0, y1): (f64, f64)) -> DrawResult {
    for span in spans {
        ctx.draw_series(std::iter::once(Rectangle::new(
            [(span.x0, y0), (span.x1, y1)],
            SPAN_SHADE.mix(0.25).filled(),
        )))
        .map_err(|e| e.to_string())?;
        for x in [span.x0, span.x1] {
            ctx.draw_series(LineSeries::new(
                [(x, y0), (x, y1)],
                SPAN_SHADE.stroke_width(1),
            ))
            .map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

/// The band between the first upper and the first lower envelope, if the chart has both.
fn envelope_band(chart: &Chart, points: &[Vec<(f64, f64)>]) -> Option<Vec<(f64, f64)>> {
    let find = |style| chart.series.iter().position(|s| s.style == style);
    let (u, l) = (find(Style::EnvelopeUpper)?, find(Style::EnvelopeLower)?);
    let mut band = points[u].clone();
    band.extend(points[l].iter().rev());
    (band.len() >= 3).then_some(band)
}

/// Every series in its style: the envelope's band and lines first, then the points over
/// them, then the other lines.
fn draw_series(
    ctx: &mut Ctx<'_, '_>,
    chart: &Chart,
    points: &[Vec<(f64, f64)>],
    colours: &[RGBColor],
) -> DrawResult {
    if let Some(band) = envelope_band(chart, points) {
        ctx.draw_series(std::iter::once(Polygon::new(
            band,
            ENVELOPE_COLOUR.mix(BAND_OPACITY).filled(),
        )))
        .map_err(|e| e.to_string())?;
    }
    let layer = |s: &Series| match s.style {
        Style::EnvelopeUpper | Style::EnvelopeLower => 0,
        Style::Points => 1,
        Style::Line | Style::LinePoints => 2,
    };
    let mut order: Vec<usize> = (0..chart.series.len()).collect();
    order.sort_by_key(|&i| layer(&chart.series[i]));
    for i in order {
        let s = &chart.series[i];
        let c = colours[i];
        let pts = &points[i];
        let envelope = c.mix(ENVELOPE_OPACITY).stroke_width(2);
        match s.style {
            Style::Line | Style::LinePoints => {
                let line = if s.style == Style::Line {
                    decimate(pts, 3000)
                } else {
                    pts.clone()
                };
                ctx.draw_series(LineSeries::new(line, c.stroke_width(2)))
                    .map_err(|e| e.to_string())?;
                if s.style == Style::LinePoints {
                    ctx.draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled())))
                        .map_err(|e| e.to_string())?;
                }
            }
            Style::Points => {
                ctx.draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))
                    .map_err(|e| e.to_string())?;
            }
            Style::EnvelopeUpper => {
                ctx.draw_series(LineSeries::new(pts.clone(), envelope))
                    .map_err(|e| e.to_string())?;
            }
            Style::EnvelopeLower => {
                ctx.draw_series(DashedLineSeries::new(pts.clone(), 8, 5, envelope))
                    .map_err(|e| e.to_string())?;
            }
        }
    }
    Ok(())
}

/// The legend, in its own column so it cannot cover the data: the series' markers and
/// names, the spans, a colour bar, then the notes after a blank line, without a marker.
fn draw_legend(
    area: &Area<'_>,
    chart: &Chart,
    colours: &[RGBColor],
    legend: &Legend,
) -> DrawResult {
    let font = ("sans-serif", LEGEND_FONT).into_font();
    for (row, &i) in legend.entries.iter().enumerate() {
        let s = &chart.series[i];
        let c = colours[i];
        let y = 60 + 22 * row as i32;
        let envelope = c.mix(ENVELOPE_OPACITY).stroke_width(2);
        match s.style {
            Style::Points => area.draw(&Circle::new((16, y), 4, c.filled())),
            Style::LinePoints => area
                .draw(&PathElement::new(vec![(4, y), (28, y)], c.stroke_width(2)))
                .and_then(|_| area.draw(&Circle::new((16, y), 4, c.filled()))),
            Style::Line => area.draw(&PathElement::new(vec![(4, y), (28, y)], c.stroke_width(2))),
            Style::EnvelopeUpper => {
                area.draw(&Rectangle::new(
                    [(4, y - 6), (28, y + 6)],
                    ENVELOPE_COLOUR.mix(BAND_OPACITY).filled(),
                ))
                .and_then(|_| area.draw(&PathElement::new(vec![(4, y - 6), (28, y - 6)], envelope)))
            }
            Style::EnvelopeLower => area
                .draw(&Rectangle::new(
                    [(4, y - 6), (28, y + 6)],
                    ENVELOPE_COLOUR.mix(BAND_OPACITY).filled(),
                ))
                .and_then(|_| area.draw(&PathElement::new(vec![(4, y + 6), (11, y + 6)], envelope)))
                .and_then(|_| {
                    area.draw(&PathElement::new(vec![(17, y + 6), (28, y + 6)], envelope))
                }),
        }
        .map_err(|e| e.to_string())?;
        area.draw(&Text::new(legend_text(&s.name), (36, y - 7), font.clone()))
            .map_err(|e| e.to_string())?;
    }
    for (row, span) in legend.spans.iter().enumerate() {
        let y = 60 + 22 * (legend.entries.len() + row) as i32;
        area.draw(&Rectangle::new(
            [(4, y - 5), (28, y + 5)],
            SPAN_SHADE.mix(0.5).filled(),
        ))
        .and_then(|_| {
            area.draw(&Text::new(
                legend_text(&span.label),
                (36, y - 7),
                font.clone(),
            ))
        })
        .map_err(|e| e.to_string())?;
    }
    let mut y = 60 + 22 * (legend.entries.len() + legend.spans.len()) as i32;
    if let Some(bar) = &legend.options.colour_bar {
        draw_colour_bar(area, bar, (4, y + 4))?;
        y += bar_rows_height() + 11;
    }
    let note_font = ("sans-serif", LEGEND_FONT).into_font().color(&NOTE_COLOUR);
    for (row, note) in legend.options.notes.iter().enumerate() {
        let ny = y + 22 * (1 + row) as i32;
        area.draw(&Text::new(
            legend_text(note),
            (4, ny - 7),
            note_font.clone(),
        ))
        .map_err(|e| e.to_string())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::view::envelope;

    /// `(x, fill colour)` of every circle and the x of every text in an SVG.
    type Circles = Vec<(f64, String)>;

    fn circles_and_texts(svg: &str) -> (Circles, Vec<f64>) {
        let attr = |tag: &str, name: &str| -> Option<String> {
            let i = tag.find(&format!(" {name}=\""))? + name.len() + 3;
            Some(tag[i..].split('"').next()?.to_string())
        };
        let mut circles = Vec::new();
        let mut texts = Vec::new();
        for tag in svg.split('<').skip(1) {
            if tag.starts_with("circle") {
                let cx = attr(tag, "cx")
                    .and_then(|v| v.parse().ok())
                    .unwrap_or(f64::NAN);
                circles.push((cx, attr(tag, "fill").unwrap_or_default()));
            } else if tag.starts_with("text") {
                texts.push(
                    attr(tag, "x")
                        .and_then(|v| v.parse().ok())
                        .unwrap_or(f64::NAN),
                );
            }
        }
        (circles, texts)
    }

    /// The `stroke` of every element drawn with a 2 px stroke (series lines, envelopes).
    fn thick_strokes(svg: &str) -> Vec<String> {
        svg.split('<')
            .filter(|t| t.contains("stroke-width=\"2\""))
            .filter_map(|t| {
                let i = t.find(" stroke=\"")? + 9;
                Some(t[i..].split('"').next()?.to_string())
            })
            .collect()
    }

    #[test]
    fn legend_sits_right_of_every_point_and_envelopes_are_black() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.svg");
        let pts: Vec<(f64, f64)> = (0..50).map(|i| (i as f64, (i % 7) as f64)).collect();
        let (upper, lower) = envelope(&pts);
        // Eight point series (the most colours a sweep plot uses) and the two envelopes.
        let mut series: Vec<Series> = (0..8)
            .map(|k| {
                Series::new(
                    format!("a long legend entry at the right edge, group {k}"),
                    pts.iter().map(|p| (p.0, p.1 + 0.1 * k as f64)).collect(),
                    Style::Points,
                )
            })
            .collect();
        series.push(Series::new("envelope max", upper, Style::EnvelopeUpper));
        series.push(Series::new("envelope min", lower, Style::EnvelopeLower));
        let chart = Chart {
            title: "t".into(),
            x_label: "x (m)".into(),
            y_label: "y (MPa)".into(),
            series,
        };
        write_chart(&path, &chart).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        let (circles, texts) = circles_and_texts(&svg);
        let in_plot: Vec<&(f64, String)> = circles
            .iter()
            .filter(|c| c.0 < PLOT_SIZE.0 as f64)
            .collect();
        let rightmost = in_plot
            .iter()
            .map(|c| c.0)
            .fold(f64::NEG_INFINITY, f64::max);
        // Legend texts: the ten entries, in the column right of the plotting area and of
        // every point.
        let legend_x: Vec<f64> = texts
            .iter()
            .copied()
            .filter(|&x| x > PLOT_SIZE.0 as f64)
            .collect();
        assert_eq!(legend_x.len(), 10, "{texts:?}");
        assert!(legend_x.iter().all(|&x| x > rightmost + 10.0));
        // Envelope strokes are black, and black is no series colour.
        let black = "#000000";
        let strokes = thick_strokes(&svg);
        assert!(!strokes.is_empty());
        assert!(
            strokes.iter().all(|c| c.eq_ignore_ascii_case(black)),
            "{strokes:?}"
        );
        let mut fills: Vec<String> = in_plot.iter().map(|c| c.1.to_uppercase()).collect();
        fills.sort();
        fills.dedup();
        assert_eq!(fills.len(), 8, "{fills:?}");
        assert!(!fills.contains(&black.to_string()));
    }
}
