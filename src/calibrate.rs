//! Calibration of unknown parameters to target natural frequencies.
//!
//! Owns the fit: any real-valued registry keys (`hoistway.travel`, `tension_sheave.radius`,
//! ...) within bounds are adjusted so that the model's first elastic frequencies match the
//! targets in least squares on the relative error r_i = f_i / f_target,i - 1.
//!
//! Method: Levenberg-Marquardt with central finite differences, in a transformed space
//! u = (1 + sin theta) / 2 that maps every real theta into the bounds (MINUIT's transform),
//! started from a small grid of points (or a Halton set when the grid would be too large)
//! in parallel. Uniqueness is judged twice: the rank and condition number of the Jacobian
//! with respect to the normalised unknowns u = (x - min) / (max - min) at the optimum,
//! and whether other starts reached a different point with a similar cost. A point the
//! model rejects (e.g. `hoistway.position` > `hoistway.travel`) counts as infinitely bad.

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use serde::Serialize;

use crate::error::{shown, Error};
use crate::modal::{self, Solver};
use crate::model::Model;
use crate::params::keys::{lookup, Access};
use crate::params::Params;

/// Why a calibration cannot run as asked: each names the unknown or target at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibrationError {
    #[error("malformed unknown `{}`: expected key=min:max, e.g. hoistway.travel=20:200", shown(.text))]
    Malformed { text: String },
    #[error("the model has {modes} elastic modes, fewer than the {targets} targets")]
    FewModes { modes: usize, targets: usize },
    #[error("calibration needs at least one unknown and one target frequency")]
    Nothing,
    #[error("target frequency {hz} must be a finite number > 0 Hz")]
    Target { hz: f64 },
    #[error("`{key}` cannot be calibrated: only real-valued keys can (it is {valid})")]
    NotReal { key: String, valid: String },
    #[error("bounds of `{key}`: need finite min < max, got {min:e}..{max:e}")]
    Bounds { key: String, min: f64, max: f64 },
    #[error("`{key}` is listed twice")]
    Twice { key: String },
    #[error("calibration: the model rejected every start point; check the bounds (e.g. hoistway.position <= hoistway.travel)")]
    NoStart,
}

impl From<CalibrationError> for Error {
    fn from(e: CalibrationError) -> Error {
        Error::Input(Box::new(e))
    }
}

/// One parameter to fit, by registry key, within [min, max].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Unknown {
    pub key: String,
    pub min: f64,
    pub max: f64,
}

impl Unknown {
    pub fn new(key: &str, min: f64, max: f64) -> Unknown {
        Unknown {
            key: key.to_string(),
            min,
            max,
        }
    }

    /// Parses `key=min:max` (the CLI form).
    pub fn parse(text: &str) -> Result<Unknown, Error> {
        let bad = || {
            Error::from(CalibrationError::Malformed {
                text: text.to_string(),
            })
        };
        let (key, range) = text.split_once('=').ok_or_else(bad)?;
        let (lo, hi) = range.split_once(':').ok_or_else(bad)?;
        let min = lo.trim().parse::<f64>().map_err(|_| bad())?;
        let max = hi.trim().parse::<f64>().map_err(|_| bad())?;
        Ok(Unknown::new(key.trim(), min, max))
    }
}

/// Knobs of the fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationOptions {
    /// Grid points per unknown for the starts (3: u = 0.2, 0.5, 0.8).
    pub grid: usize,
    /// Most starts; a larger grid is replaced by this many Halton points.
    pub max_starts: usize,
    /// Most LM iterations per start.
    pub max_iterations: usize,
}

impl Default for CalibrationOptions {
    fn default() -> Self {
        CalibrationOptions {
            grid: 3,
            max_starts: 27,
            max_iterations: 200,
        }
    }
}

/// Where one start ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StartResult {
    /// Start and end, in parameter units.
    pub start: Vec<f64>,
    pub values: Vec<f64>,
    /// Sum of squared relative errors.
    pub cost: f64,
    pub iterations: usize,
}

/// The outcome of [`calibrate`].
#[derive(Debug, Clone, Serialize)]
pub struct Calibration {
    pub unknowns: Vec<Unknown>,
    /// Fitted values, in the unknowns' order.
    pub values: Vec<f64>,
    /// The base parameters with the fitted values set.
    #[serde(skip)]
    pub params: Params,
    pub targets_hz: Vec<f64>,
    pub model_hz: Vec<f64>,
    /// f_model / f_target - 1 per mode.
    pub residuals: Vec<f64>,
    /// Sum of squared residuals.
    pub cost: f64,
    /// Largest |residual|.
    pub max_rel_error: f64,
    /// Singular values of d r / d u at the optimum (u = normalised unknowns), descending.
    pub singular_values: Vec<f64>,
    /// sigma_max / sigma_min (infinite when rank-deficient).
    pub condition: f64,
    /// Numerical rank of that Jacobian (sigma > 1e-8 sigma_max).
    pub rank: usize,
    /// Whether a fitted value sits at (within 1e-4 of the range of) a bound.
    pub at_bound: Vec<bool>,
    /// Full rank and no other start reached a different point with a similar cost.
    pub unique: bool,
    /// Other optima with a cost within 2x (+1e-12) of the best, at a different point.
    pub alternatives: Vec<StartResult>,
    pub starts: usize,
}

/// Normalised u in [0, 1] -> parameter value, and the transform theta -> u.
fn to_value(u: &Unknown, x: f64) -> f64 {
    u.min + (u.max - u.min) * x
}

fn theta_to_u(theta: f64) -> f64 {
    0.5 * (1.0 + theta.sin())
}

fn u_to_theta(u: f64) -> f64 {
    (2.0 * u.clamp(0.0, 1.0) - 1.0).asin()
}

/// The fit problem: base parameters, unknowns, targets.
struct Problem<'a> {
    base: &'a Params,
    unknowns: &'a [Unknown],
    targets: &'a [f64],
}

impl Problem<'_> {
    fn params_at(&self, u: &[f64]) -> Result<Params, Error> {
        let mut q = *self.base;
        for (unk, &x) in self.unknowns.iter().zip(u) {
            q.set_f64(&unk.key, to_value(unk, x))?;
        }
        // The trip heights do not enter the frequencies; keep them inside a fitted travel.
        q.run.start_height = q.run.start_height.min(q.hoistway.travel);
        q.run.end_height = q.run.end_height.min(q.hoistway.travel);
        Ok(q)
    }

    fn frequencies(&self, u: &[f64]) -> Result<Vec<f64>, Error> {
        let q = self.params_at(u)?;
        let model = Model::new(&q)?;
        let f = modal::solve(&model, Solver::Jacobi)?.frequencies_hz();
        if f.len() < self.targets.len() {
            return Err(CalibrationError::FewModes {
                modes: f.len(),
                targets: self.targets.len(),
            }
            .into());
        }
        Ok(f)
    }

    /// Relative residuals at normalised u; `None` where the model rejects the point.
    fn residuals(&self, u: &[f64]) -> Option<DVector<f64>> {
        let f = self.frequencies(u).ok()?;
        Some(DVector::from_iterator(
            self.targets.len(),
            self.targets.iter().zip(&f).map(|(t, f)| f / t - 1.0),
        ))
    }

    fn residuals_theta(&self, theta: &[f64]) -> Option<DVector<f64>> {
        let u: Vec<f64> = theta.iter().map(|&t| theta_to_u(t)).collect();
        self.residuals(&u)
    }

    /// d r / d theta by central differences.
    fn jacobian_theta(&self, theta: &[f64]) -> Option<DMatrix<f64>> {
        let m = self.targets.len();
        let k = theta.len();
        let mut j = DMatrix::zeros(m, k);
        let step = 1e-6;
        for c in 0..k {
            let mut tp = theta.to_vec();
            let mut tm = theta.to_vec();
            tp[c] += step;
            tm[c] -= step;
            let col = (self.residuals_theta(&tp)? - self.residuals_theta(&tm)?) / (2.0 * step);
            j.set_column(c, &col);
        }
        Some(j)
    }

    /// d r / d u at u: central differences, one-sided at a bound or where the model
    /// rejects one side (e.g. `hoistway.position` just below `hoistway.travel`).
    fn jacobian_u(&self, u: &[f64]) -> Option<DMatrix<f64>> {
        let m = self.targets.len();
        let k = u.len();
        let mut j = DMatrix::zeros(m, k);
        let step = 1e-6;
        let r0 = self.residuals(u)?;
        let at = |c: usize, x: f64| {
            let mut v = u.to_vec();
            v[c] = x;
            self.residuals(&v)
        };
        for (c, &uc) in u.iter().enumerate() {
            let hi = (uc + step).min(1.0);
            let lo = (uc - step).max(0.0);
            let col = match (at(c, hi), at(c, lo)) {
                (Some(a), Some(b)) if hi > lo => (a - b) / (hi - lo),
                (Some(a), _) if hi > uc => (a - &r0) / (hi - uc),
                (_, Some(b)) if lo < uc => (&r0 - b) / (uc - lo),
                _ => return None,
            };
            j.set_column(c, &col);
        }
        Some(j)
    }

    /// Levenberg-Marquardt from normalised start u0.
    fn solve_from(&self, u0: &[f64], max_iterations: usize) -> Option<(Vec<f64>, f64, usize)> {
        let mut theta: Vec<f64> = u0.iter().map(|&u| u_to_theta(u)).collect();
        let mut r = self.residuals_theta(&theta)?;
        let mut cost = r.norm_squared();
        let mut lambda = 1e-3;
        let mut it = 0;
        while it < max_iterations && cost > 1e-26 {
            it += 1;
            let Some(j) = self.jacobian_theta(&theta) else {
                break;
            };
            let a = j.transpose() * &j;
            let g = j.transpose() * &r;
            let mut improved = false;
            while lambda < 1e12 {
                let mut lhs = a.clone();
                for d in 0..lhs.nrows() {
                    // Marquardt scaling, with a floor so a flat direction stays solvable.
                    lhs[(d, d)] += lambda * (a[(d, d)] + 1e-12);
                }
                let Some(delta) = lhs.lu().solve(&(-&g)) else {
                    lambda *= 4.0;
                    continue;
                };
                let trial: Vec<f64> = theta.iter().zip(delta.iter()).map(|(t, d)| t + d).collect();
                match self.residuals_theta(&trial) {
                    Some(rt) if rt.norm_squared() < cost => {
                        let new_cost = rt.norm_squared();
                        let gain = cost - new_cost;
                        theta = trial;
                        r = rt;
                        cost = new_cost;
                        lambda = (lambda / 3.0).max(1e-12);
                        improved = gain > 1e-15 * cost.max(1e-30);
                        break;
                    }
                    _ => lambda *= 4.0,
                }
            }
            if !improved {
                break;
            }
        }
        let u = theta.iter().map(|&t| theta_to_u(t)).collect();
        Some((u, cost, it))
    }
}

/// The i-th point of the Halton sequence in `dims` dimensions (bases 2, 3, 5, ...).
fn halton(i: usize, dims: usize) -> Vec<f64> {
    const PRIMES: [usize; 12] = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37];
    (0..dims)
        .map(|d| {
            let b = PRIMES[d % PRIMES.len()];
            let (mut f, mut r, mut n) = (1.0, 0.0, i + 1);
            while n > 0 {
                f /= b as f64;
                r += f * (n % b) as f64;
                n /= b;
            }
            r
        })
        .collect()
}

fn start_points(k: usize, opts: &CalibrationOptions) -> Vec<Vec<f64>> {
    let g = opts.grid.max(1);
    let total = (g as f64).powi(k as i32);
    if total <= opts.max_starts.max(1) as f64 {
        let axis: Vec<f64> = if g == 1 {
            vec![0.5]
        } else {
            (0..g)
                .map(|i| 0.2 + 0.6 * i as f64 / (g - 1) as f64)
                .collect()
        };
        let mut pts = vec![Vec::new()];
        for _ in 0..k {
            pts = pts
                .into_iter()
                .flat_map(|p| {
                    axis.iter().map(move |&a| {
                        let mut q = p.clone();
                        q.push(a);
                        q
                    })
                })
                .collect();
        }
        pts
    } else {
        (0..opts.max_starts.max(1)).map(|i| halton(i, k)).collect()
    }
}

/// Fits `unknowns` so the first `targets_hz.len()` elastic frequencies match the targets.
pub fn calibrate(
    base: &Params,
    unknowns: &[Unknown],
    targets_hz: &[f64],
) -> Result<Calibration, Error> {
    calibrate_with(base, unknowns, targets_hz, &CalibrationOptions::default())
}

/// [`calibrate`] with explicit options.
pub fn calibrate_with(
    base: &Params,
    unknowns: &[Unknown],
    targets_hz: &[f64],
    opts: &CalibrationOptions,
) -> Result<Calibration, Error> {
    if unknowns.is_empty() || targets_hz.is_empty() {
        return Err(CalibrationError::Nothing.into());
    }
    for t in targets_hz {
        if !(t.is_finite() && *t > 0.0) {
            return Err(CalibrationError::Target { hz: *t }.into());
        }
    }
    for (i, u) in unknowns.iter().enumerate() {
        let spec = lookup(&u.key)?;
        if !matches!(spec.access, Access::Real { .. }) {
            return Err(CalibrationError::NotReal {
                key: u.key.clone(),
                valid: spec.valid_text(),
            }
            .into());
        }
        if !(u.min.is_finite() && u.max.is_finite() && u.min < u.max) {
            return Err(CalibrationError::Bounds {
                key: u.key.clone(),
                min: u.min,
                max: u.max,
            }
            .into());
        }
        if unknowns[..i].iter().any(|o| o.key == u.key) {
            return Err(CalibrationError::Twice { key: u.key.clone() }.into());
        }
        // Both bounds must be acceptable to the key itself.
        let mut q = *base;
        q.set_f64(&u.key, u.min)?;
        q.set_f64(&u.key, u.max)?;
    }
    let problem = Problem {
        base,
        unknowns,
        targets: targets_hz,
    };
    let starts = start_points(unknowns.len(), opts);
    let mut results: Vec<(Vec<f64>, Vec<f64>, f64, usize)> = starts
        .par_iter()
        .filter_map(|s| {
            problem
                .solve_from(s, opts.max_iterations)
                .map(|(u, c, it)| (s.clone(), u, c, it))
        })
        .collect();
    results.sort_by(|a, b| a.2.total_cmp(&b.2));
    let Some(best) = results.first().cloned() else {
        return Err(CalibrationError::NoStart.into());
    };
    let (_, u_best, cost, _) = best;
    let in_units = |u: &[f64]| -> Vec<f64> {
        unknowns
            .iter()
            .zip(u)
            .map(|(unk, &x)| to_value(unk, x))
            .collect()
    };
    let similar = 2.0 * cost + 1e-12;
    let mut alternatives: Vec<StartResult> = Vec::new();
    let mut seen: Vec<Vec<f64>> = vec![u_best.clone()];
    for (s, u, c, it) in results.iter().skip(1) {
        if *c > similar {
            continue;
        }
        let far = seen.iter().all(|v| {
            v.iter()
                .zip(u)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
                > 1e-3
        });
        if far {
            seen.push(u.clone());
            alternatives.push(StartResult {
                start: in_units(s),
                values: in_units(u),
                cost: *c,
                iterations: *it,
            });
        }
    }
    let params = problem.params_at(&u_best)?;
    let model_hz: Vec<f64> = problem.frequencies(&u_best)?;
    let residuals: Vec<f64> = targets_hz
        .iter()
        .zip(&model_hz)
        .map(|(t, f)| f / t - 1.0)
        .collect();
    let (singular_values, rank, condition) = match problem.jacobian_u(&u_best) {
        Some(j) => {
            let mut sv: Vec<f64> = j.singular_values().iter().copied().collect();
            sv.sort_by(|a, b| b.total_cmp(a));
            let smax = sv.first().copied().unwrap_or(0.0);
            let rank = sv.iter().filter(|&&s| s > 1e-8 * smax && s > 0.0).count();
            let cond = if rank == unknowns.len() && rank > 0 {
                smax / sv[rank - 1]
            } else {
                f64::INFINITY
            };
            (sv, rank, cond)
        }
        None => (Vec::new(), 0, f64::INFINITY),
    };
    let at_bound = u_best
        .iter()
        .map(|&x| !(1e-4..=1.0 - 1e-4).contains(&x))
        .collect();
    Ok(Calibration {
        unknowns: unknowns.to_vec(),
        values: in_units(&u_best),
        params,
        targets_hz: targets_hz.to_vec(),
        max_rel_error: residuals.iter().fold(0.0, |a, r| a.max(r.abs())),
        model_hz: model_hz.into_iter().take(targets_hz.len()).collect(),
        residuals,
        cost,
        singular_values,
        condition,
        unique: rank == unknowns.len() && alternatives.is_empty(),
        rank,
        at_bound,
        alternatives,
        starts: starts.len(),
    })
}
