//! `elevib simulate`: one forced-response run (or a trip) with its metrics, ride report
//! and rope code check, and its time history, cycles and plot files when asked.

use std::path::PathBuf;

use anyhow::{Context, Result};

use crate::cli::args::{scenario_arg, SimulateArgs};
use elevib::error::UsageError;
use elevib::excitation::Scenario;
use elevib::Params;

/// A time history CSV larger than this gets a warning that says how to shrink it.
const LARGE_OUT_BYTES: u64 = 100_000_000;

pub fn run(a: SimulateArgs) -> Result<()> {
    let SimulateArgs {
        params,
        scenario,
        json,
        out,
        cycles,
        yes,
        plot,
        from,
        id,
    } = a;
    if let (Some(dir), Some(id)) = (from, id) {
        if params.config.is_some() || !params.sets.is_empty() || scenario.is_some() {
            return Err(elevib::Error::from(UsageError::Needs { flag: "--from".into(), needs: "rebuilds the variant as its sweep ran it (sweep file, design point, scenario): drop --config, --set and --scenario".into() })
            .into());
        }
        return from_folder(&dir, id, json, out, cycles, yes, plot);
    }
    let p = params.resolve()?;
    let scenario = scenario_arg(scenario.as_deref())?;
    let mut echo = vec![match &params.config {
        Some(c) => format!("overrides: --config {}", c.display()),
        None if params.sets.is_empty() && scenario.is_none() => {
            "overrides: none (the paper preset)".to_string()
        }
        None => "overrides of the paper preset:".to_string(),
    }];
    echo.extend(params.sets.iter().map(|s| format!("  --set {s}")));
    if let Some(s) = &scenario {
        echo.push(format!("  --scenario {}", s.name()));
    }
    // Stdout is for people unless it carries JSON or a file streamed to `-`.
    let echo_on_stdout = !json && !streams_to_stdout(&[&out, &cycles, &plot]);
    say(&echo, echo_on_stdout)?;
    simulate(&p, scenario, json, out, cycles, yes, plot)?;
    Ok(())
}

/// Whether any of these output files is `-`, standard output.
fn streams_to_stdout(files: &[&Option<PathBuf>]) -> bool {
    files
        .iter()
        .any(|f| f.as_deref() == Some(std::path::Path::new("-")))
}

/// Lines for people: on stdout beside the metrics, on stderr when stdout is JSON.
fn say(lines: &[String], stdout: bool) -> Result<()> {
    for l in lines {
        if stdout {
            outln!("{l}");
        } else {
            errln!("{l}");
        }
    }
    Ok(())
}

/// `simulate --from DIR --id N`: the variant rebuilt from its folder, run, and its row
/// compared with the folder's.
fn from_folder(
    dir: &std::path::Path,
    id: u64,
    json: bool,
    out: Option<PathBuf>,
    cycles: Option<PathBuf>,
    yes: bool,
    plot: Option<PathBuf>,
) -> Result<()> {
    let r = elevib::sweep::rerun::Rerun::of(dir, id)?;
    say(
        &r.overrides(),
        !json && !streams_to_stdout(&[&out, &cycles, &plot]),
    )?;
    let metrics = simulate(&r.params, Some(r.scenario), json, out, cycles, yes, plot)?;
    let now = r.row_of(&metrics);
    let rows = dir.join("variants.csv");
    let verdict = match &r.row {
        None => vec![format!(
            "row: {} holds no row of variant {id} (another shard's?); this run's row:\n{now}",
            rows.display()
        )],
        Some(_) => {
            let d = r.differences(&now);
            if d.is_empty() {
                vec![format!(
                    "row: reproduces the row of variant {id} in {} bit for bit",
                    rows.display()
                )]
            } else {
                let kernel = elevib::integrate::Kernel::best().name();
                let made_on = r
                    .manifest
                    .last_maker()
                    .and_then(|m| m.cpu_kernel.as_deref());
                let gpu = if r.manifest.backend.starts_with("gpu") {
                    " (the folder ran on the GPU; the CPU agrees within the README's tolerances)"
                        .to_string()
                } else {
                    match made_on {
                        Some(k) if k != kernel => format!(
                            " (the folder's rows came from the {k} CPU kernel, this run from the {kernel} one: CPU kernels agree to about 1e-12)"
                        ),
                        _ => String::new(),
                    }
                };
                let mut v = vec![format!(
                    "row: differs from the row of variant {id} in {} in {} columns{gpu}:",
                    rows.display(),
                    d.len()
                )];
                v.extend(
                    d.iter()
                        .map(|(c, a, b)| format!("  {c}: {a} in the folder, {b} now")),
                );
                v
            }
        }
    };
    say(&verdict, !json)?;
    Ok(())
}

fn simulate(
    p: &Params,
    scenario: Option<Scenario>,
    json: bool,
    out: Option<PathBuf>,
    cycles: Option<PathBuf>,
    yes: bool,
    plot: Option<PathBuf>,
) -> Result<elevib::metrics::Metrics> {
    let plan = elevib::simulate::with_scenario(p, scenario);
    if !yes {
        elevib::budget::check_prepare(&plan)?;
    }
    let travel = scenario == Some(Scenario::Travel);
    let (metrics, travel) = if travel {
        if cycles.is_some() {
            return Err(elevib::Error::from(UsageError::Needs {
                flag: "--cycles".into(),
                needs: "is not available with --scenario travel yet (its fatigue metrics are computed; the cycle list is not kept)".into(),
            })
            .into());
        }
        let opts = elevib::travel::TravelOptions {
            record_every: plan.sim.output_every,
            ..Default::default()
        };
        // A trip that cannot be planned is refused (naming its key) by the run below.
        if let (Some(path), Ok((steps, dt, bytes))) =
            (&out, elevib::travel::history_size(&plan, &opts))
        {
            warn_large_out(path, bytes, steps, dt, opts.record_every as u64);
        }
        let r = elevib::travel::simulate_travel_with(&plan, &opts)?;
        if let Some(path) = &out {
            elevib::travel::write_travel_history(path, &r.history)?;
        }
        if let Some(path) = &plot {
            elevib::travel::write_trip_plot(path, &r)?;
        }
        (r.metrics.clone(), Some(r))
    } else {
        (
            simulate_fixed(
                &plan,
                scenario,
                out.as_deref(),
                cycles.as_deref(),
                plot.as_deref(),
                yes,
            )?,
            None,
        )
    };
    // Never print inf / NaN: say which metric and which input.
    elevib::diagnose::check_finite(&metrics, &plan).map_err(elevib::Error::from)?;
    let verdict = metrics.rope_code.verdict(&plan);
    check_verdict(&verdict, &plan)?;
    if json {
        outln!(
            "{}",
            serde_json::to_string(&metrics).context("serialising metrics")?
        );
        return Ok(metrics);
    }
    print_metrics(&metrics, scenario)?;
    if let Some(r) = &travel {
        outln!(
            "travel              {:.1} -> {:.1} m in {:.2} s (peak {:.2} m/s), {} frozen bands of {} m",
            r.start_height, r.end_height, r.duration, r.peak_speed, r.bands, r.dz
        );
        outln!(
            "eccentric frequency {:.3} Hz at peak speed (spectrum bin {:.3} Hz); cruise RMS {:.4} -> {:.4} m/s^2",
            r.eccentric_hz, r.bin_hz, r.cruise_rms_early, r.cruise_rms_late
        );
        if let Some(ride) = r.ride() {
            print_ride(ride, r.profile_cruise)?;
        }
    }
    outln!("rope code check     {verdict}");
    for path in [out, cycles, plot].into_iter().flatten() {
        errln!("wrote {}", path.display());
    }
    Ok(metrics)
}

/// Whether `text` holds a NaN or infinity as a number.
fn has_non_finite(text: &str) -> bool {
    text.split(|c: char| c.is_whitespace() || ",;:()[]=".contains(c))
        .map(|w| w.trim_matches(|c: char| c == '.' || c == '-' || c == '+'))
        .any(|w| matches!(w, "NaN" | "inf" | "nan"))
}

/// Refuses a rope code verdict with a NaN or infinite figure in it (a valid but extreme
/// rope diameter or sheave radius), naming the input furthest from the preset.
fn check_verdict(verdict: &str, p: &Params) -> Result<()> {
    if !has_non_finite(verdict) {
        return Ok(());
    }
    let suspects = elevib::diagnose::suspects(p, &Params::paper(), |k| {
        k.starts_with("hoist_rope.") || k.starts_with("sheave.") || k.starts_with("car.")
    });
    let cause = suspects.first().map_or(String::new(), |s| {
        format!(
            "; the input furthest from the paper preset is `{}` = {} (preset {})",
            s.key, s.value, s.reference
        )
    });
    Err(elevib::Error::Sim(elevib::error::SimError::NonFinite {
        metric: "the EN 81 rope code check".into(),
        value: "NaN".into(),
        cause: format!(
            "its D/d = 2 sheave.radius / hoist_rope.diameter is {:e} ({:e} m / {:e} m){cause}",
            2.0 * p.sheave.radius / p.hoist_rope.diameter,
            p.sheave.radius,
            p.hoist_rope.diameter
        ),
    })
    .into())
}

/// The trip's ISO 18738-1 ride report, as a ride-quality analyser prints it.
fn print_ride(r: &elevib::travel::RideReport, profile_cruise: Option<(f64, f64)>) -> Result<()> {
    let time = |t: Option<f64>| t.map_or("-".to_string(), |t| format!("{t:.3} s"));
    let acc = |a: Option<f64>| a.map_or("-".to_string(), |a| format!("{a:.4} m/s^2"));
    outln!("ride report (ISO 18738-1; z: profile + vibration)");
    outln!(
        "  max acceleration        {:.4} m/s^2 (10 Hz low-pass)",
        r.acc_max
    );
    outln!(
        "  max deceleration        {:.4} m/s^2 (10 Hz low-pass)",
        r.dec_max
    );
    outln!(
        "  max jerk                {:.4} m/s^3 (over 0.5 s)",
        r.jerk_max
    );
    outln!(
        "  motion                  {} -> {}",
        time(r.trip_start_s),
        time(r.trip_end_s)
    );
    let profile = profile_cruise.map_or("none".to_string(), |(a, b)| format!("{a:.3} -> {b:.3} s"));
    outln!(
        "  constant-speed region   {} -> {} (profile: {profile})",
        time(r.cruise_start_s),
        time(r.cruise_end_s)
    );
    outln!(
        "  Wk z vibration, region  max P-P {}, A95 {}",
        acc(r.cruise_wk_max_pp),
        acc(r.cruise_wk_a95_pp)
    );
    outln!(
        "  Wk z vibration, trip    max P-P {}, A95 {}",
        acc(Some(r.trip_wk_max_pp)),
        acc(Some(r.trip_wk_a95_pp))
    );
    Ok(())
}

/// Warns before a time-history file of more than [`LARGE_OUT_BYTES`] is written, saying
/// which key shrinks it and by how much.
fn warn_large_out(path: &std::path::Path, bytes: u64, steps: u64, dt: f64, every: u64) {
    if bytes <= LARGE_OUT_BYTES {
        return;
    }
    let factor = (bytes / LARGE_OUT_BYTES + 1) * 10;
    errln!(
        "warning: --out {} will be about {:.0} MB ({steps} steps of {dt:.3e} s, every {every} recorded); raise sim.output_every to shrink it, e.g. --set sim.output_every={} for about {:.0} MB",
        path.display(),
        bytes as f64 / 1e6,
        every * factor,
        bytes as f64 / 1e6 / factor as f64
    );
}

fn simulate_fixed(
    plan: &Params,
    scenario: Option<Scenario>,
    out: Option<&std::path::Path>,
    cycles: Option<&std::path::Path>,
    plot: Option<&std::path::Path>,
    yes: bool,
) -> Result<elevib::metrics::Metrics> {
    let prepared = elevib::simulate::Prepared::new(plan).map_err(|e| blame_steps(plan, e))?;
    if !yes {
        elevib::budget::check_run(&prepared)?;
    }
    if out.is_none() && cycles.is_none() && plot.is_none() {
        return Ok(prepared.run());
    }
    let every = plan.sim.output_every as u64;
    if let Some(path) = out {
        let bytes = elevib::simulate::history_bytes(&prepared, every);
        warn_large_out(
            path,
            bytes,
            prepared.grid.integrated(),
            prepared.grid.dt,
            every,
        );
    }
    let every = (out.is_some() || plot.is_some()).then_some(every);
    let (m, rows, counted) = prepared.run_inspected(every, cycles.is_some());
    if let Some(path) = out {
        elevib::simulate::write_history(path, &rows)?;
    }
    if let Some(path) = plot {
        let title = scenario.map_or("enabled inputs", |s| s.name());
        elevib::history::write_history_plot(path, &rows, title)?;
    }
    if let Some(path) = cycles {
        elevib::simulate::write_cycles(path, &counted)?;
    }
    Ok(m)
}

/// A step count over the limit says which key made the step so small.
fn blame_steps(plan: &Params, e: elevib::Error) -> elevib::Error {
    use elevib::error::SimError;
    match e {
        elevib::Error::Sim(s @ SimError::TooManySteps { .. }) => {
            let works = |q: &Params| elevib::simulate::Prepared::new(q).is_ok();
            match elevib::diagnose::cause_of(plan, works) {
                Some(cause) => elevib::Error::Sim(SimError::Caused {
                    inner: Box::new(s),
                    cause,
                }),
                None => elevib::Error::Sim(s),
            }
        }
        other => other,
    }
}

fn print_metrics(metrics: &elevib::metrics::Metrics, scenario: Option<Scenario>) -> Result<()> {
    outln!(
        "scenario               {}",
        scenario.map_or("(enabled flags)", |s| s.name())
    );
    for (c, value) in elevib::metrics::Metrics::COLUMNS
        .iter()
        .zip(metrics.values())
    {
        let (name, unit) = (c.name, c.unit);
        // A trip prints its ride report as a section of its own.
        if elevib::metrics::Metrics::is_ride_column(name) {
            continue;
        }
        let text = match (value, name) {
            (None, _) => "-".to_string(),
            (Some(v), "steps") => format!("{v:.0}"),
            (Some(v), "rope_code_ok") => if v == 1.0 { "yes" } else { "no" }.to_string(),
            (Some(v), "dt") => format!("{v:.3e} {unit}"),
            // Damage and lives span many decades.
            (Some(v), _) if v != 0.0 && !(1e-3..1e6).contains(&v.abs()) => {
                format!("{v:.4e} {unit}").trim_end().to_string()
            }
            (Some(v), _) => format!("{v:.4} {unit}").trim_end().to_string(),
        };
        outln!("{name:<22} {text}");
    }
    outln!(
        "{:<12} {:>10} {:>10} {:>10} {:>12}",
        "section",
        "max MPa",
        "min MPa",
        "dyn pp",
        "damage"
    );
    for s in &metrics.sections {
        let damage = metrics
            .fatigue
            .as_ref()
            .and_then(|f| f.fatigue_sections.iter().find(|x| x.section == s.section))
            .and_then(|f| f.damage)
            .map_or("-".to_string(), |d| format!("{d:.4e}"));
        outln!(
            "{:<12} {:>10.2} {:>10.2} {:>10.2} {:>12}",
            s.section.name(),
            s.stress_max_mpa,
            s.stress_min_mpa,
            s.stress_dyn_pp_mpa,
            damage
        );
    }
    Ok(())
}
