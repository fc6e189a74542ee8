//! How the context decides what its options leave open: the kernel and the batch size,
//! each by the probe's measurements ([`probe`]) the first time it is needed, then kept in
//! the context's [`Decisions`](super::runner::Decisions).

use super::context::{Kernel, KernelChoice};
use super::probe;
use super::runner::GpuContext;
use crate::error::Error;
use crate::simulate::Prepared;

impl GpuContext {
    /// The kernel a batch runs with: the fixed one, or the probe's choice (probing
    /// `variants` the first time).
    pub(super) fn kernel_for(&self, variants: &[&Prepared]) -> Result<Kernel, Error> {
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
}
