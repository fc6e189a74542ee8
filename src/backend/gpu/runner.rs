//! The GPU context a caller holds ([`GpuContext`]): opened once on a device, it runs
//! batches (`submit` / `collect`, or `run`) under its [`GpuOptions`] and the probe's
//! [`Decisions`]; and [`bench()`], the throughput of one batch.

use std::sync::{Mutex, MutexGuard};
use std::time::Instant;

use super::context::{self, AdapterSummary, Faults, Kernel, KernelChoice, Kernels};
use super::dispatch::{self, Engine, InFlight, Stepping};
use super::pack::{self, Rerun};
use crate::error::Error;
use crate::metrics::Metrics;
use crate::simulate::Prepared;

/// Default most steps per dispatch on a hardware GPU.
pub const DEFAULT_STEPS_PER_DISPATCH: u32 = 1024;
/// Default batches in flight.
pub const DEFAULT_DEPTH: usize = 2;
/// Most batches in flight (`--gpu-depth`): each holds its own device buffers.
pub const MAX_DEPTH: usize = 8;

/// How the context runs batches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpuOptions {
    pub kernel: KernelChoice,
    /// Batches in flight (1: no overlap of host and device work).
    pub depth: usize,
    /// Variants per batch; `None`: from the adapter's limits and a probe.
    pub batch: Option<usize>,
    /// Most steps one dispatch advances a variant (lavapipe's loop cap may lower it).
    pub steps_per_dispatch: u32,
    /// Device memory one batch may use, bytes; `None`: 1 GiB on a hardware GPU, 256 MiB on
    /// a software one.
    pub batch_memory: Option<u64>,
}

impl Default for GpuOptions {
    fn default() -> Self {
        GpuOptions {
            kernel: KernelChoice::Auto,
            depth: DEFAULT_DEPTH,
            batch: None,
            steps_per_dispatch: DEFAULT_STEPS_PER_DISPATCH,
            batch_memory: None,
        }
    }
}

/// What the context decided by measurement (see `decide`).
#[derive(Debug, Clone, Default)]
pub struct Decisions {
    pub kernel: Option<Kernel>,
    pub kernel_note: Option<String>,
    pub batch: Option<usize>,
    pub batch_note: Option<String>,
}

/// A device with the RK4 pipelines, built once and reused for every batch.
pub struct GpuContext {
    pub(super) adapter: AdapterSummary,
    engine: Mutex<Engine>,
    pub(super) options: GpuOptions,
    pub(super) decisions: Mutex<Decisions>,
}

/// A submitted batch (see `backend::Accelerator::submit`).
pub struct GpuPending {
    job: InFlight,
}

impl GpuContext {
    /// Opens the best adapter (hardware first). `Ok(None)` when no adapter exists at
    /// all (or only software ones and `allow_software` is false); `allow_software`
    /// accepts lavapipe.
    pub fn new(allow_software: bool) -> Result<Option<GpuContext>, Error> {
        match pollster::block_on(context::request_device(allow_software))? {
            Some((device, queue, adapter)) => {
                GpuContext::from_device(&device, &queue, adapter).map(Some)
            }
            None => Ok(None),
        }
    }

    /// Builds the context on a caller's device and queue (tests hand in their own).
    pub fn from_device(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        adapter: AdapterSummary,
    ) -> Result<GpuContext, Error> {
        let faults = Faults::install(device);
        let kernels = Kernels::new(device);
        faults.check()?;
        let stepping = Stepping {
            steps_per_dispatch: DEFAULT_STEPS_PER_DISPATCH,
            loop_budget: adapter.software.then_some(dispatch::LAVAPIPE_LOOP_BUDGET),
        };
        let engine = Engine::new(device.clone(), queue.clone(), kernels, faults, stepping);
        Ok(GpuContext {
            adapter,
            engine: Mutex::new(engine),
            options: GpuOptions::default(),
            decisions: Mutex::new(Decisions::default()),
        })
    }

    pub fn adapter(&self) -> &AdapterSummary {
        &self.adapter
    }

    pub fn options(&self) -> GpuOptions {
        self.options
    }

    /// Sets the options (a fixed kernel or batch replaces an earlier decision).
    pub fn set_options(&mut self, o: GpuOptions) {
        self.options = o;
        if let Ok(mut e) = self.engine.lock() {
            e.stepping.steps_per_dispatch = o.steps_per_dispatch.max(1);
        }
        if let Ok(mut d) = self.decisions.lock() {
            *d = Decisions::default();
        }
    }

    /// Chooses the kernel.
    pub fn set_kernel(&mut self, kernel: Kernel) {
        let o = GpuOptions {
            kernel: KernelChoice::Fixed(kernel),
            ..self.options
        };
        self.set_options(o);
    }

    /// Most steps one dispatch advances a variant (>= 1).
    pub fn set_steps_per_dispatch(&mut self, steps: u32) {
        let o = GpuOptions {
            steps_per_dispatch: steps.max(1),
            ..self.options
        };
        self.set_options(o);
    }

    /// Caps the storage binding size used to slice batches (tests force slices).
    pub fn set_max_binding_for_tests(&mut self, bytes: u64) {
        if let Ok(mut e) = self.engine.lock() {
            let limits = e.device.limits();
            let limit = limits
                .max_storage_buffer_binding_size
                .min(limits.max_buffer_size);
            e.max_binding = bytes.min(limit);
        }
    }

    /// Destroys the device, as a driver reset would (tests of the fallback).
    pub fn lose_device_for_tests(&self) {
        if let Ok(e) = self.engine.lock() {
            e.device.destroy();
        }
    }

    pub(crate) fn engine(&self) -> Result<MutexGuard<'_, Engine>, Error> {
        self.engine
            .lock()
            .map_err(|_| Error::Gpu("GPU state poisoned by an earlier panic".into()))
    }

    pub fn decisions(&self) -> Decisions {
        self.decisions.lock().map(|d| d.clone()).unwrap_or_default()
    }

    /// Whether the GPU path can take this variant at all (the rest run on the CPU).
    pub fn accepts(&self, p: &Prepared) -> bool {
        let Ok(l) = pack::check(0, p) else {
            return false;
        };
        // A single step must fit lavapipe's loop cap.
        match self.engine().map(|e| e.stepping.loop_budget) {
            Ok(Some(budget)) => {
                let (per_step, per_jump, fixed) =
                    dispatch::loop_iterations(Kernel::Lanes, l.slots, l.outputs);
                let (g_step, g_jump, g_fixed) =
                    dispatch::loop_iterations(Kernel::Group, l.slots, l.outputs);
                let need = (per_step + (dispatch::JUMPS_ANY_SPAN + 1) * per_jump + fixed)
                    .max(g_step + (dispatch::JUMPS_ANY_SPAN + 1) * g_jump + g_fixed);
                need < budget
            }
            Ok(None) => true,
            Err(_) => false,
        }
    }

    /// Uploads and starts a batch; [`GpuContext::collect`] returns its results.
    pub fn submit(&self, variants: &[&Prepared]) -> Result<GpuPending, Error> {
        let kernel = self.kernel_for(variants)?;
        let hosts = Engine::host(variants)?;
        let job = self
            .engine()?
            .submit(variants, &hosts, kernel, self.options.depth, None)?;
        Ok(GpuPending { job })
    }

    /// Waits for a batch: one result per variant, in order (`Err(Rerun)`: run it on the
    /// CPU).
    pub fn collect(
        &self,
        pending: GpuPending,
        variants: &[&Prepared],
    ) -> Result<Vec<Result<Metrics, Rerun>>, Error> {
        self.engine()?.collect(pending.job, variants)
    }

    /// Runs a batch to completion; variants the GPU cannot finish exactly ([`Rerun`])
    /// are run on the CPU here. `Err` for a variant beyond the shader bounds and for
    /// device loss / out of memory (fall back to the CPU).
    pub fn run(&self, variants: &[&Prepared]) -> Result<Vec<Metrics>, Error> {
        let p = self.submit(variants)?;
        Ok(self
            .collect(p, variants)?
            .into_iter()
            .zip(variants)
            .map(|(r, v)| r.unwrap_or_else(|_| v.run()))
            .collect())
    }

    /// Device memory one batch may use, bytes.
    pub fn batch_memory(&self) -> u64 {
        self.options
            .batch_memory
            .unwrap_or(if self.adapter.software {
                256 << 20
            } else {
                1 << 30
            })
    }

    /// Distinct dynamics / model blocks uploaded so far.
    pub fn blocks_uploaded(&self) -> usize {
        self.engine().map(|e| e.blocks_uploaded).unwrap_or(0)
    }
}

/// Throughput of one GPU batch.
#[derive(Debug, Clone, PartialEq)]
pub struct GpuBench {
    pub adapter: String,
    pub variants: usize,
    /// Sum over variants of their step counts.
    pub variant_steps: u64,
    /// Wall time of [`GpuContext::run`] (host work, transfers, dispatches, readback), s.
    pub wall_s: f64,
    pub variant_steps_per_s: f64,
}

/// Times one [`GpuContext::run`] over `variants`.
pub fn bench(ctx: &GpuContext, variants: &[&Prepared]) -> Result<GpuBench, Error> {
    let t = Instant::now();
    let m = ctx.run(variants)?;
    let wall_s = t.elapsed().as_secs_f64();
    let variant_steps = m.iter().map(|m| m.steps).sum::<u64>();
    Ok(GpuBench {
        adapter: format!("{} ({})", ctx.adapter.name, ctx.adapter.backend),
        variants: variants.len(),
        variant_steps,
        wall_s,
        variant_steps_per_s: variant_steps as f64 / wall_s.max(1e-12),
    })
}
