//! Doing each distinct computation once. Every variant of a sweep is the base with its
//! axis values set, under one scenario, so two variants of one scenario whose values
//! agree on every axis the scenario reads (`Scenario::affects`) have identical effective
//! parameters and identical metrics: the second is not integrated, its row gets the
//! first one's metrics (with its own id and swept values). Deterministic integration
//! makes the rows byte-identical with and without it.
//!
//! Identical variants are found within a batch and, across batches, in a first-in
//! first-out cache of the last [`CAPACITY`] distinct computations (memory bounded
//! whatever the sweep size; a duplicate further away than that is integrated again,
//! which changes no byte). Only successful results are shared: a variant whose twin
//! failed is integrated itself, so its error names its own values.

use std::collections::{HashMap, HashSet, VecDeque};

use super::shard::Shard;
use super::spec::SweepSpec;
use crate::excitation::Scenario;
use crate::metrics::Metrics;

/// Distinct computations the cache remembers.
pub const CAPACITY: usize = 16_384;

/// The effective identity of a variant: its scenario and the values of the axes that
/// scenario reads (bit patterns).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Key {
    scenario: u8,
    bits: Vec<u64>,
}

/// Which axes each scenario of a sweep reads.
#[derive(Debug, Clone)]
pub struct Reads {
    scenarios: Vec<Scenario>,
    masks: Vec<Vec<bool>>,
}

impl Reads {
    pub fn new(spec: &SweepSpec) -> Reads {
        let keys = spec.keys();
        Reads {
            scenarios: spec.scenarios.clone(),
            masks: spec
                .scenarios
                .iter()
                .map(|s| keys.iter().map(|k| s.affects(k)).collect())
                .collect(),
        }
    }

    /// The key of a variant with these axis values under `scenario`.
    pub fn key(&self, values: &[f64], scenario: Scenario) -> Option<Key> {
        let si = self.scenarios.iter().position(|&s| s == scenario)?;
        let mask = self.masks.get(si)?;
        Some(Key {
            scenario: si as u8,
            bits: values
                .iter()
                .zip(mask)
                .filter(|(_, &m)| m)
                .map(|(v, _)| v.to_bits())
                .collect(),
        })
    }

    /// The axes each scenario ignores, for messages (`braking: run.speed, ...`).
    pub fn ignored(&self, keys: &[String]) -> Vec<(Scenario, Vec<String>)> {
        self.scenarios
            .iter()
            .zip(&self.masks)
            .map(|(s, m)| {
                (
                    *s,
                    keys.iter()
                        .zip(m)
                        .filter(|(_, &r)| !r)
                        .map(|(k, _)| k.clone())
                        .collect::<Vec<_>>(),
                )
            })
            .filter(|(_, v)| !v.is_empty())
            .collect()
    }
}

/// Where a variant's metrics come from.
#[derive(Debug, Clone)]
pub enum Source {
    /// Integrate it.
    Compute,
    /// Copy the result of variant `j` of the same batch (if that one succeeds).
    Batch(usize),
    /// Copy a result from an earlier batch.
    Cached(Box<Metrics>),
}

/// The last [`CAPACITY`] successful distinct results.
#[derive(Debug)]
pub struct Cache {
    capacity: usize,
    map: HashMap<Key, Metrics>,
    order: VecDeque<Key>,
}

impl Cache {
    /// A cache of `capacity` entries (0: no deduplication at all).
    pub fn new(capacity: usize) -> Cache {
        Cache {
            capacity,
            map: HashMap::new(),
            order: VecDeque::new(),
        }
    }

    pub fn enabled(&self) -> bool {
        self.capacity > 0
    }

    /// Entries held.
    pub fn len(&self) -> usize {
        self.map.len()
    }

    pub fn is_empty(&self) -> bool {
        self.map.is_empty()
    }

    /// The source of each variant of a batch (`None`: not a computation, e.g. invalid
    /// parameters).
    pub fn plan(&self, keys: &[Option<Key>]) -> Vec<Source> {
        let mut first: HashMap<&Key, usize> = HashMap::new();
        keys.iter()
            .enumerate()
            .map(|(i, k)| {
                let Some(k) = k.as_ref().filter(|_| self.enabled()) else {
                    return Source::Compute;
                };
                if let Some(m) = self.map.get(k) {
                    return Source::Cached(Box::new(m.clone()));
                }
                match first.get(k) {
                    Some(&j) => Source::Batch(j),
                    None => {
                        first.insert(k, i);
                        Source::Compute
                    }
                }
            })
            .collect()
    }

    /// Remembers a successful result, forgetting the oldest beyond the capacity.
    pub fn insert(&mut self, key: Key, metrics: &Metrics) {
        if !self.enabled() || self.map.contains_key(&key) {
            return;
        }
        if self.map.len() >= self.capacity {
            if let Some(old) = self.order.pop_front() {
                self.map.remove(&old);
            }
        }
        self.order.push_back(key.clone());
        self.map.insert(key, metrics.clone());
    }
}

/// How many variants of a shard would be integrated and how many copied, by the same
/// rule as the run (counting every valid variant's twin as successful). `None` when
/// the shard has more than `limit` variants (not counted).
pub fn count(spec: &SweepSpec, shard: Option<Shard>, limit: u64) -> Option<(u64, u64)> {
    let shard = Shard::of(shard);
    let len = shard.len(spec.len());
    if len > limit {
        return None;
    }
    let reads = Reads::new(spec);
    let mut seen: HashSet<Key> = HashSet::new();
    let mut order: VecDeque<Key> = VecDeque::new();
    let (mut computed, mut copied) = (0u64, 0u64);
    for id in shard.ids(spec.len()) {
        let Some((values, sc)) = spec.point(id) else {
            continue;
        };
        if spec.params(&values, sc).is_err() {
            continue;
        }
        let Some(key) = reads.key(&values, sc) else {
            computed += 1;
            continue;
        };
        if seen.contains(&key) {
            copied += 1;
            continue;
        }
        computed += 1;
        if seen.len() >= CAPACITY {
            if let Some(old) = order.pop_front() {
                seen.remove(&old);
            }
        }
        order.push_back(key.clone());
        seen.insert(key);
    }
    Some((computed, copied))
}
