//! How a sweep runs (the validated plan the library takes: folder, force or resume,
//! shard, backend, budgets, deduplication, GPU options) and where its results go by
//! default.

use std::path::{Path, PathBuf};

use super::shard::Shard;
use super::spec::SweepSpec;
use crate::backend::gpu::GpuOptions;
use crate::backend::BackendChoice;
use crate::error::{Error, UsageError};
use crate::integrate::Precision;

/// How a sweep runs.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    pub out: PathBuf,
    pub force: bool,
    pub resume: bool,
    pub shard: Option<Shard>,
    pub backend: BackendChoice,
    /// Pass the size and work budgets.
    pub yes: bool,
    /// Integrate identical effective variants once (`--no-dedupe` turns it off).
    pub dedupe: bool,
    /// How a GPU engine runs (kernel, batches in flight, batch size).
    pub gpu: GpuOptions,
    /// `--accept-build`: resume rows made by another build or backend class (the
    /// manifest records it).
    pub accept_build: bool,
    /// The CPU kernel's lane scalar (`--precision`; f32 runs on the CPU only).
    pub precision: Precision,
}

impl SweepOptions {
    /// CPU, a fresh folder, deduplication on.
    pub fn new(out: impl Into<PathBuf>) -> SweepOptions {
        SweepOptions {
            out: out.into(),
            force: false,
            resume: false,
            shard: None,
            backend: BackendChoice::Cpu,
            yes: false,
            dedupe: true,
            gpu: Default::default(),
            accept_build: false,
            precision: Precision::F64,
        }
    }
}

/// The default results folder: `results/<name>` or `results/<name>/shard-K-of-N`. The
/// sweep name is validated to be one plain folder name, so this stays inside `results/`.
pub fn default_out(spec: &SweepSpec, shard: Option<Shard>) -> Result<PathBuf, Error> {
    let name = Path::new(&spec.name);
    let plain = name
        .components()
        .all(|c| matches!(c, std::path::Component::Normal(_)))
        && name.components().count() == 1;
    if !plain {
        return Err(UsageError::Value {
            place: "the sweep file".into(),
            key: "name".into(),
            value: spec.name.clone(),
            valid: "does not name a folder inside results/".into(),
        }
        .into());
    }
    let base = PathBuf::from("results").join(name);
    Ok(match shard {
        Some(s) => base.join(s.folder_name()),
        None => base,
    })
}
