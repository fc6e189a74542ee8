//! The one stand-in for a GPU that the sweep tests drive: it integrates with the CPU's own
//! numbers, so its rows must equal a CPU sweep's byte for byte, and each knob adds one way
//! a real device differs (it fails, refuses variants, returns an unknown metric, pipelines
//! its batches).

use elevib::backend::{Accelerator, Outcome, Pending, Rerun};
use elevib::metrics::Metrics;
use elevib::simulate::Prepared;
use std::cell::Cell;
use std::rc::Rc;

/// The pipelined mode: batches of `batch` variants, `depth` in flight; variants whose
/// load is 1 come back as reruns (a reversal stack that overflowed on the device).
#[derive(Debug, Clone, Copy)]
pub struct Pipeline {
    pub batch: usize,
    pub depth: usize,
}

/// A GPU stand-in. Every knob off: a perfect synchronous engine.
#[derive(Default)]
pub struct Fake {
    /// Fails like a lost device from this call on (a `run` call, or a `collect` when
    /// pipelined), counting from 1.
    pub fail_from_call: Option<u32>,
    /// Takes only variants whose load is below this (like a device with a mode limit).
    pub load_below: Option<f64>,
    /// Braking variants come back with an unknown (NaN) A95, as a device whose top-k
    /// buffer overflowed.
    pub nan_a95_on_braking: bool,
    pub pipeline: Option<Pipeline>,
    /// Variants the engine integrated.
    pub taken: Rc<Cell<usize>>,
    /// The most batches in flight at once (pipelined).
    pub most_in_flight: Rc<Cell<usize>>,
    /// Calls counted for `fail_from_call`, and batches in flight now (state, start at 0).
    pub calls: Cell<u32>,
    pub in_flight: Cell<usize>,
}

impl Fake {
    pub fn pipelined(batch: usize, depth: usize) -> Fake {
        Fake {
            pipeline: Some(Pipeline { batch, depth }),
            ..Fake::default()
        }
    }

    /// Counts a call and says whether it is one that fails.
    fn call_fails(&self) -> bool {
        self.calls.set(self.calls.get() + 1);
        self.fail_from_call.is_some_and(|k| self.calls.get() >= k)
    }

    fn lost() -> elevib::Error {
        elevib::Error::Gpu("device lost (test)".into())
    }

    fn metrics(&self, p: &Prepared) -> Metrics {
        if let Some(max) = self.load_below {
            assert!(
                p.params.car.load < max,
                "a refused variant reached the engine"
            );
        }
        let mut m = p.run();
        if self.nan_a95_on_braking && p.params.excitation.braking.enabled {
            m.acc_wk_a95_pp = f64::NAN;
        }
        m
    }
}

impl Accelerator for Fake {
    fn run(&self, v: &[&Prepared]) -> Result<Vec<Metrics>, elevib::Error> {
        if self.pipeline.is_none() && self.call_fails() {
            return Err(Fake::lost());
        }
        self.taken.set(self.taken.get() + v.len());
        Ok(v.iter().map(|p| self.metrics(p)).collect())
    }

    fn accepts(&self, p: &Prepared) -> bool {
        self.load_below.is_none_or(|max| p.params.car.load < max)
    }

    fn submit(&self, v: &[&Prepared]) -> Result<Pending, elevib::Error> {
        if self.pipeline.is_none() {
            return Ok(Pending::ready(self.run(v)));
        }
        self.in_flight.set(self.in_flight.get() + 1);
        self.most_in_flight
            .set(self.most_in_flight.get().max(self.in_flight.get()));
        self.taken.set(self.taken.get() + v.len());
        let out: Vec<Outcome> = v
            .iter()
            .map(|p| {
                if p.params.car.load == 1.0 {
                    Outcome::Rerun(Rerun::FatigueStack)
                } else {
                    Outcome::Done(Box::new(self.metrics(p)))
                }
            })
            .collect();
        Ok(Pending::new(out))
    }

    fn collect(&self, pending: Pending, v: &[&Prepared]) -> Result<Vec<Outcome>, elevib::Error> {
        if self.pipeline.is_none() {
            let r: Result<Vec<Metrics>, elevib::Error> = pending.into_inner()?;
            return Ok(r?.into_iter().map(|m| Outcome::Done(Box::new(m))).collect());
        }
        self.in_flight.set(self.in_flight.get() - 1);
        if self.call_fails() {
            return Err(Fake::lost());
        }
        let out: Vec<Outcome> = pending.into_inner()?;
        assert_eq!(out.len(), v.len());
        Ok(out)
    }

    fn depth(&self) -> usize {
        self.pipeline.map_or(1, |p| p.depth)
    }

    fn batch_variants(&self, _sample: Option<&Prepared>) -> Option<usize> {
        self.pipeline.map(|p| p.batch)
    }
}
