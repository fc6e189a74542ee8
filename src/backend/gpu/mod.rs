//! The wgpu backend: runs batches of prepared variants on a GPU (or Mesa lavapipe) and
//! returns the same [`Metrics`] as [`Prepared::run`], every column filled, computed in
//! f32 in the shader and finished on the host in f64. Owns the public API
//! ([`GpuContext`], [`GpuOptions`], [`AdapterSummary`], [`bench()`]); the work is split
//! into [`context`] (device setup, pipelines, fault capture), [`pack`] (host / WGSL
//! structs, the per-variant host work, read-back -> metrics), [`regions`] (the
//! read-write word layout), [`dispatch`] (the block arena, slicing, buffers, the
//! asynchronous submit / collect), [`probe`] (batch size, kernel and backend choice by
//! measurement), [`shader`] (sources and generated prelude) and [`wk`] (the Wk filter in
//! modal form).
//!
//! # What the GPU path computes
//!
//! In the shader: RK4 over the packed layout (`reduced::layout`), the excitations
//! (eccentric, braking torque, rail pulses, as `Excitation::signals_between_jumps`), the
//! input jumps taken exactly (`excitation::Jumps`, as `integrate::take_jumps`), and the
//! window metrics as `metrics::Accumulator::observe`: acceleration max / min / sum of
//! squares (Kahan), the Wk-weighted half-cycle P-P with its hysteresis band (count, max
//! and the [`TOPK`](regions::TOPK) largest values), the decimated cabin record behind
//! `dominant_freq_hz` (block means as `signal::Decimator`), a last-exceedance tracker for
//! `vib_duration_s` (the same answer as `signal::vibration_duration` on the stored
//! history: the last sample above 10 % of the final peak is the last one above 10 % of
//! the running peak from the peak on), per-segment dynamic stress extremes, and the
//! streaming rainflow count with Miner damage of every segment (`fatigue::Counter`: a
//! reversal stack of [`FATIGUE_STACK`](regions::FATIGUE_STACK) per segment). On the host,
//! in f64: the initial state (rest, or the periodic steady state at the window opening
//! with the Wk states, the steps before it skipped: [`pack::initial_state`]), the still
//! open last P-P pair and A95, the static stress, folds and safety factor, the spectrum of
//! the record, the duration's interpolation, and the rainflow residue and damage folds
//! (the CPU's own `fatigue::Counter::finish` from the GPU's stacks).
//!
//! Variants the GPU cannot finish exactly are returned as [`Rerun`] and run on the CPU
//! in place by the sweep (counted in `summary.json`): a reversal stack that overflowed,
//! or an A95 that is not among the top-k values (more than about 20 x TOPK = 640 P-P
//! values). Variants beyond the shader bounds ([`MAX_SLOTS`](shader::MAX_SLOTS) = 512,
//! [`MAX_OUTPUTS`](shader::MAX_OUTPUTS) = 192, so n <= 47) are not accepted and run on
//! the CPU likewise.
//!
//! # Why f32 is enough
//!
//! The rigid (zero-frequency) mode is not a slot: its acceleration is a feedthrough
//! (D u), and stresses come from the elastic modes only, so the output sums hold no
//! large terms that cancel (stress is summed as a dynamic part of a few MPa; the static
//! ~350 MPa is added on the host in f64, and the rainflow runs on the dynamic stress,
//! whose ranges are those of the total). The state recursion z <- P z + A u is a stable
//! contraction, so rounding does not grow. The eccentric phase is accumulated as a
//! float-float pair (hi + lo) and reduced to [-1/2, 1/2] turn before cos / sin, so it
//! does not drift over 10^7 steps. The Wk filter runs in modal form (see [`wk`]) because
//! its direct form is not representable in f32. The measured agreement with the f64 CPU
//! path, column by column, is in the README (`tests/gpu.rs` asserts [`TOLERANCES`]).
//!
//! # Kernels
//!
//! [`Kernel::Lanes`] (one variant per invocation, 64 per workgroup: the host sorts a
//! batch by model so that a workgroup's lanes read the same model words, and interleaves
//! their per-step words so those reads are coalesced) and [`Kernel::Group`] (one variant
//! per workgroup of 32, lanes over slots and outputs, z in workgroup memory) give the
//! same bits. `--kernel auto` times both on the first batch ([`probe`]).
//!
//! # Pipeline
//!
//! [`GpuContext`] implements the asynchronous half of `backend::Accelerator`: `submit`
//! uploads a batch (each distinct dynamics / model block once, in a content-addressed
//! arena that persists across batches) and returns; `collect` waits for exactly that
//! batch. A sweep keeps up to [`GpuOptions::depth`] batches in flight, preparing the next
//! and writing the previous one while the device steps the current one.
//!
//! # Faults
//!
//! Device loss, out-of-memory and validation errors are captured by callbacks and turn
//! into `Err(Error::Gpu)`; a lost device stays an error, so the caller can fall back to
//! the CPU for the rest of a sweep.

pub mod context;
pub mod dispatch;
pub mod pack;
pub mod probe;
pub mod regions;
pub mod shader;
pub mod wk;

use std::sync::{Mutex, MutexGuard};
use std::time::Instant;

pub use context::{AdapterSummary, Kernel, KernelChoice};
pub use pack::Rerun;

use crate::error::Error;
use crate::metrics::Metrics;
use crate::simulate::Prepared;
use context::{Faults, Kernels};
use dispatch::{Engine, InFlight, Stepping};

/// Default most steps per dispatch on a hardware GPU.
pub const DEFAULT_STEPS_PER_DISPATCH: u32 = 1024;
/// Default batches in flight.
pub const DEFAULT_DEPTH: usize = 2;
/// Most batches in flight (`--gpu-depth`): each holds its own device buffers.
pub const MAX_DEPTH: usize = 8;

/// The documented GPU-vs-CPU tolerance of every metric column that the GPU computes
/// (name, relative tolerance, absolute tolerance in the column's unit): a value passes
/// when |gpu - cpu| <= max(rel |cpu|, abs). Columns not listed are host-computed from the
/// parameters and must be equal. Measured worst cases are in the README.
pub const TOLERANCES: &[(&str, f64, f64)] = &[
    ("acc_peak", 5e-3, 0.0),
    ("acc_pp", 5e-3, 0.0),
    ("acc_rms", 5e-3, 0.0),
    ("acc_wk_max_pp", 5e-3, 0.0),
    ("acc_wk_a95_pp", 5e-3, 0.0),
    ("dominant_freq_hz", 2e-3, 0.0),
    ("vib_duration_s", 0.0, 0.05),
    ("stress_max_mpa", 0.0, 0.1),
    ("stress_min_mpa", 0.0, 0.1),
    // Measured on sweeps/paper.toml (10 s at the auto dt, 2 m/s next to the 1.23 Hz
    // mode): 0.044 MPa on the maximum, 0.089 MPa (1.1e-3) on the dynamic P-P, 1.03e-4 on
    // the safety factor; 0.1 MPa on a stress of >= 350 MPa is 2.9e-4 of it.
    ("stress_dyn_pp_mpa", 5e-3, 0.1),
    ("safety_factor_min", 3e-4, 0.0),
    ("fatigue_damage", 1e-2, 0.0),
    ("fatigue_life_events", 1e-2, 0.0),
    ("fatigue_damage_rate", 1e-2, 0.0),
    ("fatigue_life_hours", 1e-2, 0.0),
];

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

/// What the context decided by measurement (see [`probe`]).
#[derive(Debug, Clone, Default)]
pub struct Decisions {
    pub kernel: Option<Kernel>,
    pub kernel_note: Option<String>,
    pub batch: Option<usize>,
    pub batch_note: Option<String>,
}

/// A device with the RK4 pipelines, built once and reused for every batch.
pub struct GpuContext {
    adapter: AdapterSummary,
    engine: Mutex<Engine>,
    options: GpuOptions,
    decisions: Mutex<Decisions>,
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

    /// The kernel a batch runs with: the fixed one, or the probe's choice (probing
    /// `variants` the first time).
    fn kernel_for(&self, variants: &[&Prepared]) -> Result<Kernel, Error> {
        if let KernelChoice::Fixed(k) = self.options.kernel {
            return Ok(k);
        }
        if let Some(k) = self.decisions().kernel {
            return Ok(k);
        }
        let (k, note) = probe::choose_kernel(self, variants)?;
        if let Ok(mut d) = self.decisions.lock() {
            d.kernel = Some(k);
            d.kernel_note = Some(note);
        }
        Ok(k)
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

    /// Variants per batch for a sweep whose variants look like `sample`: the fixed
    /// option, else the probe's (see [`probe::batch_size`]), decided once.
    pub fn batch_variants(&self, sample: Option<&Prepared>) -> Option<usize> {
        if let Some(b) = self.options.batch {
            return Some(b.max(1));
        }
        if let Some(b) = self.decisions().batch {
            return Some(b);
        }
        let (b, note) = probe::batch_size(self, sample).ok()?;
        if let Ok(mut d) = self.decisions.lock() {
            d.batch = Some(b);
            d.batch_note = Some(note);
        }
        Some(b)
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
