//! One-core integration cost per step, as the fastest of many short repeats: the
//! `elevib bench` batch (paper model, n = 5, eccentric, dt = 1 ms, 10 s) cut to its first
//! 20 variants (20 distinct loads), prepared once, then integrated with every metric
//! (`Prepared::run_with`) on the calling thread, `reps` times. Prints ns per integrated
//! step: the minimum, the 10th percentile and the median over the repeats.
//!
//! Why the minimum: on a shared VM the neighbours slow single runs by up to 1.5x for
//! seconds at a time, so medians of long runs (what `elevib bench` prints) drift between
//! sittings. A repeat takes about 20 ms; the fastest of a hundred finds the quiet moments,
//! and alternating binaries (`for b in A B A B; do taskset -c 1 $b 100; done`) compares
//! them in the same conditions. Counts only the steps each run integrates (`Metrics::steps`;
//! a steady start skips those before the window). Uses only interfaces that predate the
//! issue-11 work, so the same file times commit 776cacf too.
//!
//! `cargo build --release --example integrate_min && taskset -c 1
//! target/release/examples/integrate_min 100` (`... 100 sink`: the integration alone, the
//! outputs handed to an observer that only keeps them alive).

use std::time::Instant;

use elevib::backend::cpu;
use elevib::bench::{batch, BenchSpec};
use elevib::excitation::INPUTS;
use elevib::integrate::{self, Observer, Scratch};
use elevib::metrics::Accumulator;

/// Keeps the outputs alive, nothing else.
struct Sink;

impl Observer for Sink {
    #[inline(always)]
    fn observe(&mut self, _step: u64, _t: f64, y: &[f64], _u: &[f64; INPUTS]) {
        std::hint::black_box(y);
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let reps: usize = args
        .next()
        .and_then(|s| s.parse().ok())
        .unwrap_or(100)
        .max(1);
    let bare = args.next().is_some_and(|s| s == "sink");
    let spec = BenchSpec {
        variants: 20,
        ..BenchSpec::default()
    };
    let mut prepared = Vec::new();
    for p in cpu::prepare_all(&batch(&spec)) {
        match p {
            Ok(p) => prepared.push(p),
            Err(e) => {
                eprintln!("integrate_min: a bench variant failed to prepare: {e}");
                std::process::exit(1);
            }
        }
    }
    let (mut acc, mut scratch) = (Accumulator::new(), Scratch::default());
    let mut steps = 0u64;
    let mut times = Vec::with_capacity(reps);
    for _ in 0..reps {
        let t = Instant::now();
        let mut n = 0;
        for p in &prepared {
            if bare {
                let _ = integrate::run(&p.packed, &mut scratch, &mut Sink);
            } else {
                n += p.run_with(&mut acc, &mut scratch).steps;
            }
        }
        times.push(t.elapsed().as_secs_f64());
        if !bare {
            steps = n;
        }
    }
    if bare {
        // The sink does not count; a run with metrics does (one repeat, not timed).
        steps = prepared
            .iter()
            .map(|p| p.run_with(&mut acc, &mut scratch).steps)
            .sum();
    }
    times.sort_by(f64::total_cmp);
    let per_step = |t: f64| t / steps.max(1) as f64 * 1e9;
    println!(
        "{} ns per step: min {:.1}, p10 {:.1}, median {:.1} ({} repeats of {} variant-steps; best {:.3e} variant-steps/s)",
        if bare { "integration alone" } else { "integration with metrics" },
        per_step(times[0]),
        per_step(times[reps / 10]),
        per_step(times[reps / 2]),
        reps,
        steps,
        steps as f64 / times[0],
    );
}
