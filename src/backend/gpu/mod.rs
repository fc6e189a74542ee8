//! The wgpu backend: runs batches of prepared variants on a GPU (or Mesa lavapipe) and
//! returns the same [`Metrics`](crate::metrics::Metrics) as
//! [`Prepared::run`](crate::simulate::Prepared::run), every column filled, computed in f32
//! in the shader and finished on the host in f64. This file only declares the parts and
//! re-exports the public API ([`GpuContext`], [`GpuOptions`], [`AdapterSummary`],
//! [`bench()`], [`TOLERANCES`]); the work is split into [`runner`] (the context a caller
//! holds: options, batches), `decide` (the kernel and batch size the probe decides),
//! [`tolerances`] (the documented GPU-vs-CPU agreement), [`context`] (device setup,
//! pipelines, fault capture), [`pack`] (host / WGSL structs, the per-variant host work,
//! read-back -> metrics), [`regions`] (the read-write word layout), [`dispatch`] (the
//! block arena, slicing, buffers, the asynchronous submit / collect), [`probe`] (batch
//! size, kernel and backend choice by measurement), [`shader`] (sources and generated
//! prelude) and [`wk`] (the Wk filter in modal form).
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
mod decide;
pub mod dispatch;
pub mod pack;
pub mod probe;
pub mod regions;
pub mod runner;
pub mod shader;
pub mod tolerances;
pub mod wk;

pub use context::{AdapterSummary, Kernel, KernelChoice};
pub use pack::Rerun;
pub use runner::{
    bench, Decisions, GpuBench, GpuContext, GpuOptions, GpuPending, DEFAULT_DEPTH,
    DEFAULT_STEPS_PER_DISPATCH, MAX_DEPTH,
};
pub use tolerances::TOLERANCES;
