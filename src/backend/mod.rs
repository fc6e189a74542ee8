//! Execution backends for batches of variants: the rayon CPU path ([`cpu`], always
//! there) and the wgpu path ([`gpu`]), chosen by `--backend auto|gpu|cpu`; the
//! [`Accelerator`] interface a sweep drives ([`accelerator`]: synchronous `run`, or the
//! pipelined `submit` / `collect`), and the honest choice between them ([`choice`]:
//! [`gpu_engine`] names a software adapter as such, `auto` takes a GPU only when a probe
//! shows it faster than the CPU).

pub mod accelerator;
pub mod choice;
pub mod cpu;
pub mod gpu;

pub use accelerator::{Accelerator, Outcome, Pending};
pub use choice::{gpu_engine, software_warning, BackendChoice, Chosen};
pub use gpu::Rerun;
