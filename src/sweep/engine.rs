//! Which engine integrates a run's batches: the CPU, or an accelerator that `--backend`
//! picks after probing a variant like the shard's next ones (or one a test hands in), and
//! the backend name the summary records.

use super::identity::BackendClass;
use super::progress::Reporter;
use super::spec::SweepSpec;
use crate::backend::gpu::GpuOptions;
use crate::backend::{Accelerator, BackendChoice};
use crate::error::Error;
use crate::excitation::Scenario;
use crate::integrate::Precision;
use crate::simulate::Prepared;

/// Whichever engine integrates the batches.
pub enum Engine {
    Cpu,
    Accelerated(Box<dyn Accelerator>),
}

impl Engine {
    /// The backend name a run on this engine records: `requested`, or that it fell back
    /// to the CPU.
    pub fn name(&self, requested: &str) -> String {
        match self {
            Engine::Cpu if requested.starts_with("gpu") => {
                format!("{requested} -> cpu (fallback)")
            }
            Engine::Cpu => "cpu".into(),
            Engine::Accelerated(_) => requested.into(),
        }
    }

    /// The arithmetic the engine's rows come from, the CPU's in `precision` (an
    /// accelerator's refusals run on the CPU within its class).
    pub fn class(&self, precision: Precision) -> BackendClass {
        match (self, precision) {
            (Engine::Cpu, Precision::F64) => BackendClass::CpuF64,
            (Engine::Cpu, Precision::F32) => BackendClass::CpuF32,
            (Engine::Accelerated(_), _) => BackendClass::GpuF32,
        }
    }
}

/// A run's engine and what to say about it.
pub struct Chosen {
    pub engine: Engine,
    /// The backend's name, e.g. `gpu (NVIDIA H100, vulkan)` or `cpu`.
    pub name: String,
    /// Why auto chose it (empty when the user or the caller named it).
    pub why: String,
    /// The variant the accelerator's probes measure (`None` on the CPU).
    pub sample: Option<Prepared>,
}

/// The engine of a run: `given` (a test's), else the one `backend` picks. `next` are the
/// ids the run integrates next; the first fixed-position one among them is the sample
/// the accelerator's probes measure (batch size, `auto`). Warnings go to `rep`.
pub fn choose(
    given: Option<(Engine, String)>,
    backend: BackendChoice,
    gpu: GpuOptions,
    spec: &SweepSpec,
    next: impl Iterator<Item = u64>,
    rep: &mut dyn Reporter,
) -> Result<Chosen, Error> {
    let wants_gpu = given.is_none() && backend != BackendChoice::Cpu;
    let sample = if wants_gpu || matches!(given, Some((Engine::Accelerated(_), _))) {
        sample_variant(spec, next)
    } else {
        None
    };
    let (engine, name, why) = match given {
        Some((e, name)) => (e, name, String::new()),
        None => {
            let c = crate::backend::gpu_engine(backend, gpu, sample.as_ref(), false)?;
            for w in &c.warnings {
                rep.warning(w);
            }
            match c.gpu {
                Some(ctx) => (Engine::Accelerated(Box::new(ctx)), c.name, c.why),
                None => (Engine::Cpu, c.name, c.why),
            }
        }
    };
    Ok(Chosen {
        engine,
        name,
        why,
        sample,
    })
}

/// The first fixed-position variant among `ids`, prepared; `None` when there is none.
fn sample_variant(spec: &SweepSpec, mut ids: impl Iterator<Item = u64>) -> Option<Prepared> {
    ids.find_map(|id| {
        let (vals, sc) = spec.point(id)?;
        if sc == Scenario::Travel {
            return None;
        }
        let p = spec.params(&vals, sc).ok()?;
        Prepared::new(&p).ok()
    })
}
