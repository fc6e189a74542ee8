//! The time-history plot of one fixed-position run (`simulate --plot`): three charts
//! stacked in one SVG, the cabin acceleration with its Wk-weighted version (ISO 18738-1),
//! the rope stress of each section, and the excitation inputs.

use std::path::Path;

use crate::chart::{decimate, write_chart, Chart, Series, Style};
use crate::error::{Error, UsageError};
use crate::excitation::Input;
use crate::metrics::signal::WkFilter;
use crate::model::dofs::RopeSection;
use crate::simulate::HistoryRow;

/// Most points drawn per series (more only thicken the line).
const MAX_POINTS: usize = 4000;

/// The Wk-weighted cabin acceleration of recorded rows (filtered from the first row, from
/// rest), `None` when the rows are too far apart for the filter.
fn wk_weighted(rows: &[HistoryRow]) -> Option<Vec<(f64, f64)>> {
    let dt = rows.get(1)?.t - rows.first()?.t;
    let mut f = WkFilter::new(dt)?;
    Some(rows.iter().map(|r| (r.t, f.step(r.cabin_acc))).collect())
}

fn pick(rows: &[HistoryRow], f: impl Fn(&HistoryRow) -> f64) -> Vec<(f64, f64)> {
    decimate(
        &rows.iter().map(|r| (r.t, f(r))).collect::<Vec<_>>(),
        MAX_POINTS,
    )
}

/// The width and height attributes of an SVG document's root element.
fn size_of(svg: &str) -> Option<(f64, f64)> {
    let root = &svg[svg.find("<svg")?..];
    let root = &root[..root.find('>')?];
    let attr = |name: &str| -> Option<f64> {
        let at = root.find(&format!(" {name}=\""))? + name.len() + 3;
        let rest = &root[at..];
        rest[..rest.find('"')?].trim_end_matches("px").parse().ok()
    };
    Some((attr("width")?, attr("height")?))
}

/// Writes the three charts of `rows` stacked into one SVG at `path`; `title` names the run.
pub fn write_history_plot(path: &Path, rows: &[HistoryRow], title: &str) -> Result<(), Error> {
    if rows.len() < 2 {
        return Err(Error::from(UsageError::Argument {
            what: "--plot".into(),
            problem: "the run recorded fewer than two instants; lower sim.output_every".into(),
        }));
    }
    let mut acc = vec![Series::new(
        "cabin acceleration",
        pick(rows, |r| r.cabin_acc),
        Style::Line,
    )];
    if let Some(wk) = wk_weighted(rows) {
        acc.push(Series::new(
            "Wk-weighted (ISO 18738-1, from the window start)",
            decimate(&wk, MAX_POINTS),
            Style::Line,
        ));
    }
    let stress = RopeSection::ALL
        .iter()
        .enumerate()
        .map(|(i, s)| Series::new(s.name(), pick(rows, |r| r.stress_mpa[i]), Style::Line))
        .collect();
    let names = ["eccentric", "braking", "rail (cabin)", "rail (frame)"];
    let inputs = Input::ALL
        .iter()
        .enumerate()
        .filter(|(i, _)| rows.iter().any(|r| r.inputs[*i] != 0.0))
        .map(|(i, _)| Series::new(names[i], pick(rows, |r| r.inputs[i]), Style::Line))
        .collect();
    let charts = [
        Chart {
            title: format!("{title}: cabin acceleration"),
            x_label: "t (s)".into(),
            y_label: "acceleration (m/s^2)".into(),
            series: acc,
        },
        Chart {
            title: "largest rope stress of each section".into(),
            x_label: "t (s)".into(),
            y_label: "stress (MPa)".into(),
            series: stress,
        },
        Chart {
            title: "excitation inputs (the force terms of each input)".into(),
            x_label: "t (s)".into(),
            y_label: "input".into(),
            series: inputs,
        },
    ];
    let mut parts = Vec::new();
    for (k, c) in charts.iter().enumerate() {
        let part = path.with_extension(format!("part{k}.svg"));
        let written = write_chart(&part, c).and_then(|_| {
            std::fs::read_to_string(&part)
                .map_err(|e| Error::io(format!("reading {}", part.display()), e))
        });
        let _ = std::fs::remove_file(&part);
        parts.push(written?);
    }
    let (mut width, mut y) = (0.0_f64, 0.0);
    let mut body = String::new();
    for p in &parts {
        let (w, h) = size_of(p).unwrap_or((1000.0, 600.0));
        let start = p.find("<svg").unwrap_or(0);
        body.push_str(&p[start..].replacen("<svg", &format!("<svg x=\"0\" y=\"{y}\""), 1));
        body.push('\n');
        width = width.max(w);
        y += h;
    }
    let svg = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" \
         width=\"{width}\" height=\"{y}\" viewBox=\"0 0 {width} {y}\">\n{body}</svg>\n"
    );
    crate::io::write_atomic(path, svg.as_bytes())
}
