//! Budgets for the work a command starts without `--yes`, and for the memory a command
//! sized by a user's number may allocate. Valid parameters can still ask for hours
//! (`hoistway.segments = 100`: seconds to prepare one model and tens of minutes to
//! integrate it; a grid of 1e8 variants): `simulate` and `sweep` estimate the cost first
//! and refuse, with exit code 2, anything over these budgets, saying what to change.
//! Two cost models, both one-core CPU time: bounds for the one-model and one-run budgets
//! (the kernel as first measured, conservative today, so a run is refused before it is
//! long), and typical costs measured on the project's 2-core dev box (AMD EPYC, KVM) for
//! a sweep's total, which is within 2x of what the sweeps in `sweeps/` take.
//!
//! - preparing one model (modes and complex modes, growing steeply with the DOF count
//!   N = 4n + 6): at most [`PREPARE_BUDGET_S`];
//! - integrating one variant (integrated steps x per-step cost of its slots and outputs):
//!   at most [`RUN_BUDGET_S`];
//! - a whole sweep (or shard): at most [`SWEEP_BUDGET_S`] of CPU time in all, and at most
//!   [`MAX_WITHOUT_YES`] variants in the design;
//! - memory: an allocation sized by a user's number (`bench --variants`) at most
//!   [`memory_budget`] (half the machine's memory); `--yes` does not pass it.
//!
//! The estimate of a whole sweep from these costs is `sweep::estimate`'s.

use crate::error::{Error, SimError};
use crate::params::Params;
use crate::simulate::Prepared;

/// More variants than this need `--yes`.
pub const MAX_WITHOUT_YES: u64 = 100_000_000;
/// One model's preparation, s.
pub const PREPARE_BUDGET_S: f64 = 10.0;
/// One variant's integration, s.
pub const RUN_BUDGET_S: f64 = 60.0;
/// A whole sweep or shard, CPU-seconds (10 CPU-hours).
pub const SWEEP_BUDGET_S: f64 = 36_000.0;

/// Bounds of one model's preparation and one run's integration, for the one-run
/// budgets: the kernel as first measured (Intel Xeon KVM box), conservative by 3-20x on
/// the code and machine of today, so a budget refuses a run before it is long.
/// Preparation of the paper model (n = 5, 26 DOFs), s.
const PREPARE_S_N5: f64 = 1.5e-3;
/// Growth of the preparation with the DOF count (fitted to 1.5 ms at n = 5, 0.5 s at
/// n = 30 and 1.5 s at n = 40).
const PREPARE_EXPONENT: f64 = 3.73;
/// Per-step cost: fixed part and part per slot x output, s.
const STEP_S: f64 = 0.5e-6;
const STEP_S_PER_SLOT_OUTPUT: f64 = 0.7e-9;
/// What a sweep's total is estimated with: typical costs measured on the AMD EPYC 2-core
/// KVM box (one core). Preparation: 0.26 ms, 45 ms, 0.37 s and 1.8 s at n = 5, 20, 40
/// and 80.
const TYPICAL_PREPARE_S_N5: f64 = 0.3e-3;
const TYPICAL_PREPARE_EXPONENT: f64 = 3.5;
/// Integration per step with its metrics: 51 ns, 0.46, 0.93, 1.7, 4.1 and 7.5 us at
/// n = 5, 20, 30, 40, 60 and 80 (slots x outputs from 550 to 200 000; the fixed part
/// includes what a combined scenario adds).
const TYPICAL_STEP_S: f64 = 40e-9;
const TYPICAL_STEP_S_PER_SLOT_OUTPUT: f64 = 41e-12;

/// The bound of one model's preparation with `segments` per rope, s.
pub fn prepare_seconds(segments: u64) -> f64 {
    let dofs = 4.0 * segments as f64 + 6.0;
    PREPARE_S_N5 * (dofs / 26.0).powf(PREPARE_EXPONENT)
}

/// The bound of a prepared variant's integration, s.
pub fn run_seconds(p: &Prepared) -> f64 {
    let l = p.reduced.layout();
    p.grid.steps as f64 * (STEP_S + STEP_S_PER_SLOT_OUTPUT * (l.slots * l.outputs) as f64)
}

/// The typical preparation of one model with `segments` per rope, s.
pub fn typical_prepare_seconds(segments: u64) -> f64 {
    let dofs = 4.0 * segments as f64 + 6.0;
    TYPICAL_PREPARE_S_N5 * (dofs / 26.0).powf(TYPICAL_PREPARE_EXPONENT)
}

/// The typical integration of a prepared variant, s.
pub fn typical_run_seconds(p: &Prepared) -> f64 {
    let l = p.reduced.layout();
    p.grid.integrated() as f64
        * (TYPICAL_STEP_S + TYPICAL_STEP_S_PER_SLOT_OUTPUT * (l.slots * l.outputs) as f64)
}

/// Human duration.
pub fn show_seconds(s: f64) -> String {
    if s < 1.0 {
        format!("{:.0} ms", s * 1e3)
    } else if s < 120.0 {
        format!("{s:.1} s")
    } else if s < 7200.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

/// Human bytes.
pub fn show_bytes(b: f64) -> String {
    if b < 1e6 {
        format!("{:.0} kB", b / 1e3)
    } else if b < 1e9 {
        format!("{:.0} MB", b / 1e6)
    } else {
        format!("{:.1} GB", b / 1e9)
    }
}

/// The environment variable that sets [`memory_budget`] in bytes (a shared node's share).
pub const MEMORY_BUDGET_VAR: &str = "ELEVIB_MEMORY_BUDGET";

/// The memory an allocation sized by a user's number may take: [`MEMORY_BUDGET_VAR`]
/// when set to a number of bytes, else half the machine's physical memory (`MemTotal`),
/// or 4 GB where that cannot be read.
pub fn memory_budget() -> u64 {
    if let Some(b) = std::env::var(MEMORY_BUDGET_VAR)
        .ok()
        .and_then(|v| v.trim().parse::<u64>().ok())
    {
        return b;
    }
    let total = std::fs::read_to_string("/proc/meminfo").ok().and_then(|t| {
        t.lines()
            .find_map(|l| l.strip_prefix("MemTotal:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
    });
    total.map_or(4_000_000_000, |kb| kb.saturating_mul(1024) / 2)
}

/// Refuses `count` items of `bytes_each` beyond [`memory_budget`]: `what` names the
/// number (`bench --variants 100000000`), `advice` what to do instead.
pub fn check_memory(what: &str, count: u64, bytes_each: u64, advice: &str) -> Result<(), Error> {
    let need = count.saturating_mul(bytes_each);
    let budget = memory_budget();
    if need > budget {
        return Err(SimError::OverMemory {
            what: what.to_string(),
            needed: show_bytes(need as f64),
            budget: show_bytes(budget as f64),
            advice: format!(
                "{advice} (at most about {} fit)",
                budget / bytes_each.max(1)
            ),
        }
        .into());
    }
    Ok(())
}

/// What to change when preparing a model is over its budget.
pub fn prepare_advice() -> String {
    format!(
        "lower hoistway.segments (the paper uses 5; 40 takes about {})",
        show_seconds(prepare_seconds(40))
    )
}

/// What to change when integrating a variant is over its budget.
pub const RUN_ADVICE: &str = "set sim.f_cut (e.g. 60 Hz: faster modes are kept statically, which lengthens the auto step), lower hoistway.segments, or shorten sim.duration";

/// Refuses a model whose preparation is over budget (before preparing it).
pub fn check_prepare(p: &Params) -> Result<(), Error> {
    let n = u64::from(p.hoistway.segments);
    let est = prepare_seconds(n);
    if est > PREPARE_BUDGET_S {
        return Err(SimError::OverBudget {
            what: format!(
                "preparing one model with hoistway.segments = {n} ({} DOFs)",
                4 * n + 6
            ),
            estimate: show_seconds(est),
            budget: show_seconds(PREPARE_BUDGET_S),
            advice: prepare_advice(),
        }
        .into());
    }
    Ok(())
}

/// Refuses a prepared run whose integration is over budget.
pub fn check_run(p: &Prepared) -> Result<(), Error> {
    let est = run_seconds(p);
    if est > RUN_BUDGET_S {
        let l = p.reduced.layout();
        return Err(SimError::OverBudget {
            what: format!(
                "integrating one run ({} steps of {:.3e} s, {} modal slots x {} outputs)",
                p.grid.steps, p.grid.dt, l.slots, l.outputs
            ),
            estimate: show_seconds(est),
            budget: show_seconds(RUN_BUDGET_S),
            advice: RUN_ADVICE.into(),
        }
        .into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimates_grow_with_the_segment_count_and_refuse_100_segments() {
        assert!((prepare_seconds(5) - PREPARE_S_N5).abs() < 1e-12);
        assert!(prepare_seconds(40) > 1.0 && prepare_seconds(40) < 3.0);
        let mut p = Params::paper();
        assert!(check_prepare(&p).is_ok());
        p.hoistway.segments = 100;
        let e = check_prepare(&p).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        let msg = e.to_string();
        assert!(
            msg.contains("hoistway.segments = 100") && msg.contains("--yes"),
            "{msg}"
        );
    }

    #[test]
    fn the_paper_run_is_well_inside_the_run_budget() {
        let p = crate::simulate::with_scenario(
            &Params::paper(),
            Some(crate::excitation::Scenario::Eccentric),
        );
        let prep = Prepared::new(&p).unwrap();
        let s = run_seconds(&prep);
        assert!(s > 1e-3 && s < 1.0, "{s}");
        check_run(&prep).unwrap();
    }
}
