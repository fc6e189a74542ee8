//! The report being written, shared by every study: markdown tables and number cells,
//! the checked claims with their verdicts, and the charts (one SVG each, linked from the
//! markdown).

use std::fmt::Write as _;
use std::path::PathBuf;

use serde::Serialize;

use crate::chart::{write_chart, Chart, Series, Style};
use crate::error::Error;
use crate::simulate::HistoryRow;

/// What the model says about one claim of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    Holds,
    Fails,
    /// The run could not decide it (quick mode leaves out what the claim needs).
    NotJudged,
}

impl Verdict {
    /// One word or two, for the terminal.
    pub fn word(self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::Fails => "fails",
            Verdict::NotJudged => "not judged",
        }
    }

    /// As the report's markdown prints it.
    pub fn markdown(self) -> &'static str {
        match self {
            Verdict::Holds => "**holds**",
            Verdict::Fails => "**does not hold**",
            Verdict::NotJudged => "*not judged*",
        }
    }
}

/// One claim of the paper checked on the model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Check {
    pub study: String,
    pub claim: String,
    pub paper: String,
    pub elevib: String,
    pub verdict: Verdict,
    /// `verdict == Verdict::Holds` (kept for readers of the older JSON).
    pub holds: bool,
    /// Why it was not judged, or what qualifies the verdict (empty otherwise).
    pub note: String,
}

/// Accumulates the markdown, the plots and the checks.
pub(super) struct Report {
    pub md: String,
    pub out: PathBuf,
    pub quick: bool,
    pub plots: Vec<PathBuf>,
    pub checks: Vec<Check>,
}

impl Report {
    pub fn new(out: PathBuf, quick: bool) -> Report {
        Report {
            md: String::new(),
            out,
            quick,
            plots: Vec::new(),
            checks: Vec::new(),
        }
    }

    /// Writes `chart` as `<out>/<file>` and links it from the markdown.
    pub fn chart(&mut self, file: &str, chart: Chart) -> Result<(), Error> {
        let path = self.out.join(file);
        write_chart(&path, &chart)?;
        let _ = writeln!(self.md, "![{}]({file})\n", chart.title);
        self.plots.push(path);
        Ok(())
    }

    /// Records a claim the run decides whatever its mode.
    pub fn check(&mut self, study: &str, claim: &str, paper: String, elevib: String, holds: bool) {
        let verdict = if holds {
            Verdict::Holds
        } else {
            Verdict::Fails
        };
        self.push(study, claim, paper, elevib, verdict, String::new());
    }

    /// [`Report::check`] with a note that qualifies the verdict (shown beside it and in
    /// the summary).
    pub fn check_noted(
        &mut self,
        study: &str,
        claim: &str,
        paper: String,
        elevib: String,
        holds: bool,
        note: &str,
    ) {
        let verdict = if holds {
            Verdict::Holds
        } else {
            Verdict::Fails
        };
        self.push(study, claim, paper, elevib, verdict, note.to_string());
    }

    /// Records a claim that only the full run can decide: in quick mode it is shown with
    /// its value but marked "not judged", `why_quick` saying what quick mode leaves out.
    pub fn check_full_only(
        &mut self,
        study: &str,
        claim: &str,
        paper: String,
        elevib: String,
        holds: bool,
        why_quick: &str,
    ) {
        if self.quick {
            let note = format!("quick mode: {why_quick}");
            self.push(study, claim, paper, elevib, Verdict::NotJudged, note);
        } else {
            self.check(study, claim, paper, elevib, holds);
        }
    }

    fn push(
        &mut self,
        study: &str,
        claim: &str,
        paper: String,
        elevib: String,
        verdict: Verdict,
        note: String,
    ) {
        let why = if note.is_empty() {
            String::new()
        } else {
            format!(" ({note})")
        };
        let _ = writeln!(
            self.md,
            "- Claim: {claim} (paper: {paper}; elevib: {elevib}) -> {}{why}",
            verdict.markdown()
        );
        self.checks.push(Check {
            study: study.into(),
            claim: claim.into(),
            paper,
            elevib,
            verdict,
            holds: verdict == Verdict::Holds,
            note,
        });
    }
}

/// A markdown table.
pub(super) fn table(headers: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "| {} |", headers.join(" | "));
    let _ = writeln!(
        s,
        "|{}|",
        headers.iter().map(|_| "---").collect::<Vec<_>>().join("|")
    );
    for r in rows {
        let _ = writeln!(s, "| {} |", r.join(" | "));
    }
    s.push('\n');
    s
}

/// Four decimals, `-` for a missing number.
pub(super) fn f4(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.4}")
    } else {
        "-".into()
    }
}

/// elevib / paper to three decimals, `-` where either is missing or the paper's is 0.
pub(super) fn ratio(model: f64, paper: f64) -> String {
    if paper != 0.0 && model.is_finite() && paper.is_finite() {
        format!("{:.3}", model / paper)
    } else {
        "-".into()
    }
}

/// A signed percentage, e.g. `+15.0 %`.
pub(super) fn pct(x: f64) -> String {
    if x.is_finite() {
        format!("{:+.1} %", 100.0 * x)
    } else {
        "-".into()
    }
}

/// One column of recorded rows after `from` as a line series.
pub(super) fn history_series(
    name: &str,
    rows: &[HistoryRow],
    from: f64,
    f: fn(&HistoryRow) -> f64,
) -> Series {
    Series::new(
        name,
        rows.iter()
            .filter(|r| r.t >= from)
            .map(|r| (r.t, f(r)))
            .collect(),
        Style::Line,
    )
}
