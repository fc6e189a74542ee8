//! A heat map as an SVG file: a value over the levels of two grid axes, one cell per
//! pair of levels coloured on the continuous scale (linear or log), its value written in
//! the cell where it fits, and a colour bar in the legend column.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::bar::{bar_rows_height, bar_width, draw_colour_bar};
use super::series::ColourBar;
use super::svg::{
    draw_err, ticked, with_description, x_labels_fit, y_label_area, DESC_FONT, MARGIN, PLOT_SIZE,
    SVG_FONT_SCALE, TICK_FONT, TITLE_FONT, X_LABEL_AREA,
};
use super::ticks::{format_value, Axis, Scale, CHAR_EM};
use crate::error::Error;

/// A value over two grid axes.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatMap {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// The labels of the columns, left to right, and of the rows, bottom to top.
    pub x_levels: Vec<String>,
    pub y_levels: Vec<String>,
    /// `cells[row * x_levels.len() + column]`; `None` where no variant has the pair.
    pub cells: Vec<Option<f64>>,
    /// What the colour shows (the colour bar's label).
    pub value_label: String,
    pub scale: Scale,
    /// The SVG's `<desc>` lines.
    pub description: Vec<String>,
}

/// The colour of a cell no variant has.
const EMPTY_CELL: RGBColor = RGBColor(225, 225, 225);
/// The font size of the values written in the cells.
const CELL_FONT: u32 = 13;
/// The fraction of a cell's pitch its coloured square takes (the rest is white gap).
const CELL_FILL: f64 = 0.96;

/// An axis of categories `0..labels.len()`: every k-th labelled, k as small as `fits`
/// allows.
fn category_axis(labels: &[String], fits: impl Fn(&[String]) -> bool) -> Axis {
    let n = labels.len().max(1);
    let mut every = 1;
    loop {
        let idx: Vec<usize> = (0..labels.len()).step_by(every).collect();
        let shown: Vec<String> = idx.iter().map(|&i| labels[i].clone()).collect();
        if every >= n || fits(&shown) {
            return Axis {
                lo: -0.5,
                hi: n as f64 - 0.5,
                ticks: idx.iter().map(|&i| i as f64).collect(),
                minor: Vec::new(),
                labels: shown,
            };
        }
        every += 1;
    }
}

/// Black or white, whichever reads better on `c` (by its luminance).
fn text_colour(c: RGBColor) -> RGBColor {
    let l = 0.2126 * c.0 as f64 + 0.7152 * c.1 as f64 + 0.0722 * c.2 as f64;
    if l < 140.0 {
        WHITE
    } else {
        BLACK
    }
}

/// Writes `map` as an SVG file (written in memory, then atomically).
pub fn write_heat_map(path: &Path, map: &HeatMap) -> Result<(), Error> {
    let (nx, ny) = (map.x_levels.len(), map.y_levels.len());
    if nx == 0 || ny == 0 || map.cells.len() != nx * ny {
        return Err(draw_err(
            path,
            format!(
                "a heat map of {nx} x {ny} levels needs {} cells, not {}",
                nx * ny,
                map.cells.len()
            ),
        ));
    }
    let values = || {
        map.cells
            .iter()
            .flatten()
            .copied()
            .filter(|v| v.is_finite())
    };
    let bar = ColourBar {
        label: map.value_label.clone(),
        lo: values().fold(f64::INFINITY, f64::min),
        hi: values().fold(f64::NEG_INFINITY, f64::max),
        scale: map.scale,
    };
    // As tall as its rows need (a 3-level axis is a strip), room for the colour bar.
    let height = (140 + 70 * ny as u32).clamp(340, PLOT_SIZE.1 + 60);
    let y_axis = category_axis(&map.y_levels, |l| {
        l.len() as f64 * 2.2 * TICK_FONT as f64 <= (height - 100) as f64
    });
    let y_area = y_label_area(&y_axis);
    let width = (PLOT_SIZE.0 - 2 * MARGIN - y_area) as f64;
    let x_axis = category_axis(&map.x_levels, |l| x_labels_fit(l, width));
    let legend_w = bar_width(&bar).max(140);
    let mut svg = String::new();
    {
        let root =
            SVGBackend::with_string(&mut svg, (PLOT_SIZE.0 + legend_w, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        let (plot_area, legend_area) = root.split_horizontally(PLOT_SIZE.0);
        let mut ctx = ChartBuilder::on(&plot_area)
            .caption(&map.title, ("sans-serif", TITLE_FONT))
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(y_area)
            .build_cartesian_2d(ticked(&x_axis), ticked(&y_axis))
            .map_err(|e| draw_err(path, e))?;
        let x_fmt = |v: &f64| x_axis.label_at(*v);
        let y_fmt = |v: &f64| y_axis.label_at(*v);
        ctx.configure_mesh()
            .disable_mesh()
            .x_desc(map.x_label.as_str())
            .y_desc(map.y_label.as_str())
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .label_style(("sans-serif", TICK_FONT))
            .axis_desc_style(("sans-serif", DESC_FONT))
            .draw()
            .map_err(|e| draw_err(path, e))?;
        let (pw, ph) = ctx.plotting_area().dim_in_pixel();
        let (cell_w, cell_h) = (pw as f64 / nx as f64, ph as f64 / ny as f64);
        let half = CELL_FILL / 2.0;
        for iy in 0..ny {
            for ix in 0..nx {
                let v = map.cells[iy * nx + ix];
                let fill = v.map_or(EMPTY_CELL, |v| bar.colour_of(v));
                let (x, y) = (ix as f64, iy as f64);
                ctx.draw_series(std::iter::once(Rectangle::new(
                    [(x - half, y - half), (x + half, y + half)],
                    fill.filled(),
                )))
                .map_err(|e| draw_err(path, e))?;
                let Some(v) = v else { continue };
                let text = format_value(v);
                let text_w =
                    text.chars().count() as f64 * CELL_FONT as f64 * SVG_FONT_SCALE * CHAR_EM;
                if text_w + 6.0 <= cell_w && cell_h >= 18.0 {
                    let style = ("sans-serif", CELL_FONT)
                        .into_font()
                        .color(&text_colour(fill))
                        .pos(Pos::new(HPos::Center, VPos::Center));
                    ctx.draw_series(std::iter::once(Text::new(text, (x, y), style)))
                        .map_err(|e| draw_err(path, e))?;
                }
            }
        }
        draw_colour_bar(&legend_area, &bar, (4, 53)).map_err(|e| draw_err(path, e))?;
        if map.cells.iter().any(Option::is_none) {
            let y = 53 + bar_rows_height() + 16;
            legend_area
                .draw(&Rectangle::new([(6, y), (24, y + 12)], EMPTY_CELL.filled()))
                .and_then(|_| {
                    legend_area.draw(&Text::new(
                        "no variant",
                        (32, y - 1),
                        ("sans-serif", 14).into_font(),
                    ))
                })
                .map_err(|e| draw_err(path, e))?;
        }
        root.present().map_err(|e| draw_err(path, e))?;
    }
    let svg = with_description(&svg, &map.description);
    crate::io::write_atomic(path, svg.as_bytes())
}
