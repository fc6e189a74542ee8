//! Execution backends for batches of variants: the rayon CPU path (always there) and
//! the wgpu path (`gpu`), chosen by `--backend auto|gpu|cpu`.

pub mod cpu;

/// What the user asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BackendChoice {
    /// A hardware GPU if there is one, else the CPU.
    Auto,
    /// A GPU adapter, software (lavapipe) accepted.
    Gpu,
    Cpu,
}

impl BackendChoice {
    pub fn parse(s: &str) -> Option<BackendChoice> {
        Some(match s {
            "auto" => BackendChoice::Auto,
            "gpu" => BackendChoice::Gpu,
            "cpu" => BackendChoice::Cpu,
            _ => return None,
        })
    }
}

/// The GPU engine for `choice`, or `None` to use the CPU. Replaced by the wgpu backend;
/// without it, `--backend gpu` is refused and `auto` uses the CPU.
pub fn gpu_engine(
    choice: BackendChoice,
) -> Result<Option<(gpu::GpuContext, String)>, crate::Error> {
    match choice {
        BackendChoice::Gpu => Err(crate::Error::Gpu("no GPU backend in this build".into())),
        _ => Ok(None),
    }
}

/// Placeholder until the wgpu backend lands.
pub mod gpu {
    use crate::metrics::Metrics;
    use crate::simulate::Prepared;
    pub struct GpuContext;
    impl GpuContext {
        pub fn run(&self, _v: &[&Prepared]) -> Result<Vec<Metrics>, crate::Error> {
            Err(crate::Error::Gpu("no GPU backend".into()))
        }
    }
}
