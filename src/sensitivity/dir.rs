//! Analysing a finished sweep folder: find its sweep file (the manifest names it), refuse
//! what cannot be analysed (a method on a design it cannot read, an unfinished run, one
//! shard), read `variants.csv`, run the methods per scenario and metric, compare them,
//! and write `sensitivity.json`, `sensitivity.md` and `plots/sensitivity_*.svg` into the
//! output folder (the sweep folder itself after a sweep; `elevib sensitivity` chooses
//! its own, see the CLI).

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::analyse::{analyse_request, Request};
use super::method::AnalysisMethod;
use super::read;
use super::result::{Convergence, DesignInfo, Factor, Failure, GroupInfo, MetricResult, Timing};
use super::summary::{summarise, Summary, FIX_BELOW};
use crate::error::{Error, FolderError, UsageError};
use crate::excitation::Scenario;
use crate::limits::Limit;
use crate::sweep::analysis::{check_metric, Settings};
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
    /// Methods (empty: the design's own, or the given-data ones for a sample).
    pub methods: Vec<AnalysisMethod>,
    /// Regional sensitivity against each of these limits.
    pub limits: Vec<Limit>,
    /// The threshold of "can be fixed" (default [`FIX_BELOW`]); giving it asks for the
    /// comparison section even with one method.
    pub fix_below: Option<f64>,
    /// Where the report goes (default: the sweep folder).
    pub out: Option<PathBuf>,
    /// The stages of a sweep run until its intervals were narrow enough.
    pub convergence: Option<Convergence>,
}

/// The manifest fields the analysis needs, read leniently (other fields may come and go).
fn manifest(dir: &Path) -> Result<serde_json::Value, Error> {
    let p = dir.join("manifest.json");
    let text = std::fs::read_to_string(&p).map_err(|_| {
        Error::from(FolderError::Lacks {
            dir: dir.display().to_string(),
            file: "manifest.json",
            hint: ": it is not a sweep results folder (run elevib sweep FILE first)",
        })
    })?;
    serde_json::from_str(&text).map_err(|e| Error::damaged(&p, e))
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
                    Error::from(FolderError::Damaged {
                        file: dir.display().to_string(),
                        problem: "manifest.json names no sweep_file; pass --sweep FILE".into(),
                    })
                })?;
            // Found from the folder too, so the analysis runs from any directory.
            crate::sweep::results::Manifest::read(dir)
                .ok()
                .and_then(|v| v.sweep_path(dir))
                .unwrap_or_else(|| PathBuf::from(named))
        }
    };
    if !path.exists() {
        return Err(FolderError::SweepFileMissing {
            file: path.display().to_string(),
            manifest: dir.join("manifest.json").display().to_string(),
        }
        .into());
    }
    // A folder that until_ci grew holds the rows of the doubled design.
    let doublings = m.get("doublings").and_then(|d| d.as_u64()).unwrap_or(0);
    SweepSpec::load(&path)?.doubled(u32::try_from(doublings).unwrap_or(u32::MAX))
}

/// Refuses folders that cannot be analysed as they are.
fn check_folder(dir: &Path, spec: &SweepSpec) -> Result<(), Error> {
    let m = manifest(dir)?;
    if let Some(shard) = m.get("shard").filter(|s| !s.is_null()) {
        return Err(FolderError::OneShard {
            dir: dir.display().to_string(),
            shard: shard.to_string(),
        }
        .into());
    }
    if m.get("complete").and_then(|c| c.as_bool()) == Some(false) {
        return Err(FolderError::Incomplete {
            dir: dir.display().to_string(),
        }
        .into());
    }
    if let Some(keys) = m.get("keys").and_then(|k| k.as_array()) {
        let keys: Vec<&str> = keys.iter().filter_map(|k| k.as_str()).collect();
        if keys != spec.design.keys() {
            return Err(FolderError::Unusable {
                dir: dir.display().to_string(),
                problem: format!(
                    "was swept over {keys:?} but the sweep file has axes {:?}; pass --sweep with the file that ran",
                    spec.design.keys()
                ),
            }
            .into());
        }
    }
    Ok(())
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
        interference: None,
        resamples: None,
        step: None,
        groups: d
            .groups()
            .map(|g| {
                (0..g.count())
                    .map(|i| GroupInfo {
                        name: g.names[i].clone(),
                        factors: g
                            .members(i)
                            .iter()
                            .map(|&f| d.keys()[f].to_string())
                            .collect(),
                    })
                    .collect()
            })
            .unwrap_or_default(),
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
        Method::Fast {
            n,
            m,
            resamples,
            seed,
        } => {
            info.units = n as u64;
            info.interference = Some(m);
            info.resamples = Some(resamples);
            info.seed = seed;
        }
        Method::FiniteDiff { count, step, seed } => {
            info.units = count as u64;
            info.step = Some(step);
            info.seed = seed;
        }
        Method::Lhs { count, seed } | Method::Sobol { count, seed } => {
            info.units = count as u64;
            info.seed = seed;
        }
        Method::Ff | Method::Grid => info.units = d.len(),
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
            loaded = load_spec(dir, opts.sweep.as_deref())?;
            &loaded
        }
    };
    let report = analyse_folder(dir, spec, opts)?;
    let out = opts.out.clone().unwrap_or_else(|| dir.to_path_buf());
    let files = write_report(&out, &report)?;
    Ok((report, files))
}

/// The report of the sweep folder `dir` of `spec`, as `opts` asks (nothing written).
pub fn analyse_folder(dir: &Path, spec: &SweepSpec, opts: &DirOptions) -> Result<Report, Error> {
    check_folder(dir, spec)?;
    // Every row's check verified before any is analysed: an edited row must not move
    // the indices. Its values against the design are the reader's to check (it says
    // when the sweep file changed after the run).
    let manifest = crate::sweep::results::Manifest::read(dir)?;
    crate::sweep::results::for_each_row(dir, &manifest, None, |_, _| Ok(()))?;
    let settings = settings(spec, opts)?;
    if let Some(sc) = opts.scenario {
        if !spec.scenarios.contains(&sc) {
            return Err(UsageError::FlagValue {
                flag: "--scenario".into(),
                value: sc.name().into(),
                problem: format!(
                    "this sweep ran {}",
                    spec.scenarios
                        .iter()
                        .map(|s| s.name())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            }
            .into());
        }
    }
    if let Some(t) = opts.fix_below {
        if !(t > 0.0 && t < 1.0) {
            return Err(UsageError::FlagValue {
                flag: "--fix-below".into(),
                value: t.to_string(),
                problem: "use a share of the variance in (0, 1), e.g. 0.01".into(),
            }
            .into());
        }
    }
    let mut request = Request {
        methods: opts.methods.clone(),
        limits: opts.limits.clone(),
        keep_empty: !settings.metrics.is_empty(),
        strict: !opts.metrics.is_empty() && !opts.methods.is_empty(),
        limit_only: Vec::new(),
    };
    let methods = request.methods_for(&spec.design)?;
    let mut metrics = settings.metric_names(spec.metric_set());
    for l in &opts.limits {
        if !metrics.contains(&l.metric) {
            metrics.push(l.metric.clone());
            request.limit_only.push(l.metric.clone());
        }
    }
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
        for a in analyse_request(&spec.design, s, &settings, &request)? {
            // The default list names every metric; one that no row of this sweep has a
            // value of (a trip's ride metrics in a sweep without a trip) is left out.
            let ex = &a.exclusions;
            if settings.metrics.is_empty()
                && a.indices.is_none()
                && ex.empty > 0
                && ex.total() >= ex.units
            {
                continue;
            }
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
    refuse_if_nothing_analysed(dir, spec, &results)?;
    let compared: Vec<AnalysisMethod> = methods
        .iter()
        .copied()
        .filter(|m| *m != AnalysisMethod::Rsa)
        .collect();
    let summary = (compared.len() >= 2 || opts.fix_below.is_some())
        .then(|| summary_of(&results, opts.fix_below.unwrap_or(FIX_BELOW)));
    Ok(Report {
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
        summary,
        convergence: opts.convergence.clone(),
        timing: Timing {
            read_s,
            analyse_s: t1.elapsed().as_secs_f64(),
        },
    })
}

/// A sample (grid, lhs, sobol) none of whose outputs the given-data methods could
/// analyse: exit 2, saying what would work.
fn refuse_if_nothing_analysed(
    dir: &Path,
    spec: &SweepSpec,
    results: &[MetricResult],
) -> Result<(), Error> {
    let sample = matches!(
        spec.design.method(),
        Method::Grid | Method::Lhs { .. } | Method::Sobol { .. }
    );
    if !sample || results.iter().any(|r| r.analysis.indices.is_some()) {
        return Ok(());
    }
    let why = results
        .iter()
        .find_map(|r| r.analysis.note.clone())
        .unwrap_or_else(|| "no metric has values".into());
    Err(FolderError::Unusable {
        dir: dir.display().to_string(),
        problem: format!(
            "is a {} sweep of {} points and no metric could be analysed ({why}); sweep a larger sample for the given-data methods (method = \"lhs\", count = 1000), or run a saltelli or morris sweep for Sobol indices or Morris screening",
            spec.design.method().name(),
            spec.design.len()
        ),
    }
    .into())
}

/// The comparison of the methods per (scenario, metric).
fn summary_of(results: &[MetricResult], fix_below: f64) -> Summary {
    let mut outputs = Vec::new();
    let mut seen: Vec<(&str, &str)> = Vec::new();
    for r in results {
        let key = (r.scenario.as_str(), r.metric.as_str());
        if seen.contains(&key) {
            continue;
        }
        seen.push(key);
        let group: Vec<(AnalysisMethod, &super::OutputAnalysis)> = results
            .iter()
            .filter(|o| (o.scenario.as_str(), o.metric.as_str()) == key)
            .filter_map(|o| Some((o.analysis.method?, &o.analysis)))
            .collect();
        if let Some(s) = summarise(key.0, key.1, &group, fix_below) {
            outputs.push(s);
        }
    }
    Summary { fix_below, outputs }
}

/// Writes sensitivity.json, sensitivity.md and the SVGs into `dir` (made if need be);
/// returns the paths.
pub fn write_report(dir: &Path, report: &Report) -> Result<Vec<PathBuf>, Error> {
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::io(format!("creating {}", dir.display()), e))?;
    let json = serde_json::to_string_pretty(report)
        .map_err(|e| Error::serialising("the sensitivity report", e))?;
    let jp = dir.join("sensitivity.json");
    crate::io::write_atomic(&jp, json.as_bytes())?;
    let mp = dir.join("sensitivity.md");
    crate::io::write_atomic(&mp, super::report::markdown(report).as_bytes())?;
    let mut files = vec![jp, mp];
    files.extend(super::plot::plot_report(dir, report)?);
    Ok(files)
}

/// For `elevib plot DIR`: the sensitivity SVGs of a sweep folder, from its
/// `sensitivity.json` (for a sensitivity design the analysis runs first, with the sweep
/// file's settings, when there is none), and from the report `elevib sensitivity` wrote
/// into `DIR/sensitivity/`, if there is one.
pub fn plot_dir(dir: &Path) -> Result<Vec<PathBuf>, Error> {
    let mut files = own_plots(dir)?;
    let sub = dir.join("sensitivity");
    if sub.join("sensitivity.json").exists() {
        files.extend(plots_of(&sub)?);
    }
    Ok(files)
}

/// The SVGs of the report in `dir`, if it has one.
fn plots_of(dir: &Path) -> Result<Vec<PathBuf>, Error> {
    let jp = dir.join("sensitivity.json");
    let text = std::fs::read_to_string(&jp)
        .map_err(|e| Error::io(format!("reading {}", jp.display()), e))?;
    let report: Report = serde_json::from_str(&text).map_err(|e| Error::damaged(&jp, e))?;
    super::plot::plot_report(dir, &report)
}

/// The SVGs of the sweep folder's own report, analysing a sensitivity design first.
fn own_plots(dir: &Path) -> Result<Vec<PathBuf>, Error> {
    if dir.join("sensitivity.json").exists() {
        return plots_of(dir);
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
