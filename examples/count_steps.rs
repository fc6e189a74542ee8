//! The driver of `scripts/count.sh`: a fixed batch of the `elevib bench` model, run in
//! phases that callgrind counts one by one (`--toggle-collect='*count_phase_*'`), so the
//! instructions per variant-step are a property of the code, not of the host.
//!
//! `count_steps N [f64|f32]` (the CPU kernel's lane scalar, f64 by default) prepares the first variants of the bench batch with N segments (20 at
//! n = 5, fewer at larger n; dt = 1 ms at n = 5 as `elevib bench`, the default auto step
//! otherwise, settle 0 so every step computes every output), each at two step counts
//! (`SHORT` and `LONG`, both whole chunks of the kernel). Then, on one thread, each phase
//! runs at both step counts in a function of its own:
//!
//! - `integrate`: `integrate::run` with an observer that only keeps the outputs alive (the
//!   outputs the metrics read: no frame acceleration);
//! - `metrics`: `integrate::run` observed by the metrics accumulator (set up per variant,
//!   not finished);
//! - `end_to_end`: `backend::cpu::run_all` on a one-thread pool (preparation, each
//!   distinct model decomposed once, integration and metrics, as a sweep runs a batch).
//!
//! The difference between a phase's two counts over the variant-steps between them is its
//! cost per variant-step (what a phase pays once per variant cancels); `end_to_end`'s
//! fixed part (its count less the per-step cost) is the preparation and set-up of the
//! batch. The driver prints the batch; `scripts/count.sh` reads the counts.

use elevib::backend::cpu;
use elevib::bench::{batch, BenchSpec};
use elevib::error::VariantError;
use elevib::excitation::INPUTS;
use elevib::integrate::{self, Kernel, Observer, Precision, Scratch};
use elevib::params::Params;
use elevib::simulate::Prepared;

/// Step counts of the two runs: multiples of the kernel's 48-step chunk.
const SHORT: u64 = 480;
const LONG: u64 = 960;

/// Keeps the outputs alive, reads no frame acceleration (as the metrics).
struct Sink;

impl Observer for Sink {
    fn needs_frame(&self) -> bool {
        false
    }

    #[inline(always)]
    fn observe(&mut self, _step: u64, _t: f64, y: &[f64], _u: &[f64; INPUTS]) {
        std::hint::black_box(y);
    }
}

/// The lane scalar of every phase (the driver's second argument).
static PRECISION: std::sync::OnceLock<Precision> = std::sync::OnceLock::new();

fn precision() -> Precision {
    PRECISION.get().copied().unwrap_or_default()
}

fn integrate_all(prepared: &[Prepared]) {
    let mut scratch = Scratch::default();
    for p in prepared {
        let _ = integrate::run_precision(
            Kernel::best(),
            precision(),
            &p.packed,
            &mut scratch,
            &mut Sink,
        );
    }
}

/// The integration observed by the metrics accumulator, without its finish (the
/// spectrum, the fatigue folds: once per variant, and not linear in the steps at the
/// few steps counted here).
fn metrics_all(prepared: &[Prepared]) {
    let mut scratch = Scratch::default();
    for p in prepared {
        let mut acc = p.accumulator();
        let _ = integrate::run_precision(
            Kernel::best(),
            precision(),
            &p.packed,
            &mut scratch,
            &mut acc,
        );
        std::hint::black_box(&acc);
    }
}

fn end_to_end(params: &[Params]) {
    let batch: Vec<_> = params.iter().map(|p| Ok(*p)).collect();
    std::hint::black_box(cpu::run_all_in(&batch, precision()));
}

#[inline(never)]
fn count_phase_prepare(p: &[Params]) -> Vec<Result<Prepared, VariantError>> {
    cpu::prepare_all(&p.iter().map(|p| Ok(*p)).collect::<Vec<_>>())
}

// One function per phase and step count (their distinct constants keep the linker from
// folding the identical bodies into one symbol).
#[inline(never)]
fn count_phase_integrate_short(p: &[Prepared]) {
    std::hint::black_box(1);
    integrate_all(p)
}
#[inline(never)]
fn count_phase_integrate_long(p: &[Prepared]) {
    std::hint::black_box(2);
    integrate_all(p)
}
#[inline(never)]
fn count_phase_metrics_short(p: &[Prepared]) {
    std::hint::black_box(3);
    metrics_all(p)
}
#[inline(never)]
fn count_phase_metrics_long(p: &[Prepared]) {
    std::hint::black_box(4);
    metrics_all(p)
}
#[inline(never)]
fn count_phase_end_to_end_short(p: &[Params]) {
    std::hint::black_box(5);
    end_to_end(p)
}
#[inline(never)]
fn count_phase_end_to_end_long(p: &[Params]) {
    std::hint::black_box(6);
    end_to_end(p)
}

/// The batch's parameters at `steps` steps of `dt` from a window opening at t = 0.
fn at_steps(base: &[Params], dt: f64, steps: u64) -> Vec<Params> {
    base.iter()
        .map(|p| {
            let mut q = *p;
            q.sim.dt = Some(dt);
            q.sim.duration = steps as f64 * dt;
            q.sim.settle = 0.0;
            q
        })
        .collect()
}

fn main() {
    let n: u32 = match std::env::args().nth(1).map(|s| s.parse()) {
        Some(Ok(n)) => n,
        _ => {
            eprintln!("usage: count_steps N [f64|f32] (segments per rope: 5, 20, 40)");
            std::process::exit(2);
        }
    };
    let arg = std::env::args().nth(2);
    let Some(precision) = Precision::parse(arg.as_deref().unwrap_or("f64")) else {
        eprintln!("count_steps: the precision is f64 or f32");
        std::process::exit(2);
    };
    let _ = PRECISION.set(precision);
    // The bench's first 20 variants (20 distinct models) at n = 5; one at larger n, whose
    // preparation dominates the time under callgrind.
    let variants = if n == 5 { 20 } else { 1 };
    let spec = BenchSpec {
        variants,
        segments: n,
        dt: (n == 5).then_some(1e-3),
        ..BenchSpec::default()
    };
    let base: Vec<Params> = match batch(&spec).into_iter().collect() {
        Ok(b) => b,
        Err(e) => {
            eprintln!("count_steps: {e}");
            std::process::exit(1);
        }
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a one-thread pool");
    pool.install(|| {
        // Each distinct model decomposed once; the step the bench takes
        // (the auto step at n != 5), then fixed for both step counts.
        let prepared: Vec<Prepared> = count_phase_prepare(&base)
            .into_iter()
            .map(|p| p.unwrap_or_else(|e| panic!("count_steps: {e}")))
            .collect();
        let dt = prepared[0].grid.dt;
        let at = |steps: u64| -> Vec<Prepared> {
            at_steps(&base, dt, steps)
                .iter()
                .zip(&prepared)
                .map(|(q, p)| {
                    Prepared::from_reduced(q, p.reduced.clone())
                        .unwrap_or_else(|e| panic!("count_steps: {e}"))
                })
                .collect()
        };
        let (short, long) = (at(SHORT), at(LONG));
        let p = &short[0];
        println!(
            "count_steps: n = {n}, {}, {variants} variants, {} slots, {} outputs, dt {:.4e} s, {SHORT} and {LONG} steps",
            precision.name(),
            p.reduced.slots(),
            p.reduced.outputs(),
            dt
        );
        // Once uncounted: what runs once per process (the FFT planner's tables) is no
        // cost of either step count.
        metrics_all(&short[..1]);
        count_phase_integrate_short(&short);
        count_phase_integrate_long(&long);
        count_phase_metrics_short(&short);
        count_phase_metrics_long(&long);
        if n == 5 {
            count_phase_end_to_end_short(&at_steps(&base, dt, SHORT));
            count_phase_end_to_end_long(&at_steps(&base, dt, LONG));
        }
    });
}
