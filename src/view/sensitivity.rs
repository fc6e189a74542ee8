//! The results page's sensitivity section of a Saltelli or Morris sweep: for every analysed
//! metric, its index table with intervals and the first-half convergence column, and its
//! tornado chart, with a link to `sensitivity.md`.
//!
//! The report is read loosely (as JSON values) from `DIR/sensitivity/sensitivity.json`,
//! else `DIR/sensitivity.json`, so a page is still written for a report that lacks a field.

use std::fmt::Write as _;
use std::path::Path;

use serde_json::Value;

use super::columns::Columns;
use super::html::{escape, unit_cell};
use super::order::in_reading_order;

/// Where a folder's sensitivity report lies, relative to the folder: its own
/// `sensitivity/` folder first, then the folder itself.
const REPORT_DIRS: &[&str] = &["sensitivity/", ""];

/// A sensitivity report found beside a sweep: the folder it lies in (relative to the
/// sweep's, `""` or `"sensitivity/"`) and its JSON.
pub(super) struct Found {
    pub(super) rel: &'static str,
    pub(super) report: Value,
}

/// The folder's sensitivity report, if it has a readable one.
pub(super) fn find(dir: &Path) -> Option<Found> {
    REPORT_DIRS.iter().find_map(|rel| {
        let text = std::fs::read_to_string(dir.join(rel).join("sensitivity.json")).ok()?;
        let report: Value = serde_json::from_str(&text).ok()?;
        Some(Found { rel, report })
    })
}

/// An index as the page prints it (three decimals, never `-0.000`).
fn idx(v: f64) -> String {
    let s = format!("{v:.3}");
    if s == "-0.000" {
        "0.000".into()
    } else {
        s
    }
}

/// An estimate `{"value", "ci": [lo, hi]}` as `value [lo, hi]` (`-` without a value).
fn estimate(e: Option<&Value>, fmt: fn(f64) -> String) -> String {
    let Some(v) = e.and_then(|e| e.get("value")).and_then(Value::as_f64) else {
        return "-".into();
    };
    let ci = e
        .and_then(|e| e.get("ci"))
        .and_then(Value::as_array)
        .and_then(|c| Some((c.first()?.as_f64()?, c.get(1)?.as_f64()?)));
    match ci {
        Some((lo, hi)) => format!("{} [{}, {}]", fmt(v), fmt(lo), fmt(hi)),
        None => fmt(v),
    }
}

fn number(v: Option<&Value>, fmt: fn(f64) -> String) -> String {
    v.and_then(Value::as_f64).map_or("-".into(), fmt)
}

/// A value in the output's unit, four significant digits.
fn sig(v: f64) -> String {
    super::html::num(v)
}

/// Whether a result had no value of its output in any row (a metric the sweep's
/// scenarios do not compute): the page leaves it out.
fn without_values(r: &Value) -> bool {
    let ex = r.get("exclusions");
    let get = |k: &str| ex.and_then(|e| e.get(k)).and_then(Value::as_u64);
    r.get("indices").is_none_or(Value::is_null)
        && matches!((get("units"), get("empty")), (Some(u), Some(e)) if u > 0 && e == u)
}

/// The file name of a result's tornado chart, as the sensitivity plots name it.
fn plot_name(r: &Value, several_scenarios: bool) -> String {
    let metric = r.get("metric").and_then(Value::as_str).unwrap_or("");
    let scenario = r.get("scenario").and_then(Value::as_str).unwrap_or("");
    if several_scenarios {
        format!("sensitivity_{metric}_{scenario}.svg")
    } else {
        format!("sensitivity_{metric}.svg")
    }
}

/// The section's body for the report of `dir` (nothing when it has none).
pub(super) fn section(dir: &Path, columns: &Columns, h: &mut String) {
    let Some(Found { rel, report }) = find(dir) else {
        return;
    };
    let design = report.get("design").unwrap_or(&Value::Null);
    let method = design.get("method").and_then(Value::as_str).unwrap_or("");
    let confidence = report
        .get("confidence")
        .and_then(Value::as_f64)
        .map_or("-".into(), |c| format!("{:.0} %", c * 100.0));
    let units = design.get("units").and_then(Value::as_u64);
    let what = if method == "morris" {
        "Morris screening"
    } else {
        "Sobol indices"
    };
    let md = format!("{rel}sensitivity.md");
    let _ = writeln!(
        h,
        "<p class=\"note\">{what} of this sweep ({method} design{}), {confidence} bootstrap \
         intervals in brackets. The last column is the same index from the first half of the \
         {} only: close to the full value, the estimate has converged. The full report, with \
         the design and every factor's distribution: <a href=\"{m}\">{m}</a>.</p>",
        units.map_or(String::new(), |u| format!(
            ", {u} {}",
            if method == "morris" {
                "trajectories"
            } else {
                "base points"
            }
        )),
        if method == "morris" {
            "trajectories"
        } else {
            "base points"
        },
        m = escape(&md)
    );
    let mut results: Vec<&Value> = report
        .get("results")
        .and_then(Value::as_array)
        .map(|r| r.iter().filter(|r| !without_values(r)).collect())
        .unwrap_or_default();
    // Ride first, then stress and safety, then fatigue, as everywhere on the page (a
    // stable sort: scenarios keep the report's order within a metric).
    in_reading_order(&mut results, |r| {
        r.get("metric").and_then(Value::as_str).unwrap_or("")
    });
    let several = report
        .get("scenarios")
        .and_then(Value::as_array)
        .is_some_and(|s| s.len() > 1);
    for r in results {
        result(dir, rel, columns, r, several, h);
    }
}

/// One analysed (scenario, metric): heading, index table, tornado chart.
fn result(dir: &Path, rel: &str, columns: &Columns, r: &Value, several: bool, h: &mut String) {
    let metric = r.get("metric").and_then(Value::as_str).unwrap_or("");
    let scenario = r.get("scenario").and_then(Value::as_str).unwrap_or("");
    let unit = r
        .get("unit")
        .and_then(Value::as_str)
        .map_or_else(|| columns.unit(metric), str::to_string);
    let meaning = columns
        .get(metric)
        .map(|c| c.meaning)
        .unwrap_or_else(|| text(r.get("meaning")));
    let _ = writeln!(
        h,
        "<h4><code>{}</code>{}: {}</h4>",
        escape(metric),
        if several {
            format!(", scenario {}", escape(scenario))
        } else {
            String::new()
        },
        escape(&meaning)
    );
    let indices = r.get("indices").filter(|i| !i.is_null());
    let Some(indices) = indices else {
        let _ = writeln!(
            h,
            "<p class=\"note\">Not estimated: {}</p>",
            escape(&text(r.get("note")))
        );
        return;
    };
    h.push_str("<div class=\"sens\">\n");
    let factors = indices
        .get("factors")
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default();
    if indices.get("method").and_then(Value::as_str) == Some("morris") {
        let u = unit_cell(&unit);
        let _ = writeln!(
            h,
            "<table>\n<tr><th>factor</th><th>mu* ({u}) [interval]</th><th>mu ({u})</th>\
             <th>sigma ({u})</th><th>mu* from the first half ({u})</th></tr>"
        );
        for f in &factors {
            let _ = writeln!(
                h,
                "<tr><td><code>{}</code></td><td class=\"n\">{}</td><td class=\"n\">{}</td>\
                 <td class=\"n\">{}</td><td class=\"n\">{}</td></tr>",
                escape(&text(f.get("factor"))),
                estimate(f.get("mu_star"), sig),
                number(f.get("mu"), sig),
                number(f.get("sigma"), sig),
                number(f.get("mu_star_half"), sig)
            );
        }
    } else {
        h.push_str(
            "<table>\n<tr><th>factor</th><th>S1, first order [interval]</th>\
             <th>ST, total [interval]</th><th>ST from the first half</th></tr>\n",
        );
        for f in &factors {
            let _ = writeln!(
                h,
                "<tr><td><code>{}</code></td><td class=\"n\">{}</td><td class=\"n\">{}</td>\
                 <td class=\"n\">{}</td></tr>",
                escape(&text(f.get("factor"))),
                estimate(f.get("s1"), idx),
                estimate(f.get("st"), idx),
                number(f.get("st_half"), idx)
            );
        }
    }
    h.push_str("</table>\n");
    let name = plot_name(r, several);
    let src = [format!("{rel}plots/{name}"), format!("plots/{name}")]
        .into_iter()
        .find(|s| dir.join(s).is_file());
    if let Some(src) = src {
        let _ = writeln!(
            h,
            "<figure><a href=\"{s}\"><img src=\"{s}\" alt=\"tornado chart of {m}\" \
             loading=\"lazy\"></a><figcaption>Tornado chart of <code>{m}</code></figcaption>\
             </figure>",
            s = escape(&src),
            m = escape(metric)
        );
    }
    h.push_str("</div>\n");
}

fn text(v: Option<&Value>) -> String {
    match v {
        Some(Value::String(s)) => s.clone(),
        Some(Value::Null) | None => String::new(),
        Some(v) => v.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimates_read_with_their_interval_and_without_negative_zero() {
        let e = serde_json::json!({"value": 0.5274, "ci": [0.4871, 0.5716]});
        assert_eq!(estimate(Some(&e), idx), "0.527 [0.487, 0.572]");
        let bare = serde_json::json!({"value": -0.0001});
        assert_eq!(estimate(Some(&bare), idx), "0.000");
        assert_eq!(estimate(None, idx), "-");
    }

    #[test]
    fn a_metric_without_values_is_left_out_and_one_with_a_note_is_not() {
        let empty = serde_json::json!({"metric": "ride_acc_max", "indices": null,
            "exclusions": {"units": 100, "failed": 0, "empty": 100, "missing": 0}});
        assert!(without_values(&empty));
        let failed = serde_json::json!({"metric": "acc_pp", "indices": null,
            "exclusions": {"units": 100, "failed": 99, "empty": 0, "missing": 0}});
        assert!(!without_values(&failed));
    }
}
