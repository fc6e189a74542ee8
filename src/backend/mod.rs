//! Execution backends for batches of variants: the rayon CPU path (always there) and
//! the wgpu path (`gpu`), chosen by `--backend auto|gpu|cpu`; the [`Accelerator`]
//! interface a sweep drives (synchronous `run`, or the pipelined `submit` / `collect`),
//! and the honest choice between them ([`gpu_engine`]: a software adapter is named as
//! such, `auto` takes a GPU only when a probe shows it faster than the CPU).

pub mod cpu;
pub mod gpu;

use crate::metrics::Metrics;
use crate::simulate::Prepared;
pub use gpu::Rerun;

/// One variant's result from an accelerator.
#[derive(Debug, Clone)]
pub enum Outcome {
    Done(Box<Metrics>),
    /// The engine could not finish this variant exactly: run it on the CPU.
    Rerun(Rerun),
}

/// A submitted batch (what [`Accelerator::submit`] returns and `collect` takes back).
pub struct Pending(Box<dyn std::any::Any>);

impl Pending {
    /// A batch whose results are already known (the default, synchronous `submit`).
    pub fn ready(r: Result<Vec<Metrics>, crate::Error>) -> Pending {
        Pending(Box::new(r))
    }

    pub fn new<T: 'static>(t: T) -> Pending {
        Pending(Box::new(t))
    }

    /// The engine's own handle back.
    pub fn into_inner<T: 'static>(self) -> Result<T, crate::Error> {
        self.0
            .downcast::<T>()
            .map(|b| *b)
            .map_err(|_| crate::Error::Gpu("internal: a batch handle of another engine".into()))
    }
}

/// An engine that integrates whole batches of prepared variants (the GPU; a test double).
pub trait Accelerator {
    /// One result per variant, in order; `Err` means the engine failed (the caller falls
    /// back to the CPU for the rest).
    fn run(&self, variants: &[&Prepared]) -> Result<Vec<Metrics>, crate::Error>;

    /// Whether the engine can take this variant at all (the rest run on the CPU).
    fn accepts(&self, _variant: &Prepared) -> bool {
        true
    }

    /// Starts a batch and returns without waiting where the engine can (the default runs
    /// it at once). At most [`Accelerator::depth`] batches are in flight.
    fn submit(&self, variants: &[&Prepared]) -> Result<Pending, crate::Error> {
        Ok(Pending::ready(self.run(variants)))
    }

    /// The results of a submitted batch (the same variants), one per variant in order.
    fn collect(
        &self,
        pending: Pending,
        _variants: &[&Prepared],
    ) -> Result<Vec<Outcome>, crate::Error> {
        let r: Result<Vec<Metrics>, crate::Error> = pending.into_inner()?;
        Ok(r?.into_iter().map(|m| Outcome::Done(Box::new(m))).collect())
    }

    /// Batches the engine keeps in flight (1: none overlaps the host's work).
    fn depth(&self) -> usize {
        1
    }

    /// Variants per batch the engine wants for variants like `sample` (`None`: the
    /// caller's default).
    fn batch_variants(&self, _sample: Option<&Prepared>) -> Option<usize> {
        None
    }

    /// What the engine decided and why (kernel, batch size), for the user.
    fn notes(&self) -> Vec<String> {
        Vec::new()
    }
}

impl Accelerator for gpu::GpuContext {
    fn run(&self, variants: &[&Prepared]) -> Result<Vec<Metrics>, crate::Error> {
        gpu::GpuContext::run(self, variants)
    }

    fn accepts(&self, v: &Prepared) -> bool {
        gpu::GpuContext::accepts(self, v)
    }

    fn submit(&self, variants: &[&Prepared]) -> Result<Pending, crate::Error> {
        gpu::GpuContext::submit(self, variants).map(Pending::new)
    }

    fn collect(
        &self,
        pending: Pending,
        variants: &[&Prepared],
    ) -> Result<Vec<Outcome>, crate::Error> {
        let p: gpu::GpuPending = pending.into_inner()?;
        Ok(gpu::GpuContext::collect(self, p, variants)?
            .into_iter()
            .map(|r| match r {
                Ok(m) => Outcome::Done(Box::new(m)),
                Err(why) => Outcome::Rerun(why),
            })
            .collect())
    }

    fn depth(&self) -> usize {
        self.options().depth.max(1)
    }

    fn batch_variants(&self, sample: Option<&Prepared>) -> Option<usize> {
        gpu::GpuContext::batch_variants(self, sample)
    }

    fn notes(&self) -> Vec<String> {
        let d = self.decisions();
        [d.kernel_note, d.batch_note]
            .into_iter()
            .flatten()
            .collect()
    }
}

/// What the user asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BackendChoice {
    /// A hardware GPU if a probe shows it faster than the CPU, else the CPU.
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

/// The engine [`gpu_engine`] chose and what to tell the user.
pub struct Chosen {
    /// The GPU context, or `None` for the CPU.
    pub gpu: Option<gpu::GpuContext>,
    /// The backend's name, e.g. `gpu (NVIDIA H100, vulkan)` or `cpu`.
    pub name: String,
    /// Why `auto` chose it (empty when the user named the backend).
    pub why: String,
    /// Things the user must know (a software adapter).
    pub warnings: Vec<String>,
}

/// The warning for a software adapter.
pub fn software_warning(a: &gpu::AdapterSummary) -> String {
    format!(
        "the GPU adapter `{}` ({}) is a software renderer that runs on the CPU: expect it to be far slower than --backend cpu (20-100x on Mesa lavapipe)",
        a.name, a.backend
    )
}

fn gpu_name(a: &gpu::AdapterSummary) -> String {
    format!(
        "gpu ({}, {}{})",
        a.name,
        a.backend,
        if a.software { ", software" } else { "" }
    )
}

/// Picks the engine for `choice`. `gpu` takes any adapter (a software one with a
/// warning) and is an error when none exists. `auto` takes a hardware adapter only, and
/// only when a short probe on variants like `sample` ([`gpu::probe::gpu_vs_cpu`]) shows
/// it faster than the CPU; it says which it picked and why. `probe_software` lets `auto`
/// probe a software adapter too (tests; it never wins on a real machine).
pub fn gpu_engine(
    choice: BackendChoice,
    options: gpu::GpuOptions,
    sample: Option<&Prepared>,
    probe_software: bool,
) -> Result<Chosen, crate::Error> {
    let cpu = |why: String| Chosen {
        gpu: None,
        name: "cpu".into(),
        why,
        warnings: Vec::new(),
    };
    match choice {
        BackendChoice::Cpu => Ok(cpu(String::new())),
        BackendChoice::Gpu => {
            let Some(mut c) = gpu::GpuContext::new(true)? else {
                return Err(crate::Error::Gpu(
                    "--backend gpu: no GPU adapter found (for a software one, install Mesa's lavapipe: apt-get install mesa-vulkan-drivers)".into(),
                ));
            };
            c.set_options(options);
            let a = c.adapter().clone();
            Ok(Chosen {
                name: gpu_name(&a),
                why: String::new(),
                warnings: if a.software {
                    vec![software_warning(&a)]
                } else {
                    Vec::new()
                },
                gpu: Some(c),
            })
        }
        BackendChoice::Auto => {
            let found = gpu::GpuContext::new(probe_software).unwrap_or(None);
            let Some(mut c) = found else {
                let why = match gpu::context::software_only() {
                    Some(name) => format!(
                        " (auto: the only GPU adapter, `{name}`, is a software renderer, slower than the CPU)"
                    ),
                    None => " (auto: no hardware GPU adapter found)".into(),
                };
                return Ok(cpu(why));
            };
            c.set_options(options);
            let own;
            let sample = match sample {
                Some(s) => s,
                None => {
                    own = gpu::probe::synthetic_sample()?;
                    &own
                }
            };
            match gpu::probe::gpu_vs_cpu(&c, sample) {
                Ok((g, cpu_rate)) if g > cpu_rate => {
                    let a = c.adapter().clone();
                    Ok(Chosen {
                        name: gpu_name(&a),
                        why: format!(
                            " (auto: a probe ran {g:.3e} variant-steps/s on the GPU against {cpu_rate:.3e} on the CPU)"
                        ),
                        warnings: Vec::new(),
                        gpu: Some(c),
                    })
                }
                Ok((g, cpu_rate)) => Ok(cpu(format!(
                    " (auto: a probe ran {g:.3e} variant-steps/s on {} against {cpu_rate:.3e} on the CPU)",
                    c.adapter().name
                ))),
                Err(e) => Ok(cpu(format!(" (auto: the GPU probe failed: {e})"))),
            }
        }
    }
}
