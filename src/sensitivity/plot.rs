//! Tornado / bar SVGs of a sensitivity report (plotters, the palette and error helper of
//! [`crate::chart`]): per (scenario, metric, method), one row per factor sorted by
//! importance, Sobol S1 and ST bars (or Morris mu* and sigma, or one or two columns of
//! another method's table) with the bootstrap interval as whiskers, written to
//! `DIR/plots/` under [`plot_name`]; and per (scenario, metric) of a sweep run until its
//! intervals were narrow, the indices and the widest interval against the design size.

use std::path::{Path, PathBuf};

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::indices::{Estimate, Indices, TableResult, TermKind};
use super::method::AnalysisMethod;
use super::result::{plot_name, MetricResult, Report};
use crate::chart::{colour, draw_err};
use crate::error::Error;

/// One bar of a row: its value and interval.
struct Bar {
    est: Estimate,
}

/// A factor's name and its bars.
type Row = (String, Vec<Bar>);

/// Draws every analysed result of `report`; returns the files written.
pub fn plot_report(dir: &Path, report: &Report) -> Result<Vec<PathBuf>, Error> {
    let out = dir.join("plots");
    std::fs::create_dir_all(&out)
        .map_err(|e| Error::io(format!("creating {}", out.display()), e))?;
    let several = report.scenarios.len() > 1;
    let mut files = Vec::new();
    for r in &report.results {
        if r.analysis.indices.is_none() {
            continue;
        }
        let path = out.join(plot_name(r, several));
        draw(&path, r, report.confidence)?;
        files.push(path);
    }
    if let Some(c) = &report.convergence {
        files.extend(super::plot_convergence::plot(&out, c, several)?);
    }
    Ok(files)
}

/// The columns a method's bars show, with their legend names.
fn table_bars(m: AnalysisMethod) -> &'static [(&'static str, &'static str)] {
    match m {
        AnalysisMethod::Fast => &[("S1", "S1 (first order)"), ("ST", "ST (total)")],
        AnalysisMethod::RbdFast => &[("S1", "S1 (first order)")],
        AnalysisMethod::Delta => &[
            ("delta", "delta (moment-independent)"),
            ("S1", "S1 (first order)"),
        ],
        AnalysisMethod::Pawn => &[
            ("median", "median KS over slices"),
            ("maximum", "maximum KS over slices"),
        ],
        AnalysisMethod::Dgsm => &[("dgsm", "DGSM bound on ST")],
        AnalysisMethod::Ff => &[("ME", "main effect")],
        AnalysisMethod::Hdmr => &[("S", "S (first order)"), ("ST", "ST (sum over terms)")],
        AnalysisMethod::Rsa => &[("KS", "KS (passing against failing rows)")],
        AnalysisMethod::Sobol | AnalysisMethod::Morris => &[],
    }
}

/// The bars of a method's table: its factors (groups, dummies) and the shown columns.
fn table_rows(r: &MetricResult, t: &TableResult) -> Option<(Vec<Row>, Vec<String>, String)> {
    let m = r.analysis.method?;
    let cols: Vec<(usize, &str)> = table_bars(m)
        .iter()
        .filter_map(|&(c, label)| Some((t.columns.iter().position(|n| n == c)?, label)))
        .collect();
    if cols.is_empty() {
        return None;
    }
    let rows = t
        .terms
        .iter()
        .filter(|row| {
            matches!(
                row.kind,
                TermKind::Factor | TermKind::Group | TermKind::Dummy
            )
        })
        .map(|row| {
            let bars = cols
                .iter()
                .map(|&(c, _)| Bar {
                    est: row.values.get(c).copied().flatten().unwrap_or(Estimate {
                        value: f64::NAN,
                        ci: None,
                    }),
                })
                .collect();
            (row.name.clone(), bars)
        })
        .collect();
    let x_desc = match m {
        AnalysisMethod::Ff => format!(
            "{} main effect{}",
            r.metric,
            if r.unit.is_empty() {
                String::new()
            } else {
                format!(" ({})", r.unit)
            }
        ),
        AnalysisMethod::Pawn | AnalysisMethod::Rsa => "Kolmogorov-Smirnov distance".into(),
        _ => "index".into(),
    };
    Some((rows, cols.iter().map(|c| c.1.to_string()).collect(), x_desc))
}

/// The bars of one result: rows (factor, bars) in drawing order, the two bars' names and
/// the x axis' description; `None` for a result without indices.
fn bars_of(r: &MetricResult) -> Option<(Vec<Row>, Vec<String>, String)> {
    let (mut rows, names, x_desc): (Vec<Row>, Vec<String>, String) = match &r.analysis.indices {
        Some(Indices::Sobol(res)) => (
            res.factors
                .iter()
                .map(|f| (f.factor.clone(), vec![Bar { est: f.s1 }, Bar { est: f.st }]))
                .collect(),
            vec!["S1 (first order)".into(), "ST (total)".into()],
            "Sobol index (share of the variance)".into(),
        ),
        Some(Indices::Morris(res)) => (
            res.factors
                .iter()
                .map(|f| {
                    let sigma = Estimate {
                        value: f.sigma,
                        ci: None,
                    };
                    (
                        f.factor.clone(),
                        vec![Bar { est: f.mu_star }, Bar { est: sigma }],
                    )
                })
                .collect(),
            vec![
                "mu* (mean |elementary effect|)".into(),
                "sigma (spread of the effects)".into(),
            ],
            format!(
                "{} per full factor range{}",
                r.metric,
                if r.unit.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", r.unit)
                }
            ),
        ),
        Some(other) => table_rows(r, other.table()?)?,
        None => return None,
    };
    // Ascending, so the largest (ST, or Morris mu*, or the table's lead) is at the top.
    let lead = match &r.analysis.indices {
        Some(Indices::Sobol(_)) => 1,
        Some(Indices::Fast(_)) | Some(Indices::Hdmr(_)) => names.len() - 1,
        _ => 0,
    };
    let key = |row: &Row| {
        let v = row.1[lead].est.value;
        if matches!(r.analysis.indices, Some(Indices::Ff(_))) {
            v.abs()
        } else {
            v
        }
    };
    rows.sort_by(|a, b| key(a).total_cmp(&key(b)));
    Some((rows, names, x_desc))
}

/// The x range that holds every finite bar and whisker, from 0 unless a value is below.
fn x_range(rows: &[Row]) -> (f64, f64) {
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    for (_, bars) in rows {
        for b in bars {
            let [l, h] = b.est.ci.unwrap_or([b.est.value, b.est.value]);
            for v in [b.est.value, l, h] {
                if v.is_finite() {
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
            }
        }
    }
    if hi <= lo {
        hi = lo + 1.0;
    }
    let pad = 0.05 * (hi - lo);
    (if lo < 0.0 { lo - pad } else { 0.0 }, hi + pad)
}

/// The chart context of the bars: x the statistic, y the factor rows.
type Ctx<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Bar `series` of every row (0 in the upper half of its row, 1 in the lower) with its
/// interval as a whisker, and its legend entry.
fn draw_bars(ctx: &mut Ctx<'_, '_>, rows: &[Row], series: usize, name: &str) -> Result<(), String> {
    let c = colour(series);
    let single = rows.first().is_some_and(|r| r.1.len() == 1);
    let (top, bottom) = if single {
        (0.3, -0.3)
    } else if series == 0 {
        (0.38, 0.02)
    } else {
        (-0.02, -0.38)
    };
    let rects: Vec<Rectangle<(f64, f64)>> = rows
        .iter()
        .enumerate()
        .filter(|(_, (_, bars))| bars[series].est.value.is_finite())
        .map(|(y, (_, bars))| {
            let y = y as f64;
            Rectangle::new(
                [(0.0, y + bottom), (bars[series].est.value, y + top)],
                c.mix(0.75).filled(),
            )
        })
        .collect();
    ctx.draw_series(rects)
        .map_err(|e| e.to_string())?
        .label(name)
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], c.mix(0.75).filled()));
    let mut whiskers = Vec::new();
    for (y, (_, bars)) in rows.iter().enumerate() {
        if let Some([l, h]) = bars[series].est.ci {
            let ym = y as f64 + (top + bottom) / 2.0;
            let cap = 0.1;
            for seg in [
                vec![(l, ym), (h, ym)],
                vec![(l, ym - cap), (l, ym + cap)],
                vec![(h, ym - cap), (h, ym + cap)],
            ] {
                whiskers.push(PathElement::new(seg, BLACK.stroke_width(1)));
            }
        }
    }
    ctx.draw_series(whiskers).map_err(|e| e.to_string())?;
    Ok(())
}

fn draw(path: &Path, r: &MetricResult, confidence: f64) -> Result<(), Error> {
    let Some((rows, names, x_desc)) = bars_of(r) else {
        return Ok(());
    };
    let k = rows.len();
    let (x0, x1) = x_range(&rows);
    let label_w = rows
        .iter()
        .map(|(n, _)| n.len())
        .max()
        .unwrap_or(10)
        .clamp(10, 48) as u32
        * 8
        + 20;
    let height = 150 + 46 * k as u32;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (960, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        let what = match &r.analysis.indices {
            Some(Indices::Sobol(_)) => "Sobol indices".to_string(),
            Some(Indices::Morris(_)) => "Morris screening".to_string(),
            Some(other) => {
                let m = r.analysis.method.map_or("", |m| m.name());
                match other.table().and_then(|t| t.split.as_ref()) {
                    Some(sp) => format!("{m} against {}", sp.text),
                    None => m.to_string(),
                }
            }
            None => String::new(),
        };
        let title = format!(
            "{} ({}): {what} {}",
            r.metric,
            r.scenario,
            format_args!("with {:.0} % bootstrap intervals", confidence * 100.0)
        );
        let mut ctx = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(14)
            .x_label_area_size(45)
            .y_label_area_size(label_w)
            .build_cartesian_2d(x0..x1, -0.5..(k as f64 - 0.5))
            .map_err(|e| draw_err(path, e))?;
        ctx.configure_mesh()
            .disable_y_mesh()
            .y_labels(0)
            .x_desc(x_desc.as_str())
            .draw()
            .map_err(|e| draw_err(path, e))?;
        for (series, name) in names.iter().enumerate() {
            draw_bars(&mut ctx, &rows, series, name).map_err(|e| draw_err(path, e))?;
        }
        ctx.configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .draw()
            .map_err(|e| draw_err(path, e))?;
        // Factor names beside their rows, right-aligned against the plot area.
        let style = ("sans-serif", 14)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Right, VPos::Center));
        for (y, (name, _)) in rows.iter().enumerate() {
            let (px, py) = ctx.backend_coord(&(x0, y as f64));
            root.draw(&Text::new(name.clone(), (px - 8, py), style.clone()))
                .map_err(|e| draw_err(path, e))?;
        }
        root.present().map_err(|e| draw_err(path, e))?;
    }
    crate::io::write_atomic(path, svg.as_bytes())
}
