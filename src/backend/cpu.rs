//! The CPU backend: variants in parallel on rayon. A batch first finds the distinct
//! modal models among its variants (same masses, stiffnesses, geometry; any speed or
//! excitation) and decomposes each once, then integrates every variant with per-worker
//! buffers (accumulator, integrator scratch) reused across variants. A variant that
//! fails carries its [`VariantError`] through; the rest of the batch runs.

use std::collections::BTreeMap;
use std::sync::Arc;

use rayon::prelude::*;

use crate::error::VariantError;
use crate::integrate::{Kernel, Precision, Scratch};
use crate::metrics::{Accumulator, Metrics};
use crate::params::Params;
use crate::reduced::Reduced;
use crate::simulate::{model_key, Prepared};

/// A hashable identity of a variant's modal model (`{:?}` of f64 is its exact
/// round-trip value, so equal keys mean bit-equal model parameters).
fn key_text(p: &Params) -> String {
    format!("{:?}", model_key(p))
}

fn build_reduced(p: &Params) -> Result<Arc<Reduced>, VariantError> {
    // A failing model check names the key that caused it.
    crate::diagnose::reduce(p)
        .map(Arc::new)
        .map_err(VariantError::preparation)
}

/// Prepares every variant, decomposing each distinct model once (in parallel).
pub fn prepare_all(params: &[Result<Params, VariantError>]) -> Vec<Result<Prepared, VariantError>> {
    let keys: Vec<Option<String>> = params
        .par_iter()
        .map(|p| p.as_ref().ok().map(key_text))
        .collect();
    // Ordered, not hashed: the same work on every run (a hash map's random seed moves the
    // preparation's instruction count, which `scripts/count.sh` reports).
    let mut index: BTreeMap<&str, usize> = BTreeMap::new();
    let mut first: Vec<usize> = Vec::new();
    for (i, k) in keys.iter().enumerate() {
        if let Some(k) = k {
            index.entry(k.as_str()).or_insert_with(|| {
                first.push(i);
                first.len() - 1
            });
        }
    }
    let reduced: Vec<Result<Arc<Reduced>, VariantError>> = first
        .par_iter()
        .map(|&i| match &params[i] {
            Ok(p) => build_reduced(p),
            Err(e) => Err(e.clone()),
        })
        .collect();
    params
        .par_iter()
        .zip(keys.par_iter())
        .map(|(p, k)| {
            let p = p.as_ref().map_err(Clone::clone)?;
            let slot = k.as_deref().and_then(|k| index.get(k)).copied();
            let r = slot
                .and_then(|s| reduced.get(s))
                .ok_or(VariantError::Backend("no model for the variant"))?;
            let r = r.as_ref().map_err(Clone::clone)?;
            Prepared::from_reduced(p, (**r).clone()).map_err(VariantError::preparation)
        })
        .collect()
}

/// Runs every variant (in parallel) and returns its metrics or its error, in input order.
pub fn run_all(params: &[Result<Params, VariantError>]) -> Vec<Result<Metrics, VariantError>> {
    run_all_in(params, Precision::F64)
}

/// [`run_all`] in a chosen lane scalar.
pub fn run_all_in(
    params: &[Result<Params, VariantError>],
    precision: Precision,
) -> Vec<Result<Metrics, VariantError>> {
    run_prepared_in(&prepare_all(params), precision)
}

/// Integrates prepared variants in parallel, in input order.
pub fn run_prepared(
    prepared: &[Result<Prepared, VariantError>],
) -> Vec<Result<Metrics, VariantError>> {
    run_prepared_in(prepared, Precision::F64)
}

/// [`run_prepared`] in a chosen lane scalar.
pub fn run_prepared_in(
    prepared: &[Result<Prepared, VariantError>],
    precision: Precision,
) -> Vec<Result<Metrics, VariantError>> {
    run_prepared_on(prepared, Kernel::best(), precision)
}

/// [`run_prepared_in`] on a chosen kernel (`elevib bench --cpu-kernel`).
pub fn run_prepared_on(
    prepared: &[Result<Prepared, VariantError>],
    kernel: Kernel,
    precision: Precision,
) -> Vec<Result<Metrics, VariantError>> {
    prepared
        .par_iter()
        .map_init(
            || (Accumulator::new(), Scratch::default()),
            |(acc, scratch), p| match p {
                Ok(p) => Ok(p.run_in(kernel, precision, acc, scratch)),
                Err(e) => Err(e.clone()),
            },
        )
        .collect()
}
