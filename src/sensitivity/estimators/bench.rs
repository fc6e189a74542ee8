//! Timing of the given-data estimators (RBD-FAST, delta, PAWN, HDMR, RSA) on a synthetic
//! sample of the size the analysis of a large sweep has: uniform factors, an output
//! that depends on all of them, and the given number of bootstrap resamples.

use std::time::Instant;

use super::{delta, hdmr, pawn, rbd_fast, rsa, Bootstrap, Inputs};
use crate::sweep::design::{hash, SplitMix64};

/// A reproducible sample: `rows x factors` uniform inputs and the output
/// `sum_i (i + 1) x_i^2 + x_0 x_1` (each factor matters, none alone).
pub fn synthetic(rows: usize, factors: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = SplitMix64(hash(&[seed, rows as u64, factors as u64]));
    let x: Vec<f64> = (0..rows * factors)
        .map(|_| (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
        .collect();
    let y = x
        .chunks_exact(factors)
        .map(|r| {
            let s: f64 = r
                .iter()
                .enumerate()
                .map(|(i, v)| (i + 1) as f64 * v * v)
                .sum();
            s + r[0] * r.get(1).copied().unwrap_or(0.0)
        })
        .collect();
    (x, y)
}

/// Seconds each given-data estimator takes on `rows x factors` with `resamples`
/// bootstrap resamples (all factors, one output), in the order RBD-FAST, delta, PAWN,
/// HDMR (first order), RSA (split at the output's median).
pub fn bench_given_data(rows: usize, factors: usize, resamples: usize) -> Vec<(String, f64)> {
    bench_given_data_cpu(rows, factors, resamples)
        .into_iter()
        .map(|t| (t.name, t.wall_s))
        .collect()
}

/// One estimator's time: wall clock, and the CPU time of the whole process over it.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatorTime {
    pub name: String,
    pub wall_s: f64,
    /// User + system seconds of every thread (Linux; `None` elsewhere). On a shared
    /// machine the wall clock counts the other processes' turns too; the CPU time does
    /// not, and with every thread busy it bounds the wall time on an idle machine.
    pub cpu_s: Option<f64>,
}

/// User + system CPU seconds of this process so far, from `/proc/self/stat` (clock ticks
/// of 1/100 s, Linux's USER_HZ on every architecture it runs on).
fn process_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The command name may hold spaces; the fields after its closing parenthesis don't.
    let rest = &stat[stat.rfind(')')? + 1..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    // utime and stime are fields 14 and 15 of the line, 12 and 13 after the name.
    let utime: f64 = fields.get(11)?.parse().ok()?;
    let stime: f64 = fields.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

/// [`bench_given_data`] with the CPU time of each estimator.
pub fn bench_given_data_cpu(rows: usize, factors: usize, resamples: usize) -> Vec<EstimatorTime> {
    let (x, y) = synthetic(rows, factors, 1);
    let Ok(inputs) = Inputs::new("bench", &x, factors) else {
        return Vec::new();
    };
    let boot = Bootstrap {
        resamples,
        confidence: 0.95,
        seed: 7,
    };
    let mut sorted = y.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted.get(rows / 2).copied().unwrap_or(0.0);
    let pass: Vec<bool> = y.iter().map(|&v| v <= median).collect();
    let mut out = Vec::new();
    let mut time = |name: &str, f: &dyn Fn() -> bool| {
        let cpu = process_cpu_s();
        let t = Instant::now();
        let ok = f();
        let wall_s = t.elapsed().as_secs_f64();
        out.push(EstimatorTime {
            name: if ok {
                name.to_string()
            } else {
                format!("{name} (failed)")
            },
            wall_s,
            cpu_s: cpu.zip(process_cpu_s()).map(|(a, b)| b - a),
        });
    };
    time("rbd-fast", &|| {
        rbd_fast::analyse(&inputs, &y, &rbd_fast::RbdOptions::default(), &boot).is_ok()
    });
    time("delta", &|| delta::analyse(&inputs, &y, &boot).is_ok());
    time("pawn", &|| {
        pawn::analyse(&inputs, &y, &pawn::PawnOptions::default(), &boot).is_ok()
    });
    time("hdmr", &|| {
        hdmr::analyse(&inputs, &y, &hdmr::HdmrOptions::default(), &boot).is_ok()
    });
    time("rsa", &|| {
        rsa::analyse(&inputs, &pass, &rsa::RsaOptions::default(), &boot).is_ok()
    });
    out
}
