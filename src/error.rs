//! The library's typed errors. Each variant carries the offending key or value and says
//! what would be valid; `Error::exit_code` maps them to the CLI's exit codes. A variant of
//! a batch that fails does not fail the batch: its [`VariantError`] says in which phase
//! and becomes the text of its row's `error` cell. A value a user gave is echoed through
//! [`shown`], so a 300-digit number or a 120 KB string comes back cut short.

use std::sync::Arc;

use thiserror::Error;

/// The most characters of a user's value an error message echoes.
pub const MAX_ECHO: usize = 100;

/// `text` as echoed in messages: cut to [`MAX_ECHO`] characters, saying how long it was.
pub fn shown(text: &str) -> String {
    let n = text.chars().count();
    if n <= MAX_ECHO {
        return text.to_string();
    }
    let head: String = text.chars().take(MAX_ECHO).collect();
    format!("{head}... ({n} characters)")
}

/// A number as people write it: plain when short, else in exponent form (`1e-300`,
/// not three hundred zeros).
pub fn compact(x: f64) -> String {
    let plain = format!("{x}");
    if plain.len() <= 12 {
        plain
    } else {
        format!("{x:e}")
    }
}

/// A bad parameter, config file or override.
#[derive(Debug, Error)]
pub enum ParamError {
    #[error("unknown key `{}`; did you mean `{suggestion}`?", shown(.key))]
    UnknownKey { key: String, suggestion: String },
    #[error("invalid value {} for `{key}`: expected {valid}", shown(.value))]
    Invalid {
        key: String,
        value: String,
        valid: String,
    },
    #[error("`{key}` = {} is not allowed here: need {valid}", shown(.value))]
    Relation {
        key: String,
        value: String,
        valid: String,
    },
    /// A key error inside a file (`--config`, a sweep's base config): the file, then the
    /// error (kept as a field, not a source, so the message says it once).
    #[error("{origin}: {inner}")]
    InFile {
        origin: String,
        inner: Box<ParamError>,
    },
    #[error("malformed TOML in {origin}: {message}")]
    Toml { origin: String, message: String },
    #[error("{origin} is a sweep file (it has `{key}`), not a parameter file: run it with `elevib sweep {origin}`; --config takes parameter keys (`elevib params` lists them)")]
    SweepFileAsConfig { origin: String, key: String },
    #[error("malformed override `{}`: expected key=value, e.g. car.load=0.5", shown(.text))]
    MalformedSet { text: String },
    #[error("unknown preset `{}`; valid presets: {valid}", shown(.name))]
    UnknownPreset { name: String, valid: String },
    #[error("cannot read {path}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// An input file that is not read at all (a device, a FIFO, too large).
    #[error(transparent)]
    File(#[from] FileError),
}

/// A model that cannot be analysed (should not happen for validated parameters).
#[derive(Debug, Error)]
pub enum ModelError {
    #[error("the mass matrix is not positive definite (check masses and inertias)")]
    MassNotPositiveDefinite,
    #[error("expected exactly one rigid (zero-frequency) mode, found {found}")]
    RigidModes { found: usize },
    #[error("the damped modal decomposition failed: {reason}")]
    ComplexModes { reason: String },
    /// A deep check failed and the parameter behind it was found (`crate::diagnose`).
    #[error("{inner}; {cause}")]
    Caused {
        inner: Box<ModelError>,
        cause: String,
    },
    #[error("no unique static equilibrium at car position z = {position} m: the stiffness matrix is singular beyond the rigid loop mode")]
    NoStaticEquilibrium { position: f64 },
}

impl ParamError {
    /// The parameter key the error names, if it names one.
    pub fn key(&self) -> Option<&str> {
        match self {
            ParamError::UnknownKey { key, .. }
            | ParamError::Invalid { key, .. }
            | ParamError::Relation { key, .. } => Some(key),
            ParamError::InFile { inner, .. } => inner.key(),
            _ => None,
        }
    }
}

/// A simulation request that cannot be run as asked.
#[derive(Debug, Clone, Error)]
pub enum SimError {
    #[error("sim.dt = {dt} s is outside the RK4 stability region of this model; the largest stable step is {max_stable:.6e} s (or use sim.dt = \"auto\")")]
    UnstableDt { dt: f64, max_stable: f64 },
    #[error("sim.dt = {dt} s: the ISO 2631-1 Wk weighting of the acc_wk_* metrics cannot be realised at this step; it needs dt <= {max_dt} s (a sampling rate of at least 100 Hz). Use a smaller sim.dt or sim.dt = \"auto\"")]
    WkDt { dt: f64, max_dt: f64 },
    #[error("the periodic steady state of the eccentric response does not exist at this step (a mode resonates: |P - e^(i Omega dt)| = 0); use sim.initial = \"rest\" or another sim.dt")]
    NoSteadyState,
    #[error("no excitation is enabled: enable one of excitation.eccentric.enabled, excitation.braking.enabled, excitation.rail.enabled or pass --scenario")]
    NoExcitation,
    #[error("unknown scenario `{}`; valid: {valid}", shown(.name))]
    UnknownScenario { name: String, valid: String },
    #[error("the run needs {steps} steps (duration {duration} s at dt {dt:.3e} s); the limit is {limit}: raise sim.dt, set sim.f_cut, or shorten sim.duration")]
    TooManySteps {
        steps: u64,
        duration: f64,
        dt: f64,
        limit: u64,
    },
    #[error("metric `{metric}` is {value} (not a finite number): {cause}")]
    NonFinite {
        metric: String,
        value: String,
        cause: String,
    },
    #[error("{what} is estimated at {estimate}, over the budget of {budget}: {advice}; or pass --yes to run it anyway")]
    OverBudget {
        what: String,
        estimate: String,
        budget: String,
        advice: String,
    },
    /// More memory than the machine has would be needed (`--yes` does not pass this).
    #[error("{what} needs about {needed} of memory, more than the {budget} elevib allows itself here: {advice}")]
    OverMemory {
        what: String,
        needed: String,
        budget: String,
        advice: String,
    },
    /// Every variant of a sweep failed: `first` says how the first did.
    #[error(
        "every one of the {variants} variants failed (the error column of {csv} says why){first}"
    )]
    AllFailed {
        variants: u64,
        csv: String,
        first: String,
    },
    /// A run error whose cause was found among the parameters (`crate::diagnose`).
    #[error("{inner}; {cause}")]
    Caused { inner: Box<SimError>, cause: String },
}

/// A flag, a key of an input file, or a combination of them that cannot be used as
/// given: each names the flag or key, the value given (cut short by [`shown`]) and what
/// would be valid. The CLI prints them; the exit code is 2.
#[derive(Debug, Clone, Error)]
pub enum UsageError {
    /// A flag with a value it does not take (`--shard 3/2`, `--threads 0`).
    #[error("{flag} `{}` is not valid: {valid}", shown(.value))]
    Flag {
        flag: String,
        value: String,
        valid: String,
    },
    /// A flag that needs another flag or value (`--plot` without `--scenario travel`).
    #[error("{flag} {needs}")]
    Needs { flag: String, needs: String },
    /// A key a table of a file does not take.
    #[error("unknown key `{}` in {place}; did you mean `{near}`? (valid: {valid})", shown(.key))]
    UnknownKey {
        place: String,
        key: String,
        near: String,
        valid: String,
    },
    /// A key of a file whose value has the wrong type or is out of what it takes.
    #[error("{place}: `{key}` = {} {valid}", shown(.value))]
    Value {
        place: String,
        key: String,
        value: String,
        valid: String,
    },
    /// A file, or a part of one, that lacks what it needs or holds what cannot go
    /// together (`give either values or min/max`).
    #[error("{place}: {problem}")]
    File { place: String, problem: String },
    /// A flag whose value cannot be used, with why (`--until-ci 3: give ... in (0, 2)`).
    #[error("{flag} {}: {problem}", shown(.value))]
    FlagValue {
        flag: String,
        value: String,
        problem: String,
    },
    /// A flag whose number is out of its range (`--gpu-depth 0`).
    #[error("{flag} {} is not valid: {valid}", shown(.value))]
    FlagRange {
        flag: String,
        value: String,
        valid: String,
    },
    /// A flag whose number is over what it may be (`--threads 999`): why, and the most.
    #[error("{flag} {} is more than {why}; give at most {max}", shown(.value))]
    FlagOver {
        flag: String,
        value: String,
        why: String,
        max: String,
    },
    /// A setting of a file's table that cannot be used (`confidence = 2 is not valid`).
    #[error("{key} = {} {problem}", shown(.value))]
    Setting {
        key: String,
        value: String,
        problem: String,
    },
    /// An entry of a file's table that cannot be used (`[limits] acc_pp = 3: give a table
    /// of bounds`): where, the value given, and why.
    #[error("{key} = {}: {problem}", shown(.value))]
    Entry {
        key: String,
        value: String,
        problem: String,
    },
    /// A results folder whose rows give nothing to plot: the file, and why.
    #[error("{file}{problem}")]
    NothingToPlot { file: String, problem: String },
    /// A key of a table that is not one it takes, or not here (`[limits] x: `mean` is
    /// not a bound`): where, the key, and why.
    #[error("{place}: `{key}` {problem}")]
    Key {
        place: String,
        key: String,
        problem: String,
    },
    /// A column name `variants.csv` does not have.
    #[error("{what}: no column `{}` in this variants.csv{} (columns: {valid})", shown(.name), near_text(.near))]
    Column {
        what: String,
        name: String,
        near: Option<String>,
        valid: String,
    },
    /// A column that exists but cannot be used as asked (`holds text; compare it with ==`).
    #[error("{what}: `{column}` {problem}")]
    ColumnUse {
        what: String,
        column: String,
        problem: String,
    },
    /// A value compared with a number column that is not a finite number.
    #[error("{what}: `{}` is not a finite number (the column `{column}` holds numbers{unit})", shown(.value))]
    ColumnValue {
        what: String,
        column: String,
        value: String,
        /// `, in MPa` or nothing.
        unit: String,
    },
    /// A metric name that is not one of `Metrics::names()`; `place` is where it was
    /// given (a table of a file), or nothing for a flag or a list.
    #[error("{}unknown metric `{}`; did you mean `{near}`? (valid: {valid})", place_prefix(.place), shown(.name))]
    Metric {
        place: Option<String>,
        name: String,
        near: String,
        valid: String,
    },
    /// An input that cannot be used as given (an argument of a library call, an output
    /// an estimator refused, a method and a design that do not go together): which, and
    /// what is wrong, naming the value.
    #[error("{what}: {problem}")]
    Argument { what: String, problem: String },
}

fn near_text(near: &Option<String>) -> String {
    near.as_ref()
        .map(|n| format!("; did you mean `{n}`?"))
        .unwrap_or_default()
}

fn place_prefix(place: &Option<String>) -> String {
    place.as_ref().map(|p| format!("{p}: ")).unwrap_or_default()
}

/// A file elevib was asked to read or write that it must not touch as asked: the path,
/// what it is, and what would be valid.
#[derive(Debug, Clone, Error)]
pub enum FileError {
    /// An output path that exists and is not a regular file (a symlink, FIFO, device or
    /// folder): replacing it would destroy it, writing through it would write elsewhere.
    #[error("{path} is a {kind}, not a regular file: elevib writes {role} only to a new path or over a regular file{hint}")]
    NotRegular {
        path: String,
        kind: &'static str,
        role: &'static str,
        /// What to do instead (`; give - for standard output`), or nothing.
        hint: &'static str,
    },
    /// An input that is not a regular file (a device or FIFO has no end to read to).
    #[error(
        "{path} is a {kind}, not a regular file: elevib reads {role} only from a regular file"
    )]
    NotRegularInput {
        path: String,
        kind: &'static str,
        role: &'static str,
    },
    /// An input larger than elevib reads.
    #[error("{path} is {size} bytes, more than elevib reads for {role} ({limit} bytes)")]
    TooLarge {
        path: String,
        size: u64,
        limit: u64,
        role: &'static str,
    },
}

/// A results folder, or a file of one, that cannot be used as asked: which folder or
/// file, and what would be valid. Exit code 2.
#[derive(Debug, Clone, Error)]
pub enum FolderError {
    /// Another live process holds the folder's lock.
    #[error("{dir} is in use by another elevib run ({holder}); wait for it to finish or stop it (the lock goes with that process), or choose another --out")]
    Locked { dir: String, holder: String },
    /// A folder that exists and holds something, without `--force` or `--resume`.
    #[error(
        "results folder {dir} already exists; use --force to overwrite or --resume to continue"
    )]
    Exists { dir: String },
    /// `--resume` of a folder that holds files but no manifest.
    #[error("--resume: {dir} holds files ({present}) but no manifest.json, so it is not a sweep results folder; use --force to overwrite it or choose another --out")]
    NotResults { dir: String, present: String },
    /// The folder holds results of another sweep, shard or results format.
    #[error("{what}: {dir} holds results of a different sweep: {}; {advice}", .differences.join("; "))]
    OtherSweep {
        what: &'static str,
        dir: String,
        differences: Vec<String>,
        advice: &'static str,
    },
    /// The folder holds another shard.
    #[error("--resume: {dir} holds shard {there} but this run asks for shard {here}; use the same --shard, or --force")]
    OtherShard {
        dir: String,
        there: String,
        here: String,
    },
    /// Rows of another build of elevib or another backend class would be mixed.
    #[error("{what}: {made}; {now}: the rows would mix two builds or backends. Run it with the build and backend that made them, start over with --force, or pass --accept-build if you know the difference does not change the results (the manifest then says so)")]
    OtherMaker {
        what: String,
        made: String,
        now: String,
    },
    /// A file of the folder that is damaged, edited or not this sweep's.
    #[error("{file}: {problem}")]
    Damaged { file: String, problem: String },
    /// A folder without a file the command reads (`hint` says what to do, or is empty).
    #[error("{dir} has no {file}{hint}")]
    Lacks {
        dir: String,
        file: &'static str,
        hint: &'static str,
    },
    /// A folder that cannot be used as asked: the folder, then why.
    #[error("{dir} {problem}")]
    Unusable { dir: String, problem: String },
    /// The sweep file a folder's manifest names is not where it says.
    #[error("the sweep file {file} (named in {manifest}) is not found; pass --sweep FILE with the file that ran")]
    SweepFileMissing { file: String, manifest: String },
    /// A sweep folder whose run has not finished.
    #[error(
        "the sweep in {dir} is not complete; finish it with elevib sweep FILE --out {dir} --resume"
    )]
    Incomplete { dir: String },
    /// A folder holding one shard where the whole sweep is needed.
    #[error("{dir} holds one shard ({shard}) of the sweep; merge the shards first (elevib merge DIRS --out MERGED) and analyse the merged folder")]
    OneShard { dir: String, shard: String },
    /// An output file that exists where the command does not replace one.
    #[error("{path} already exists: pass --force to replace it, or choose another --out")]
    Occupied { path: String },
    /// No `stem-N` name is left under `parent` for a fresh folder.
    #[error("{parent}: no free {stem}-N folder name left")]
    NoFreeName { parent: String, stem: String },
    /// A row of `variants.csv` or of the journal that fails verification.
    #[error("{file} line {line}: {problem}")]
    Row {
        file: String,
        line: u64,
        problem: RowProblem,
    },
}

/// What is wrong with one row of a results folder.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RowProblem {
    #[error("the row of variant {id} fails its check: it was edited, or comes from another sweep")]
    Check { id: String },
    #[error("not a row of this sweep (no check column)")]
    NoCheck,
    #[error("malformed row ({0})")]
    Malformed(String),
    #[error("`{}` in column {column} is not a number", shown(.text))]
    NotNumber { column: String, text: String },
    #[error("a row cut short")]
    CutShort,
    #[error("variant {id} is outside the design ({total} variants)")]
    OutsideDesign { id: u64, total: u64 },
    #[error("variant {id} does not belong to shard {shard}")]
    OtherShard { id: u64, shard: String },
    #[error("variant {id} appears twice")]
    Twice { id: u64 },
    #[error("variant {want} is missing (the next row is {id})")]
    Missing { want: u64, id: u64 },
    #[error("variant {id} has `{key}` = {}, but the design's value there is {design}: the row is not the design's", shown(.value))]
    NotDesign {
        id: u64,
        key: String,
        value: String,
        design: String,
    },
    #[error("variant {id} has scenario {}, but the design's is {design}: the row is not the design's", shown(.scenario))]
    Scenario {
        id: u64,
        scenario: String,
        design: String,
    },
}

/// Anything the library can fail with.
#[derive(Debug, Error)]
pub enum Error {
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error(transparent)]
    Invalid(#[from] UsageError),
    #[error(transparent)]
    File(#[from] FileError),
    #[error(transparent)]
    Folder(#[from] FolderError),
    #[error("{context}")]
    Io {
        context: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{0}")]
    Gpu(String),
    /// A caller stopped a sweep through its reporter (the folder can be resumed).
    #[error("{0}")]
    Stopped(String),
    /// Input a module of its own refused with its typed error (a sensitivity estimator,
    /// a sampler, a limit), which says what to do instead; those modules convert into
    /// it, so this file imports none of them.
    #[error("{0}")]
    Input(Box<dyn std::error::Error + Send + Sync + 'static>),
}

impl Error {
    /// 2 for bad input (the user can fix it), 1 for everything else.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Invalid(_) | Error::File(_) | Error::Folder(_) => 2,
            Error::Io { .. } | Error::Gpu(_) | Error::Stopped(_) => 1,
            Error::Param(_) | Error::Sim(_) => 2,
            Error::Model(_) | Error::Input(_) => 2,
        }
    }

    pub fn io(context: impl Into<String>, source: std::io::Error) -> Error {
        Error::Io {
            context: context.into(),
            source,
        }
    }

    /// A file that does not hold what it should (malformed JSON or CSV): the file, then
    /// the reader's complaint.
    pub fn damaged(file: &std::path::Path, problem: impl std::fmt::Display) -> Error {
        FolderError::Damaged {
            file: file.display().to_string(),
            problem: problem.to_string(),
        }
        .into()
    }

    /// A value elevib made that could not be serialised (a bug, not the user's input).
    pub fn serialising(what: &str, e: impl std::fmt::Display) -> Error {
        Error::io(
            format!("serialising {what}"),
            std::io::Error::other(e.to_string()),
        )
    }
}

/// Why one variant of a batch has no metrics: the phase it failed in, with the error of
/// that phase (which names the key or metric where there is one). Its text is exactly
/// the phase error's, so it reads the same in the CSV `error` cell whatever the phase.
/// Cheap to clone: a batch hands a failed variant's error to each of its copies.
#[derive(Debug, Clone, Error)]
pub enum VariantError {
    /// The variant id is beyond the design.
    #[error("variant id outside the design")]
    OutsideDesign,
    /// Its parameters are invalid (a value out of range, a relation violated).
    #[error("{0}")]
    Parameters(Arc<Error>),
    /// Its model could not be prepared (modes, the reduced model, the time grid).
    #[error("{0}")]
    Preparation(Arc<Error>),
    /// Its integration failed (a trip's).
    #[error("{0}")]
    Integration(Arc<Error>),
    /// A metric came out infinite or NaN (`SimError::NonFinite`, with its likely cause).
    #[error("{0}")]
    NonFinite(SimError),
    /// An engine lost track of the variant (a bug, not the variant's fault).
    #[error("internal: {0}")]
    Backend(&'static str),
}

impl VariantError {
    /// Invalid parameters.
    pub fn parameters(e: impl Into<Error>) -> VariantError {
        VariantError::Parameters(Arc::new(e.into()))
    }

    /// A model that could not be prepared.
    pub fn preparation(e: impl Into<Error>) -> VariantError {
        VariantError::Preparation(Arc::new(e.into()))
    }

    /// A failed integration.
    pub fn integration(e: impl Into<Error>) -> VariantError {
        VariantError::Integration(Arc::new(e.into()))
    }

    /// The parameter key the error names, if any.
    pub fn key(&self) -> Option<&str> {
        match self {
            VariantError::Parameters(e)
            | VariantError::Preparation(e)
            | VariantError::Integration(e) => match e.as_ref() {
                Error::Param(p) => p.key(),
                _ => None,
            },
            _ => None,
        }
    }

    /// The metric the error names, if any.
    pub fn metric(&self) -> Option<&str> {
        match self {
            VariantError::NonFinite(SimError::NonFinite { metric, .. }) => Some(metric),
            _ => None,
        }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_variant_error_reads_as_its_phase_error_and_names_its_key_or_metric() {
        let bad = ParamError::Invalid {
            key: "car.load".into(),
            value: "7".into(),
            valid: "0 to 1".into(),
        };
        let text = bad.to_string();
        let e = VariantError::parameters(bad);
        assert_eq!(e.to_string(), text);
        assert_eq!(e.key(), Some("car.load"));
        let nf = SimError::NonFinite {
            metric: "acc_pp".into(),
            value: "NaN".into(),
            cause: "the response overflowed f64".into(),
        };
        let text = nf.to_string();
        let e = VariantError::NonFinite(nf);
        assert_eq!(e.to_string(), text);
        assert_eq!((e.metric(), e.key()), (Some("acc_pp"), None));
        assert_eq!(
            VariantError::Backend("variant not evaluated").to_string(),
            "internal: variant not evaluated"
        );
        assert_eq!(
            VariantError::OutsideDesign.to_string(),
            "variant id outside the design"
        );
    }
}
