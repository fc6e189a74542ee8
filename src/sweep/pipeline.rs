//! The batch path of a sweep run as a bounded pipeline: [`prepare`] builds a batch's
//! parameters, its deduplication plan and its prepared variants, and submits the
//! accelerator's share; [`finish`] collects it, runs the rest on the CPU (trips, variants
//! the accelerator refuses or asks to rerun, everything after a device failure) and
//! resolves the copies. [`super::batches`] keeps up to `Accelerator::depth` batches between
//! the two, so the host prepares batch k + 1 and writes batch k - 1 while the device
//! steps batch k. With the CPU engine the depth is 1 and the two run back to back.
//!
//! The rows do not depend on the batch size or the depth: every variant's metrics come
//! from its own deterministic integration (the GPU's lanes and workgroups do not
//! interact), and a copy is resolved from the identical variant's result wherever that
//! one ran (in the batch, an earlier batch still in flight, or the cache).

use std::collections::{HashMap, VecDeque};

use rayon::prelude::*;

use super::dedupe::{Cache, Key, Reads, Source};
use super::engine::Engine;
use super::progress::Reporter;
use super::results::summary::AcceleratorCounts;
use super::spec::SweepSpec;
use crate::backend::{cpu, Outcome, Pending, Rerun};
use crate::error::VariantError;
use crate::excitation::Scenario;
use crate::integrate::Precision;
use crate::metrics::Metrics;
use crate::params::Params;
use crate::simulate::Prepared;

/// Where a variant's metrics come from (the dedupe plan plus in-flight batches).
enum Plan {
    Compute,
    /// The result of variant j of this batch.
    Batch(usize),
    Cached(Box<Metrics>),
    /// The result of an identical variant in an earlier batch that was still in flight
    /// when this one was planned.
    Earlier(Key),
}

/// One batch between preparation and writing.
pub struct Stage {
    pub ids: Vec<u64>,
    pub points: Vec<Option<(Vec<f64>, Scenario)>>,
    pub keys: Vec<Option<Key>>,
    params: Vec<Result<Params, VariantError>>,
    plan: Vec<Plan>,
    /// Batch indices integrated on the fixed-position path, their preparation, and which
    /// of them (positions in `fixed`) went to the accelerator.
    fixed: Vec<usize>,
    prepared: Vec<Result<Prepared, VariantError>>,
    on_gpu: Vec<usize>,
    pending: Option<Pending>,
    /// Batch indices that are trips (the travel integrator, CPU, f64).
    trips: Vec<usize>,
    /// The lane scalar of the fixed-position variants the CPU integrates.
    pub precision: Precision,
}

impl Stage {
    /// Keys this batch computes (for the plans of later batches).
    pub fn computed_keys(&self) -> impl Iterator<Item = &Key> {
        self.plan
            .iter()
            .zip(&self.keys)
            .filter(|(p, _)| matches!(p, Plan::Compute))
            .filter_map(|(_, k)| k.as_ref())
    }
}

/// A batch's metrics (or errors) and what it integrated.
pub struct Evaluated {
    pub results: Vec<Result<Metrics, VariantError>>,
    /// Variants integrated, rows whose metrics were copied, steps of the integrated
    /// variants that succeeded.
    pub computed: u64,
    pub copied: u64,
    pub steps: f64,
}

/// Successful results of the batches finished most recently (for [`Plan::Earlier`]).
#[derive(Default)]
pub struct Recent {
    batches: VecDeque<HashMap<Key, Metrics>>,
}

impl Recent {
    fn find(&self, k: &Key) -> Option<&Metrics> {
        self.batches.iter().rev().find_map(|b| b.get(k))
    }

    /// Keeps a finished batch's results while `depth` later batches may refer to them.
    pub fn push(&mut self, results: HashMap<Key, Metrics>, depth: usize) {
        self.batches.push_back(results);
        while self.batches.len() > depth.max(1) {
            self.batches.pop_front();
        }
    }
}

/// Builds batch `ids` and submits its accelerator share. `in_flight` holds the keys
/// computed by batches planned before and not finished yet. `counts` is `Some` in a run
/// that started on an accelerator (after a failure its batches count as run on the CPU
/// after the failure).
#[allow(clippy::too_many_arguments)]
pub fn prepare(
    spec: &SweepSpec,
    ids: Vec<u64>,
    reads: &Reads,
    cache: &Cache,
    in_flight: &HashMap<Key, u64>,
    engine: &mut Engine,
    counts: Option<&mut AcceleratorCounts>,
    rep: &mut dyn Reporter,
) -> Stage {
    let points: Vec<Option<(Vec<f64>, Scenario)>> = ids.iter().map(|&id| spec.point(id)).collect();
    let params: Vec<Result<Params, VariantError>> = points
        .iter()
        .map(|pt| match pt {
            Some((vals, sc)) => spec.params(vals, *sc).map_err(VariantError::parameters),
            None => Err(VariantError::OutsideDesign),
        })
        .collect();
    let keys: Vec<Option<Key>> = points
        .iter()
        .zip(&params)
        .map(|(pt, p)| match (pt, p) {
            (Some((v, sc)), Ok(_)) => reads.key(v, *sc),
            _ => None,
        })
        .collect();
    let plan: Vec<Plan> = cache
        .plan(&keys)
        .into_iter()
        .zip(&keys)
        .map(|(s, k)| match s {
            Source::Compute => match k {
                Some(k) if cache.enabled() && in_flight.contains_key(k) => Plan::Earlier(k.clone()),
                _ => Plan::Compute,
            },
            Source::Batch(j) => Plan::Batch(j),
            Source::Cached(m) => Plan::Cached(m),
        })
        .collect();
    let is_trip = |i: usize| matches!(points[i], Some((_, Scenario::Travel)));
    let compute: Vec<usize> = (0..ids.len())
        .filter(|&i| matches!(plan[i], Plan::Compute) && params[i].is_ok())
        .collect();
    let (trips, fixed): (Vec<usize>, Vec<usize>) = compute.into_iter().partition(|&i| is_trip(i));
    let fixed_params: Vec<Result<Params, VariantError>> =
        fixed.iter().map(|&i| params[i].clone()).collect();
    let prepared = cpu::prepare_all(&fixed_params);
    let mut stage = Stage {
        ids,
        points,
        keys,
        params,
        plan,
        fixed,
        prepared,
        on_gpu: Vec::new(),
        pending: None,
        trips,
        precision: Precision::F64,
    };
    let Some(counts) = counts else {
        return stage;
    };
    counts.cpu_trips += stage.trips.len() as u64;
    if let Engine::Cpu = engine {
        counts.cpu_after_failure += stage.prepared.iter().filter(|p| p.is_ok()).count() as u64;
    }
    if let Engine::Accelerated(acc) = engine {
        let mut refs = Vec::new();
        for (pos, p) in stage.prepared.iter().enumerate() {
            if let Ok(p) = p {
                if acc.accepts(p) {
                    stage.on_gpu.push(pos);
                    refs.push(p);
                } else {
                    counts.cpu_refused += 1;
                }
            }
        }
        if !refs.is_empty() {
            match acc.submit(&refs) {
                Ok(p) => stage.pending = Some(p),
                Err(e) => {
                    rep.warning(&format!(
                        "the GPU failed ({e}); finished variants are kept, the rest runs on the CPU"
                    ));
                    counts.cpu_after_failure += stage.on_gpu.len() as u64;
                    stage.on_gpu.clear();
                    *engine = Engine::Cpu;
                }
            }
        }
    }
    stage
}

fn checked(
    r: Result<Metrics, VariantError>,
    p: &Result<Params, VariantError>,
) -> Result<Metrics, VariantError> {
    r.and_then(|m| {
        let p = p.as_ref().map_err(Clone::clone)?;
        crate::diagnose::check_finite(&m, p)
            .map(|_| m)
            .map_err(VariantError::NonFinite)
    })
}

/// Collects a batch, completes it on the CPU and resolves its copies.
pub fn finish(
    mut stage: Stage,
    engine: &mut Engine,
    recent: &Recent,
    counts: &mut AcceleratorCounts,
    rep: &mut dyn Reporter,
) -> Evaluated {
    let n = stage.ids.len();
    let mut out: Vec<Option<Result<Metrics, VariantError>>> = vec![None; n];
    // Fixed-position variants: the accelerator's results, the rest on the CPU.
    let mut on_cpu = vec![true; stage.fixed.len()];
    if let Some(pending) = stage.pending.take() {
        let refs: Vec<&Prepared> = stage
            .on_gpu
            .iter()
            .filter_map(|&pos| stage.prepared[pos].as_ref().ok())
            .collect();
        let collected = match engine {
            Engine::Accelerated(acc) => Some(acc.collect(pending, &refs)),
            // The engine failed on an earlier batch: this one runs on the CPU.
            Engine::Cpu => None,
        };
        match collected {
            Some(Ok(outs)) if outs.len() == refs.len() => {
                for (&pos, o) in stage.on_gpu.iter().zip(outs) {
                    match o {
                        Outcome::Done(m) if crate::diagnose::first_non_finite(&m).is_none() => {
                            on_cpu[pos] = false;
                            counts.accelerated += 1;
                            out[stage.fixed[pos]] = Some(Ok(*m));
                        }
                        Outcome::Done(_) => counts.cpu_non_finite += 1,
                        Outcome::Rerun(Rerun::FatigueStack) => counts.cpu_fatigue_stack += 1,
                        Outcome::Rerun(Rerun::A95) => counts.cpu_a95 += 1,
                    }
                }
            }
            other => {
                match other {
                    Some(Ok(outs)) => rep.warning(&format!(
                        "the GPU returned {} results for {} variants; finished variants are kept, the rest runs on the CPU",
                        outs.len(),
                        refs.len()
                    )),
                    Some(Err(e)) => rep.warning(&format!(
                        "the GPU failed ({e}); finished variants are kept, the rest runs on the CPU"
                    )),
                    None => {}
                }
                counts.cpu_after_failure += refs.len() as u64;
                *engine = Engine::Cpu;
            }
        }
    }
    let cpu_positions: Vec<usize> = (0..stage.fixed.len()).filter(|&p| on_cpu[p]).collect();
    let cpu_prepared: Vec<Result<Prepared, VariantError>> = cpu_positions
        .iter()
        .map(|&p| {
            let moved = Err(VariantError::Backend("variant moved to the CPU"));
            std::mem::replace(&mut stage.prepared[p], moved)
        })
        .collect();
    // Put back what the CPU needs and keep the order: the run returns one result each.
    let cpu_results = cpu::run_prepared_in(&cpu_prepared, stage.precision);
    for (&pos, r) in cpu_positions.iter().zip(cpu_results) {
        out[stage.fixed[pos]] = Some(r);
    }
    let trip_results: Vec<Result<Metrics, VariantError>> = stage
        .trips
        .par_iter()
        .map(|&i| trip(&stage.params[i]))
        .collect();
    for (&i, r) in stage.trips.iter().zip(trip_results) {
        out[i] = Some(r);
    }
    let mut computed = 0u64;
    let mut steps = 0.0;
    for (slot, params) in out.iter_mut().zip(&stage.params) {
        if let Some(r) = slot.take() {
            let c = checked(r, params);
            if let Ok(m) = &c {
                steps += m.steps as f64;
            }
            computed += 1;
            *slot = Some(c);
        }
    }
    // Copies; a variant whose twin failed (or is no longer known) is integrated itself.
    let mut copied = 0u64;
    let mut again = Vec::new();
    for i in 0..n {
        if let Err(e) = &stage.params[i] {
            out[i] = Some(Err(e.clone()));
            continue;
        }
        let found = match &stage.plan[i] {
            Plan::Compute => continue,
            Plan::Cached(m) => Some((**m).clone()),
            Plan::Batch(j) => match &out[*j] {
                Some(Ok(m)) => Some(m.clone()),
                _ => None,
            },
            Plan::Earlier(k) => recent.find(k).cloned(),
        };
        match found {
            Some(m) => {
                out[i] = Some(Ok(m));
                copied += 1;
            }
            None => again.push(i),
        }
    }
    if !again.is_empty() {
        let params: Vec<Result<Params, VariantError>> =
            again.iter().map(|&i| stage.params[i].clone()).collect();
        let trips: Vec<bool> = again
            .iter()
            .map(|&i| matches!(stage.points[i], Some((_, Scenario::Travel))))
            .collect();
        let results = run_on_cpu(&trips, &params, stage.precision);
        for (&i, r) in again.iter().zip(results) {
            let c = checked(r, &stage.params[i]);
            if let Ok(m) = &c {
                steps += m.steps as f64;
            }
            computed += 1;
            out[i] = Some(c);
        }
    }
    let results = out
        .into_iter()
        .map(|r| r.unwrap_or(Err(VariantError::Backend("variant not evaluated"))))
        .collect();
    Evaluated {
        results,
        computed,
        copied,
        steps,
    }
}

/// One trip on the travel integrator (a trip's parameters that failed stay failed).
fn trip(p: &Result<Params, VariantError>) -> Result<Metrics, VariantError> {
    match p {
        Ok(p) => crate::simulate::run_trip(p).map_err(VariantError::integration),
        Err(e) => Err(e.clone()),
    }
}

/// Runs variants on the CPU, in input order: those flagged in `trips` on the travel
/// integrator (the car moves, so no fixed-position engine can integrate them), in
/// parallel, the rest through the CPU backend in one batch.
fn run_on_cpu(
    trips: &[bool],
    params: &[Result<Params, VariantError>],
    precision: Precision,
) -> Vec<Result<Metrics, VariantError>> {
    let is_trip = |i: usize| trips.get(i).copied().unwrap_or(false);
    if !(0..params.len()).any(is_trip) {
        return cpu::run_all_in(params, precision);
    }
    let (trip_ids, rest): (Vec<usize>, Vec<usize>) = (0..params.len()).partition(|&i| is_trip(i));
    let trip_results: Vec<Result<Metrics, VariantError>> =
        trip_ids.par_iter().map(|&i| trip(&params[i])).collect();
    let rest: Vec<Result<Params, VariantError>> = rest.iter().map(|&i| params[i].clone()).collect();
    let mut rest_results = cpu::run_all_in(&rest, precision).into_iter();
    let mut trip_results = trip_results.into_iter();
    (0..params.len())
        .map(|i| {
            let next = if is_trip(i) {
                trip_results.next()
            } else {
                rest_results.next()
            };
            next.unwrap_or(Err(VariantError::Backend("result count mismatch")))
        })
        .collect()
}
