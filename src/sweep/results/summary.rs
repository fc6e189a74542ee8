//! `summary.json`: the labelled metric envelopes of a sweep, overall and along each
//! axis, the run's information and counts, written and read here (accumulated by
//! [`super::summary_builder`]).

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, FolderError};

/// Min and max of one metric over the sweep, with the ids where they occur (the first
/// id on a tie) and the unit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Envelope {
    pub min: f64,
    pub max: f64,
    pub min_id: u64,
    pub max_id: u64,
    pub count: u64,
    pub unit: String,
}

/// Min and max of one metric at one axis point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AxisEnvelope {
    pub min: f64,
    pub max: f64,
    pub min_id: u64,
    pub max_id: u64,
    pub unit: String,
}

/// The envelope of the metrics at one value (or bin) of an axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AxisPoint {
    pub value: f64,
    pub count: u64,
    pub metrics: BTreeMap<String, AxisEnvelope>,
    /// Finite-difference slope of each metric's max towards the next point.
    pub slope_of_max: BTreeMap<String, f64>,
}

/// Run information (not deterministic: timing and machine).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    pub backend: String,
    pub threads: usize,
    pub wall_s: f64,
    pub variants_per_s: f64,
    pub variant_steps_per_s: f64,
    /// CPU time (user + system, every thread) of this process's batches, and what the
    /// sweep's estimate said the whole sweep (or shard) would take: how far to trust
    /// `--dry-run` and the budget on this machine.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpu_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimated_cpu_s: Option<f64>,
    /// Where the variants of an accelerated (GPU) run were integrated; absent for a CPU
    /// run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accelerator: Option<AcceleratorCounts>,
}

/// How the integrated variants of an accelerated run split between the accelerator and
/// the CPU, and why each CPU one ran there (this process's run only).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct AcceleratorCounts {
    /// Finished on the accelerator.
    pub accelerated: u64,
    /// Beyond what the accelerator takes (the GPU: more than MAX_SLOTS modes or
    /// MAX_OUTPUTS outputs, n > 47).
    pub cpu_refused: u64,
    /// Rerun on the CPU: a rope segment's reversal stack overflowed on the GPU.
    pub cpu_fatigue_stack: u64,
    /// Rerun on the CPU: more P-P values than the GPU's top-k resolves the A95 from.
    pub cpu_a95: u64,
    /// Rerun on the CPU: a non-finite metric from the accelerator.
    pub cpu_non_finite: u64,
    /// Run on the CPU after the accelerator failed (device lost).
    pub cpu_after_failure: u64,
    /// Trips (travel): always on the CPU travel integrator.
    pub cpu_trips: u64,
}

impl RunInfo {
    /// No run: a summary rebuilt from rows already on disk.
    pub fn none() -> RunInfo {
        RunInfo {
            backend: "none".into(),
            threads: 0,
            wall_s: 0.0,
            variants_per_s: 0.0,
            variant_steps_per_s: 0.0,
            cpu_s: None,
            estimated_cpu_s: None,
            accelerator: None,
        }
    }
}

impl AcceleratorCounts {
    /// Variants run on the CPU, for any reason.
    pub fn on_cpu(&self) -> u64 {
        self.cpu_refused
            + self.cpu_fatigue_stack
            + self.cpu_a95
            + self.cpu_non_finite
            + self.cpu_after_failure
            + self.cpu_trips
    }
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub name: String,
    /// Rows written.
    pub variants: u64,
    pub failed: u64,
    /// Variants integrated (over every run into this folder, resumes included).
    pub computed: u64,
    /// Rows copied from an identical computation (see `Scenario::affects`).
    pub copied: u64,
    /// The first failed variant, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_error: Option<FirstError>,
    pub run: RunInfo,
    /// The rows judged against the sweep's limits (written by `elevib sweep` once the
    /// rows are complete; absent in a summary rebuilt from rows alone).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decisions: Option<crate::decisions::Decisions>,
    pub metrics: BTreeMap<String, Envelope>,
    /// axis key -> scenario -> points along the axis.
    pub axes: BTreeMap<String, BTreeMap<String, Vec<AxisPoint>>>,
}

/// The first failed variant of a sweep and why it failed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FirstError {
    pub id: u64,
    pub error: String,
}

pub fn write_summary(dir: &Path, summary: &Summary) -> Result<(), Error> {
    let text = serde_json::to_string_pretty(summary)
        .map_err(|e| Error::serialising("the sweep summary", e))?;
    crate::io::write_atomic(&dir.join("summary.json"), text.as_bytes())
}

/// Reads `dir/summary.json` (a missing one is bad input: exit 2).
pub fn read_summary(dir: &Path) -> Result<Summary, Error> {
    let p = dir.join("summary.json");
    let text = std::fs::read_to_string(&p).map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound {
            Error::from(FolderError::Lacks {
                dir: dir.display().to_string(),
                file: "summary.json",
                hint: "",
            })
        } else {
            Error::io(format!("reading {}", p.display()), e)
        }
    })?;
    serde_json::from_str(&text)
        .map_err(|e| Error::damaged(&p, format!("not a sweep summary ({e})")))
}
