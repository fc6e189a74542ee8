//! `elevib sweep`: a sweep file run into its results folder (or described with
//! `--dry-run`), its summary printed, its results page written and, for a sensitivity
//! design, its analysis run.

use std::path::Path;

use anyhow::Result;

use super::sensitivity::print_sensitivity;
use crate::cli::args::SweepArgs;
use crate::cli::page::{print_page, write_page};
use crate::cli::plan::{self, backend_choice, gpu_options, set_threads};
use crate::cli::progress::StderrReporter;
use elevib::params::keys;
use elevib::sweep::dry_run::{self, DRY_RUN_COUNT_LIMIT};
use elevib::sweep::results::Summary;
use elevib::sweep::shard::Shard;
use elevib::sweep::spec::SweepSpec;

/// Runs `elevib sweep`.
pub fn run(a: SweepArgs) -> Result<()> {
    let SweepArgs {
        file,
        out,
        backend,
        precision,
        force,
        resume,
        shard,
        dry_run,
        yes,
        threads,
        quiet,
        no_analysis,
        until_ci,
        until_budget,
        no_dedupe,
        kernel,
        gpu_batch,
        gpu_depth,
        accept_build,
        limits,
        objective,
    } = a;
    set_threads(threads)?;
    let gpu = gpu_options(&kernel, gpu_batch, gpu_depth)?;
    let spec = SweepSpec::load(&file)?;
    for w in spec.design.warnings() {
        errln!("warning: {w}");
    }
    let shard = shard.as_deref().map(Shard::parse).transpose()?;
    let backend = backend_choice(&backend)?;
    let precision = plan::precision(&precision)?;
    let keys_with_units = keys_with_units(&spec);
    let criteria = criteria_of(&spec, &limits, objective.as_deref())?;
    if dry_run {
        describe(&spec, shard, no_dedupe, &keys_with_units)?;
        let limits: Vec<String> = criteria
            .limits
            .iter()
            .map(|c| format!("{} ({})", c.limit, c.source.label()))
            .collect();
        outln!("  limits: {}", limits.join("; "));
        outln!("  best design by: {}", criteria.objective);
        return Ok(());
    }
    let out = match out {
        Some(o) => o,
        None => elevib::sweep::default_out(&spec, shard)?,
    };
    let opts = elevib::sweep::SweepOptions {
        out: out.clone(),
        force,
        resume,
        shard,
        backend,
        yes,
        dedupe: !no_dedupe,
        gpu,
        accept_build,
        precision,
    };
    let mut rep = StderrReporter::new(&spec.name, quiet);
    let until = until_of(&spec, until_ci, until_budget)?;
    if until.is_some() && no_analysis {
        return Err(elevib::Error::from(elevib::error::UsageError::Needs {
            flag: "--until-ci".into(),
            needs: "decides by the analysis: drop --no-analysis".into(),
        })
        .into());
    }
    let (mut summary, report) = match until {
        Some(u) => {
            let analysis = elevib::sensitivity::dir::DirOptions::default();
            let r = elevib::sensitivity::until::run_until(&spec, u, &opts, &analysis, &mut rep)?;
            (r.summary, Some(r.report))
        }
        None => (elevib::sweep::run(&spec, &opts, &mut rep)?, None),
    };
    if summary.variants > 0 {
        summary.decisions = Some(elevib::decisions::judge_dir(&out, &criteria)?);
        elevib::sweep::results::write_summary(&out, &summary)?;
    }
    // The page is written before anything is printed, so a closed stdout cannot lose it.
    let page = (summary.variants > 0).then(|| write_page(&out));
    if summary.variants == 0 {
        outln!(
            "sweep {}: no variants in this shard -> {}",
            summary.name,
            out.display()
        );
        return Ok(());
    }
    print_summary(&summary, &keys_with_units, &out)?;
    let plots = page
        .as_ref()
        .and_then(|p| p.as_ref().ok())
        .map(|p| p.plots.clone());
    print_page(&out, page)?;
    if summary.failed == summary.variants {
        let first = summary.first_error.as_ref().map_or(String::new(), |f| {
            format!("; variant {}: {}", f.id, f.error)
        });
        return Err(elevib::Error::from(elevib::error::SimError::AllFailed {
            variants: summary.variants,
            csv: out.join("variants.csv").display().to_string(),
            first,
        })
        .into());
    }
    if let Some(report) = report {
        print_sensitivity(&report, &out)?;
    } else if spec.design.method().is_sensitivity() && !no_analysis {
        if shard.is_some() {
            errln!("sensitivity: a shard alone cannot be analysed; elevib merge the shards, then elevib sensitivity MERGED");
        } else {
            let opts = elevib::sensitivity::dir::DirOptions::default();
            let spec = elevib::sweep::folder::as_found(&spec, &out)?;
            let report = elevib::sweep::results::manifest::writing_outputs(&out, || {
                elevib::sensitivity::dir::analyse_dir(&out, Some(&spec), &opts)
            })?;
            // The page again, now with the sensitivity result beside the plots.
            if let Some(plots) = &plots {
                let again = elevib::sweep::results::manifest::writing_outputs(&out, || {
                    elevib::view::write_page(&out, plots).map(|index| ((), vec![index]))
                });
                if let Err(e) = again {
                    errln!("warning: no sensitivity on the results page: {e}");
                }
            }
            print_sensitivity(&report, &out)?;
        }
    }
    Ok(())
}

/// The limits and objective the rows are judged by: the sweep file's, the command line's
/// and the built-in rope check (parsed before anything runs).
fn criteria_of(
    spec: &SweepSpec,
    limits: &[String],
    objective: Option<&str>,
) -> Result<elevib::decisions::Criteria> {
    let (cli, objective) = crate::cli::plan::limits_and_objective(limits, objective)?;
    let objective = objective.or_else(|| spec.objective.clone());
    Ok(elevib::decisions::Criteria::new(
        &spec.limits,
        &cli,
        objective,
    ))
}

/// The run-until-sure settings in force: the command line's over the design's.
fn until_of(
    spec: &SweepSpec,
    ci: Option<f64>,
    budget: Option<u64>,
) -> Result<Option<elevib::sweep::spec::Until>> {
    let from_file = spec.until;
    let ci = match (ci, from_file) {
        (Some(w), _) => w,
        (None, Some(u)) => u.ci,
        (None, None) if budget.is_some() => {
            return Err(elevib::Error::from(elevib::error::UsageError::Needs {
                flag: "--until-budget".into(),
                needs: "limits --until-ci: add --until-ci W (the widest interval to stop at)"
                    .into(),
            })
            .into())
        }
        (None, None) => return Ok(None),
    };
    if !(ci > 0.0 && ci < 2.0) {
        return Err(elevib::Error::from(elevib::error::UsageError::FlagValue {
            flag: "--until-ci".into(),
            value: ci.to_string(),
            problem: "give the widest interval of an index to stop at, in (0, 2), e.g. 0.05".into(),
        })
        .into());
    }
    Ok(Some(elevib::sweep::spec::Until {
        ci,
        budget: budget.or(from_file.and_then(|u| u.budget)),
    }))
}

/// The swept keys with their units, for people.
fn keys_with_units(spec: &SweepSpec) -> String {
    spec.keys()
        .iter()
        .map(|k| match keys::lookup(k).map(|s| s.unit) {
            Ok(u) if !u.is_empty() => format!("{k} ({u})"),
            _ => k.clone(),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// `--dry-run`: the variant count, the deduplicated work, the estimated cost and the
/// first variants; nothing runs.
fn describe(
    spec: &SweepSpec,
    shard: Option<Shard>,
    no_dedupe: bool,
    keys_with_units: &str,
) -> Result<()> {
    let in_shard = shard.map_or(String::new(), |s| {
        format!(" ({} in shard {s})", s.len(spec.len()))
    });
    outln!(
        "sweep {}: {} variants{in_shard}, keys [{keys_with_units}], scenarios [{}]",
        spec.name,
        spec.len(),
        spec.scenarios
            .iter()
            .map(|s| s.name())
            .collect::<Vec<_>>()
            .join(", ")
    );
    if no_dedupe {
        outln!("  dedupe: off (every variant integrated)");
    } else {
        match elevib::sweep::dedupe::count(spec, shard, DRY_RUN_COUNT_LIMIT) {
            Some((computed, copied)) => outln!(
                "  dedupe: {computed} computed, {copied} rows copied from an identical variant"
            ),
            None => outln!(
                "  dedupe: not counted (more than {} variants)",
                DRY_RUN_COUNT_LIMIT
            ),
        }
        let reads = elevib::sweep::dedupe::Reads::new(spec);
        for (sc, ignored) in reads.ignored(&spec.keys()) {
            outln!("    {} does not read {}", sc.name(), ignored.join(", "));
        }
    }
    let e = elevib::sweep::estimate::estimate_sweep(spec, shard, !no_dedupe);
    outln!(
        "  estimated work: {} of CPU time ({} to integrate a variant on average); bounds for the budgets: {} to prepare the largest model, {} for the longest variant",
        elevib::budget::show_seconds(e.total_s),
        elevib::budget::show_seconds(e.mean_run_s),
        elevib::budget::show_seconds(e.prepare_s),
        elevib::budget::show_seconds(e.run_s)
    );
    for line in dry_run::describe(spec, shard, 10) {
        outln!("  {line}");
    }
    Ok(())
}

/// The summary of a finished sweep: counts, rate, the swept keys, the verdicts against
/// the limits and the worst and best variant of the headline metrics in words.
fn print_summary(summary: &Summary, keys_with_units: &str, out: &Path) -> Result<()> {
    let r = &summary.run;
    // No rate where nothing was integrated (every variant failed before stepping).
    let rate = if r.variant_steps_per_s > 0.0 {
        format!(
            "{:.0} variants/s, {:.3e} variant-steps/s",
            r.variants_per_s, r.variant_steps_per_s
        )
    } else {
        "no step integrated".to_string()
    };
    outln!(
        "sweep {}: {} variants ({} failed; {} integrated, {} copied from identical variants) on {} in {:.2} s: {rate}, {} threads -> {}",
        summary.name,
        summary.variants,
        summary.failed,
        summary.computed,
        summary.copied,
        r.backend,
        r.wall_s,
        r.threads,
        out.display()
    );
    if let Some(cpu) = r.cpu_s {
        let estimated = r.estimated_cpu_s.map_or(String::new(), |e| {
            format!(" (estimated {})", elevib::budget::show_seconds(e))
        });
        outln!(
            "  CPU time: {}{estimated}",
            elevib::budget::show_seconds(cpu)
        );
    }
    outln!("  swept: {keys_with_units}");
    if let Some(d) = &summary.decisions {
        for line in d.verdict_lines().iter().chain(&d.extreme_lines()) {
            outln!("  {line}");
        }
    }
    Ok(())
}
