//! Execution backends for batches of variants: the rayon CPU path (always there) and
//! the wgpu path (`gpu`), chosen by `--backend auto|gpu|cpu`.

pub mod cpu;
pub mod gpu;

/// An engine that integrates whole batches of prepared variants (the GPU; a test double).
pub trait Accelerator {
    /// One result per variant, in order; `Err` means the engine failed (the caller falls
    /// back to the CPU for the rest).
    fn run(
        &self,
        variants: &[&crate::simulate::Prepared],
    ) -> Result<Vec<crate::metrics::Metrics>, crate::Error>;

    /// Whether the engine can take this variant at all (the rest run on the CPU).
    fn accepts(&self, _variant: &crate::simulate::Prepared) -> bool {
        true
    }
}

impl Accelerator for gpu::GpuContext {
    fn run(
        &self,
        variants: &[&crate::simulate::Prepared],
    ) -> Result<Vec<crate::metrics::Metrics>, crate::Error> {
        gpu::GpuContext::run(self, variants)
    }

    fn accepts(&self, v: &crate::simulate::Prepared) -> bool {
        let l = v.reduced.layout();
        l.slots <= gpu::shader::MAX_SLOTS && l.outputs <= gpu::shader::MAX_OUTPUTS
    }
}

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

/// The GPU engine for `choice`, or `None` to use the CPU. `auto` takes a hardware
/// adapter only and says which one it uses; `gpu` accepts a software one (lavapipe) too
/// and is an error when none exists.
pub fn gpu_engine(
    choice: BackendChoice,
) -> Result<Option<(gpu::GpuContext, String)>, crate::Error> {
    let allow_software = choice == BackendChoice::Gpu;
    let ctx = match choice {
        BackendChoice::Cpu => return Ok(None),
        BackendChoice::Auto => gpu::GpuContext::new(false).unwrap_or(None),
        BackendChoice::Gpu => gpu::GpuContext::new(allow_software)?,
    };
    match ctx {
        Some(c) => {
            let a = c.adapter();
            let name = format!(
                "gpu ({}, {}{})",
                a.name,
                a.backend,
                if a.software { ", software" } else { "" }
            );
            Ok(Some((c, name)))
        }
        None if choice == BackendChoice::Gpu => Err(crate::Error::Gpu(
            "--backend gpu: no GPU adapter found (for a software one, install Mesa's lavapipe: apt-get install mesa-vulkan-drivers)".into(),
        )),
        None => Ok(None),
    }
}
