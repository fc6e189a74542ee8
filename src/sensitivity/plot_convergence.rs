//! The convergence SVG of a sweep run until its intervals were narrow enough: per
//! (scenario, metric), the followed indices of each factor against the design size
//! (base points or replicates, log scale) with their intervals, and below them the
//! widest interval's width against the target.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::result::{convergence_plot_name, Convergence};
use crate::chart::{colour, draw_err};
use crate::error::Error;

/// Draws one SVG per (scenario, metric) into `out`; returns the files written.
pub fn plot(out: &Path, c: &Convergence, several: bool) -> Result<Vec<PathBuf>, Error> {
    let Some(last) = c.steps.last() else {
        return Ok(Vec::new());
    };
    let mut keys: Vec<(String, String)> = Vec::new();
    for p in &last.indices {
        let k = (p.scenario.clone(), p.metric.clone());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let mut files = Vec::new();
    for (scenario, metric) in keys {
        let path = out.join(convergence_plot_name(&scenario, &metric, several));
        draw(&path, c, &scenario, &metric)?;
        files.push(path);
    }
    Ok(files)
}

/// One series: a (factor, index) across the stages, `(units, value, lo, hi)`.
type Series = (String, Vec<(f64, f64, f64, f64)>);

fn series(c: &Convergence, scenario: &str, metric: &str) -> Vec<Series> {
    let mut out: Vec<Series> = Vec::new();
    for st in &c.steps {
        for p in st
            .indices
            .iter()
            .filter(|p| p.scenario == scenario && p.metric == metric && p.index != "S1")
        {
            let name = format!("{} {}", p.factor, p.index);
            let pt = (st.units as f64, p.value, p.lo, p.hi);
            match out.iter_mut().find(|s| s.0 == name) {
                Some(s) => s.1.push(pt),
                None => out.push((name, vec![pt])),
            }
        }
    }
    out
}

fn draw(path: &Path, c: &Convergence, scenario: &str, metric: &str) -> Result<(), Error> {
    let lines = series(c, scenario, metric);
    let widths: Vec<(f64, f64)> = c
        .steps
        .iter()
        .filter_map(|st| {
            st.indices
                .iter()
                .filter(|p| p.scenario == scenario && p.metric == metric)
                .map(|p| p.hi - p.lo)
                .max_by(f64::total_cmp)
                .map(|w| (st.units as f64, w))
        })
        .collect();
    let x0 = c.steps.first().map_or(1.0, |s| s.units as f64) / 1.5;
    let x1 = c.steps.last().map_or(2.0, |s| s.units as f64) * 1.5;
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    for (_, pts) in &lines {
        for &(_, v, l, h) in pts {
            for x in [v, l, h] {
                if x.is_finite() {
                    lo = lo.min(x);
                    hi = hi.max(x);
                }
            }
        }
    }
    let hi = if hi <= lo {
        lo + 1.0
    } else {
        hi + 0.05 * (hi - lo)
    };
    let wmax = widths
        .iter()
        .map(|w| w.1)
        .chain([c.target])
        .fold(0.0, f64::max)
        * 1.15;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (960, 760)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        let (top, bottom) = root.split_vertically(480);
        let mut ctx = ChartBuilder::on(&top)
            .caption(
                format!("{metric} ({scenario}): indices against the design size"),
                ("sans-serif", 18),
            )
            .margin(14)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d((x0..x1).log_scale(), lo..hi)
            .map_err(|e| draw_err(path, e))?;
        ctx.configure_mesh()
            .max_light_lines(0)
            .x_label_formatter(&|x| format!("{x:.0}"))
            .x_desc("base points (replicates for eFAST)")
            .y_desc("index (ST; dgsm for DGSM)")
            .draw()
            .map_err(|e| draw_err(path, e))?;
        for (i, (name, pts)) in lines.iter().enumerate() {
            let col = colour(i);
            ctx.draw_series(LineSeries::new(
                pts.iter().map(|p| (p.0, p.1)),
                col.stroke_width(2),
            ))
            .map_err(|e| draw_err(path, e))?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], col.stroke_width(2)));
            let whiskers = pts
                .iter()
                .filter(|p| p.2.is_finite() && p.3.is_finite())
                .flat_map(|&(x, _, l, h)| {
                    let (a, b) = (x / 1.04, x * 1.04);
                    [
                        vec![(x, l), (x, h)],
                        vec![(a, l), (b, l)],
                        vec![(a, h), (b, h)],
                    ]
                })
                .map(|seg| PathElement::new(seg, col.stroke_width(1)));
            ctx.draw_series(whiskers).map_err(|e| draw_err(path, e))?;
        }
        ctx.configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .draw()
            .map_err(|e| draw_err(path, e))?;
        let mut w = ChartBuilder::on(&bottom)
            .caption("widest interval against the target", ("sans-serif", 16))
            .margin(14)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d((x0..x1).log_scale(), 0.0..wmax.max(1e-9))
            .map_err(|e| draw_err(path, e))?;
        w.configure_mesh()
            .max_light_lines(0)
            .x_label_formatter(&|x| format!("{x:.0}"))
            .x_desc("base points (replicates for eFAST)")
            .y_desc("interval width")
            .draw()
            .map_err(|e| draw_err(path, e))?;
        w.draw_series(LineSeries::new(
            widths.iter().copied(),
            colour(0).stroke_width(2),
        ))
        .map_err(|e| draw_err(path, e))?;
        w.draw_series(
            widths
                .iter()
                .map(|&p| Circle::new(p, 4, colour(0).filled())),
        )
        .map_err(|e| draw_err(path, e))?;
        w.draw_series(LineSeries::new(
            [(x0, c.target), (x1, c.target)],
            RED.stroke_width(1),
        ))
        .map_err(|e| draw_err(path, e))?;
        root.present().map_err(|e| draw_err(path, e))?;
    }
    crate::io::write_atomic(path, svg.as_bytes())
}
