//! `elevib sensitivity`: the Sobol indices or Morris screening of a finished sweep, as
//! tables (or JSON), with the files the analysis writes.

use anyhow::{Context, Result};

use crate::cli::args::{scenario_arg, SensitivityArgs};
use crate::cli::plan::set_threads;

pub fn run(a: SensitivityArgs) -> Result<()> {
    let SensitivityArgs {
        dir,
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
    let opts = elevib::sensitivity::dir::DirOptions {
        metrics,
        scenario: scenario_arg(scenario.as_deref())?,
        bootstrap,
        confidence,
        seed,
        sweep,
    };
    // Under the folder's lock, the files it writes recorded in the manifest.
    let report = elevib::sweep::results::manifest::writing_outputs(&dir, || {
        elevib::sensitivity::dir::analyse_dir(&dir, None, &opts)
    })?;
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
    print_sensitivity(&report, &dir)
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
        if d.method == "saltelli" {
            "base points"
        } else {
            "trajectories"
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
