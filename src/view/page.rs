//! The results page of a sweep: `DIR/index.html`, one self-contained file (inline CSS, no
//! script, plots referenced by relative path) that opens from disk with no server. It
//! shows the run's facts (`summary.json`, `manifest.json`), the envelope of every metric
//! with units and the ids where it occurs, the envelopes along each axis, the plots
//! ([`super::plot_sweep_detailed`]) and what every CSV column means.
//!
//! `summary.json` is read loosely (as JSON values), so a page is still written for a
//! folder whose summary lacks a field; an envelope is the labelled
//! `{"min","max","min_id","max_id","unit"}` the sweep writes (anything else shows as `-`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::Value;

use super::columns::Columns;
use super::html::{escape, num, num_of, text_of, unit_cell};
use super::plots::{plot_sweep_detailed, SweepPlots};
use super::sample::MAX_PLOT_POINTS;
use crate::error::Error;

/// What [`results_page`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ResultsPage {
    pub index: PathBuf,
    pub plots: SweepPlots,
}

/// Draws the sweep's plots and writes `dir/index.html` around them. A sweep whose plots
/// cannot be drawn (no key takes two values) still gets a page, which says why.
pub fn results_page(dir: &Path) -> Result<ResultsPage, Error> {
    let plots = match plot_sweep_detailed(dir) {
        Ok(p) => p,
        Err(Error::Usage(why)) => SweepPlots {
            plots: Vec::new(),
            skipped: vec![format!("no plots: {why}")],
        },
        Err(e) => return Err(e),
    };
    let index = write_page(dir, &plots)?;
    Ok(ResultsPage { index, plots })
}

fn read_json(path: &Path) -> Result<Option<Value>, Error> {
    match std::fs::read_to_string(path) {
        Ok(text) => serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| Error::Usage(format!("{}: not valid JSON: {e}", path.display()))),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(Error::io(format!("reading {}", path.display()), e)),
    }
}

/// One envelope as `summary.json` gives it.
#[derive(Debug, Clone, PartialEq)]
struct Env {
    min: f64,
    max: f64,
    min_id: Option<u64>,
    max_id: Option<u64>,
    unit: Option<String>,
}

/// One labelled envelope `{"min","max","min_id","max_id","unit"}` (ids and unit optional).
fn envelope_of(v: &Value) -> Option<Env> {
    let o = v.as_object()?;
    Some(Env {
        min: o.get("min")?.as_f64()?,
        max: o.get("max")?.as_f64()?,
        min_id: o.get("min_id").and_then(Value::as_u64),
        max_id: o.get("max_id").and_then(Value::as_u64),
        unit: o.get("unit").and_then(Value::as_str).map(str::to_string),
    })
}

const CSS: &str = "body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;margin:2rem auto;\
max-width:1400px;padding:0 1rem;color:#1b1b1b;line-height:1.4}\
h1{font-size:1.6rem;margin-bottom:.2rem}h2{font-size:1.25rem;margin-top:2rem;border-bottom:1px solid #ddd}\
table{border-collapse:collapse;margin:.5rem 0;font-size:.9rem}\
th,td{border:1px solid #ccc;padding:.25rem .5rem;text-align:left;vertical-align:top}\
td.n{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}\
th{background:#f3f3f3}.facts th{width:12rem}\
.plots{display:grid;grid-template-columns:repeat(auto-fill,minmax(560px,1fr));gap:1rem}\
figure{margin:0;border:1px solid #ddd;padding:.5rem;background:#fff}\
figure img{width:100%;height:auto}figcaption{font-size:.85rem;color:#444}\
.note{color:#555;font-size:.9rem}details{margin:.4rem 0}summary{cursor:pointer}\
code{background:#f3f3f3;padding:0 .2rem}";

/// Writes `dir/index.html` from the folder's JSON files and `plots`; returns its path.
pub fn write_page(dir: &Path, plots: &SweepPlots) -> Result<PathBuf, Error> {
    let summary = read_json(&dir.join("summary.json"))?.ok_or_else(|| {
        Error::Usage(format!(
            "{} has no summary.json: is it a finished sweep's results folder?",
            dir.display()
        ))
    })?;
    let manifest = read_json(&dir.join("manifest.json"))?.unwrap_or(Value::Null);
    let columns = Columns::read(dir);
    let name = summary
        .get("name")
        .and_then(Value::as_str)
        .unwrap_or("sweep")
        .to_string();
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>elevib sweep {n}</title>\n<style>{CSS}</style>\n</head>\n<body>\n\
         <h1>Sweep <code>{n}</code></h1>\n<p class=\"note\">Results of <code>elevib sweep</code>; \
         this page was written by elevib from the files beside it.</p>\n",
        n = escape(&name)
    );
    facts(&mut h, &summary, &manifest);
    failures(&mut h, dir, &summary);
    super::decisions::section(&mut h, dir, &summary, &columns);
    envelopes(&mut h, &summary, &columns);
    plots_section(&mut h, plots);
    axes(&mut h, &summary, &columns);
    columns_section(&mut h, dir, &columns);
    files(&mut h, dir);
    h.push_str("</body>\n</html>\n");
    let path = dir.join("index.html");
    crate::io::write_atomic(&path, h.as_bytes())?;
    Ok(path)
}

fn facts(h: &mut String, s: &Value, m: &Value) {
    let run = s.get("run").unwrap_or(&Value::Null);
    let mut rows: Vec<(&str, String)> = Vec::new();
    let variants = text_of(s.get("variants"));
    let total = m.get("variants_total").and_then(Value::as_u64);
    rows.push((
        "variants",
        match (m.get("shard").and_then(Value::as_array), total) {
            (Some(sh), Some(t)) if sh.len() == 2 => {
                format!("{variants} (shard {}/{} of {t})", sh[0], sh[1])
            }
            _ => variants,
        },
    ));
    rows.push(("failed", text_of(s.get("failed"))));
    rows.push(("backend", text_of(run.get("backend"))));
    rows.push(("threads", text_of(run.get("threads"))));
    rows.push((
        "wall time",
        run.get("wall_s")
            .and_then(Value::as_f64)
            .map_or("-".into(), |t| format!("{} s", num(t))),
    ));
    rows.push((
        "variants/s",
        num_of(run.get("variants_per_s").unwrap_or(&Value::Null)),
    ));
    rows.push((
        "variant-steps/s",
        num_of(run.get("variant_steps_per_s").unwrap_or(&Value::Null)),
    ));
    if !m.is_null() {
        let dt = match (
            m.get("dt_min").and_then(Value::as_f64),
            m.get("dt_max").and_then(Value::as_f64),
        ) {
            (Some(a), Some(b)) if a == b => format!(" ({} s)", num(a)),
            (Some(a), Some(b)) => format!(" ({} .. {} s)", num(a), num(b)),
            _ => String::new(),
        };
        rows.push(("time step sim.dt", format!("{}{dt}", text_of(m.get("dt")))));
        rows.push(("sweep file", text_of(m.get("sweep_file"))));
        rows.push(("sweep file SHA-256", text_of(m.get("sweep_sha256"))));
        rows.push(("elevib version", text_of(m.get("elevib_version"))));
        rows.push((
            "complete",
            match m.get("complete").and_then(Value::as_bool) {
                Some(true) => "yes".into(),
                Some(false) => "no (an interrupted run: rerun with --resume)".into(),
                None => "-".into(),
            },
        ));
    }
    h.push_str("<h2>Run</h2>\n<table class=\"facts\">\n");
    for (k, v) in rows {
        let _ = writeln!(h, "<tr><th>{k}</th><td>{v}</td></tr>");
    }
    h.push_str("</table>\n");
}

/// The first failed variants with their error text, read from `variants.csv`.
fn failures(h: &mut String, dir: &Path, s: &Value) {
    let failed = s.get("failed").and_then(Value::as_u64).unwrap_or(0);
    if failed == 0 {
        return;
    }
    let _ = writeln!(
        h,
        "<h2>Failed variants</h2>\n<p>{failed} variants failed (invalid parameters at that \
         point of the design); the <code>error</code> column of <code>variants.csv</code> \
         says why. The first few:</p>"
    );
    let Ok(mut rdr) = csv::Reader::from_path(dir.join("variants.csv")) else {
        return;
    };
    let Ok(header) = rdr.headers() else {
        return;
    };
    let (Some(idc), Some(ec)) = (
        header.iter().position(|c| c == "id"),
        header.iter().position(|c| c == "error"),
    ) else {
        return;
    };
    h.push_str("<table>\n<tr><th>id</th><th>error</th></tr>\n");
    // One reused record: the file may hold millions of rows before the tenth failure.
    let mut rec = csv::StringRecord::new();
    let mut shown = 0;
    while shown < 10 && rdr.read_record(&mut rec).unwrap_or(false) {
        if rec.get(ec).is_some_and(|e| !e.trim().is_empty()) {
            shown += 1;
            let _ = writeln!(
                h,
                "<tr><td class=\"n\">{}</td><td>{}</td></tr>",
                escape(rec.get(idc).unwrap_or("")),
                escape(rec.get(ec).unwrap_or(""))
            );
        }
    }
    h.push_str("</table>\n");
}

fn envelopes(h: &mut String, s: &Value, columns: &Columns) {
    let Some(metrics) = s.get("metrics").and_then(Value::as_object) else {
        return;
    };
    h.push_str(
        "<h2>Envelopes</h2>\n<p class=\"note\">Every metric's smallest and largest value over \
         the successful variants and the variant ids (<code>id</code> column of \
         <code>variants.csv</code>) where they occur.</p>\n<table>\n<tr><th>metric</th>\
         <th>unit</th><th>min</th><th>id of min</th><th>max</th><th>id of max</th>\
         <th>variants</th><th>meaning</th></tr>\n",
    );
    for (name, e) in metrics {
        let info = columns.get(name);
        let unit = e
            .get("unit")
            .and_then(Value::as_str)
            .map(str::to_string)
            .or_else(|| info.as_ref().map(|c| c.unit.clone()))
            .unwrap_or_default();
        let meaning = info.map(|c| c.meaning).unwrap_or_default();
        let cell = |k: &str| e.get(k).map_or("-".into(), num_of);
        let id = |k: &str| text_of(e.get(k));
        let _ = writeln!(
            h,
            "<tr><td><code>{}</code></td><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td>\
             <td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td>{}</td></tr>",
            escape(name),
            unit_cell(&unit),
            cell("min"),
            id("min_id"),
            cell("max"),
            id("max_id"),
            id("count"),
            escape(&meaning)
        );
    }
    h.push_str("</table>\n");
}

fn plots_section(h: &mut String, plots: &SweepPlots) {
    h.push_str("<h2>Plots</h2>\n");
    if plots.plots.is_empty() {
        h.push_str("<p>No plots.</p>\n");
    } else {
        let _ = writeln!(
            h,
            "<p class=\"note\">Each variant is a point, coloured by a second swept key; the \
             black lines are the envelope (max solid, min dashed) over the other keys. A plot \
             of more than {MAX_PLOT_POINTS} variants shows {MAX_PLOT_POINTS} of them (the same \
             ones on every run: a sample by id) and says so; its envelope is over all of \
             them.</p>",
        );
        let mut scenarios: Vec<&str> = plots.plots.iter().map(|p| p.scenario.as_str()).collect();
        scenarios.dedup();
        for sc in scenarios {
            if !sc.is_empty() {
                let _ = writeln!(h, "<h3>Scenario {}</h3>", escape(sc));
            }
            h.push_str("<div class=\"plots\">\n");
            for p in plots.plots.iter().filter(|p| p.scenario == sc) {
                let file = p
                    .path
                    .file_name()
                    .map(|f| f.to_string_lossy().into_owned())
                    .unwrap_or_default();
                let src = format!("plots/{file}");
                let sample = if p.sampled() {
                    format!(
                        "; {} of {} variants shown, envelope over all",
                        p.shown, p.variants
                    )
                } else {
                    String::new()
                };
                let _ = writeln!(
                    h,
                    "<figure><a href=\"{s}\"><img src=\"{s}\" alt=\"{t}\" loading=\"lazy\"></a>\
                     <figcaption>{t}{c}</figcaption></figure>",
                    s = escape(&src),
                    t = escape(&p.title),
                    c = escape(&sample)
                );
            }
            h.push_str("</div>\n");
        }
    }
    if !plots.skipped.is_empty() {
        h.push_str("<p class=\"note\">Not drawn:</p>\n<ul class=\"note\">\n");
        for s in &plots.skipped {
            let _ = writeln!(h, "<li>{}</li>", escape(s));
        }
        h.push_str("</ul>\n");
    }
}

fn axes(h: &mut String, s: &Value, columns: &Columns) {
    let Some(axes) = s.get("axes").and_then(Value::as_object) else {
        return;
    };
    if axes.is_empty() {
        return;
    }
    h.push_str(
        "<h2>Along each axis</h2>\n<p class=\"note\">For each value of a swept key (or bin, \
         when it takes more than 64 values), the range of each metric over the other keys, \
         and the ids where the extremes occur.</p>\n",
    );
    for (key, per) in axes {
        let Some(per) = per.as_object() else {
            continue;
        };
        for (scenario, points) in per {
            let Some(points) = points.as_array() else {
                continue;
            };
            let names: Vec<String> = points
                .iter()
                .filter_map(|p| p.get("metrics").and_then(Value::as_object))
                .flat_map(|m| m.keys().cloned())
                .fold(Vec::new(), |mut v, k| {
                    if !v.contains(&k) {
                        v.push(k);
                    }
                    v
                });
            let key_unit = unit_cell(&columns.unit(key));
            let _ = write!(
                h,
                "<details><summary><code>{k}</code> ({key_unit}), {sc}: {n} values</summary>\n\
                 <table>\n<tr><th>{k} ({key_unit})</th><th>variants</th>",
                k = escape(key),
                sc = escape(scenario),
                n = points.len()
            );
            for m in &names {
                let unit = points
                    .iter()
                    .filter_map(|p| p.get("metrics")?.get(m)?.get("unit")?.as_str())
                    .next()
                    .map(str::to_string)
                    .unwrap_or_else(|| columns.unit(m));
                let _ = write!(
                    h,
                    "<th><code>{}</code> ({})</th>",
                    escape(m),
                    unit_cell(&unit)
                );
            }
            h.push_str("</tr>\n");
            for p in points {
                let _ = write!(
                    h,
                    "<tr><td class=\"n\">{}</td><td class=\"n\">{}</td>",
                    p.get("value").map_or("-".into(), num_of),
                    text_of(p.get("count"))
                );
                for m in &names {
                    let cell = p
                        .get("metrics")
                        .and_then(|x| x.get(m))
                        .and_then(envelope_of)
                        .map_or("-".into(), |e| match (e.min_id, e.max_id) {
                            (Some(a), Some(b)) => {
                                format!("{} (id {a}) .. {} (id {b})", num(e.min), num(e.max))
                            }
                            _ => format!("{} .. {}", num(e.min), num(e.max)),
                        });
                    let _ = write!(h, "<td class=\"n\">{cell}</td>");
                }
                h.push_str("</tr>\n");
            }
            h.push_str("</table>\n</details>\n");
        }
    }
}

fn columns_section(h: &mut String, dir: &Path, columns: &Columns) {
    // The file's list when there is one, else the CSV header described from the
    // built-in tables.
    let list: Vec<(String, String, String)> = if columns.has_file {
        columns
            .file_entries()
            .iter()
            .map(|c| (c.name.clone(), c.unit.clone(), c.meaning.clone()))
            .collect()
    } else {
        let header: Vec<String> = csv::Reader::from_path(dir.join("variants.csv"))
            .ok()
            .and_then(|mut r| r.headers().ok().cloned())
            .map(|h| h.iter().map(str::to_string).collect())
            .unwrap_or_default();
        header
            .into_iter()
            .map(|name| {
                let fixed = match name.as_str() {
                    "id" => Some("variant id (the design's row, the same for every shard)"),
                    "scenario" => Some("which excitations the variant runs"),
                    "error" => Some("why the variant failed (empty when it ran)"),
                    _ => None,
                };
                match (fixed, columns.get(&name)) {
                    (Some(m), _) => (name, String::new(), m.to_string()),
                    (None, Some(c)) => (name, c.unit, c.meaning),
                    (None, None) => (name, String::new(), String::new()),
                }
            })
            .collect()
    };
    if list.is_empty() {
        return;
    }
    h.push_str(
        "<h2>Columns of variants.csv</h2>\n<table>\n<tr><th>column</th><th>unit</th>\
         <th>meaning</th></tr>\n",
    );
    for (name, unit, meaning) in list {
        let _ = writeln!(
            h,
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td></tr>",
            escape(&name),
            unit_cell(&unit),
            escape(&meaning)
        );
    }
    h.push_str("</table>\n");
}

fn files(h: &mut String, dir: &Path) {
    let present: Vec<&str> = [
        "variants.csv",
        "summary.json",
        "manifest.json",
        "columns.json",
    ]
    .into_iter()
    .filter(|f| dir.join(f).is_file())
    .collect();
    if present.is_empty() {
        return;
    }
    h.push_str("<h2>Files</h2>\n<ul>\n");
    for f in present {
        let _ = writeln!(h, "<li><a href=\"{f}\">{f}</a></li>");
    }
    h.push_str("</ul>\n");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labelled_envelopes_are_read_and_nothing_else() {
        let new: Value =
            serde_json::json!({"min": 1.0, "max": 2.0, "min_id": 3, "max_id": 4, "unit": "MPa"});
        // A bare pair is no envelope; nor is a label without its numbers.
        assert_eq!(envelope_of(&serde_json::json!([1.0, 2.0])), None);
        assert_eq!(
            envelope_of(&serde_json::json!({"min": 1.0, "unit": "MPa"})),
            None
        );
        let labelled = envelope_of(&new).unwrap();
        assert_eq!(
            labelled,
            Env {
                min: 1.0,
                max: 2.0,
                min_id: Some(3),
                max_id: Some(4),
                unit: Some("MPa".into())
            }
        );
        assert_eq!(escape("<a & \"b\">"), "&lt;a &amp; &quot;b&quot;&gt;");
    }
}
