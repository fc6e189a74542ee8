//! How a sweep run reports: the [`Reporter`] trait the library calls (the start, progress
//! after each batch, notes, warnings, the end) and what it hands over. The library prints
//! nothing itself: the CLI's reporter writes to stderr, a test's may stop the run.

use std::ops::ControlFlow;

/// What a run is about to do, for the reporter.
#[derive(Debug, Clone)]
pub struct Started {
    pub backend: String,
    /// Why auto chose it, if it says something (" (auto: no hardware GPU adapter found)").
    pub why: String,
    pub threads: usize,
    /// Variants in this shard.
    pub total: u64,
    /// Rows already done (resumed).
    pub done: u64,
    /// A torn tail dropped from the journal, in words.
    pub dropped: Option<String>,
}

/// Memory the run holds, for tests and curious readers: bounded, whatever the sweep size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Held {
    /// Rows (of the current batch) in memory.
    pub batch_rows: usize,
    /// The most a batch holds.
    pub batch_capacity: usize,
    /// Results in the dedupe cache.
    pub dedupe_entries: usize,
}

/// After each batch.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    pub done: u64,
    pub total: u64,
    /// Variants run by this process (not resumed).
    pub fresh: u64,
    pub elapsed_s: f64,
    pub held: Held,
}

/// Where a run's progress, notes and warnings go. Returning `Break` from `progress`
/// stops the run after the batch just written (the folder can be resumed).
pub trait Reporter {
    fn started(&mut self, _s: &Started) {}
    fn progress(&mut self, _p: &Progress) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
    /// Something the user may like to know (printed unless quiet).
    fn note(&mut self, _msg: &str) {}
    /// Something the user must know (always printed).
    fn warning(&mut self, _msg: &str) {}
    fn finished(&mut self) {}
}

/// Reports nothing.
pub struct Silent;
impl Reporter for Silent {}
