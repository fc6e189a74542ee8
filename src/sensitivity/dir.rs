//! Analysing a finished sweep folder: find its sweep file (the manifest names it), refuse
//! what cannot be analysed (not a saltelli / morris sweep, an unfinished run, one shard),
//! read `variants.csv`, run the estimators per scenario and metric, and write
//! `sensitivity.json`, `sensitivity.md` and `plots/sensitivity_*.svg`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::analyse::analyse;
use super::read;
use super::result::{DesignInfo, Factor, Failure, MetricResult, Timing};
use super::settings::{check_metric, Settings};
use crate::error::Error;
use crate::excitation::Scenario;
use crate::sweep::design::{short, AxisValues, Method, Spacing};
use crate::sweep::spec::SweepSpec;

/// The report this module writes, where the command line names it.
pub use super::result::Report;

/// What the command line may change over the sweep file's `[sensitivity]`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DirOptions {
    /// Metrics to analyse (empty: the sweep file's list, or the default list).
    pub metrics: Vec<String>,
    /// Only this scenario (default: every scenario of the sweep).
    pub scenario: Option<Scenario>,
    pub bootstrap: Option<usize>,
    pub confidence: Option<f64>,
    pub seed: Option<u64>,
    /// The sweep file (default: the one the manifest names).
    pub sweep: Option<PathBuf>,
}

/// The manifest fields the analysis needs, read leniently (other fields may come and go).
fn manifest(dir: &Path) -> Result<serde_json::Value, Error> {
    let p = dir.join("manifest.json");
    let text = std::fs::read_to_string(&p).map_err(|_| {
        Error::Usage(format!(
            "{} has no manifest.json: it is not a sweep results folder (run elevib sweep FILE first)",
            dir.display()
        ))
    })?;
    serde_json::from_str(&text).map_err(|e| Error::Usage(format!("{}: {e}", p.display())))
}

/// The sweep file of `dir`: `--sweep` if given, else the one its manifest names.
pub fn load_spec(dir: &Path, sweep: Option<&Path>) -> Result<SweepSpec, Error> {
    let m = manifest(dir)?;
    let path = match sweep {
        Some(p) => p.to_path_buf(),
        None => {
            let named = m
                .get("sweep_file")
                .and_then(|v| v.as_str())
                .ok_or_else(|| {
                    Error::Usage(format!(
                        "{}: manifest.json names no sweep_file; pass --sweep FILE",
                        dir.display()
                    ))
                })?;
            // Found from the folder too, so the analysis runs from any directory.
            crate::sweep::results::Manifest::read(dir)
                .ok()
                .and_then(|v| v.sweep_path(dir))
                .unwrap_or_else(|| PathBuf::from(named))
        }
    };
    if !path.exists() {
        return Err(Error::Usage(format!(
            "the sweep file {} (named in {}) is not found; pass --sweep FILE with the file that ran",
            path.display(),
            dir.join("manifest.json").display()
        )));
    }
    SweepSpec::load(&path)
}

/// Refuses folders that cannot be analysed as they are.
fn check_folder(dir: &Path, spec: &SweepSpec) -> Result<(), Error> {
    let m = manifest(dir)?;
    if let Some(shard) = m.get("shard").filter(|s| !s.is_null()) {
        return Err(Error::Usage(format!(
            "{} holds one shard ({shard}) of the sweep; merge the shards first (elevib merge DIRS --out MERGED) and analyse the merged folder",
            dir.display()
        )));
    }
    if m.get("complete").and_then(|c| c.as_bool()) == Some(false) {
        return Err(Error::Usage(format!(
            "the sweep in {} is not complete; finish it with elevib sweep FILE --out {} --resume",
            dir.display(),
            dir.display()
        )));
    }
    if let Some(keys) = m.get("keys").and_then(|k| k.as_array()) {
        let keys: Vec<&str> = keys.iter().filter_map(|k| k.as_str()).collect();
        if keys != spec.design.keys() {
            return Err(Error::Usage(format!(
                "{} was swept over {keys:?} but the sweep file has axes {:?}; pass --sweep with the file that ran",
                dir.display(),
                spec.design.keys()
            )));
        }
    }
    not_sensitivity(dir, spec)
}

fn not_sensitivity(dir: &Path, spec: &SweepSpec) -> Result<(), Error> {
    let method = spec.design.method();
    if method.is_sensitivity() {
        return Ok(());
    }
    Err(Error::Usage(format!(
        "{} is a {} sweep, not a saltelli or morris one: Sobol indices and Morris screening need those designs' structure (set method = \"saltelli\" or \"morris\" in [design] and run the sweep again)",
        dir.display(),
        method.name()
    )))
}

fn describe_axis(values: &AxisValues) -> String {
    match values {
        AxisValues::List(v) => format!("categorical {v:?}"),
        AxisValues::Range {
            min, max, spacing, ..
        } => match spacing {
            Spacing::Linear => format!("uniform [{}, {}]", short(*min), short(*max)),
            Spacing::Log => format!("log-uniform [{}, {}]", short(*min), short(*max)),
        },
        AxisValues::Dist(d) => d.describe(),
    }
}

/// The design's description for the report.
pub fn design_info(spec: &SweepSpec) -> DesignInfo {
    let d = &spec.design;
    let factors = d
        .axes()
        .iter()
        .map(|a| Factor {
            key: a.key.clone(),
            unit: crate::params::keys::lookup(&a.key)
                .map(|s| s.unit.to_string())
                .unwrap_or_default(),
            distribution: describe_axis(&a.values),
        })
        .collect();
    let mut info = DesignInfo {
        method: d.method().name().into(),
        units: 0,
        points: d.len(),
        second_order: None,
        levels: None,
        delta: None,
        candidates: None,
        seed: 0,
        factors,
        warnings: d.warnings(),
    };
    match *d.method() {
        Method::Saltelli {
            count,
            seed,
            second_order,
        } => {
            info.units = count as u64;
            info.second_order = Some(second_order);
            info.seed = seed;
        }
        Method::Morris {
            trajectories,
            levels,
            seed,
            candidates,
        } => {
            info.units = trajectories as u64;
            info.levels = Some(levels);
            info.delta = Some(crate::sweep::design::morris_delta(levels));
            info.candidates = candidates;
            info.seed = seed;
        }
        _ => {}
    }
    info
}

/// The settings in force: the sweep file's `[sensitivity]` with the options over it.
pub fn settings(spec: &SweepSpec, opts: &DirOptions) -> Result<Settings, Error> {
    let mut s = spec.analysis.clone();
    if !opts.metrics.is_empty() {
        s.metrics = opts
            .metrics
            .iter()
            .map(|m| check_metric(m).map(|c| c.name.to_string()))
            .collect::<Result<_, _>>()?;
    }
    if let Some(b) = opts.bootstrap {
        s.bootstrap = b;
    }
    if let Some(c) = opts.confidence {
        s.confidence = c;
    }
    if let Some(seed) = opts.seed {
        s.seed = seed;
    }
    s.validate()?;
    Ok(s)
}

/// Analyses the sweep folder `dir` (with `spec` when the caller has it, e.g. right after
/// the sweep) and writes its report files; returns the report and the files written.
pub fn analyse_dir(
    dir: &Path,
    spec: Option<&SweepSpec>,
    opts: &DirOptions,
) -> Result<(Report, Vec<PathBuf>), Error> {
    let loaded;
    let spec = match spec {
        Some(s) => s,
        None => {
            // A grid folder is refused before anything else is asked of it.
            loaded = load_spec(dir, opts.sweep.as_deref())?;
            &loaded
        }
    };
    check_folder(dir, spec)?;
    // Every row's check verified before any is analysed: an edited row must not move
    // the indices. Its values against the design are the reader's to check (it says
    // when the sweep file changed after the run).
    let manifest = crate::sweep::results::Manifest::read(dir)?;
    crate::sweep::results::for_each_row(dir, &manifest, None, |_, _| Ok(()))?;
    let settings = settings(spec, opts)?;
    if let Some(sc) = opts.scenario {
        if !spec.scenarios.contains(&sc) {
            return Err(Error::Usage(format!(
                "--scenario {}: this sweep ran {}",
                sc.name(),
                spec.scenarios
                    .iter()
                    .map(|s| s.name())
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
    }
    let metrics = settings.metric_names();
    let t0 = Instant::now();
    let (samples, stats) =
        read::read_variants(&dir.join("variants.csv"), spec, &metrics, opts.scenario)?;
    let read_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let mut results = Vec::new();
    let mut failures = Vec::new();
    for (sc, s) in spec.scenarios.iter().zip(&samples) {
        let Some(s) = s else { continue };
        failures.extend(s.failures.iter().map(|(id, e)| Failure {
            id: *id,
            error: e.clone(),
        }));
        for a in analyse(&spec.design, s, &settings)? {
            let col = crate::metrics::Metrics::column(&a.output);
            results.push(MetricResult {
                scenario: sc.name().into(),
                metric: a.output.clone(),
                unit: col.map_or(String::new(), |c| c.unit.to_string()),
                meaning: col.map_or(String::new(), |c| c.meaning.to_string()),
                analysis: a,
            });
        }
    }
    let report = Report {
        sweep: spec.name.clone(),
        sweep_file: spec.source.display().to_string(),
        design: design_info(spec),
        scenarios: spec
            .scenarios
            .iter()
            .filter(|s| opts.scenario.is_none_or(|o| o == **s))
            .map(|s| s.name().to_string())
            .collect(),
        bootstrap: settings.bootstrap,
        confidence: settings.confidence,
        bootstrap_seed: settings.seed,
        rows: stats.rows,
        failed_rows: stats.failed_rows,
        missing_rows: stats.missing_rows,
        failures,
        results,
        timing: Timing {
            read_s,
            analyse_s: t1.elapsed().as_secs_f64(),
        },
    };
    let files = write_report(dir, &report)?;
    Ok((report, files))
}

/// Writes sensitivity.json, sensitivity.md and the SVGs; returns the paths.
pub fn write_report(dir: &Path, report: &Report) -> Result<Vec<PathBuf>, Error> {
    let json = serde_json::to_string_pretty(report).map_err(|e| Error::Usage(e.to_string()))?;
    let jp = dir.join("sensitivity.json");
    crate::io::write_atomic(&jp, json.as_bytes())?;
    let mp = dir.join("sensitivity.md");
    crate::io::write_atomic(&mp, super::report::markdown(report).as_bytes())?;
    let mut files = vec![jp, mp];
    files.extend(super::plot::plot_report(dir, report)?);
    Ok(files)
}

/// For `elevib plot DIR`: the sensitivity SVGs of a saltelli / morris sweep folder, from
/// its `sensitivity.json` (the analysis runs first, with the sweep file's settings, when
/// there is none); nothing for other folders.
pub fn plot_dir(dir: &Path) -> Result<Vec<PathBuf>, Error> {
    let jp = dir.join("sensitivity.json");
    if let Ok(text) = std::fs::read_to_string(&jp) {
        let report: Report = serde_json::from_str(&text)
            .map_err(|e| Error::Usage(format!("{}: {e}", jp.display())))?;
        return super::plot::plot_report(dir, &report);
    }
    let Ok(spec) = load_spec(dir, None) else {
        return Ok(Vec::new());
    };
    if !spec.design.method().is_sensitivity() {
        return Ok(Vec::new());
    }
    let (_, files) = analyse_dir(dir, Some(&spec), &DirOptions::default())?;
    Ok(files
        .into_iter()
        .filter(|f| f.extension().is_some_and(|e| e == "svg"))
        .collect())
}
