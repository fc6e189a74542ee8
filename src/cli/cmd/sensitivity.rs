//! `elevib sensitivity`: the sensitivity of a finished sweep by the methods asked for (the
//! design's own by default), as tables (or JSON), with the files the analysis writes into
//! its own folder.

use anyhow::{Context, Result};

use crate::cli::args::{scenario_arg, SensitivityArgs};
use crate::cli::plan::set_threads;

pub fn run(a: SensitivityArgs) -> Result<()> {
    let SensitivityArgs {
        dir,
        methods,
        limits,
        fix_below,
        out,
        metrics,
        scenario,
        bootstrap,
        confidence,
        seed,
        sweep,
        threads,
        json,
    } = a;
    set_threads(threads)?;
    let out = out.unwrap_or_else(|| dir.join("sensitivity"));
    let opts = elevib::sensitivity::dir::DirOptions {
        metrics,
        scenario: scenario_arg(scenario.as_deref())?,
        bootstrap,
        confidence,
        seed,
        sweep,
        methods: elevib::sensitivity::AnalysisMethod::parse_list(&methods)?,
        limits: limits
            .iter()
            .map(|l| elevib::limits::Limit::parse(l).map_err(elevib::Error::from))
            .collect::<Result<_, _>>()?,
        fix_below,
        out: Some(out.clone()),
        convergence: None,
    };
    // Under the folder's lock, the files it writes recorded in the manifest.
    let report = elevib::sweep::results::manifest::writing_outputs(&dir, || {
        elevib::sensitivity::dir::analyse_dir(&dir, None, &opts)
    })?;
    // A folder with a results page gets it again, so the page shows this result, not the
    // last one (a failure leaves the analysis written and says so).
    if dir.join("index.html").is_file() {
        if let Err(e) = elevib::view::results_page(&dir) {
            errln!(
                "warning: the results page {} was not rewritten: {e}",
                dir.join("index.html").display()
            );
        }
    }
    for w in &report.design.warnings {
        errln!("warning: {w}");
    }
    if json {
        outln!(
            "{}",
            serde_json::to_string_pretty(&report).context("serialising the report")?
        );
        return Ok(());
    }
    print_sensitivity(&report, &out)
}

pub fn print_sensitivity(
    report: &elevib::sensitivity::dir::Report,
    dir: &std::path::Path,
) -> Result<()> {
    let d = &report.design;
    outln!(
        "sensitivity {} ({}, {} {}, {} rows, {} failed): {} bootstrap resamples, {:.0} % intervals",
        report.sweep,
        d.method,
        d.units,
        match d.method.as_str() {
            "saltelli" | "finite_diff" => "base points",
            "morris" => "trajectories",
            "fast" => "points per curve",
            _ => "points",
        },
        report.rows,
        report.failed_rows,
        report.bootstrap,
        report.confidence * 100.0
    );
    for f in &report.failures {
        outln!("  failed variant {}: {}", f.id, f.error);
    }
    for line in elevib::sensitivity::report::terminal(report) {
        outln!("{line}");
    }
    outln!(
        "analysed in {:.2} s (read {:.2} s, estimators + bootstrap {:.2} s) -> {}",
        report.timing.read_s + report.timing.analyse_s,
        report.timing.read_s,
        report.timing.analyse_s,
        dir.join("sensitivity.md").display()
    );
    Ok(())
}
