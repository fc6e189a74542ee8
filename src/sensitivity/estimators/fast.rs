//! eFAST first and total orders (Saltelli, Tarantola & Chan 1999) from the search-curve
//! sample of [`crate::sweep::design::fast`], computed per curve as SALib's
//! `fast.analyze` does: the power spectrum of the block's outputs, `S1` the share of
//! variance at the first `M` harmonics of `omega_0`, `ST = 1 -` the share at the
//! frequencies below `omega_0 / 2` (those of the other factors).
//!
//! With several replicates (fresh phases each, Saltelli 1999's resampling) the index is
//! their mean and the interval a percentile bootstrap over the replicates. SALib instead
//! reports `z * sd` of the indices of half-size bootstrap draws of the rows of one curve;
//! a draw of rows breaks the curve's equal spacing, so that spread measures the
//! resampling, not the estimate, and it is not reproduced here. One replicate gives the
//! indices without an interval.

use rustfft::num_complex::Complex;
use rustfft::FftPlanner;

use super::resample::{percentile, unit_draws};
use super::{check_output, estimates, Bootstrap, EstimatorError, IndexTable, Term};
use crate::sweep::design::fast::FastPlan;

const METHOD: &str = "fast";

/// `(S1, ST)` of one curve's outputs, `omega` the frequency of the curve's factor.
pub fn curve_orders(
    y: &[f64],
    m: usize,
    omega: usize,
    planner: &mut FftPlanner<f64>,
) -> (f64, f64) {
    let n = y.len();
    let mut buf: Vec<Complex<f64>> = y.iter().map(|&v| Complex::new(v, 0.0)).collect();
    planner.plan_fft_forward(n).process(&mut buf);
    // Sp[k - 1] = |f_k / N|^2 for k = 1 .. ceil(N / 2) - 1, as SALib indexes it.
    let nf = n as f64;
    let sp = |k: usize| (buf[k] / nf).norm_sqr();
    let v = 2.0 * (1..n.div_ceil(2)).map(sp).sum::<f64>();
    let d1 = 2.0 * (1..=m).map(|p| sp(p * omega)).sum::<f64>();
    let dt = 2.0 * (1..=omega / 2).map(sp).sum::<f64>();
    (d1 / v, 1.0 - dt / v)
}

/// eFAST indices of one output over `plan`'s rows: terms are the factors, columns
/// `S1` and `ST`.
pub fn analyse(plan: &FastPlan, y: &[f64], boot: &Bootstrap) -> Result<IndexTable, EstimatorError> {
    analyse_curves(plan, y, None, boot)
}

/// [`analyse`] over the curves flagged in `usable` (`usable[r * D + i]`: the curve of
/// factor `i` in replicate `r`; `None`: all). A factor's indices are the mean over its
/// usable replicates, so a curve with a failed row drops only that factor's replicate;
/// the outputs of the other curves are not read.
pub fn analyse_curves(
    plan: &FastPlan,
    y: &[f64],
    usable: Option<&[bool]>,
    boot: &Bootstrap,
) -> Result<IndexTable, EstimatorError> {
    plan.validate().map_err(|e| EstimatorError::Layout {
        method: METHOD,
        design: "fast",
        reason: e.to_string(),
    })?;
    boot.validate(METHOD)?;
    if y.len() != plan.rows() {
        return Err(EstimatorError::Lengths {
            method: METHOD,
            inputs: plan.rows(),
            outputs: y.len(),
        });
    }
    let (n, d, reps) = (plan.n, plan.factors, plan.resamples);
    let used =
        |r: usize, i: usize| usable.is_none_or(|u| u.get(r * d + i).copied().unwrap_or(false));
    let kept: Vec<f64> = (0..reps * d)
        .filter(|&c| used(c / d, c % d))
        .flat_map(|c| y[c * n..(c + 1) * n].iter().copied())
        .collect();
    if kept.is_empty() {
        return Err(EstimatorError::TooFewRows {
            method: METHOD,
            need: n,
            got: 0,
            hint: "every curve has a failed or empty row; fix the failures and run the sweep again"
                .into(),
        });
    }
    check_output(METHOD, &kept)?;
    let omega = plan.omega0();
    let mut planner = FftPlanner::new();
    // per[r][2 i], per[r][2 i + 1]: S1 and ST of factor i in replicate r (NaN: unused).
    let per: Vec<Vec<f64>> = (0..reps)
        .map(|r| {
            (0..d)
                .flat_map(|i| {
                    if !used(r, i) {
                        return [f64::NAN, f64::NAN];
                    }
                    let start = (r * d + i) * n;
                    let (s1, st) = curve_orders(&y[start..start + n], plan.m, omega, &mut planner);
                    [s1, st]
                })
                .collect()
        })
        .collect();
    let mean_of = |w: Option<&[u32]>| -> Vec<f64> {
        let mut acc = vec![0.0; 2 * d];
        let mut total = vec![0.0; 2 * d];
        for (r, row) in per.iter().enumerate() {
            let wr = w.map_or(1.0, |w| f64::from(w[r]));
            for ((a, t), v) in acc.iter_mut().zip(total.iter_mut()).zip(row) {
                if !v.is_nan() {
                    *a += wr * v;
                    *t += wr;
                }
            }
        }
        acc.iter()
            .zip(&total)
            .map(|(a, t)| if *t > 0.0 { a / t } else { f64::NAN })
            .collect()
    };
    let point = mean_of(None);
    let mut notes = Vec::new();
    let ci = if reps >= 2 && boot.resamples > 0 {
        let draws = unit_draws(reps, boot, 0, |w, out| out.extend(mean_of(Some(w))));
        Some(percentile(&draws, 2 * d, boot.confidence))
    } else {
        if boot.resamples > 0 {
            notes.push(
                "one replicate: no interval; use resamples >= 2 (each a fresh set of phases) for intervals"
                    .to_string(),
            );
        }
        None
    };
    let dropped: Vec<String> = (0..d)
        .filter_map(|i| {
            let n_drop = (0..reps).filter(|&r| !used(r, i)).count();
            (n_drop > 0).then(|| format!("factor {i}: {n_drop} of {reps}"))
        })
        .collect();
    if !dropped.is_empty() {
        notes.push(format!(
            "replicates dropped for a failed or empty row on their curve: {}",
            dropped.join(", ")
        ));
    }
    if point.iter().any(|v| !v.is_finite()) {
        notes.push("a curve's output is constant: its indices are undefined (NaN)".into());
    }
    let all = estimates(&point, ci.as_deref());
    Ok(IndexTable {
        method: METHOD,
        rows: kept.len(),
        columns: vec!["S1", "ST"],
        terms: (0..d).map(|factor| Term::Factor { factor }).collect(),
        values: all.chunks_exact(2).map(<[_]>::to_vec).collect(),
        notes,
    })
}
