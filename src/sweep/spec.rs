//! Sweep files (TOML): a name, a base (preset or config file), scenarios, fixed overrides
//! (`[set]`, docs/model.md keys) and axes over any numeric parameter key, with a design method
//! (full grid, Latin hypercube, scrambled Sobol, Saltelli, Morris, eFAST, finite
//! differences, fractional factorial), per-axis distributions and groups, and the
//! analysis settings (`[sensitivity]`). Parsed into a validated [`SweepSpec`].
//!
//! ```toml
//! name = "paper"
//! scenarios = ["eccentric", "rail"]      # or scenario = "combined"
//! [base]
//! preset = "paper"                       # or config = "base.toml" (relative to this file)
//! [set]
//! "sim.duration" = 10                    # or nested: [set.sim] duration = 10
//! [design]
//! method = "grid"                        # "lhs" / "sobol" need count (and take seed)
//! [[axis]]
//! key = "car.load"
//! min = 0.0
//! max = 1.0
//! steps = 11                             # or values = [0, 0.5, 1]; spacing = "log"
//! ```
//!
//! Limits judge the rows without changing them (see [`crate::decisions::criteria`]):
//!
//! ```toml
//! objective = "min stress_max_mpa"       # picks the best passing design
//! [limits]
//! acc_wk_max_pp = { max = 0.25 }
//! safety_factor_min = { min = 12 }
//! ```
//!
//! Sensitivity designs (see [`super::design`] for the row order):
//!
//! ```toml
//! [design]
//! method = "saltelli"                    # count = base points N (a power of two)
//! count = 1024
//! second_order = false                   # true adds BA_i rows and S2
//! seed = 1
//! # until_ci = 0.05                     # saltelli / fast / finite_diff: double the base
//! # until_budget = 200000                #   points (replicates) until every S1 / ST
//! #                                      #   interval is narrower, within the budget
//! # method = "morris", trajectories = 20, levels = 4, optimise = 500 (candidates)
//! # method = "fast", n = 1025 (> 4 m^2 points per curve), m = 4, resamples = 8
//! # method = "finite_diff", count = 1024 (Sobol base points), step = 0.01 (unit range)
//! # method = "ff" (two levels: each axis at its ends; bounded axes only)
//! [sensitivity]                          # optional; CLI flags override
//! metrics = ["stress_max_mpa"]           # default: every metric column but dt, steps
//! bootstrap = 1000
//! confidence = 0.95
//! [[axis]]
//! key = "hoist_rope.modulus"
//! dist = "normal"                        # or "lognormal" (median, sigma), "triangular"
//! mean = 1.176e11                        # (min, mode, max); normal / lognormal take
//! sd = 5e9                               # optional min / max truncation
//! group = "rope"                         # saltelli / morris: axes of one group move
//!                                        # together, the indices are per group
//! ```

use std::path::{Path, PathBuf};

use super::design::{Axis, AxisValues, Design, Distribution, Method, Spacing};
use super::identity::{Identity, Include};
use crate::error::{Error, SimError, UsageError};
use crate::excitation::Scenario;
use crate::io::hash::sha256_hex;
use crate::params::{config, keys, Params};

/// A parsed, validated sweep.
#[derive(Debug, Clone)]
pub struct SweepSpec {
    pub name: String,
    pub description: String,
    /// Base parameters with `[set]` applied (validated once more per variant).
    pub base: Params,
    pub scenarios: Vec<Scenario>,
    pub design: Design,
    /// `[sensitivity]`: what the analysis of a saltelli / morris sweep reports.
    pub analysis: super::analysis::Settings,
    /// SHA-256 of the sweep file's bytes (shards must agree on it).
    pub hash: String,
    pub source: PathBuf,
    /// Everything that decides the rows (see [`Identity`]).
    pub identity: Identity,
    /// `until_ci` / `until_budget` of `[design]`: grow the design until its intervals are
    /// narrow enough.
    pub until: Option<Until>,
    /// How often the design was doubled from the sweep file's (see [`SweepSpec::doubled`]).
    pub doublings: u32,
    /// `[limits]`: what a design must meet (they judge the rows; they do not change them).
    pub limits: Vec<crate::limits::Limit>,
    /// `objective`: what picks the best passing design.
    pub objective: Option<crate::decisions::Objective>,
}

/// Run a sweep, double its design and resume until every followed interval is narrower
/// than `ci`, or the next doubling would pass `budget` variants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Until {
    /// Widest interval allowed (an index's `hi - lo`).
    pub ci: f64,
    /// Most variants (design points x scenarios) to grow to.
    pub budget: Option<u64>,
}

const TOP_KEYS: &[&str] = &[
    "name",
    "description",
    "scenario",
    "scenarios",
    "base",
    "set",
    "design",
    "axis",
    "sensitivity",
    "limits",
    "objective",
];
const AXIS_KEYS: &[&str] = &[
    "key", "values", "min", "max", "steps", "spacing", "dist", "mean", "sd", "median", "sigma",
    "mode", "group",
];
const DESIGN_KEYS: &[&str] = &[
    "method",
    "count",
    "seed",
    "second_order",
    "trajectories",
    "levels",
    "optimise",
    "n",
    "m",
    "resamples",
    "step",
    "until_ci",
    "until_budget",
];
/// The design methods of a sweep file.
const METHODS: &[&str] = &[
    "grid",
    "lhs",
    "sobol",
    "saltelli",
    "morris",
    "fast",
    "finite_diff",
    "ff",
];
/// The designs that double keeping their rows (`until_ci`).
const GROWING: &[&str] = &["saltelli", "fast", "finite_diff"];
const SENSITIVITY_KEYS: &[&str] = &["metrics", "bootstrap", "confidence", "seed"];
/// `[design]` keys and the methods that take them.
const METHOD_KEYS: &[(&str, &[&str])] = &[
    ("count", &["lhs", "sobol", "saltelli", "finite_diff"]),
    ("second_order", &["saltelli"]),
    ("trajectories", &["morris"]),
    ("levels", &["morris"]),
    ("optimise", &["morris"]),
    ("n", &["fast"]),
    ("m", &["fast"]),
    ("resamples", &["fast"]),
    ("step", &["finite_diff"]),
    ("until_ci", GROWING),
    ("until_budget", GROWING),
];
const BASE_KEYS: &[&str] = &["preset", "config"];

/// A problem of a table of the sweep file: where (the file, a table of it), then what.
fn in_file(place: &str, problem: impl Into<String>) -> Error {
    UsageError::File {
        place: place.to_string(),
        problem: problem.into(),
    }
    .into()
}

fn check_keys(table: &toml::Table, allowed: &[&str], place: &str) -> Result<(), Error> {
    for k in table.keys() {
        if !allowed.contains(&k.as_str()) {
            // Bounded cost and echo, whatever the length of the key.
            let probe: String = k.chars().take(keys::MAX_SHOWN_KEY).collect();
            let near = allowed
                .iter()
                .min_by_key(|a| strsim::levenshtein(a, &probe))
                .copied()
                .unwrap_or("");
            return Err(Error::from(UsageError::UnknownKey {
                place: place.to_string(),
                key: keys::shown_key(k),
                near: near.to_string(),
                valid: allowed.join(", "),
            }));
        }
    }
    Ok(())
}

fn get_f64(t: &toml::Table, key: &str, place: &str) -> Result<Option<f64>, Error> {
    match t.get(key) {
        None => Ok(None),
        Some(toml::Value::Float(x)) => Ok(Some(*x)),
        Some(toml::Value::Integer(i)) => Ok(Some(*i as f64)),
        Some(other) => Err(Error::from(UsageError::Value {
            place: place.to_string(),
            key: key.to_string(),
            value: other.to_string(),
            valid: "must be a number".into(),
        })),
    }
}

fn get_str<'a>(t: &'a toml::Table, key: &str, place: &str) -> Result<Option<&'a str>, Error> {
    match t.get(key) {
        None => Ok(None),
        Some(toml::Value::String(s)) => Ok(Some(s)),
        Some(other) => Err(Error::from(UsageError::Value {
            place: place.to_string(),
            key: key.to_string(),
            value: other.to_string(),
            valid: "must be a string".into(),
        })),
    }
}

fn get_count(t: &toml::Table, key: &str, place: &str) -> Result<Option<u64>, Error> {
    match t.get(key) {
        None => Ok(None),
        Some(toml::Value::Integer(i)) if *i >= 0 => Ok(Some(*i as u64)),
        Some(other) => Err(Error::from(UsageError::Value {
            place: place.to_string(),
            key: key.to_string(),
            value: other.to_string(),
            valid: "must be a non-negative integer".into(),
        })),
    }
}

fn parse_scenario(name: &str) -> Result<Scenario, Error> {
    Scenario::parse(name).ok_or_else(|| {
        Error::from(SimError::UnknownScenario {
            name: name.to_string(),
            valid: Scenario::NAMES.join(", "),
        })
    })
}

fn get_bool(t: &toml::Table, key: &str, place: &str) -> Result<Option<bool>, Error> {
    match t.get(key) {
        None => Ok(None),
        Some(toml::Value::Boolean(b)) => Ok(Some(*b)),
        Some(other) => Err(Error::from(UsageError::Value {
            place: place.to_string(),
            key: key.to_string(),
            value: other.to_string(),
            valid: "must be true or false".into(),
        })),
    }
}

/// The keys each `dist` takes (besides `key` and `dist`).
fn dist_keys(dist: &str) -> &'static [&'static str] {
    match dist {
        "normal" => &["mean", "sd", "min", "max"],
        "lognormal" => &["median", "sigma", "min", "max"],
        "triangular" => &["min", "mode", "max"],
        _ => &["min", "max", "steps", "spacing"],
    }
}

fn parse_dist(t: &toml::Table, place: &str, dist: &str) -> Result<Distribution, Error> {
    let allowed = dist_keys(dist);
    for k in t.keys() {
        if !["key", "dist", "group"].contains(&k.as_str()) && !allowed.contains(&k.as_str()) {
            return Err(in_file(
                place,
                format!(
                    "`{k}` does not apply to dist = \"{dist}\", which takes {}",
                    allowed.join(", ")
                ),
            ));
        }
    }
    let need = |k: &str| -> Result<f64, Error> {
        get_f64(t, k, place)?.ok_or_else(|| {
            in_file(
                place,
                format!(
                    "dist = \"{dist}\" needs `{k}` (it takes {})",
                    allowed.join(", ")
                ),
            )
        })
    };
    let (min, max) = (get_f64(t, "min", place)?, get_f64(t, "max", place)?);
    Ok(match dist {
        "normal" => Distribution::Normal {
            mean: need("mean")?,
            sd: need("sd")?,
            min,
            max,
        },
        "lognormal" => Distribution::LogNormal {
            median: need("median")?,
            sigma: need("sigma")?,
            min,
            max,
        },
        _ => Distribution::Triangular {
            min: need("min")?,
            mode: need("mode")?,
            max: need("max")?,
        },
    })
}

fn parse_axis(t: &toml::Table, index: usize, method: &Method) -> Result<Axis, Error> {
    let place = format!("[[axis]] #{}", index + 1);
    check_keys(t, AXIS_KEYS, &place)?;
    let key = get_str(t, "key", &place)?.ok_or_else(|| {
        Error::from(UsageError::Needs {
            flag: place.to_string(),
            needs: "needs `key`, a parameter name such as car.load".into(),
        })
    })?;
    let spec = keys::lookup(key)?;
    if !spec.is_numeric() {
        return Err(in_file(
            &place,
            format!(
                "`{key}` is not numeric ({}); put it in [set] instead",
                spec.valid_text()
            ),
        ));
    }
    let place = format!("axis `{key}`");
    let grid = matches!(method, Method::Grid);
    let dist = get_str(t, "dist", &place)?;
    if let Some(d) = dist.filter(|d| *d != "uniform") {
        if !["normal", "lognormal", "triangular"].contains(&d) {
            return Err(in_file(&place, format!("dist `{d}` is not valid; use \"uniform\" (default), \"normal\", \"lognormal\" or \"triangular\"")));
        }
        if t.contains_key("values") {
            return Err(in_file(
                &place,
                "give either `values` or a `dist`, not both",
            ));
        }
        if grid {
            return Err(in_file(&place, format!("dist = \"{d}\" applies to sampled designs (lhs, sobol, saltelli, morris); a grid takes `values` or `min`/`max`/`steps`")));
        }
        return Ok(Axis {
            key: key.to_string(),
            values: AxisValues::Dist(parse_dist(t, &place, d)?),
        });
    }
    for k in ["mean", "sd", "median", "sigma", "mode"] {
        if t.contains_key(k) {
            return Err(in_file(&place, format!("`{k}` belongs to a distribution; add dist = \"normal\", \"lognormal\" or \"triangular\"")));
        }
    }
    let values = if let Some(v) = t.get("values") {
        if t.contains_key("min") || t.contains_key("max") || t.contains_key("steps") {
            return Err(in_file(
                &place,
                "give either `values` or `min`/`max`/`steps`, not both",
            ));
        }
        let arr = v
            .as_array()
            .ok_or_else(|| in_file(&place, "`values` must be an array of numbers"))?;
        let list = arr
            .iter()
            .map(|x| match x {
                toml::Value::Float(f) => Ok(*f),
                toml::Value::Integer(i) => Ok(*i as f64),
                other => Err(in_file(&place, format!("value {other} is not a number"))),
            })
            .collect::<Result<Vec<f64>, Error>>()?;
        AxisValues::List(list)
    } else {
        let min = get_f64(t, "min", &place)?.ok_or_else(|| {
            Error::from(UsageError::Needs {
                flag: place.to_string(),
                needs: "needs `values` or `min` and `max`".into(),
            })
        })?;
        let max = get_f64(t, "max", &place)?.ok_or_else(|| {
            Error::from(UsageError::Needs {
                flag: place.to_string(),
                needs: "needs `max` with `min`".into(),
            })
        })?;
        let steps = get_count(t, "steps", &place)?;
        let steps = match (grid, steps) {
            (true, None) => {
                return Err(in_file(&place, "a grid range needs `steps`, the number of values from min to max (>= 2), or give `values = [...]`"))
            }
            (false, Some(_)) => {
                return Err(in_file(&place, format!("`steps` applies to grid designs only; method = \"{}\" samples [min, max] continuously, so remove `steps`", method.name())))
            }
            (_, steps) => steps.unwrap_or(0) as usize,
        };
        let spacing = match get_str(t, "spacing", &place)? {
            None | Some("linear") => Spacing::Linear,
            Some("log") => Spacing::Log,
            Some(other) => {
                return Err(in_file(
                    &place,
                    format!("spacing `{other}` is not valid; use \"linear\" or \"log\""),
                ))
            }
        };
        AxisValues::Range {
            min,
            max,
            steps,
            spacing,
        }
    };
    Ok(Axis {
        key: key.to_string(),
        values,
    })
}

/// `[design]`: the method and its parameters; a key of another method is an error.
fn parse_method(t: &toml::Table) -> Result<Method, Error> {
    let place = "[design]";
    check_keys(t, DESIGN_KEYS, place)?;
    let name = get_str(t, "method", place)?.unwrap_or("grid");
    if !METHODS.contains(&name) {
        return Err(in_file(
            place,
            format!(
                "method `{name}` is not valid; use {}",
                METHODS
                    .iter()
                    .map(|m| format!("\"{m}\""))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ));
    }
    for (key, methods) in METHOD_KEYS {
        if t.contains_key(*key) && !methods.contains(&name) {
            let what = if name == "grid" && *key == "count" {
                "; a grid's size is the product of its axes".to_string()
            } else {
                String::new()
            };
            return Err(in_file(
                place,
                format!(
                    "`{key}` applies to method = {} only, not {name}{what}",
                    methods
                        .iter()
                        .map(|m| format!("\"{m}\""))
                        .collect::<Vec<_>>()
                        .join(" / ")
                ),
            ));
        }
    }
    let seed = get_count(t, "seed", place)?.unwrap_or(0);
    let need = |key: &str, what: &str| -> Result<usize, Error> {
        get_count(t, key, place)?
            .map(|v| usize::try_from(v).unwrap_or(usize::MAX))
            .ok_or_else(|| in_file(place, format!("method = \"{name}\" needs `{key}`, {what}")))
    };
    Ok(match name {
        "lhs" => Method::Lhs {
            count: need("count", "the number of points")?,
            seed,
        },
        "sobol" => Method::Sobol {
            count: need("count", "the number of points")?,
            seed,
        },
        "saltelli" => Method::Saltelli {
            count: need(
                "count",
                "the number of base points N (a power of two; the sweep runs N (k + 2) variants)",
            )?,
            seed,
            second_order: get_bool(t, "second_order", place)?.unwrap_or(false),
        },
        "morris" => Method::Morris {
            trajectories: need(
                "trajectories",
                "the number of one-at-a-time trajectories r (10 to 50 is usual)",
            )?,
            levels: need("levels", "the number of grid levels p (4 is usual)")?,
            seed,
            candidates: get_count(t, "optimise", place)?
                .map(|v| usize::try_from(v).unwrap_or(usize::MAX)),
        },
        "fast" => Method::Fast {
            n: need(
                "n",
                "the points per search curve (more than 4 m^2; 1025 is usual for m = 4)",
            )?,
            m: count_or(t, "m", 4, place)?,
            resamples: count_or(t, "resamples", 1, place)?,
            seed,
        },
        "finite_diff" => Method::FiniteDiff {
            count: need(
                "count",
                "the number of Sobol base points N (a power of two; the sweep runs N (k + 1) variants)",
            )?,
            step: get_f64(t, "step", place)?.unwrap_or(0.01),
            seed,
        },
        "ff" => Method::Ff,
        _ => Method::Grid,
    })
}

/// An optional count with its default.
fn count_or(t: &toml::Table, key: &str, default: usize, place: &str) -> Result<usize, Error> {
    Ok(get_count(t, key, place)?.map_or(default, |v| usize::try_from(v).unwrap_or(usize::MAX)))
}

/// `until_ci` and `until_budget` of `[design]` (their methods are checked by the caller).
fn parse_until(t: &toml::Table) -> Result<Option<Until>, Error> {
    let place = "[design]";
    let ci = get_f64(t, "until_ci", place)?;
    let budget = get_count(t, "until_budget", place)?;
    match (ci, budget) {
        (None, None) => Ok(None),
        (None, Some(b)) => Err(in_file(place, format!("until_budget = {b} limits how far until_ci grows the design; add until_ci = W, the widest interval to stop at (e.g. 0.05)"))),
        (Some(w), _) if !(w > 0.0 && w < 2.0) => Err(in_file(place, format!("until_ci = {w} is not valid; give the widest interval of an index to stop at, in (0, 2), e.g. 0.05"))),
        (Some(ci), budget) => Ok(Some(Until { ci, budget })),
    }
}

/// The groups of the axes' `group` keys (`None` when no axis has one).
fn parse_groups(
    tables: &[&toml::Table],
    axes: &[Axis],
    method: &Method,
) -> Result<Option<super::design::Groups>, Error> {
    let mut labels = Vec::with_capacity(tables.len());
    for (t, a) in tables.iter().zip(axes) {
        let place = format!("axis `{}`", a.key);
        let g = get_str(t, "group", &place)?;
        if let Some(g) = g {
            if !matches!(method, Method::Saltelli { .. } | Method::Morris { .. }) {
                return Err(in_file(&place, format!("`group` applies to method = \"saltelli\" (grouped Sobol indices) or \"morris\" (grouped screening), not {}; remove it or change the method", method.name())));
            }
            if g.trim().is_empty() {
                return Err(in_file(&place, "group = \"\" names no group; give the group's name, or leave `group` out for an axis of its own"));
            }
        }
        labels.push(g.map(str::to_string));
    }
    let keys: Vec<&str> = axes.iter().map(|a| a.key.as_str()).collect();
    super::design::Groups::from_labels(&labels, &keys).map_err(Error::from)
}

/// `[sensitivity]`: metrics (checked against `Metrics::COLUMNS`), bootstrap, confidence, seed.
fn parse_sensitivity(t: &toml::Table) -> Result<super::analysis::Settings, Error> {
    let place = "[sensitivity]";
    check_keys(t, SENSITIVITY_KEYS, place)?;
    let mut s = super::analysis::Settings::default();
    if let Some(v) = t.get("metrics") {
        let arr = v
            .as_array()
            .ok_or_else(|| in_file(place, "`metrics` must be an array of metric names"))?;
        s.metrics = arr
            .iter()
            .map(|m| match m {
                toml::Value::String(name) => {
                    super::analysis::check_metric(name).map(|c| c.name.to_string())
                }
                other => Err(in_file(place, format!("metric {other} must be a string"))),
            })
            .collect::<Result<_, _>>()?;
    }
    if let Some(b) = get_count(t, "bootstrap", place)? {
        s.bootstrap = usize::try_from(b).unwrap_or(usize::MAX);
    }
    if let Some(c) = get_f64(t, "confidence", place)? {
        s.confidence = c;
    }
    if let Some(seed) = get_count(t, "seed", place)? {
        s.seed = seed;
    }
    s.validate()?;
    Ok(s)
}

impl SweepSpec {
    /// Reads and validates a sweep file.
    pub fn load(path: &Path) -> Result<SweepSpec, Error> {
        let bytes = crate::io::read_input(path, "a sweep file")?;
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let hash = sha256_hex(&bytes);
        SweepSpec::parse(&text, path, hash)
    }

    /// Parses sweep TOML; `path` names it in errors and anchors a relative base config.
    pub fn parse(text: &str, path: &Path, hash: String) -> Result<SweepSpec, Error> {
        let origin = path.display().to_string();
        let table = config::parse_toml(text, &origin)?;
        check_keys(&table, TOP_KEYS, &origin)?;
        let name = get_str(&table, "name", &origin)?
            .map(str::to_string)
            .or_else(|| path.file_stem().map(|s| s.to_string_lossy().into_owned()))
            .unwrap_or_else(|| "sweep".into());
        check_name(&name, &origin)?;
        let description = get_str(&table, "description", &origin)?
            .unwrap_or("")
            .to_string();

        let mut base = Params::paper();
        let mut includes = Vec::new();
        if let Some(b) = table.get("base") {
            let b = b
                .as_table()
                .ok_or_else(|| in_file(&origin, "[base] must be a table"))?;
            check_keys(b, BASE_KEYS, "[base]")?;
            if let Some(preset) = get_str(b, "preset", "[base]")? {
                base = Params::preset(preset)?;
            }
            if let Some(cfg) = get_str(b, "config", "[base]")? {
                let p = path.parent().unwrap_or(Path::new(".")).join(cfg);
                let text = config::read_text(&p)?;
                includes.push(Include {
                    path: cfg.to_string(),
                    sha256: sha256_hex(text.as_bytes()),
                });
                config::apply_toml_str(&mut base, &text, &p.display().to_string())?;
            }
        }
        if let Some(s) = table.get("set") {
            let s = s
                .as_table()
                .ok_or_else(|| in_file(&origin, "[set] must be a table of parameter keys"))?;
            config::apply_table(&mut base, s, &[])?;
        }

        let scenarios = match (table.get("scenario"), table.get("scenarios")) {
            (Some(_), Some(_)) => {
                return Err(in_file(&origin, "give `scenario` or `scenarios`, not both"))
            }
            (Some(toml::Value::String(s)), None) => vec![parse_scenario(s)?],
            (None, Some(toml::Value::Array(a))) if !a.is_empty() => a
                .iter()
                .map(|v| match v {
                    toml::Value::String(s) => parse_scenario(s),
                    other => Err(in_file(
                        &origin,
                        format!("scenario {other} must be a string"),
                    )),
                })
                .collect::<Result<Vec<_>, _>>()?,
            (None, None) => {
                return Err(in_file(
                    &origin,
                    format!(
                        "no scenario; add e.g. scenario = \"eccentric\" (valid: {})",
                        Scenario::NAMES.join(", ")
                    ),
                ))
            }
            _ => {
                return Err(in_file(
                    &origin,
                    "`scenario` must be a string, `scenarios` a non-empty array of strings",
                ))
            }
        };
        let design_t = match table.get("design") {
            None => toml::Table::new(),
            Some(toml::Value::Table(t)) => t.clone(),
            Some(_) => return Err(in_file(&origin, "[design] must be a table")),
        };
        let method = parse_method(&design_t)?;
        let until = parse_until(&design_t)?;
        let tables: Vec<&toml::Table> = match table.get("axis") {
            None => Vec::new(),
            Some(toml::Value::Array(a)) => a
                .iter()
                .enumerate()
                .map(|(i, v)| {
                    v.as_table().ok_or_else(|| {
                        Error::from(UsageError::Needs {
                            flag: format!("[[axis]] #{}", i + 1),
                            needs: "must be a table".into(),
                        })
                    })
                })
                .collect::<Result<Vec<_>, _>>()?,
            Some(_) => return Err(in_file(&origin, "use [[axis]] tables for the axes")),
        };
        let axes = tables
            .iter()
            .enumerate()
            .map(|(i, t)| parse_axis(t, i, &method))
            .collect::<Result<Vec<_>, _>>()?;
        let groups = parse_groups(&tables, &axes, &method)?;
        let design = Design::with_groups(axes, method, groups)
            .map_err(|e| in_file(&origin, format!("{e}")))?;
        check_spans(&design, &origin)?;
        // Any sweep can be analysed (the given-data methods take any sample).
        let analysis = match table.get("sensitivity") {
            None => super::analysis::Settings::default(),
            Some(toml::Value::Table(t)) => parse_sensitivity(t)?,
            Some(_) => return Err(in_file(&origin, "[sensitivity] must be a table")),
        };
        let limits = match table.get("limits") {
            None => Vec::new(),
            Some(toml::Value::Table(t)) => crate::decisions::parse_limits_table(t, &origin)?,
            Some(_) => {
                return Err(in_file(
                    &origin,
                    "[limits] must be a table, e.g. acc_wk_max_pp = { max = 0.25 }",
                ))
            }
        };
        let objective = match table.get("objective") {
            None => None,
            Some(toml::Value::String(s)) => Some(
                crate::decisions::Objective::parse(s)
                    .map_err(|e| in_file(&origin, format!("{e}")))?,
            ),
            Some(other) => {
                return Err(in_file(
                    &origin,
                    format!("objective = {other} must be a string, e.g. \"min stress_max_mpa\""),
                ))
            }
        };
        let identity = Identity::new(hash.clone(), includes, &base);
        Ok(SweepSpec {
            name,
            description,
            base,
            scenarios,
            design,
            analysis,
            hash,
            source: path.to_path_buf(),
            identity,
            until,
            doublings: 0,
            limits,
            objective,
        })
    }

    /// Total number of variants (design points x scenarios).
    pub fn len(&self) -> u64 {
        self.design
            .len()
            .saturating_mul(self.scenarios.len() as u64)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The design's `[min, max]` of each axis, in axis order.
    pub fn axis_ranges(&self) -> Vec<[f64; 2]> {
        self.design.axes().iter().map(|a| a.values.span()).collect()
    }

    /// The same sweep with its design doubled `times` times (see
    /// [`super::design::Method::doubled`]): its first variants are this sweep's, id for
    /// id, under the same identity. An error for a design that does not double.
    pub fn doubled(&self, times: u32) -> Result<SweepSpec, Error> {
        let mut spec = self.clone();
        for _ in 0..times {
            spec.design = spec
                .design
                .doubled()
                .ok_or_else(|| {
                    Error::from(UsageError::File {
                        place: spec.source.display().to_string(),
                        problem: format!(
                            "a {} design does not grow keeping its rows; until_ci takes method = \"saltelli\", \"fast\" or \"finite_diff\"",
                            spec.design.method().name()
                        ),
                    })
                })?
                .map_err(|e| {
                    Error::from(UsageError::File {
                        place: spec.source.display().to_string(),
                        problem: format!("doubling the design: {e}"),
                    })
                })?;
            spec.doublings += 1;
        }
        Ok(spec)
    }

    /// The swept keys, in axis order.
    pub fn keys(&self) -> Vec<String> {
        self.design.keys().into_iter().map(str::to_string).collect()
    }

    /// The metric columns of this sweep's rows (the ride report's only with a trip).
    pub fn metric_set(&self) -> crate::sweep::results::MetricSet {
        crate::sweep::results::MetricSet::of(&self.scenarios)
    }

    /// Variant `id`: its axis values and scenario. Scenario varies fastest.
    pub fn point(&self, id: u64) -> Option<(Vec<f64>, Scenario)> {
        let ns = self.scenarios.len() as u64;
        let values = self.design.point(id / ns)?;
        Some((values, self.scenarios[(id % ns) as usize]))
    }

    /// The parameters of variant `id` (validated) or why they are invalid.
    pub fn params(&self, values: &[f64], scenario: Scenario) -> Result<Params, Error> {
        let mut p = self.base;
        for (key, v) in self.design.keys().iter().zip(values) {
            p.set_f64(key, *v)?;
        }
        scenario.apply(&mut p);
        p.validate()?;
        crate::model::geometry::validate(&p)?;
        Ok(p)
    }
}

/// Refuses an axis whose values or samples reach beyond the finite numbers (`values =
/// [inf]`, a lognormal with `sigma = 1e300`): every row would echo them.
fn check_spans(design: &Design, origin: &str) -> Result<(), Error> {
    for a in design.axes() {
        let [lo, hi] = a.values.span();
        if !(lo.is_finite() && hi.is_finite()) {
            return Err(UsageError::Value {
                place: origin.to_string(),
                key: format!("axis {}", a.key),
                value: format!("[{lo}, {hi}]"),
                valid: "is not finite: its values or its distribution's parameters reach beyond the numbers a row can hold; give finite values or smaller parameters".into(),
            }
            .into());
        }
    }
    Ok(())
}

/// A sweep name names its results folder under `results/`: letters, digits, '-', '_'
/// and '.', starting with a letter or digit (so never `.`, `..` or a hidden folder).
fn check_name(name: &str, origin: &str) -> Result<(), Error> {
    let ok = name.len() <= 100
        && name.starts_with(|c: char| c.is_ascii_alphanumeric())
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c));
    if ok {
        return Ok(());
    }
    let shown: String = name.chars().take(40).collect();
    let more = if name.chars().count() > 40 { "..." } else { "" };
    Err(in_file(origin, format!("name `{shown}{more}` must start with a letter or digit and hold only letters, digits, '-', '_' or '.', at most 100 characters (it names the results folder results/<name>)")))
}
