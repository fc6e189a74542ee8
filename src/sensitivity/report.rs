//! The human-readable forms of a sensitivity [`Report`]: `sensitivity.md` (deterministic:
//! no timings) and the terminal summary the CLI prints. The Sobol and Morris sections are
//! here; the other methods' tables, the comparison of methods and the convergence are in
//! [`super::report_tables`].

use std::fmt::Write;

use super::indices::{Estimate, Indices, MorrisResult, SobolFactor, SobolResult};
use super::report_tables;
use super::result::{plot_name, MetricResult, Report};

/// Four significant digits, plain for ordinary magnitudes.
pub fn sig(v: f64) -> String {
    if !v.is_finite() {
        return "-".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let mag = v.abs().log10().floor() as i32;
    if (-3..6).contains(&mag) {
        let decimals = (3 - mag).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.3e}")
    }
}

pub(super) fn idx(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3}")
    } else {
        "-".into()
    }
}

pub(super) fn ci(e: &Estimate, f: fn(f64) -> String) -> String {
    e.ci.map_or("-".into(), |[lo, hi]| format!("[{}, {}]", f(lo), f(hi)))
}

pub(super) fn exclusions_text(r: &MetricResult, unit_name: &str) -> String {
    let e = &r.analysis.exclusions;
    if e.total() == 0 {
        return format!("All {} {unit_name} used", e.units);
    }
    let mut why = Vec::new();
    if e.failed > 0 {
        why.push(format!("{} with a failed variant", e.failed));
    }
    if e.empty > 0 {
        why.push(format!(
            "{} with an empty or non-finite {}",
            e.empty, r.metric
        ));
    }
    if e.missing > 0 {
        why.push(format!("{} with a missing row", e.missing));
    }
    format!(
        "{} of {} {unit_name} used; {} excluded whole ({})",
        e.units - e.total(),
        e.units,
        e.total(),
        why.join(", ")
    )
}

/// `sensitivity.md`.
pub fn markdown(rep: &Report) -> String {
    let mut s = String::new();
    design_section(&mut s, rep);
    let d = &rep.design;
    let _ = writeln!(
        s,
        "\n## Factors\n\n| factor | unit | distribution |\n|---|---|---|"
    );
    for f in &d.factors {
        let unit = if f.unit.is_empty() {
            "-"
        } else {
            f.unit.as_str()
        };
        let _ = writeln!(s, "| `{}` | {unit} | {} |", f.key, f.distribution);
    }
    let _ = writeln!(
        s,
        "\n## Variants\n\n{} rows read, {} failed, {} missing.",
        rep.rows, rep.failed_rows, rep.missing_rows
    );
    if !rep.failures.is_empty() {
        let _ = writeln!(s, "\nFirst failures:\n");
        for f in &rep.failures {
            let _ = writeln!(s, "- id {}: {}", f.id, f.error);
        }
    }
    let several = rep.scenarios.len() > 1;
    for (i, r) in rep.results.iter().enumerate() {
        let same = |o: &MetricResult| o.scenario == r.scenario && o.metric == r.metric;
        let first = i == 0 || !same(&rep.results[i - 1]);
        let alone = rep.results.iter().filter(|o| same(o)).count() == 1;
        if first {
            result_heading(&mut s, r);
        }
        if !alone {
            report_tables::method_heading(&mut s, rep, r);
        }
        result_section(&mut s, rep, r, several);
    }
    report_tables::summary_section(&mut s, rep);
    report_tables::convergence_section(&mut s, rep);
    let classic = rep.results.is_empty() || rep.results.iter().any(MetricResult::is_classic);
    if !classic {
        let _ = writeln!(s, "\n## How to read this");
        report_tables::reading(&mut s, rep);
        return s;
    }
    let _ = writeln!(
        s,
        "\n## How to read this\n\nS1 is the share of the metric's variance a factor causes alone; ST adds every interaction it takes part in, so ST - S1 is its interaction share and a factor with ST near 0 can be fixed anywhere in its range. A sum of S1 near 1 means an additive model. The interval says how sure the estimate is from this many variants; the N/2 column beside N shows whether it has settled (if they differ by more than the interval, run more base points). For Morris, a large mu* marks an important factor and sigma / mu* above about 0.5 a non-linear or interacting one; mu has the sign of the effect."
    );
    report_tables::reading(&mut s, rep);
    s
}

/// The title, the design, the intervals' settings and the design's warnings.
fn design_section(s: &mut String, rep: &Report) {
    let d = &rep.design;
    let pct = rep.confidence * 100.0;
    let _ = writeln!(
        s,
        "# Sensitivity analysis: `{}` ({})\n",
        rep.sweep, d.method
    );
    let _ = writeln!(s, "Sweep file `{}`. ", rep.sweep_file);
    match d.method.as_str() {
        "saltelli" => {
            let k = d.factors.len();
            let rows = if d.second_order == Some(true) {
                2 * k + 2
            } else {
                k + 2
            };
            let _ = writeln!(
                s,
                "Saltelli design: N = {} base points x {rows} rows ({}) = {} variants per scenario, seed {}. S1: Saltelli et al. (2010); ST: Jansen (1999){}; all normalised by the variance of the A and B rows.",
                d.units,
                if d.second_order == Some(true) { "A, AB_1..AB_k, BA_1..BA_k, B" } else { "A, AB_1..AB_k, B" },
                d.points,
                d.seed,
                if d.second_order == Some(true) { "; S2: Saltelli (2002)" } else { "" }
            );
        }
        "morris" => {
            let _ = writeln!(
                s,
                "Morris design: r = {} trajectories of {} points, {} levels (step delta = {}){}, seed {}: {} variants per scenario. Elementary effects are output changes per full range of a factor (unit step / delta); mu* = mean |EE| (Campolongo et al. 2007), sigma = their standard deviation.",
                d.units,
                d.factors.len() + 1,
                d.levels.unwrap_or(0),
                d.delta.map_or("-".into(), sig),
                d.candidates.map_or(String::new(), |m| format!(", the most spread of {m} candidates (Campolongo et al. 2007)")),
                d.seed,
                d.points
            );
        }
        _ => report_tables::design_text(s, d),
    }
    if matches!(d.method.as_str(), "saltelli" | "morris") {
        let _ = writeln!(
            s,
            "\nConfidence intervals: {pct:.0} % percentile bootstrap, {} resamples of the {} (seed {}).",
            rep.bootstrap,
            if d.method == "saltelli" { "base points" } else { "trajectories" },
            rep.bootstrap_seed
        );
    } else {
        let _ = writeln!(
            s,
            "\nConfidence intervals: {pct:.0} % percentile intervals of {} seeded resamples (seed {}); each method's section says what it resamples.",
            rep.bootstrap, rep.bootstrap_seed
        );
    }
    report_tables::groups_text(s, d);
    for w in &d.warnings {
        let _ = writeln!(s, "\n**Warning:** {w}");
    }
}

/// The heading of one (scenario, metric) and what the metric means.
fn result_heading(s: &mut String, r: &MetricResult) {
    let unit = if r.unit.is_empty() {
        String::new()
    } else {
        format!(" ({})", r.unit)
    };
    let _ = writeln!(
        s,
        "\n## `{}`{unit}, {} scenario\n\n{}.",
        r.metric,
        r.scenario,
        capitalised(&r.meaning)
    );
}

/// One (scenario, metric, method): how many units it used, then its table.
fn result_section(s: &mut String, rep: &Report, r: &MetricResult, several: bool) {
    let d = &rep.design;
    let pct = rep.confidence * 100.0;
    let unit_name = r.method(d).unit_name();
    let _ = writeln!(s, "{}.", exclusions_text(r, unit_name));
    let Some(ind) = &r.analysis.indices else {
        let _ = writeln!(
            s,
            "\nNot analysed: {}.",
            r.analysis.note.as_deref().unwrap_or("no usable values")
        );
        return;
    };
    match ind {
        Indices::Sobol(res) => sobol_tables(s, r, res, pct),
        Indices::Morris(res) => morris_table(s, r, res, pct),
        other => {
            let Some(t) = other.table() else { return };
            report_tables::table_section(s, rep, r, t, pct);
        }
    }
    let _ = writeln!(s, "\n![{}](plots/{})", r.metric, plot_name(r, several));
}

/// The Sobol indices of one result: S1 and ST per factor, S2 per pair, one reading.
fn sobol_tables(s: &mut String, r: &MetricResult, res: &SobolResult, pct: f64) {
    // A dimensionless metric (safety factor) has no unit to print.
    let unit = if r.unit.is_empty() {
        String::new()
    } else {
        format!(" {}", r.unit)
    };
    let _ = writeln!(
        s,
        "Mean {}{unit}, standard deviation {}{unit} over the A and B rows.\n",
        sig(res.mean),
        sig(res.variance.max(0.0).sqrt()),
    );
    let _ = writeln!(
        s,
        "| factor | S1 | {pct:.0} % CI | ST | {pct:.0} % CI | S1 (first N/2) | ST (first N/2) |\n|---|---:|---|---:|---|---:|---:|"
    );
    let mut order: Vec<usize> = (0..res.factors.len()).collect();
    order.sort_by(|&a, &b| res.factors[b].st.value.total_cmp(&res.factors[a].st.value));
    for &i in &order {
        let f = &res.factors[i];
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} | {} | {} | {} |",
            f.factor,
            idx(f.s1.value),
            ci(&f.s1, idx),
            idx(f.st.value),
            ci(&f.st, idx),
            f.s1_half.map_or("-".into(), idx),
            f.st_half.map_or("-".into(), idx)
        );
    }
    let _ = writeln!(
        s,
        "| sum of S1 | {} | {} | | | | |",
        idx(res.sum_s1.value),
        ci(&res.sum_s1, idx)
    );
    if !res.pairs.is_empty() {
        let _ = writeln!(s, "\n| pair | S2 | {pct:.0} % CI |\n|---|---:|---|");
        for p in &res.pairs {
            let _ = writeln!(
                s,
                "| `{}` x `{}` | {} | {} |",
                p.a,
                p.b,
                idx(p.s2.value),
                ci(&p.s2, idx)
            );
        }
    }
    let _ = writeln!(s, "\n{}", sobol_reading(res));
}

/// The Morris screening of one result: mu, mu* and sigma per factor.
fn morris_table(s: &mut String, r: &MetricResult, res: &MorrisResult, pct: f64) {
    let _ = writeln!(
        s,
        "\n| factor | mu ({u}) | mu* ({u}) | {pct:.0} % CI | sigma ({u}) | sigma / mu* | mu* (first half) |\n|---|---:|---:|---|---:|---:|---:|",
        u = if r.unit.is_empty() { "-" } else { r.unit.as_str() }
    );
    let mut order: Vec<usize> = (0..res.factors.len()).collect();
    order.sort_by(|&a, &b| {
        res.factors[b]
            .mu_star
            .value
            .total_cmp(&res.factors[a].mu_star.value)
    });
    for &i in &order {
        let f = &res.factors[i];
        let ratio = if f.mu_star.value > 0.0 {
            f.sigma / f.mu_star.value
        } else {
            f64::NAN
        };
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} | {} | {} | {} |",
            f.factor,
            sig(f.mu),
            sig(f.mu_star.value),
            ci(&f.mu_star, sig),
            sig(f.sigma),
            idx(ratio),
            f.mu_star_half.map_or("-".into(), sig)
        );
    }
}

pub(super) fn capitalised(text: &str) -> String {
    let mut c = text.chars();
    c.next()
        .map_or(String::new(), |f| f.to_uppercase().chain(c).collect())
}

/// One sentence on the leading factors and the additivity.
fn sobol_reading(res: &SobolResult) -> String {
    let mut by_st: Vec<&SobolFactor> = res.factors.iter().collect();
    by_st.sort_by(|a, b| b.st.value.total_cmp(&a.st.value));
    let lead: Vec<String> = by_st
        .iter()
        .take_while(|f| f.st.value >= 0.05)
        .map(|f| format!("`{}` (ST {})", f.factor, idx(f.st.value)))
        .collect();
    let negligible: Vec<String> = by_st
        .iter()
        .filter(|f| f.st.ci.map_or(f.st.value < 0.01, |c| c[1] < 0.01))
        .map(|f| format!("`{}`", f.factor))
        .collect();
    let mut t = if lead.is_empty() {
        "No factor reaches ST = 0.05.".to_string()
    } else {
        format!("Driven by {}.", lead.join(", "))
    };
    let sum = res.sum_s1.value;
    let _ = write!(
        t,
        " Sum of S1 = {}: {}.",
        idx(sum),
        if sum > 1.1 {
            "above 1, which only sampling error gives: too few base points to judge"
        } else if sum >= 0.9 {
            "nearly additive"
        } else if sum >= 0.7 {
            "mostly additive, with some interaction"
        } else {
            "strong interactions"
        }
    );
    if !negligible.is_empty() {
        let _ = write!(t, " Negligible (ST below 0.01): {}.", negligible.join(", "));
    }
    t
}

/// The terminal summary: one block per (scenario, metric).
pub fn terminal(rep: &Report) -> Vec<String> {
    let mut out = Vec::new();
    let pct = rep.confidence * 100.0;
    for r in &rep.results {
        let unit = if r.unit.is_empty() {
            String::new()
        } else {
            format!(" ({})", r.unit)
        };
        let method = r.method(&rep.design);
        let unit_name = method.unit_name();
        let by = if r.is_classic() {
            String::new()
        } else {
            format!(" [{}]", method.name())
        };
        out.push(format!(
            "{}{unit}, {}{by}: {}",
            r.metric,
            r.scenario,
            exclusions_text(r, unit_name)
        ));
        match &r.analysis.indices {
            None => out.push(format!(
                "  not analysed: {}",
                r.analysis.note.as_deref().unwrap_or("no usable values")
            )),
            Some(Indices::Sobol(res)) => {
                out.push(format!(
                    "  {:<36} {:>6} {:<16} {:>6} {:<16} {:>7}",
                    "factor",
                    "S1",
                    format!("{pct:.0} % CI"),
                    "ST",
                    format!("{pct:.0} % CI"),
                    "ST(N/2)"
                ));
                let mut fs: Vec<_> = res.factors.iter().collect();
                fs.sort_by(|a, b| b.st.value.total_cmp(&a.st.value));
                for f in fs {
                    out.push(format!(
                        "  {:<36} {:>6} {:<16} {:>6} {:<16} {:>7}",
                        f.factor,
                        idx(f.s1.value),
                        ci(&f.s1, idx),
                        idx(f.st.value),
                        ci(&f.st, idx),
                        f.st_half.map_or("-".into(), idx)
                    ));
                }
                out.push(format!(
                    "  sum of S1 = {} {}",
                    idx(res.sum_s1.value),
                    ci(&res.sum_s1, idx)
                ));
            }
            Some(Indices::Morris(res)) => {
                out.push(format!(
                    "  {:<36} {:>10} {:>10} {:<24} {:>10}",
                    "factor",
                    "mu",
                    "mu*",
                    format!("{pct:.0} % CI"),
                    "sigma"
                ));
                let mut fs: Vec<_> = res.factors.iter().collect();
                fs.sort_by(|a, b| b.mu_star.value.total_cmp(&a.mu_star.value));
                for f in fs {
                    out.push(format!(
                        "  {:<36} {:>10} {:>10} {:<24} {:>10}",
                        f.factor,
                        sig(f.mu),
                        sig(f.mu_star.value),
                        ci(&f.mu_star, sig),
                        sig(f.sigma)
                    ));
                }
            }
            Some(other) => {
                if let Some(t) = other.table() {
                    out.extend(report_tables::terminal_table(r, t, pct));
                }
            }
        }
    }
    out.extend(report_tables::terminal_summary(rep));
    out
}
