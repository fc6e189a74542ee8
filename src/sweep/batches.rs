//! The batch loop of a run: the shard's ids from where the journal ends, in batches, kept
//! up to the engine's depth in flight through [`super::pipeline`] (the device steps the
//! oldest batch while the host prepares the next ones), each finished batch's results
//! shared through the dedupe cache and appended to the journal as one record, progress
//! reported after each. One batch of rows is in memory at a time.

use crate::io::cpu_time::process_cpu_seconds;
use std::collections::{HashMap, HashSet, VecDeque};
use std::time::Instant;

use super::dedupe::{self, Cache, Key, Reads};
use super::engine::Engine;
use super::journal::batch_meta;
use super::pipeline::{self, Recent, Stage};
use super::progress::{Held, Progress, Reporter};
use super::results::rows::push_result;
use super::results::summary::{AcceleratorCounts, RunInfo};
use super::shard::Shard;
use super::spec::SweepSpec;
use crate::error::Error;
use crate::integrate::Precision;
use crate::io::journal::JournalWriter;
use crate::simulate::Prepared;

/// Variants per batch and worker thread.
const BATCH_PER_THREAD: usize = 64;

/// What the batch loop works through.
pub struct Batches<'a> {
    pub spec: &'a SweepSpec,
    pub shard: Shard,
    /// Rows the journal holds already, and the shard's variant count.
    pub done: u64,
    pub total: u64,
    pub threads: usize,
    /// Share identical computations (`--no-dedupe` turns it off).
    pub dedupe: bool,
    /// The variant the accelerator's batch size is chosen for.
    pub sample: Option<&'a Prepared>,
    /// The CPU kernel's lane scalar.
    pub precision: Precision,
}

/// What this process's batches ran.
pub struct Ran {
    /// Variants run (not resumed), and the steps of those integrated successfully.
    pub fresh: u64,
    pub steps: f64,
    /// Where the variants of an accelerated run were integrated (`None` on the CPU).
    pub counts: Option<AcceleratorCounts>,
    pub wall_s: f64,
    /// CPU time of the batches (see [`RunInfo::cpu_s`]).
    pub cpu_s: Option<f64>,
}

impl Ran {
    /// The run's information for `summary.json`.
    pub fn info(&self, backend: String, threads: usize) -> RunInfo {
        let per_s = |x: f64| {
            if self.fresh > 0 {
                x / self.wall_s.max(1e-9)
            } else {
                0.0
            }
        };
        RunInfo {
            backend,
            threads,
            wall_s: self.wall_s,
            variants_per_s: per_s(self.fresh as f64),
            variant_steps_per_s: per_s(self.steps),
            cpu_s: self.cpu_s,
            estimated_cpu_s: None,
            accelerator: self.counts,
        }
    }
}

/// The batches in flight and what they share: the dedupe cache, the keys computed by
/// batches not finished yet, and the results of the batches finished most recently.
struct InFlight {
    reads: Reads,
    cache: Cache,
    counts: AcceleratorCounts,
    accelerated: bool,
    depth: usize,
    recent: Recent,
    keys: HashMap<Key, u64>,
    stages: VecDeque<(u64, Stage)>,
    seq: u64,
    precision: Precision,
}

/// A batch written: its rows and what it integrated.
struct Written {
    rows: usize,
    computed: u64,
    copied: u64,
    steps: f64,
}

impl InFlight {
    /// Prepares batch `ids` (ending at shard position `end`) and submits its accelerator
    /// share.
    fn prepare(
        &mut self,
        spec: &SweepSpec,
        ids: Vec<u64>,
        end: u64,
        engine: &mut Engine,
        rep: &mut dyn Reporter,
    ) {
        let mut stage = pipeline::prepare(
            spec,
            ids,
            &self.reads,
            &self.cache,
            &self.keys,
            engine,
            self.accelerated.then_some(&mut self.counts),
            rep,
        );
        stage.precision = self.precision;
        for key in stage.computed_keys() {
            self.keys.insert(key.clone(), self.seq);
        }
        self.stages.push_back((end, stage));
        self.seq += 1;
    }

    /// Finishes `stage`, shares its computed results with later batches and writes its
    /// rows into `text`.
    fn finish(
        &mut self,
        spec: &SweepSpec,
        stage: Stage,
        engine: &mut Engine,
        text: &mut String,
        rep: &mut dyn Reporter,
    ) -> Written {
        let ids = stage.ids.clone();
        let points = stage.points.clone();
        let keys = stage.keys.clone();
        let computes: Vec<bool> = {
            let set: HashSet<&Key> = stage.computed_keys().collect();
            keys.iter()
                .map(|k| k.as_ref().is_some_and(|k| set.contains(k)))
                .collect()
        };
        let ev = pipeline::finish(stage, engine, &self.recent, &mut self.counts, rep);
        let mut finished = HashMap::new();
        let mut seen = HashSet::new();
        for ((&c, r), key) in computes.iter().zip(&ev.results).zip(&keys) {
            if let (true, Some(key)) = (c, key) {
                // The first occurrence of a computed key is the computation.
                if !seen.insert(key.clone()) {
                    continue;
                }
                self.keys.remove(key);
                if let Ok(m) = r {
                    self.cache.insert(key.clone(), m);
                    if self.depth > 1 {
                        finished.insert(key.clone(), m.clone());
                    }
                }
            }
        }
        if self.depth > 1 {
            self.recent.push(finished, self.depth);
        }
        text.clear();
        let set = spec.metric_set();
        for ((&id, pt), r) in ids.iter().zip(&points).zip(&ev.results) {
            let (vals, sc) = pt.clone().unwrap_or((Vec::new(), spec.scenarios[0]));
            let r = r.as_ref().map_err(|e| e as &dyn std::fmt::Display);
            push_result(text, &spec.identity.sha256, set, id, &vals, sc, r);
        }
        Written {
            rows: ev.results.len(),
            computed: ev.computed,
            copied: ev.copied,
            steps: ev.steps,
        }
    }
}

/// Runs the batches from `b.done` to `b.total` on `engine` (which falls back to the CPU
/// for good when an accelerator fails), appending each to `journal`. A reporter that
/// breaks stops the run after the batch just written (`Error::Stopped`).
pub fn run(
    b: &Batches<'_>,
    engine: &mut Engine,
    mut journal: JournalWriter,
    rep: &mut dyn Reporter,
) -> Result<Ran, Error> {
    let start = Instant::now();
    let cpu_start = process_cpu_seconds();
    let cpu_batch = (b.threads * BATCH_PER_THREAD).max(BATCH_PER_THREAD);
    let (batch, depth, accelerated) = match &*engine {
        Engine::Accelerated(a) => (
            a.batch_variants(b.sample).unwrap_or(cpu_batch).max(1),
            a.depth().max(1),
            true,
        ),
        Engine::Cpu => (cpu_batch, 1, false),
    };
    let mut fl = InFlight {
        reads: Reads::new(b.spec),
        cache: Cache::new(if b.dedupe { dedupe::CAPACITY } else { 0 }),
        counts: AcceleratorCounts::default(),
        accelerated,
        depth,
        recent: Recent::default(),
        keys: HashMap::new(),
        stages: VecDeque::new(),
        seq: 0,
        precision: b.precision,
    };
    let (total, mut done) = (b.total, b.done);
    let mut next = done;
    let mut noted = false;
    let (mut fresh, mut steps) = (0u64, 0.0f64);
    let mut text = String::new();
    while done < total {
        // Fill the pipeline: the device steps the oldest batch while the host prepares
        // the next ones.
        while next < total && fl.stages.len() < depth {
            let end = (next + batch as u64).min(total);
            let ids: Vec<u64> = (next..end).map(|i| b.shard.id(i)).collect();
            fl.prepare(b.spec, ids, end, engine, rep);
            next = end;
            if !noted {
                noted = true;
                if let Engine::Accelerated(a) = &*engine {
                    for note in a.notes() {
                        rep.note(&format!("gpu: {note}"));
                    }
                }
            }
        }
        let Some((end, stage)) = fl.stages.pop_front() else {
            break;
        };
        let w = fl.finish(b.spec, stage, engine, &mut text, rep);
        steps += w.steps;
        journal.append(&batch_meta(w.rows, w.computed, w.copied), text.as_bytes())?;
        done = end;
        fresh += w.rows as u64;
        let p = Progress {
            done,
            total,
            fresh,
            elapsed_s: start.elapsed().as_secs_f64(),
            held: Held {
                batch_rows: w.rows,
                batch_capacity: batch,
                dedupe_entries: fl.cache.len(),
            },
        };
        if rep.progress(&p).is_break() {
            journal.sync()?;
            rep.finished();
            return Err(Error::Stopped(format!(
                "the sweep was stopped after {done} of {total} variants; continue with --resume"
            )));
        }
    }
    journal.sync()?;
    drop(journal);
    rep.finished();
    let counts = fl.counts;
    if accelerated && counts.on_cpu() > 0 {
        rep.note(&format!(
            "gpu: {} variants integrated on the GPU, {} on the CPU ({} beyond the GPU's bounds, {} reversal-stack overflows, {} A95 beyond the top-k, {} non-finite, {} after a GPU failure, {} trips)",
            counts.accelerated,
            counts.on_cpu(),
            counts.cpu_refused,
            counts.cpu_fatigue_stack,
            counts.cpu_a95,
            counts.cpu_non_finite,
            counts.cpu_after_failure,
            counts.cpu_trips
        ));
    }
    Ok(Ran {
        fresh,
        steps,
        counts: accelerated.then_some(counts),
        wall_s: start.elapsed().as_secs_f64(),
        cpu_s: cpu_start.and_then(|a| Some(process_cpu_seconds()? - a)),
    })
}
