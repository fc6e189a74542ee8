//! Budgets for the work a command starts without `--yes`. Valid parameters can still ask
//! for hours (`hoistway.segments = 100`: ~40 s to prepare one model and tens of minutes
//! to integrate it; a grid of 1e8 variants): `simulate` and `sweep` estimate the cost
//! first and refuse, with exit code 2, anything over these budgets, saying what to
//! change. The estimates are one-core CPU time on the project's 2-core dev box (Intel
//! Xeon, KVM), from measured preparation and step costs; a faster machine only makes
//! them conservative.
//!
//! - preparing one model (modes and complex modes, O(N^3.7) in the DOF count N = 4n + 6):
//!   at most [`PREPARE_BUDGET_S`];
//! - integrating one variant (steps x per-step cost of its slots x outputs): at most
//!   [`RUN_BUDGET_S`];
//! - a whole sweep (or shard): at most [`SWEEP_BUDGET_S`] of CPU time in all, and at most
//!   [`MAX_WITHOUT_YES`] variants in the design.

use crate::error::{Error, SimError};
use crate::params::Params;
use crate::simulate::Prepared;
use crate::sweep::shard::Shard;
use crate::sweep::spec::SweepSpec;

/// More variants than this need `--yes`.
pub const MAX_WITHOUT_YES: u64 = 100_000_000;
/// One model's preparation, s.
pub const PREPARE_BUDGET_S: f64 = 10.0;
/// One variant's integration, s.
pub const RUN_BUDGET_S: f64 = 60.0;
/// A whole sweep or shard, CPU-seconds (10 CPU-hours).
pub const SWEEP_BUDGET_S: f64 = 36_000.0;

/// Preparation of the paper model (n = 5, 26 DOFs), s.
const PREPARE_S_N5: f64 = 1.5e-3;
/// Growth of the preparation with the DOF count (fitted to 1.5 ms at n = 5, 0.5 s at
/// n = 30 and 1.5 s at n = 40).
const PREPARE_EXPONENT: f64 = 3.73;
/// Per-step cost: fixed part and part per slot x output, s.
const STEP_S: f64 = 0.5e-6;
const STEP_S_PER_SLOT_OUTPUT: f64 = 0.7e-9;

/// Estimated preparation of one model with `segments` per rope, s.
pub fn prepare_seconds(segments: u64) -> f64 {
    let dofs = 4.0 * segments as f64 + 6.0;
    PREPARE_S_N5 * (dofs / 26.0).powf(PREPARE_EXPONENT)
}

/// Estimated integration of a prepared variant, s.
pub fn run_seconds(p: &Prepared) -> f64 {
    let l = p.reduced.layout();
    p.grid.steps as f64 * (STEP_S + STEP_S_PER_SLOT_OUTPUT * (l.slots * l.outputs) as f64)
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

fn prepare_advice() -> String {
    format!(
        "lower hoistway.segments (the paper uses 5; 40 takes about {})",
        show_seconds(prepare_seconds(40))
    )
}

const RUN_ADVICE: &str = "set sim.f_cut (e.g. 60 Hz: faster modes are kept statically, which lengthens the auto step), lower hoistway.segments, or shorten sim.duration";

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

/// What a sweep (or shard) is estimated to cost.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepEstimate {
    pub variants: u64,
    /// The largest `hoistway.segments` of the design.
    pub max_segments: u64,
    pub prepare_s: f64,
    /// The largest integration estimate among the probed variants.
    pub run_s: f64,
    pub total_s: f64,
}

/// The largest segment count any variant of the sweep has.
fn max_segments(spec: &SweepSpec) -> u64 {
    let base = u64::from(spec.base.hoistway.segments);
    spec.design
        .axes()
        .iter()
        .find(|a| a.key == "hoistway.segments")
        .map_or(base, |a| a.values.span()[1] as u64)
}

/// Estimates a sweep's cost: preparation from the largest segment count, integration
/// from preparing the first, middle and last variant of the shard (only the first when
/// one preparation is slow); every variant counted as a model of its own.
pub fn estimate_sweep(spec: &SweepSpec, shard: Option<Shard>) -> SweepEstimate {
    let shard = Shard::of(shard);
    let variants = shard.len(spec.len());
    let max_segments = max_segments(spec);
    let prepare_s = prepare_seconds(max_segments);
    let mut run_s: f64 = 0.0;
    if variants > 0 && prepare_s <= PREPARE_BUDGET_S {
        let picks: &[u64] = if prepare_s < 0.1 {
            &[0, variants / 2, variants - 1]
        } else {
            &[0]
        };
        for &i in picks {
            let Some((vals, sc)) = spec.point(shard.id(i)) else {
                continue;
            };
            let Ok(p) = spec.params(&vals, sc) else {
                continue;
            };
            if let Ok(prep) = Prepared::new(&p) {
                run_s = run_s.max(run_seconds(&prep));
            }
        }
    }
    SweepEstimate {
        variants,
        max_segments,
        prepare_s,
        run_s,
        total_s: variants as f64 * (prepare_s + run_s),
    }
}

/// Refuses a sweep of more than [`MAX_WITHOUT_YES`] variants (without `--yes`).
pub fn check_sweep_size(total: u64) -> Result<(), Error> {
    if total > MAX_WITHOUT_YES {
        return Err(Error::Usage(format!(
            "the sweep has {total} variants (more than {MAX_WITHOUT_YES}); pass --yes to run it anyway"
        )));
    }
    Ok(())
}

/// Refuses a sweep over any budget (without `--yes`).
pub fn check_sweep(spec: &SweepSpec, shard: Option<Shard>) -> Result<SweepEstimate, Error> {
    let e = estimate_sweep(spec, shard);
    if e.prepare_s > PREPARE_BUDGET_S {
        return Err(SimError::OverBudget {
            what: format!(
                "preparing one model with hoistway.segments = {} ({} DOFs)",
                e.max_segments,
                4 * e.max_segments + 6
            ),
            estimate: show_seconds(e.prepare_s),
            budget: show_seconds(PREPARE_BUDGET_S),
            advice: prepare_advice(),
        }
        .into());
    }
    if e.run_s > RUN_BUDGET_S {
        return Err(SimError::OverBudget {
            what: "integrating one variant".into(),
            estimate: show_seconds(e.run_s),
            budget: show_seconds(RUN_BUDGET_S),
            advice: RUN_ADVICE.into(),
        }
        .into());
    }
    if e.total_s > SWEEP_BUDGET_S {
        return Err(SimError::OverBudget {
            what: format!(
                "the sweep ({} variants x {} each)",
                e.variants,
                show_seconds(e.prepare_s + e.run_s)
            ),
            estimate: format!("{} of CPU time", show_seconds(e.total_s)),
            budget: show_seconds(SWEEP_BUDGET_S),
            advice: "use fewer variants, shard it (--shard K/N: the budget is per shard), or set sim.f_cut / shorten sim.duration".into(),
        }
        .into());
    }
    Ok(e)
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
