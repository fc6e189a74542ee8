//! The library's typed errors. Each variant carries the offending key or value and says
//! what would be valid; `Error::exit_code` maps them to the CLI's exit codes. A variant of
//! a batch that fails does not fail the batch: its [`VariantError`] says in which phase
//! and becomes the text of its row's `error` cell.

use std::sync::Arc;

use thiserror::Error;

/// A bad parameter, config file or override.
#[derive(Debug, Error)]
pub enum ParamError {
    #[error("unknown key `{key}`; did you mean `{suggestion}`?")]
    UnknownKey { key: String, suggestion: String },
    #[error("invalid value {value} for `{key}`: expected {valid}")]
    Invalid {
        key: String,
        value: String,
        valid: String,
    },
    #[error("`{key}` = {value} is not allowed here: need {valid}")]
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
    #[error("malformed override `{text}`: expected key=value, e.g. car.load=0.5")]
    MalformedSet { text: String },
    #[error("unknown preset `{name}`; valid presets: {valid}")]
    UnknownPreset { name: String, valid: String },
    #[error("cannot read {path}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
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
    #[error("unknown scenario `{name}`; valid: {valid}")]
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
    #[error("{0}")]
    Usage(String),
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
            Error::Io { .. } | Error::Gpu(_) | Error::Stopped(_) => 1,
            Error::Param(_) | Error::Sim(_) | Error::Usage(_) => 2,
            Error::Model(_) | Error::Input(_) => 2,
        }
    }

    pub fn io(context: impl Into<String>, source: std::io::Error) -> Error {
        Error::Io {
            context: context.into(),
            source,
        }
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
