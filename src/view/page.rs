//! The results page of a sweep: `DIR/index.html`, one self-contained file (inline CSS, no
//! script, plots referenced by relative path) that opens from disk with no server. It
//! shows the run's facts (`summary.json`, `manifest.json`), the envelope of every metric
//! with units and the ids where it occurs, in the order an engineer reads them (ride,
//! stress and safety, fatigue; bookkeeping apart), the heat maps, the plots
//! ([`super::plot_sweep_with`]) one to a row, the envelopes along each axis and what
//! every CSV column means, in `columns.json`'s words.
//!
//! Each section is one function of [`Page`] in [`SECTIONS`], so a new one is a function
//! and a line there; the sensitivity result of a Saltelli or Morris sweep is
//! [`super::sensitivity`]'s.
//!
//! `summary.json` is read loosely (as JSON values), so a page is still written for a
//! folder whose summary lacks a field; an envelope is the labelled
//! `{"min","max","min_id","max_id","unit"}` the sweep writes (anything else shows as `-`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::Value;

use super::columns::Columns;
use super::draw::plot_sweep_with;
use super::html::{escape, num, num_of, text_of, unit_cell};
use super::order::{in_reading_order, topic, Topic};
use super::plots::{PlotOptions, SweepPlots};
use super::sample::MAX_PLOT_POINTS;
use crate::error::{Error, FolderError};
use crate::metrics::Metrics;

/// What [`results_page`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ResultsPage {
    pub index: PathBuf,
    pub plots: SweepPlots,
}

/// Draws the sweep's plots and writes `dir/index.html` around them. A sweep whose plots
/// cannot be drawn (no key takes two values) still gets a page, which says why.
pub fn results_page(dir: &Path) -> Result<ResultsPage, Error> {
    results_page_with(dir, &PlotOptions::default())
}

/// [`results_page`] with the plots drawn with `options`.
pub fn results_page_with(dir: &Path, options: &PlotOptions) -> Result<ResultsPage, Error> {
    let plots = match plot_sweep_with(dir, options) {
        Ok(p) => p,
        // Rows that give nothing to draw, or a folder without them, still get a page.
        Err(why @ (Error::Invalid(_) | Error::Folder(FolderError::Lacks { .. }))) => SweepPlots {
            skipped: vec![format!("no plots: {why}")],
            ..SweepPlots::default()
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
            .map_err(|e| Error::damaged(path, format!("not valid JSON: {e}"))),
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

/// The page's style. Plots are shown one to a row at about their own size (their text
/// stays readable); a click opens the SVG alone.
const CSS: &str = "body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;margin:2rem auto;\
max-width:1400px;padding:0 1rem;color:#1b1b1b;line-height:1.4}\
h1{font-size:1.6rem;margin-bottom:.2rem}h2{font-size:1.25rem;margin-top:2rem;border-bottom:1px solid #ddd}\
h3{font-size:1.1rem;margin-top:1.5rem}h4{font-size:1rem;margin:1.2rem 0 .3rem}\
table{border-collapse:collapse;margin:.5rem 0;font-size:.9rem}\
th,td{border:1px solid #ccc;padding:.25rem .5rem;text-align:left;vertical-align:top}\
td.n{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}\
th{background:#f3f3f3}.facts th{width:12rem}th.topic{background:#e4e9f0}\
.plots{display:grid;grid-template-columns:repeat(auto-fill,minmax(min(100%,1100px),1fr));gap:1rem}\
figure{margin:0;border:1px solid #ddd;padding:.5rem;background:#fff}\
figure img{max-width:100%;height:auto;display:block}figcaption{font-size:.85rem;color:#444}\
.note{color:#555;font-size:.9rem}details{margin:.4rem 0}summary{cursor:pointer}\
code{background:#f3f3f3;padding:0 .2rem}\
.sens{display:flex;flex-wrap:wrap;gap:1rem;align-items:flex-start}.sens figure{flex:1 1 520px;max-width:980px}";

/// What every section reads: the folder's JSON files, its columns and its plots.
struct Page<'a> {
    dir: &'a Path,
    summary: Value,
    manifest: Value,
    columns: Columns,
    plots: &'a SweepPlots,
}

/// One section: its anchor and heading, and the function that writes its body
/// (nothing when it has nothing to show: then the heading is left out too).
struct Section {
    id: &'static str,
    title: &'static str,
    write: fn(&Page, &mut String),
}

/// The page's sections, in order.
const SECTIONS: &[Section] = &[
    Section {
        id: "run",
        title: "Run",
        write: |p, h| p.facts(h),
    },
    Section {
        id: "failed",
        title: "Failed variants",
        write: |p, h| p.failures(h),
    },
    Section {
        id: "decisions",
        title: "",
        write: |p, h| super::decisions::section(h, p.dir, &p.summary, &p.columns),
    },
    Section {
        id: "envelopes",
        title: "Envelopes",
        write: |p, h| p.envelopes(h),
    },
    Section {
        id: "sensitivity",
        title: "Sensitivity",
        write: |p, h| super::sensitivity::section(p.dir, &p.columns, h),
    },
    Section {
        id: "maps",
        title: "Maps",
        write: |p, h| p.maps(h),
    },
    Section {
        id: "plots",
        title: "Plots",
        write: |p, h| p.plots(h),
    },
    Section {
        id: "axes",
        title: "Along each axis",
        write: |p, h| p.axes(h),
    },
    Section {
        id: "columns",
        title: "Columns",
        write: |p, h| p.columns_section(h),
    },
    Section {
        id: "files",
        title: "Files",
        write: |p, h| p.files(h),
    },
];

/// Writes `dir/index.html` from the folder's JSON files and `plots`; returns its path.
pub fn write_page(dir: &Path, plots: &SweepPlots) -> Result<PathBuf, Error> {
    let summary = read_json(&dir.join("summary.json"))?.ok_or_else(|| {
        Error::from(FolderError::Lacks {
            dir: dir.display().to_string(),
            file: "summary.json",
            hint: ": is it a finished sweep's results folder?",
        })
    })?;
    let page = Page {
        dir,
        summary,
        manifest: read_json(&dir.join("manifest.json"))?.unwrap_or(Value::Null),
        columns: Columns::read(dir),
        plots,
    };
    let name = page
        .summary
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
    // Each section with something to show, under its heading (an anchor for links
    // into the page from outside).
    for s in SECTIONS {
        let mut body = String::new();
        (s.write)(&page, &mut body);
        if !body.is_empty() {
            // A section without a title writes its own headings.
            if !s.title.is_empty() {
                let _ = writeln!(h, "<h2 id=\"{}\">{}</h2>", s.id, s.title);
            }
            h.push_str(&body);
        }
    }
    h.push_str("</body>\n</html>\n");
    let path = dir.join("index.html");
    crate::io::write_atomic(&path, h.as_bytes())?;
    Ok(path)
}

/// A metric's unit: the summary's label, else the column's.
fn unit_of(e: &Value, columns: &Columns, name: &str) -> String {
    e.get("unit")
        .and_then(Value::as_str)
        .map(str::to_string)
        .unwrap_or_else(|| columns.unit(name))
}

impl Page<'_> {
    /// Whether column `name` is one the page leaves out (no value in any row).
    fn hidden(&self, name: &str) -> bool {
        self.plots.empty_columns.iter().any(|c| c == name)
    }
    fn facts(&self, h: &mut String) {
        let (s, m) = (&self.summary, &self.manifest);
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
        h.push_str("<table class=\"facts\">\n");
        for (k, v) in rows {
            let _ = writeln!(h, "<tr><th>{k}</th><td>{v}</td></tr>");
        }
        h.push_str("</table>\n");
    }

    /// The first failed variants with their error text, read from `variants.csv`.
    fn failures(&self, h: &mut String) {
        let (dir, s) = (self.dir, &self.summary);
        let failed = s.get("failed").and_then(Value::as_u64).unwrap_or(0);
        if failed == 0 {
            return;
        }
        let _ = writeln!(
            h,
            "<p>{failed} variants failed (invalid parameters at that \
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

    /// The envelope table: result metrics by topic, then the bookkeeping apart.
    fn envelopes(&self, h: &mut String) {
        let Some(metrics) = self.summary.get("metrics").and_then(Value::as_object) else {
            return;
        };
        let mut names: Vec<&String> = metrics.keys().filter(|n| !self.hidden(n)).collect();
        in_reading_order(&mut names, |n| n.as_str());
        let (book, results): (Vec<&String>, Vec<&String>) = names
            .into_iter()
            .partition(|n| topic(n) == Topic::Bookkeeping);
        h.push_str(
            "<p class=\"note\">Every metric's smallest and largest value over the successful \
             variants and the variant ids (<code>id</code> column of <code>variants.csv</code>) \
             where they occur: ride first, then stress and safety, then fatigue.</p>\n",
        );
        let head = "<table>\n<tr><th>metric</th><th>unit</th><th>min</th><th>id of min</th>\
                    <th>max</th><th>id of max</th><th>variants</th><th>meaning</th></tr>\n";
        h.push_str(head);
        let mut current = None;
        for name in results {
            let t = topic(name);
            if current != Some(t) {
                current = Some(t);
                let _ = writeln!(
                    h,
                    "<tr><th class=\"topic\" colspan=\"8\">{}</th></tr>",
                    t.heading()
                );
            }
            self.envelope_row(h, name, &metrics[name.as_str()]);
        }
        h.push_str("</table>\n");
        if !book.is_empty() {
            h.push_str(
                "<h3>Bookkeeping</h3>\n<p class=\"note\">How the variants were integrated, \
                 not results.</p>\n",
            );
            h.push_str(head);
            for name in book {
                self.envelope_row(h, name, &metrics[name.as_str()]);
            }
            h.push_str("</table>\n");
        }
    }

    fn envelope_row(&self, h: &mut String, name: &str, e: &Value) {
        let unit = unit_of(e, &self.columns, name);
        let meaning = self
            .columns
            .get(name)
            .map(|c| c.meaning)
            .unwrap_or_default();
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

    /// A figure of one SVG in `plots/`, linked to the file itself.
    fn figure(h: &mut String, path: &Path, title: &str, caption: &str) {
        let file = path
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default();
        let src = format!("plots/{file}");
        let _ = writeln!(
            h,
            "<figure><a href=\"{s}\"><img src=\"{s}\" alt=\"{t}\" loading=\"lazy\"></a>\
             <figcaption>{t}{c}</figcaption></figure>",
            s = escape(&src),
            t = escape(title),
            c = escape(caption)
        );
    }

    /// The heat maps, by scenario.
    fn maps(&self, h: &mut String) {
        let maps = &self.plots.maps;
        if maps.is_empty() {
            return;
        }
        let _ = writeln!(
            h,
            "<p class=\"note\">Each metric over two swept keys with few values: a cell is the \
             largest value of the variants with that pair of values, over every other key \
             (the worst case there). The colour scale is logarithmic for a metric that spans \
             more than three decades.</p>"
        );
        let mut scenarios: Vec<&str> = maps.iter().map(|m| m.scenario.as_str()).collect();
        scenarios.dedup();
        for sc in scenarios {
            if !sc.is_empty() {
                let _ = writeln!(h, "<h3>Scenario {}</h3>", escape(sc));
            }
            h.push_str("<div class=\"plots\">\n");
            for m in maps.iter().filter(|m| m.scenario == sc) {
                let cap = format!("; {} x {} cells", m.x_levels, m.y_levels);
                Self::figure(h, &m.path, &m.title, &cap);
            }
            h.push_str("</div>\n");
        }
    }

    /// The envelope plots, by scenario and metric (in reading order), one to a row.
    fn plots(&self, h: &mut String) {
        let plots = self.plots;
        if plots.plots.is_empty() {
            h.push_str("<p>No plots.</p>\n");
        } else {
            let _ = writeln!(
                h,
                "<p class=\"note\">Each variant is a point, coloured by a second swept key (a \
                 colour bar when it takes more than 8 values); the grey band between the black \
                 lines is the envelope (max solid, min dashed) over the other keys. A metric \
                 that spans more than three decades has a log axis. A plot of more than \
                 {MAX_PLOT_POINTS} variants shows {MAX_PLOT_POINTS} of them (the same ones on \
                 every run: a sample by id) and says so; its envelope is over all of them. \
                 Click a plot to open it alone.</p>",
            );
            let mut scenarios: Vec<&str> =
                plots.plots.iter().map(|p| p.scenario.as_str()).collect();
            scenarios.dedup();
            for sc in scenarios {
                if !sc.is_empty() {
                    let _ = writeln!(h, "<h3>Scenario {}</h3>", escape(sc));
                }
                let mut metrics: Vec<&str> = Vec::new();
                for p in plots.plots.iter().filter(|p| p.scenario == sc) {
                    if !metrics.contains(&p.metric.as_str()) {
                        metrics.push(&p.metric);
                    }
                }
                in_reading_order(&mut metrics, |m| m);
                for metric in metrics {
                    let meaning = self.columns.axis_label(metric);
                    let _ = writeln!(
                        h,
                        "<h4><code>{}</code>: {}</h4>\n<div class=\"plots\">",
                        escape(metric),
                        escape(&meaning)
                    );
                    for p in plots
                        .plots
                        .iter()
                        .filter(|p| p.scenario == sc && p.metric == metric)
                    {
                        let sample = if p.sampled() {
                            format!(
                                "; {} of {} variants shown, envelope over all",
                                p.shown, p.variants
                            )
                        } else {
                            String::new()
                        };
                        Self::figure(h, &p.path, &p.title, &sample);
                    }
                    h.push_str("</div>\n");
                }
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
    fn axes(&self, h: &mut String) {
        let columns = &self.columns;
        let Some(axes) = self.summary.get("axes").and_then(Value::as_object) else {
            return;
        };
        if axes.is_empty() {
            return;
        }
        h.push_str(
            "<p class=\"note\">For each value of a swept key (or bin, \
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
                let mut names: Vec<String> = points
                    .iter()
                    .filter_map(|p| p.get("metrics").and_then(Value::as_object))
                    .flat_map(|m| m.keys().cloned())
                    .fold(Vec::new(), |mut v, k| {
                        if !v.contains(&k) {
                            v.push(k);
                        }
                        v
                    });
                names.retain(|n| !self.hidden(n));
                in_reading_order(&mut names, |n| n.as_str());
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

    /// What every column of `variants.csv` means, in `columns.json`'s words (the CSV header
    /// described the same way without one): the columns that identify a variant, its
    /// metrics in reading order, the error, then the bookkeeping. Metric columns without a
    /// value in any row are left out.
    fn columns_section(&self, h: &mut String) {
        let columns = &self.columns;
        let names: Vec<String> = if columns.has_file {
            columns
                .file_entries()
                .iter()
                .map(|c| c.name.clone())
                .collect()
        } else {
            csv::Reader::from_path(self.dir.join("variants.csv"))
                .ok()
                .and_then(|mut r| r.headers().ok().cloned())
                .map(|h| h.iter().map(str::to_string).collect())
                .unwrap_or_default()
        };
        let is_metric = |n: &str| Metrics::column(n).is_some() || topic(n) != Topic::Other;
        let mut names: Vec<String> = names.into_iter().filter(|n| !self.hidden(n)).collect();
        // What identifies a variant and whether it ran first (in file order), then the
        // metrics by topic, then the bookkeeping.
        let rank = |n: &str| match (n, is_metric(n)) {
            ("error", _) | (_, false) => 0,
            _ if topic(n) == Topic::Bookkeeping => 3,
            _ => 1,
        };
        in_reading_order(&mut names, |n| n.as_str());
        names.sort_by_key(|n| rank(n));
        if names.is_empty() {
            return;
        }
        h.push_str(
            "<p class=\"note\">The columns of <code>variants.csv</code>, as \
             <code>columns.json</code> describes them.</p>\n<table>\n<tr><th>column</th>\
             <th>unit</th><th>meaning</th></tr>\n",
        );
        let mut current = None;
        for name in names {
            let r = rank(&name);
            if r == 1 || r == 3 {
                let t = topic(&name);
                if current != Some(t) {
                    current = Some(t);
                    let _ = writeln!(
                        h,
                        "<tr><th class=\"topic\" colspan=\"3\">{}</th></tr>",
                        t.heading()
                    );
                }
            }
            let info = columns.get(&name);
            let _ = writeln!(
                h,
                "<tr><td><code>{}</code></td><td>{}</td><td>{}</td></tr>",
                escape(&name),
                unit_cell(&info.as_ref().map(|c| c.unit.clone()).unwrap_or_default()),
                escape(&info.map(|c| c.meaning).unwrap_or_default())
            );
        }
        h.push_str("</table>\n");
    }
    fn files(&self, h: &mut String) {
        let dir = self.dir;
        let present: Vec<&str> = [
            "variants.csv",
            "summary.json",
            "manifest.json",
            "columns.json",
        ]
        .into_iter()
        .filter(|f| dir.join(f).is_file())
        .collect();
        let report = super::sensitivity::find(dir).map(|f| format!("{}sensitivity.md", f.rel));
        let present: Vec<&str> = present
            .into_iter()
            .chain(report.as_deref().filter(|m| dir.join(m).is_file()))
            .collect();
        if present.is_empty() {
            return;
        }
        h.push_str("<ul>\n");
        for f in present {
            let _ = writeln!(h, "<li><a href=\"{f}\">{f}</a></li>");
        }
        h.push_str("</ul>\n");
    }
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
