//! The honest choice of an engine for `--backend auto|gpu|cpu`: a software adapter is
//! named as such, `auto` takes a GPU only when a probe on the run's own variants shows it
//! faster than the CPU, and the user is told which it picked and why.

use super::gpu;
use crate::simulate::Prepared;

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
