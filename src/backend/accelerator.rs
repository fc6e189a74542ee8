//! The interface a sweep drives an engine through: [`Accelerator`] (synchronous `run`,
//! or the pipelined `submit` / `collect` with a [`Pending`] handle), each variant's
//! [`Outcome`], and the GPU context's implementation of it.

use super::gpu::{self, Rerun};
use crate::metrics::Metrics;
use crate::simulate::Prepared;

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
