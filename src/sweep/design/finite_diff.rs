//! The finite-difference sample for derivative-based measures (DGSM, Sobol & Kucherenko
//! 2009) in SALib's `finite_diff` layout: each base point followed by one point per
//! factor that moves that factor alone by one step.
//!
//! # Row order
//!
//! Base point `j` (of `N`) gives rows `j (D + 1)` (the base point `x`) and
//! `j (D + 1) + 1 + i` for factor `i` (`x` with `x_i` moved to `x_i + h`, or to
//! `x_i - h` where `x_i + h > 1`), in unit coordinates. SALib's `dgsm.analyze` reads the
//! step from the rows themselves, so it gives the same numbers on these rows. Two
//! differences from SALib's sampler, both on purpose: the step is `h` in unit
//! coordinates (SALib's is `delta * x_i` in physical ones, which vanishes at `x_i = 0`
//! and is clipped to a zero step at the upper bound), and the base points are any unit
//! points given (by default the Owen-scrambled Sobol points of a `sobol` design with the
//! same seed, where SALib skips 1024 unscrambled ones).

use super::method::MAX_SOBOL_COUNT;
use super::sampler_error::SamplerError;
use super::sobol::{scrambled_point, scrambled_tables};

/// Rows per base point for `factors` factors.
pub fn rows_per_point(factors: usize) -> usize {
    factors + 1
}

/// Checks a step `h` in `(0, 0.5]` of the unit range (so `x + h` or `x - h` stays in it).
pub fn check_step(h: f64) -> Result<(), SamplerError> {
    if !(h > 0.0 && h <= 0.5) {
        return Err(SamplerError::parameter(
            "finite_diff",
            "step",
            h,
            "use a step in (0, 0.5] of the unit range, e.g. 0.01",
        ));
    }
    Ok(())
}

/// The unit coordinate factor `i` of a base point at `x` moves to: `x + h`, or `x - h`
/// where that would leave `[0, 1]`.
pub fn stepped(x: f64, h: f64) -> f64 {
    let up = x + h;
    if up <= 1.0 {
        up
    } else {
        x - h
    }
}

/// The finite-difference rows around `base` (row-major `N x factors`, unit
/// coordinates) with step `h` in `(0, 0.5]`.
pub fn finite_diff_rows(base: &[f64], factors: usize, h: f64) -> Result<Vec<f64>, SamplerError> {
    check_step(h)?;
    if factors == 0 || !base.len().is_multiple_of(factors) {
        return Err(SamplerError::parameter(
            "finite_diff",
            "factors",
            factors,
            format!("the base points ({} values) must be whole rows", base.len()),
        ));
    }
    if let Some(v) = base.iter().find(|v| !(0.0..=1.0).contains(*v)) {
        return Err(SamplerError::parameter(
            "finite_diff",
            "base point",
            v,
            "base points must be unit coordinates in [0, 1]",
        ));
    }
    let per = rows_per_point(factors);
    let mut out = Vec::with_capacity(base.len() / factors * per * factors);
    for x in base.chunks_exact(factors) {
        out.extend_from_slice(x);
        for i in 0..factors {
            let start = out.len();
            out.extend_from_slice(x);
            out[start + i] = stepped(x[i], h);
        }
    }
    Ok(out)
}

/// `n` base points from the Owen-scrambled Sobol sequence (the points of a `sobol`
/// design over `factors` unit axes with this seed), with their finite-difference rows.
pub fn finite_diff_sobol(
    factors: usize,
    n: usize,
    h: f64,
    seed: u64,
) -> Result<Vec<f64>, SamplerError> {
    let bad = |valid: String| SamplerError::parameter("finite_diff", "n", n, valid);
    let index = u32::try_from(n)
        .ok()
        .filter(|_| (n as u64) <= MAX_SOBOL_COUNT)
        .ok_or_else(|| {
            bad(format!(
                "the Sobol base points are at most {MAX_SOBOL_COUNT}"
            ))
        })?;
    let (dirs, keys) = scrambled_tables(factors, seed).ok_or_else(|| {
        SamplerError::parameter(
            "finite_diff",
            "factors",
            factors,
            "the Sobol base points have at most 32 dimensions",
        )
    })?;
    let mut base = vec![0.0; n * factors];
    for (j, x) in (0..index).zip(base.chunks_exact_mut(factors.max(1))) {
        scrambled_point(&dirs, &keys, j, x);
    }
    finite_diff_rows(&base, factors, h)
}
