//! The CPU backend: variants in parallel on rayon, one worker's buffers (accumulator,
//! integrator scratch, a small cache of reduced models) reused across its variants.

use std::sync::Arc;

use rayon::prelude::*;

use crate::error::Error;
use crate::integrate::Scratch;
use crate::metrics::{Accumulator, Metrics};
use crate::model::Model;
use crate::params::Params;
use crate::reduced::Reduced;
use crate::simulate::{model_key, Prepared};

/// Reduced models a worker keeps (variants of a grid arrive in runs sharing a model).
const CACHE: usize = 8;

/// Per-worker state.
struct Worker {
    acc: Accumulator,
    scratch: Scratch,
    cache: Vec<(Params, Arc<Reduced>)>,
}

impl Worker {
    fn new() -> Worker {
        Worker {
            acc: Accumulator::new(),
            scratch: Scratch::default(),
            cache: Vec::with_capacity(CACHE),
        }
    }

    fn prepare(&mut self, p: &Params) -> Result<Prepared, Error> {
        let key = model_key(p);
        let reduced = match self.cache.iter().position(|(k, _)| *k == key) {
            Some(i) => Arc::clone(&self.cache[i].1),
            None => {
                let model = Model::new(p)?;
                let r = Arc::new(Reduced::from_model(&model)?);
                if self.cache.len() == CACHE {
                    self.cache.remove(0);
                }
                self.cache.push((key, Arc::clone(&r)));
                r
            }
        };
        Prepared::from_reduced(p, (*reduced).clone())
    }

    fn run(&mut self, p: &Params) -> Result<Metrics, Error> {
        let prep = self.prepare(p)?;
        Ok(prep.run_with(&mut self.acc, &mut self.scratch))
    }
}

/// Runs every variant (in parallel) and returns its metrics or its error, in input order.
pub fn run_all(params: &[Result<Params, String>]) -> Vec<Result<Metrics, String>> {
    params
        .par_iter()
        .map_init(Worker::new, |w, p| match p {
            Ok(p) => w.run(p).map_err(|e| e.to_string()),
            Err(e) => Err(e.clone()),
        })
        .collect()
}

/// Prepares variants in parallel (for the GPU path, which integrates them itself).
pub fn prepare_all(params: &[Result<Params, String>]) -> Vec<Result<Prepared, String>> {
    params
        .par_iter()
        .map_init(Worker::new, |w, p| match p {
            Ok(p) => w.prepare(p).map_err(|e| e.to_string()),
            Err(e) => Err(e.clone()),
        })
        .collect()
}
