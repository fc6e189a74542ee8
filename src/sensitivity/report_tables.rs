//! The parts of `sensitivity.md` and of the terminal summary beside Sobol and Morris:
//! the other designs' descriptions, one table per method (eFAST, RBD-FAST, delta, PAWN,
//! DGSM, ff, HDMR, regional sensitivity with its pass fractions per factor bin), the
//! comparison of the methods (ranking, disagreements, factors that can be fixed) and the
//! convergence of a sweep run until its intervals were narrow enough.

use std::fmt::Write;

use super::indices::{Estimate, Indices, TableResult, TermKind, TermRow};
use super::method::AnalysisMethod;
use super::report::{ci, idx, sig};
use super::result::{convergence_plot_name, DesignInfo, MetricResult, Report};
use crate::sweep::design::short;

/// How a column is printed: an index (3 decimals) or a value in the metric's unit.
#[derive(Clone, Copy)]
enum Style {
    Index,
    Value,
}

impl Style {
    fn f(self) -> fn(f64) -> String {
        match self {
            Style::Index => idx,
            Style::Value => sig,
        }
    }
}

/// The columns a method's table shows (the JSON holds all of them).
fn shown(method: AnalysisMethod) -> &'static [(&'static str, Style)] {
    use Style::{Index, Value};
    match method {
        AnalysisMethod::Fast => &[("S1", Index), ("ST", Index)],
        AnalysisMethod::RbdFast => &[("S1", Index)],
        AnalysisMethod::Delta => &[("delta", Index), ("S1", Index)],
        AnalysisMethod::Pawn => &[
            ("minimum", Index),
            ("median", Index),
            ("maximum", Index),
            ("CV", Index),
        ],
        AnalysisMethod::Dgsm => &[("vi", Value), ("dgsm", Index)],
        AnalysisMethod::Ff => &[("ME", Value)],
        AnalysisMethod::Hdmr => &[("S", Index), ("Sa", Index), ("Sb", Index), ("ST", Index)],
        AnalysisMethod::Rsa => &[("KS", Index), ("CvM", Value)],
        AnalysisMethod::Sobol | AnalysisMethod::Morris => &[],
    }
}

/// The column a method's rows are sorted by (largest first).
fn sort_column(method: AnalysisMethod) -> &'static str {
    match method {
        AnalysisMethod::Fast | AnalysisMethod::Hdmr => "ST",
        AnalysisMethod::RbdFast => "S1",
        AnalysisMethod::Delta => "delta",
        AnalysisMethod::Pawn => "median",
        AnalysisMethod::Dgsm => "dgsm",
        AnalysisMethod::Ff => "ME",
        AnalysisMethod::Rsa => "KS",
        _ => "",
    }
}

/// The section title of a method.
fn title(method: AnalysisMethod) -> &'static str {
    match method {
        AnalysisMethod::Sobol => "Sobol indices",
        AnalysisMethod::Morris => "Morris screening",
        AnalysisMethod::Fast => "eFAST",
        AnalysisMethod::RbdFast => "RBD-FAST",
        AnalysisMethod::Delta => "delta (moment-independent)",
        AnalysisMethod::Pawn => "PAWN",
        AnalysisMethod::Dgsm => "DGSM",
        AnalysisMethod::Ff => "Fractional factorial",
        AnalysisMethod::Hdmr => "HDMR",
        AnalysisMethod::Rsa => "Regional sensitivity",
    }
}

/// What a method estimates and what its interval resamples, in one sentence.
fn about(method: AnalysisMethod) -> &'static str {
    match method {
        AnalysisMethod::Fast => "eFAST (Saltelli, Tarantola & Chan 1999): S1 is the share of the output's power at the first M harmonics of the factor's curve frequency, ST one minus the share at the frequencies of the other factors; the mean over the replicates, the interval a bootstrap of the replicates.",
        AnalysisMethod::RbdFast => "RBD-FAST (Tarantola et al. 2006, Plischke 2010, bias-corrected as Tissot & Prieur 2012): the first-order index from the rows as they are, 10 harmonics; the interval a bootstrap of the rows (m-out-of-n past 32 768 rows).",
        AnalysisMethod::Delta => "Borgonovo's (2007) moment-independent delta (the Plischke et al. 2013 estimator, bias-reduced): how far the output's distribution moves when the factor is known, 0 exactly when it does not depend on it; S1 from the same classes; the interval a Poisson bootstrap of the rows.",
        AnalysisMethod::Pawn => "PAWN (Pianosi & Wagener 2015): the Kolmogorov-Smirnov distance between the output's distribution in each of 10 slices of the factor and over all rows, summarised over the slices; the interval a Poisson bootstrap of the rows.",
        AnalysisMethod::Dgsm => "DGSM (Sobol & Kucherenko 2009): vi is the mean squared derivative per unit range of the factor, dgsm = vi / (pi^2 V) an upper bound on ST; the interval a bootstrap of the base points.",
        AnalysisMethod::Ff => "Fractional factorial (Saltelli et al. 2008): ME is half the difference between the mean output with the factor at its upper and at its lower end, in the metric's unit; a dummy column's effect measures what the design aliases (interactions of three or more factors); no interval (the design is saturated).",
        AnalysisMethod::Hdmr => "HDMR (Li et al. 2010), first-order B-spline components: S = Sa (structural) + Sb (correlative), ST the sum over the factor's terms; the interval a bootstrap of whole refits.",
        AnalysisMethod::Rsa => "Regional sensitivity (Hornberger & Spear 1981): KS is the Kolmogorov-Smirnov distance between the factor's values in the rows that pass and in those that fail (0: it does not separate them), CvM the Cramér-von Mises statistic; the pass fraction per bin of the factor says where to move it; the intervals a Poisson bootstrap of the rows.",
        AnalysisMethod::Sobol | AnalysisMethod::Morris => "",
    }
}

/// The design paragraph of the designs beside Saltelli and Morris.
pub(super) fn design_text(s: &mut String, d: &DesignInfo) {
    let k = d.factors.len();
    let _ = match d.method.as_str() {
        "fast" => writeln!(
            s,
            "eFAST design: {} replicates of one search curve of n = {} points per factor (interference factor M = {}), {} variants per scenario, seed {}. Row order: replicate r, factor i's curve, point j is row (r k + i) n + j (SALib's fast_sampler layout, replicate by replicate).",
            d.resamples.unwrap_or(1),
            d.units,
            d.interference.unwrap_or(4),
            d.points,
            d.seed
        ),
        "finite_diff" => writeln!(
            s,
            "Finite-difference design: N = {} Sobol base points x {} rows (the base point, then one per factor moved by {} of its unit range) = {} variants per scenario, seed {}.",
            d.units,
            k + 1,
            d.step.map_or("-".into(), sig),
            d.points,
            d.seed
        ),
        "ff" => writeln!(
            s,
            "Fractional-factorial design: {} rows (a Hadamard foldover; every factor at its lower and upper end), {} factors.",
            d.points, k
        ),
        m => writeln!(
            s,
            "A {m} sample of {} points per scenario{}: analysed from the rows as given by the given-data methods.",
            d.points,
            if m == "grid" {
                String::new()
            } else {
                format!(", seed {}", d.seed)
            }
        ),
    };
}

/// The groups of factors, if the design has them.
pub(super) fn groups_text(s: &mut String, d: &DesignInfo) {
    if d.groups.is_empty() {
        return;
    }
    let list: Vec<String> = d
        .groups
        .iter()
        .map(|g| {
            format!(
                "`{}` = {}",
                g.name,
                g.factors
                    .iter()
                    .map(|f| format!("`{f}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
        .collect();
    let _ = writeln!(
        s,
        "\nGroups of factors (each moved together; the indices are per group): {}.",
        list.join("; ")
    );
}

/// The sub-heading of one method where a metric has several.
pub(super) fn method_heading(s: &mut String, rep: &Report, r: &MetricResult) {
    let m = r.method(&rep.design);
    let limit = r
        .analysis
        .indices
        .as_ref()
        .and_then(Indices::table)
        .and_then(|t| t.split.as_ref())
        .map_or(String::new(), |sp| format!(": `{}`", sp.text));
    let _ = writeln!(s, "\n### {}{limit}\n", title(m));
}

fn cell(e: Option<Estimate>, f: fn(f64) -> String) -> (String, String) {
    match e {
        Some(e) => (f(e.value), ci(&e, f)),
        None => ("-".into(), "-".into()),
    }
}

fn column(t: &TableResult, name: &str) -> Option<usize> {
    t.columns.iter().position(|c| c == name)
}

/// The rows of `terms` sorted by column `c` (largest first; by size for a main effect).
fn sorted<'a>(
    terms: impl Iterator<Item = &'a TermRow>,
    c: Option<usize>,
    by_size: bool,
) -> Vec<&'a TermRow> {
    let mut v: Vec<&TermRow> = terms.collect();
    let key = |t: &TermRow| {
        let x = c
            .and_then(|c| t.values.get(c).copied().flatten())
            .map_or(f64::NEG_INFINITY, |e| {
                if by_size {
                    e.value.abs()
                } else {
                    e.value
                }
            });
        if x.is_nan() {
            f64::NEG_INFINITY
        } else {
            x
        }
    };
    v.sort_by(|a, b| key(b).total_cmp(&key(a)));
    v
}

/// One method's table of one output, with what it means and its notes.
pub(super) fn table_section(
    s: &mut String,
    rep: &Report,
    r: &MetricResult,
    t: &TableResult,
    pct: f64,
) {
    let m = r.method(&rep.design);
    let cols: Vec<(usize, &str, Style)> = shown(m)
        .iter()
        .filter_map(|&(n, st)| Some((column(t, n)?, n, st)))
        .collect();
    let with_ci: Vec<bool> = cols
        .iter()
        .map(|&(c, _, _)| {
            t.terms.iter().any(|row| {
                row.values
                    .get(c)
                    .copied()
                    .flatten()
                    .is_some_and(|e| e.ci.is_some())
            })
        })
        .collect();
    if let Some(sp) = &t.split {
        let _ = writeln!(
            s,
            "Split by `{}`: {} of {} rows pass.",
            sp.text, sp.passing, sp.rows
        );
    }
    let _ = writeln!(s, "{}\n", about(m));
    let unit = if r.unit.is_empty() {
        "-"
    } else {
        r.unit.as_str()
    };
    let mut head = String::from("| factor |");
    let mut rule = String::from("|---|");
    for ((_, n, st), ci_col) in cols.iter().zip(&with_ci) {
        match st {
            Style::Value => {
                let _ = write!(head, " {n} ({unit}) |");
            }
            Style::Index => {
                let _ = write!(head, " {n} |");
            }
        }
        rule.push_str("---:|");
        if *ci_col {
            let _ = write!(head, " {pct:.0} % CI |");
            rule.push_str("---|");
        }
    }
    let _ = writeln!(s, "{head}\n{rule}");
    let by_size = m == AnalysisMethod::Ff;
    let key = column(t, sort_column(m));
    let singles = t.terms.iter().filter(|row| {
        matches!(
            row.kind,
            TermKind::Factor | TermKind::Group | TermKind::Dummy
        )
    });
    for row in sorted(singles, key, by_size) {
        let mut line = format!("| `{}` |", row.name);
        for (&(c, _, st), ci_col) in cols.iter().zip(&with_ci) {
            let (v, interval) = cell(row.values.get(c).copied().flatten(), st.f());
            let _ = write!(line, " {v} |");
            if *ci_col {
                let _ = write!(line, " {interval} |");
            }
        }
        let _ = writeln!(s, "{line}");
    }
    if m == AnalysisMethod::Ff {
        interactions(s, t, unit);
    }
    if let Some(sp) = &t.split {
        pass_fractions(s, rep, sp);
    }
    for n in &t.notes {
        let _ = writeln!(s, "\nNote: {n}.");
    }
    let _ = writeln!(s, "\n{}", table_reading(m, t));
}

/// The largest two-factor interactions of a fractional factorial.
fn interactions(s: &mut String, t: &TableResult, unit: &str) {
    let Some(c) = column(t, "IE") else { return };
    let pairs = sorted(
        t.terms.iter().filter(|r| r.kind == TermKind::Pair),
        Some(c),
        true,
    );
    if pairs.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "\nLargest two-factor interactions ({} of {}; each is aliased with others in this design):\n\n| pair | IE ({unit}) |\n|---|---:|",
        pairs.len().min(10),
        pairs.len()
    );
    for p in pairs.iter().take(10) {
        let v = p
            .values
            .get(c)
            .copied()
            .flatten()
            .map_or("-".into(), |e| sig(e.value));
        let _ = writeln!(s, "| `{}` | {v} |", p.name);
    }
}

/// Regional sensitivity: the pass fraction in each bin of each factor, and the best bin.
fn pass_fractions(s: &mut String, rep: &Report, sp: &super::indices::Split) {
    let _ = writeln!(
        s,
        "\nPass fraction per bin of each factor (10 equal-count bins, lowest values first):\n\n| factor | pass fraction by bin | best bin | its pass fraction |\n|---|---|---|---:|"
    );
    for f in &rep.design.factors {
        let bins: Vec<&super::indices::BinRow> =
            sp.bins.iter().filter(|b| b.factor == f.key).collect();
        if bins.is_empty() {
            continue;
        }
        let fr = |b: &super::indices::BinRow| b.pass_fraction.map_or(f64::NAN, |e| e.value);
        let list: Vec<String> = bins.iter().map(|b| format!("{:.2}", fr(b))).collect();
        let best = bins
            .iter()
            .filter(|b| fr(b).is_finite())
            .max_by(|a, b| fr(a).total_cmp(&fr(b)));
        let unit = if f.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", f.unit)
        };
        let (range, frac) = best.map_or(("-".into(), "-".into()), |b| {
            (
                format!("[{}, {}]{unit}", sig(b.lo), sig(b.hi)),
                b.pass_fraction
                    .map_or("-".into(), |e| format!("{} {}", idx(e.value), ci(&e, idx))),
            )
        });
        let _ = writeln!(s, "| `{}` | {} | {range} | {frac} |", f.key, list.join(" "));
    }
}

/// One sentence on the leading factors of a method's table.
fn table_reading(m: AnalysisMethod, t: &TableResult) -> String {
    let Some(c) = column(t, sort_column(m)) else {
        return String::new();
    };
    let by_size = m == AnalysisMethod::Ff;
    let lead: Vec<String> = sorted(t.factors(), Some(c), by_size)
        .iter()
        .take(3)
        .filter_map(|row| {
            let e = row.values.get(c).copied().flatten()?;
            Some(format!(
                "`{}` ({} {})",
                row.name,
                sort_column(m),
                if by_size { sig(e.value) } else { idx(e.value) }
            ))
        })
        .collect();
    if lead.is_empty() {
        return "No index could be estimated.".into();
    }
    format!("Largest: {}.", lead.join(", "))
}

/// The comparison of the methods: per output, the ranking, the disagreements and the
/// factors that can be fixed.
pub(super) fn summary_section(s: &mut String, rep: &Report) {
    let Some(sum) = &rep.summary else { return };
    let _ = writeln!(
        s,
        "\n## Across the methods\n\nEach method ranks the factors by its own measure; the ranking is by their mean rank. A place is stable when no method puts the next factor significantly (intervals apart) above it. A factor can be fixed when every method here that bounds its total effect (Sobol or eFAST ST, the DGSM bound) puts it below {} (the upper end of its interval).",
        short(sum.fix_below)
    );
    let several = rep.scenarios.len() > 1;
    for o in &sum.outputs {
        let scen = if several {
            format!(", {} scenario", o.scenario)
        } else {
            String::new()
        };
        let _ = writeln!(s, "\n### `{}`{scen}\n", o.metric);
        let mut head = String::from("| rank | factor |");
        let mut rule = String::from("|---:|---|");
        for m in &o.measures {
            let _ = write!(head, " {} {} |", m.method, m.index);
            rule.push_str("---:|");
        }
        let _ = writeln!(s, "{head} stable |\n{rule}---|");
        for row in &o.ranking {
            let mut line = format!("| {} | `{}` |", row.rank, row.factor);
            for r in &row.ranks {
                let _ = write!(line, " {} |", r.map_or("-".into(), |v| v.to_string()));
            }
            let _ = writeln!(line, " {} |", if row.stable { "yes" } else { "no" });
            s.push_str(&line);
        }
        if o.measures.len() >= 2 {
            if o.disagreements.is_empty() {
                let _ = writeln!(s, "\nThe methods agree: none orders a pair of factors against another with separate intervals.");
            } else {
                let _ = writeln!(
                    s,
                    "\nWhere the methods disagree (intervals apart, opposite order):\n"
                );
                for d in o.disagreements.iter().take(12) {
                    let _ = writeln!(s, "- {d}");
                }
                if o.disagreements.len() > 12 {
                    let _ = writeln!(s, "- and {} more pairs", o.disagreements.len() - 12);
                }
            }
        }
        if o.fixing_measures.is_empty() {
            let _ = writeln!(s, "\nFactors that can be fixed: not decided here (no method here bounds the total effect: run a saltelli, fast or finite_diff design for sobol, fast or dgsm).");
        } else if o.fixable.is_empty() {
            let _ = writeln!(
                s,
                "\nFactors that can be fixed (below {} by {}): none.",
                short(sum.fix_below),
                o.fixing_measures.join(", ")
            );
        } else {
            let list: Vec<String> = o
                .fixable
                .iter()
                .map(|f| format!("`{}` ({})", f.factor, f.by.join(", ")))
                .collect();
            let _ = writeln!(
                s,
                "\nFactors that can be fixed (below {} by {}): {}.",
                short(sum.fix_below),
                o.fixing_measures.join(", "),
                list.join(", ")
            );
        }
    }
}

/// The stages of a sweep run until its intervals were narrow enough.
pub(super) fn convergence_section(s: &mut String, rep: &Report) {
    let Some(c) = &rep.convergence else { return };
    let unit = if rep.design.method == "fast" {
        "replicates"
    } else {
        "base points"
    };
    let _ = writeln!(
        s,
        "\n## Convergence\n\nRun until every interval of S1 and ST (dgsm for DGSM) is narrower than {}{}: {}.\n\n| {unit} | variants per scenario | widest interval | of |\n|---:|---:|---:|---|",
        short(c.target),
        c.budget.map_or(String::new(), |b| format!(", at most {b} variants")),
        c.stopped
    );
    for st in &c.steps {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            st.units,
            st.points,
            st.widest.map_or("-".into(), idx),
            st.widest_at
        );
    }
    let several = rep.scenarios.len() > 1;
    let mut seen: Vec<(&str, &str)> = Vec::new();
    if let Some(last) = c.steps.last() {
        for p in &last.indices {
            let key = (p.scenario.as_str(), p.metric.as_str());
            if !seen.contains(&key) {
                seen.push(key);
                let _ = writeln!(
                    s,
                    "\n![convergence of {}](plots/{})",
                    p.metric,
                    convergence_plot_name(&p.scenario, &p.metric, several)
                );
            }
        }
    }
}

/// The paragraphs of "How to read this" for the methods in the report beside Sobol and
/// Morris.
pub(super) fn reading(s: &mut String, rep: &Report) {
    let mut seen = Vec::new();
    for r in &rep.results {
        let m = r.method(&rep.design);
        if !r.is_classic() && !seen.contains(&m) {
            seen.push(m);
        }
    }
    seen.sort();
    for m in seen {
        let text = match m {
            AnalysisMethod::Fast => "eFAST's S1 and ST read as Sobol's; they converge faster per variant but carry a bias of the frequency interference (M).",
            AnalysisMethod::RbdFast => "RBD-FAST gives first orders only, from any sample: compare them with Sobol's S1; a factor with a small S1 may still act through interactions.",
            AnalysisMethod::Delta => "delta is 0 when the output does not depend on a factor and grows as knowing the factor moves the output's whole distribution (tails included, where a variance share sees little); a small positive value is the estimator's noise floor.",
            AnalysisMethod::Pawn => "PAWN's KS distances are robust for skewed outputs; the median over slices is the usual index, the maximum the strongest effect in any part of the range.",
            AnalysisMethod::Dgsm => "The DGSM bound is an upper bound on ST: a factor whose bound is small can be fixed; a large bound alone does not make it important.",
            AnalysisMethod::Ff => "The fractional factorial screens many factors in few runs: a main effect is clear of two-factor interactions, but the interactions are aliased with each other.",
            AnalysisMethod::Hdmr => "HDMR's S splits into a structural part Sa and a correlative part Sb (non-zero only where factors are correlated in the sample).",
            AnalysisMethod::Rsa => "In a regional analysis a large KS marks a factor that separates passing from failing designs; its pass fraction per bin says in which part of its range the limit is kept.",
            _ => continue,
        };
        let _ = writeln!(s, "\n{text}");
    }
    if rep.summary.is_some() {
        let _ = writeln!(s, "\nAcross the methods, agreement on the ranking is the evidence that it does not depend on the estimator; a disagreement names the pairs to look at with more variants or a design made for one method.");
    }
}

/// The terminal lines of one method's table.
pub(super) fn terminal_table(r: &MetricResult, t: &TableResult, pct: f64) -> Vec<String> {
    let m = r.analysis.method.unwrap_or(AnalysisMethod::Sobol);
    let cols: Vec<(usize, &str, Style)> = shown(m)
        .iter()
        .filter_map(|&(n, st)| Some((column(t, n)?, n, st)))
        .take(2)
        .collect();
    let mut out = Vec::new();
    if let Some(sp) = &t.split {
        out.push(format!(
            "  {}: {} of {} rows pass",
            sp.text, sp.passing, sp.rows
        ));
    }
    let mut head = format!("  {:<36}", "factor");
    for (_, n, _) in &cols {
        let _ = write!(head, " {n:>8} {:<18}", format!("{pct:.0} % CI"));
    }
    out.push(head);
    let key = column(t, sort_column(m));
    for row in sorted(t.factors(), key, m == AnalysisMethod::Ff) {
        let mut line = format!("  {:<36}", row.name);
        for &(c, _, st) in &cols {
            let (v, interval) = cell(row.values.get(c).copied().flatten(), st.f());
            let _ = write!(line, " {v:>8} {interval:<18}");
        }
        out.push(line);
    }
    out
}

/// The terminal lines of the comparison: the ranking and what can be fixed, per output.
pub(super) fn terminal_summary(rep: &Report) -> Vec<String> {
    let Some(sum) = &rep.summary else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for o in &sum.outputs {
        let order: Vec<String> = o.ranking.iter().map(|r| r.factor.clone()).collect();
        out.push(format!(
            "{} ({}), ranking across {}: {}",
            o.metric,
            o.scenario,
            o.measures
                .iter()
                .map(|m| m.method.clone())
                .collect::<Vec<_>>()
                .join(", "),
            order.join(" > ")
        ));
        if !o.disagreements.is_empty() {
            out.push(format!(
                "  methods disagree on {} pair(s), e.g. {}",
                o.disagreements.len(),
                o.disagreements[0]
            ));
        }
        if !o.fixing_measures.is_empty() {
            let f: Vec<&str> = o.fixable.iter().map(|f| f.factor.as_str()).collect();
            out.push(format!(
                "  can be fixed (below {}): {}",
                short(sum.fix_below),
                if f.is_empty() {
                    "none".to_string()
                } else {
                    f.join(", ")
                }
            ));
        }
    }
    out
}
