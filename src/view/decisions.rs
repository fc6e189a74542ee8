//! The results page's answers: how many variants pass each limit and all of them, the
//! best passing design with its parameter values, and for every metric (ride, stress and
//! safety, fatigue; bookkeeping apart) the worst and best variant by scenario and swept
//! values. Read from `summary.json`'s `decisions`, or judged here against the built-in
//! rope check for a folder whose summary has none (a merge, an older sweep).

use std::fmt::Write as _;
use std::path::Path;

use serde_json::Value;

use super::columns::Columns;
use super::html::{escape, num, unit_cell};
use crate::decisions::text::values_text;
use crate::decisions::{judge_dir, Criteria, Decisions, Design};

/// The decisions of the folder: the summary's, else judged now (`None` when neither works).
fn decisions_of(dir: &Path, summary: &Value) -> Option<Decisions> {
    summary
        .get("decisions")
        .and_then(|d| serde_json::from_value(d.clone()).ok())
        .or_else(|| judge_dir(dir, &Criteria::built_in()).ok())
}

/// Writes the verdicts and the worst / best designs sections.
pub(super) fn section(h: &mut String, dir: &Path, summary: &Value, columns: &Columns) {
    let Some(d) = decisions_of(dir, summary) else {
        return;
    };
    verdicts(h, &d);
    extremes(h, &d, columns);
}

fn verdicts(h: &mut String, d: &Decisions) {
    let _ = writeln!(
        h,
        "<h2 id=\"verdicts\">Limits and verdicts</h2>\n<p class=\"note\">Each limit counted over \
         the {} variants that ran{}; a trip's ride limits apply to trips only. Limits come \
         from the sweep file's <code>[limits]</code>, <code>--limit</code>, and the EN \
         81-20/-50 rope check built in.</p>\n<table>\n<tr><th>limit</th><th>from</th>\
         <th>pass</th><th>fail</th><th>no value</th></tr>",
        d.variants,
        if d.failed > 0 {
            format!(" ({} failed to run)", d.failed)
        } else {
            String::new()
        }
    );
    for c in &d.limits {
        let _ = writeln!(
            h,
            "<tr><td><code>{}</code></td><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td>\
             <td class=\"n\">{}</td></tr>",
            escape(&c.criterion.limit.to_string()),
            escape(c.criterion.source.label()),
            c.pass,
            c.fail,
            c.no_value
        );
    }
    let _ = writeln!(
        h,
        "<tr><th>every limit</th><td></td><td class=\"n\">{}</td><td class=\"n\">{}</td><td></td></tr>\n\
         </table>\n<p>{} of {} design points pass every limit in every scenario.</p>",
        d.pass_all,
        d.variants - d.pass_all,
        d.designs_pass_all,
        d.designs
    );
    let _ = writeln!(
        h,
        "<p><strong>Best passing design</strong> ({}): {}</p>",
        escape(&format!("by {} over its scenarios", d.objective)),
        escape(d.best_line().split_once(": ").map_or("", |(_, t)| t))
    );
    if let Some(b) = &d.best {
        h.push_str("<table>\n<tr><th>key</th><th>value</th><th>unit</th></tr>\n");
        for (k, v) in d.keys.iter().zip(&b.values) {
            let unit = crate::params::keys::lookup(k).map_or("", |s| s.unit);
            let _ = writeln!(
                h,
                "<tr><td><code>{}</code></td><td class=\"n\">{}</td><td>{}</td></tr>",
                escape(k),
                num(*v),
                unit_cell(unit)
            );
        }
        h.push_str("</table>\n");
    }
}

fn design_cell(keys: &[String], d: &Design) -> String {
    format!(
        "id {} <code>{}</code>: {}",
        d.id,
        escape(&d.scenario),
        escape(&values_text(keys, &d.values))
    )
}

fn extremes(h: &mut String, d: &Decisions, columns: &Columns) {
    h.push_str(
        "<h2 id=\"worst-best\">Worst and best designs</h2>\n<p class=\"note\">For every metric, \
         the variant at its worst end (the largest value; the smallest for safety factors, \
         lives and the smallest rope stress) and at its best, with its scenario and swept \
         values (the <code>id</code> column of <code>variants.csv</code>; rerun one with \
         <code>elevib simulate --from DIR --id N</code>). Ride first, then stress and \
         safety, then fatigue.</p>\n<table>\n<tr><th>metric</th><th>unit</th><th>worst</th>\
         <th>worst variant</th><th>best</th><th>best variant</th><th>variants</th>\
         <th>meaning</th></tr>\n",
    );
    let mut group = "";
    let mut bookkeeping = Vec::new();
    for e in &d.extremes {
        if e.group == crate::decisions::Group::Bookkeeping.title() {
            bookkeeping.push(e);
            continue;
        }
        if e.group != group {
            group = &e.group;
            let _ = writeln!(h, "<tr><th colspan=\"8\">{}</th></tr>", escape(group));
        }
        let meaning = columns
            .get(&e.metric)
            .map(|c| c.meaning)
            .unwrap_or_default();
        let _ = writeln!(
            h,
            "<tr><td><code>{}</code></td><td>{}</td><td class=\"n\">{}</td><td>{}</td>\
             <td class=\"n\">{}</td><td>{}</td><td class=\"n\">{}</td><td>{}</td></tr>",
            escape(&e.metric),
            unit_cell(&e.unit),
            num(e.worst.value),
            design_cell(&d.keys, &e.worst),
            num(e.best.value),
            design_cell(&d.keys, &e.best),
            e.count,
            escape(&meaning)
        );
    }
    h.push_str("</table>\n");
    if bookkeeping.is_empty() {
        return;
    }
    h.push_str(
        "<details><summary>Bookkeeping: time step and steps (how the runs were integrated; \
         each row's <code>check</code> guards it against edits)</summary>\n<table>\n\
         <tr><th>column</th><th>unit</th><th>smallest</th><th>largest</th></tr>\n",
    );
    for e in bookkeeping {
        let (lo, hi) = (
            e.worst.value.min(e.best.value),
            e.worst.value.max(e.best.value),
        );
        let _ = writeln!(
            h,
            "<tr><td><code>{}</code></td><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td></tr>",
            escape(&e.metric),
            unit_cell(&e.unit),
            num(lo),
            num(hi)
        );
    }
    h.push_str("</table>\n</details>\n");
}
