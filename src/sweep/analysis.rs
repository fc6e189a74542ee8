//! How a sensitivity analysis of a sweep is run (metrics, bootstrap resamples, confidence
//! level, seed) and which metric names it accepts: the `[sensitivity]` table of a sweep
//! file, read by the sweep layer and used by `sensitivity`.

use crate::error::{Error, UsageError};
use crate::metrics::{Column, Metrics};
use crate::sweep::results::MetricSet;

/// How an analysis is run: which metrics, how many bootstrap resamples, which level.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Metric names (`Metrics::COLUMNS`); empty means every column but `dt` and `steps`.
    pub metrics: Vec<String>,
    /// Bootstrap resamples for the confidence intervals (0: no intervals).
    pub bootstrap: usize,
    /// Confidence level of the intervals, in (0, 1).
    pub confidence: f64,
    /// Seed of the bootstrap resampling (the intervals are reproducible).
    pub seed: u64,
}

impl Default for Settings {
    fn default() -> Settings {
        Settings {
            metrics: Vec::new(),
            bootstrap: 1000,
            confidence: 0.95,
            seed: 0,
        }
    }
}

/// Most bootstrap resamples (each costs one pass over the base points).
pub const MAX_BOOTSTRAP: usize = 1_000_000;

impl Settings {
    /// Checks the level and the resample count.
    pub fn validate(&self) -> Result<(), Error> {
        if !(self.confidence > 0.0 && self.confidence < 1.0) {
            return Err(Error::from(UsageError::Setting {
                key: "confidence".into(),
                value: self.confidence.to_string(),
                problem: "is not valid: use a level in (0, 1), e.g. 0.95".into(),
            }));
        }
        if self.bootstrap > MAX_BOOTSTRAP {
            return Err(Error::from(UsageError::Setting { key: "bootstrap".into(), value: self.bootstrap.to_string(), problem: format!("is too many resamples: use at most {MAX_BOOTSTRAP} (1000 is usual; 0 for no intervals)") }));
        }
        for m in &self.metrics {
            check_metric(m)?;
        }
        Ok(())
    }

    /// The metric names to analyse: the ones given, or the default list of those a
    /// results file of `set` has.
    pub fn metric_names(&self, set: MetricSet) -> Vec<String> {
        if self.metrics.is_empty() {
            let present: Vec<&str> = set.names().collect();
            let mut m = default_metrics();
            m.retain(|n| present.contains(&n.as_str()));
            m
        } else {
            self.metrics.clone()
        }
    }
}

/// Every metric column except the integrator's bookkeeping (`dt`, `steps`).
pub fn default_metrics() -> Vec<String> {
    Metrics::COLUMNS
        .iter()
        .map(|c| c.name)
        .filter(|n| !["dt", "steps"].contains(n))
        .map(str::to_string)
        .collect()
}

/// The metric column called `name`, or an error naming the nearest one.
pub fn check_metric(name: &str) -> Result<&'static Column, Error> {
    Metrics::column(name).ok_or_else(|| {
        let near = Metrics::COLUMNS
            .iter()
            .min_by_key(|c| strsim::levenshtein(c.name, name))
            .map_or("", |c| c.name);
        Error::from(UsageError::Metric {
            place: None,
            name: name.to_string(),
            near: near.to_string(),
            valid: Metrics::names().collect::<Vec<_>>().join(", "),
        })
    })
}
