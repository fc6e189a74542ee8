//! The fixed-step RK4 integrator over one packed reduced model (layout in
//! `reduced::layout`). Each step is O(slots) for the state and O(slots x outputs) for the
//! outputs; nothing is allocated per step and the outputs go to an [`Observer`]
//! (the metrics accumulator, optionally a time-history recorder), step by step in order.
//! The steps of a chunk run in two passes: the modal recursion, lane group by lane group
//! with the state in registers across the chunk's steps, then one register-blocked
//! product for all the chunk's outputs (the feedthrough added before each block is
//! stored; only the outputs the observer reads), over output weights repacked per variant
//! into the worker's [`Scratch`] (real slots give one row, complex slots two). Where the CPU has
//! AVX2 + FMA ([`Kernel`]) both use fused multiply-add, the product as intrinsics; where it
//! also has AVX-512F, with eight f64 (sixteen f32) rows to a vector (the lane formats of
//! `lanes`).
//!
//! One concept per file: the step loop and the per-worker buffers (`kernel`), the
//! observer seam ([`observer`]), the lane formats and the lane view of a variant (`lanes`), the state
//! recursion (`recursion`), the output product (`product`), fused or plain arithmetic
//! (`arith`), the initial state ([`steady_state`]: the exact periodic steady state of the
//! RK4 recursion under the eccentric input, or rest), the jump step (`jumps`: an input
//! jump inside a step is integrated exactly, the continuous rest of the input by RK4) and
//! the floor a kernel is judged against (`peak`: the multiply-adds a step needs, the
//! core's fused multiply-add peak).

mod arith;
mod jumps;
mod kernel;
mod lanes;
pub mod observer;
mod peak;
mod product;
mod recursion;
mod steady;

pub use kernel::{run, run_kernel, run_precision, BadPacking, Kernel, Scratch};
pub use lanes::Precision;
pub use observer::{Observer, Rows, SteadyOutputs};
pub use peak::{fma_peak, multiply_adds_per_step};
pub use steady::steady_state;
