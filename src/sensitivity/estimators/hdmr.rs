//! HDMR (Li et al. 2010) from given data, as SALib's `hdmr.analyze`: each factor scaled
//! to `[0, 1]` by its sample range, first-order component functions in `m + 3` cubic
//! B-splines of `m` intervals (scaled by `m^3`, as SALib's), fitted by ridge regression
//! (`lambda`) and backfitting until the squared coefficients change by less than 1e-3
//! (at most `max_iter` sweeps); second-order components (optional) in the tensor products
//! of two factors' splines, each fitted alone to the first-order residual. The ANCOVA
//! indices of every term are `S = cov(f_t, y) / V`, the structural part
//! `Sa = var(f_t) / V` and the correlative part `Sb = cov(f_t, sum_other f) / V`
//! (SALib's `ddof` conventions), and `ST` of a factor sums `S` over its terms.
//!
//! The fit works on the Gram matrix of the splines, so a pass over the rows costs the
//! products of the nonzero splines (4 per factor) and backfitting never touches the rows.
//! The values equal SALib's with `K = 1` (one fit on all rows); SALib's default averages
//! `K = 20` fits on random halves. The F-test term selection is not done. The interval
//! is the percentile bootstrap of whole refits on resampled rows (m-out-of-n past
//! `resample_rows`, rescaled to `N`), where SALib reports `z * sd` over its `K` halves.

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use super::resample::{rescaled, subsample_draws};
use super::{check_xy, estimates, Bootstrap, Estimate, EstimatorError, IndexTable, Inputs, Term};

const METHOD: &str = "hdmr";
/// Most factors with second-order terms (their terms then number at most 210).
pub const MAX_PAIR_FACTORS: usize = 20;

/// HDMR settings (SALib's defaults but `order`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HdmrOptions {
    /// 1: first-order terms only; 2: also every pair.
    pub order: usize,
    /// B-spline intervals `m` (SALib's default 2).
    pub intervals: usize,
    /// Ridge term (SALib's default 0.01).
    pub lambda: f64,
    /// Backfitting sweeps at most (SALib's default 100).
    pub max_iter: usize,
    /// Rows per bootstrap refit at most.
    pub resample_rows: usize,
}

impl Default for HdmrOptions {
    fn default() -> HdmrOptions {
        HdmrOptions {
            order: 1,
            intervals: 2,
            lambda: 0.01,
            max_iter: 100,
            resample_rows: 1 << 13,
        }
    }
}

/// The cubic B-splines of every factor on its scaled range.
struct Basis {
    m: usize,
    lo: Vec<f64>,
    width: Vec<f64>,
}

impl Basis {
    /// The first nonzero spline of factor `i` at `x` and the four nonzero values.
    fn eval(&self, i: usize, x: f64) -> (usize, [f64; 4]) {
        let mf = self.m as f64;
        let u = ((x - self.lo[i]) / self.width[i]) * mf;
        let c = (u.floor().max(0.0) as usize).min(self.m - 1);
        let f = u - c as f64;
        let s = mf * mf * mf / 6.0;
        let g = 1.0 - f;
        (
            c,
            [
                s * g * g * g,
                s * (3.0 * f * f * f - 6.0 * f * f + 4.0),
                s * (-3.0 * f * f * f + 3.0 * f * f + 3.0 * f + 1.0),
                s * f * f * f,
            ],
        )
    }

    fn size(&self) -> usize {
        self.m + 3
    }

    /// The first-order component of factor `j` at `x` for coefficients `c1`.
    fn first_order(&self, c1: &[DVector<f64>], j: usize, x: f64) -> f64 {
        let (c, v) = self.eval(j, x);
        (0..4).map(|l| v[l] * c1[j][c + l]).sum()
    }
}

/// Sums over rows: the first-order Gram matrix `G`, `B^T y`, `B^T 1`, `sum y`, `sum y^2`.
#[derive(Clone)]
struct FirstSums {
    g: Vec<f64>,
    by: Vec<f64>,
    b1: Vec<f64>,
    n: f64,
    sy: f64,
    syy: f64,
}

impl FirstSums {
    fn new(p: usize) -> FirstSums {
        FirstSums {
            g: vec![0.0; p * p],
            by: vec![0.0; p],
            b1: vec![0.0; p],
            n: 0.0,
            sy: 0.0,
            syy: 0.0,
        }
    }

    fn add(mut self, o: &FirstSums) -> FirstSums {
        for (a, b) in self.g.iter_mut().zip(&o.g) {
            *a += b;
        }
        for (a, b) in self.by.iter_mut().zip(&o.by) {
            *a += b;
        }
        for (a, b) in self.b1.iter_mut().zip(&o.b1) {
            *a += b;
        }
        self.n += o.n;
        self.sy += o.sy;
        self.syy += o.syy;
        self
    }
}

/// The rows an evaluation runs over: all (in parallel chunks) or drawn ones.
#[derive(Clone, Copy)]
enum Rows<'a> {
    All(usize),
    Drawn(&'a [u32]),
}

impl Rows<'_> {
    /// `f` folded over the rows into `init()` accumulators, summed with `add`.
    fn fold<A, I, F, C>(self, init: I, f: F, add: C) -> A
    where
        A: Send,
        I: Fn() -> A + Sync + Send,
        F: Fn(&mut A, usize) + Sync + Send,
        C: Fn(A, A) -> A + Sync + Send,
    {
        match self {
            Rows::All(n) => (0..n.div_ceil(4096))
                .into_par_iter()
                .map(|c| {
                    let mut a = init();
                    for r in c * 4096..((c + 1) * 4096).min(n) {
                        f(&mut a, r);
                    }
                    a
                })
                .reduce(&init, &add),
            Rows::Drawn(ids) => {
                let mut a = init();
                for &r in ids {
                    f(&mut a, r as usize);
                }
                a
            }
        }
    }
}

/// `(G_jj + lambda I)^-1 v` for a symmetric positive `G`; zero when it is singular (SALib
/// keeps a zero component then).
fn ridge_solve(g: &DMatrix<f64>, lambda: f64, v: &DVector<f64>) -> DVector<f64> {
    let a = g + DMatrix::identity(g.nrows(), g.ncols()) * lambda;
    match a.cholesky() {
        Some(ch) => ch.solve(v),
        None => DVector::zeros(v.len()),
    }
}

/// The first-order coefficients: ridge fits of each factor alone, then backfitting
/// (Gauss-Seidel on the normal equations) until the squared coefficients settle.
fn backfit(first: &FirstSums, d: usize, q: usize, opts: &HdmrOptions) -> Vec<DVector<f64>> {
    let f0 = first.sy / first.n;
    let p = d * q;
    let block =
        |j: usize, z: usize| DMatrix::from_fn(q, q, |r, c| first.g[(j * q + r) * p + z * q + c]);
    let b_res: Vec<DVector<f64>> = (0..d)
        .map(|j| DVector::from_fn(q, |r, _| first.by[j * q + r] - f0 * first.b1[j * q + r]))
        .collect();
    // Individual fits, then backfitting (Gauss-Seidel on the normal equations).
    let diag: Vec<DMatrix<f64>> = (0..d).map(|j| block(j, j)).collect();
    let cross: Vec<Vec<DMatrix<f64>>> = (0..d)
        .map(|j| (0..d).map(|z| block(j, z)).collect())
        .collect();
    let mut c1: Vec<DVector<f64>> = (0..d)
        .map(|j| ridge_solve(&diag[j], opts.lambda, &b_res[j]))
        .collect();
    let mut old: Vec<f64> = c1.iter().map(|c| c.norm_squared()).collect();
    for _ in 0..opts.max_iter {
        for j in 0..d {
            let mut v = b_res[j].clone();
            for z in (0..d).filter(|&z| z != j) {
                v -= &cross[j][z] * &c1[z];
            }
            c1[j] = ridge_solve(&diag[j], opts.lambda, &v);
        }
        let new: Vec<f64> = c1.iter().map(|c| c.norm_squared()).collect();
        let change = new
            .iter()
            .zip(&old)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        old = new;
        if change <= 1e-3 {
            break;
        }
    }
    c1
}

/// Every pair `i < j` of `d` factors with `order >= 2`, none otherwise.
fn pair_list(d: usize, order: usize) -> Vec<(usize, usize)> {
    if order >= 2 {
        (0..d)
            .flat_map(|i| (i + 1..d).map(move |j| (i, j)))
            .collect()
    } else {
        Vec::new()
    }
}

/// Second-order coefficients: each pair's tensor splines fitted alone to the
/// first-order residual `y - f0 - sum f_j`.
#[allow(clippy::too_many_arguments)]
fn fit_pairs(
    x: &Inputs,
    y: &[f64],
    rows: Rows,
    basis: &Basis,
    opts: &HdmrOptions,
    pairs: &[(usize, usize)],
    c1: &[DVector<f64>],
    f0: f64,
) -> Vec<DVector<f64>> {
    let q = basis.size();
    let q2 = q * q;
    let d = x.factors();
    let first_value = |row: &[f64], j: usize| basis.first_order(c1, j, row[j]);
    if pairs.is_empty() {
        Vec::new()
    } else {
        let sums = rows.fold(
            || vec![0.0; pairs.len() * (q2 * q2 + q2)],
            |a, r| {
                let row = x.row(r);
                let res = y[r] - f0 - (0..d).map(|j| first_value(row, j)).sum::<f64>();
                let ev: Vec<(usize, [f64; 4])> = (0..d).map(|j| basis.eval(j, row[j])).collect();
                for (k, &(i, j)) in pairs.iter().enumerate() {
                    let acc = &mut a[k * (q2 * q2 + q2)..(k + 1) * (q2 * q2 + q2)];
                    let (ci, vi) = ev[i];
                    let (cj, vj) = ev[j];
                    let mut ids = [0usize; 16];
                    let mut vals = [0.0; 16];
                    for s in 0..4 {
                        for t in 0..4 {
                            ids[4 * s + t] = (ci + s) * q + cj + t;
                            vals[4 * s + t] = vi[s] * vj[t];
                        }
                    }
                    for s in 0..16 {
                        acc[q2 * q2 + ids[s]] += vals[s] * res;
                        for t in 0..16 {
                            acc[ids[s] * q2 + ids[t]] += vals[s] * vals[t];
                        }
                    }
                }
            },
            |mut a, b| {
                a.iter_mut().zip(&b).for_each(|(x, y)| *x += y);
                a
            },
        );
        (0..pairs.len())
            .map(|k| {
                let acc = &sums[k * (q2 * q2 + q2)..(k + 1) * (q2 * q2 + q2)];
                let g = DMatrix::from_row_slice(q2, q2, &acc[..q2 * q2]);
                let v = DVector::from_column_slice(&acc[q2 * q2..]);
                ridge_solve(&g, opts.lambda, &v)
            })
            .collect()
    }
}

/// The fitted HDMR of some rows and its indices `[S (T), Sa (T), Sb (T), ST (D)]`, `T`
/// the terms (factors, then pairs).
fn indices(x: &Inputs, y: &[f64], rows: Rows, basis: &Basis, opts: &HdmrOptions) -> Vec<f64> {
    let d = x.factors();
    let q = basis.size();
    let p = d * q;
    let first = rows.fold(
        || FirstSums::new(p),
        |a, r| {
            let row = x.row(r);
            let yr = y[r];
            // At most 60 factors of 4 nonzero splines each.
            let mut idx = [0usize; 240];
            let mut val = [0.0f64; 240];
            let mut nz = 0;
            for (i, &xi) in row.iter().enumerate() {
                let (c, v) = basis.eval(i, xi);
                for (l, &vl) in v.iter().enumerate() {
                    idx[nz] = i * q + c + l;
                    val[nz] = vl;
                    nz += 1;
                }
            }
            for s in 0..nz {
                let (ia, va) = (idx[s], val[s]);
                a.by[ia] += va * yr;
                a.b1[ia] += va;
                let g = &mut a.g[ia * p..(ia + 1) * p];
                for t in 0..nz {
                    g[idx[t]] += va * val[t];
                }
            }
            a.n += 1.0;
            a.sy += yr;
            a.syy += yr * yr;
        },
        |a, b| a.add(&b),
    );
    let n = first.n;
    let f0 = first.sy / n;
    let c1 = backfit(&first, d, q, opts);
    let first_value = |row: &[f64], j: usize| basis.first_order(&c1, j, row[j]);
    let pairs = pair_list(d, opts.order);
    let c2 = fit_pairs(x, y, rows, basis, opts, &pairs, &c1, f0);
    // ANCOVA over the rows: per term sum f, sum f^2, sum f y, sum f (sum of all terms).
    let t_count = d + pairs.len();
    let mom = rows.fold(
        || vec![0.0; 4 * t_count],
        |a, r| {
            let row = x.row(r);
            let mut f = [0.0f64; 256];
            let t_n = t_count.min(256);
            for (j, fj) in f.iter_mut().enumerate().take(d.min(t_n)) {
                *fj = first_value(row, j);
            }
            for (k, &(i, j)) in pairs.iter().enumerate().take(t_n.saturating_sub(d)) {
                let (ci, vi) = basis.eval(i, row[i]);
                let (cj, vj) = basis.eval(j, row[j]);
                let mut s = 0.0;
                for a in 0..4 {
                    for b in 0..4 {
                        s += vi[a] * vj[b] * c2[k][(ci + a) * q + cj + b];
                    }
                }
                f[d + k] = s;
            }
            let total: f64 = f[..t_n].iter().sum();
            for t in 0..t_n {
                a[4 * t] += f[t];
                a[4 * t + 1] += f[t] * f[t];
                a[4 * t + 2] += f[t] * y[r];
                a[4 * t + 3] += f[t] * total;
            }
        },
        |mut a, b| {
            a.iter_mut().zip(&b).for_each(|(x, y)| *x += y);
            a
        },
    );
    let ybar = first.sy / n;
    let v_y = first.syy / n - ybar * ybar;
    let sum_all: f64 = (0..t_count).map(|t| mom[4 * t]).sum();
    let mut out = vec![0.0; 3 * t_count + d];
    for t in 0..t_count {
        let (sf, sff, sfy, sft) = (mom[4 * t], mom[4 * t + 1], mom[4 * t + 2], mom[4 * t + 3]);
        let mf = sf / n;
        out[t] = (sfy - n * mf * ybar) / (n - 1.0) / v_y;
        out[t_count + t] = (sff / n - mf * mf) / v_y;
        // cov(f_t, total - f_t), ddof = 1.
        let m_rest = (sum_all - sf) / n;
        out[2 * t_count + t] = ((sft - sff) - n * mf * m_rest) / (n - 1.0) / v_y;
    }
    for i in 0..d {
        let mut st = out[i];
        for (k, &(a, b)) in pairs.iter().enumerate() {
            if a == i || b == i {
                st += out[d + k];
            }
        }
        out[3 * t_count + i] = st;
    }
    out
}

/// HDMR indices: terms are the factors (columns `S`, `Sa`, `Sb`, `ST`) and, with
/// `order = 2`, the pairs (`ST` NaN).
pub fn analyse(
    x: &Inputs,
    y: &[f64],
    opts: &HdmrOptions,
    boot: &Bootstrap,
) -> Result<IndexTable, EstimatorError> {
    boot.validate(METHOD)?;
    let bad = |key: &'static str, value: String, valid: &str| EstimatorError::Parameter {
        method: METHOD,
        key,
        value,
        valid: valid.to_string(),
    };
    if !(1..=2).contains(&opts.order) {
        return Err(bad(
            "order",
            opts.order.to_string(),
            "use 1 (first order) or 2 (and pairs)",
        ));
    }
    if !(1..=10).contains(&opts.intervals) {
        return Err(bad(
            "intervals",
            opts.intervals.to_string(),
            "use 1 to 10 B-spline intervals (2 is SALib's default)",
        ));
    }
    if !(opts.lambda >= 0.0 && opts.lambda <= 10.0) {
        return Err(bad(
            "lambda",
            opts.lambda.to_string(),
            "use a ridge term in [0, 10] (0.01 is SALib's default)",
        ));
    }
    let d = x.factors();
    if !(2..=60).contains(&d) || (opts.order == 2 && d > MAX_PAIR_FACTORS) {
        return Err(bad(
            "factors",
            d.to_string(),
            &format!("HDMR here takes 2 to 60 factors, at most {MAX_PAIR_FACTORS} with order = 2"),
        ));
    }
    check_xy(
        METHOD,
        x,
        y,
        300,
        "300 is SALib's minimum; sweep more rows (an lhs design of count = 1000 or more)",
    )?;
    let n = y.len();
    let (mut lo, mut width) = (Vec::with_capacity(d), Vec::with_capacity(d));
    for i in 0..d {
        let col = x.column(i);
        let (a, b) = col
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        if b <= a {
            return Err(bad(
                "factor",
                i.to_string(),
                "every factor must vary over the rows (leave constant ones out)",
            ));
        }
        lo.push(a);
        width.push(b - a);
    }
    let basis = Basis {
        m: opts.intervals,
        lo,
        width,
    };
    let point = indices(x, y, Rows::All(n), &basis, opts);
    let pairs = pair_list(d, opts.order);
    let t_count = d + pairs.len();
    let ci = (boot.resamples > 0).then(|| {
        let m = opts.resample_rows.clamp(300, n.max(300)).min(n);
        let draws = subsample_draws(n, m, boot, 0, |ids, out| {
            out.extend(indices(x, y, Rows::Drawn(ids), &basis, opts));
        });
        rescaled(&point, &draws, n, m, boot.confidence)
    });
    let est = estimates(&point, ci.as_deref());
    let nan = Estimate {
        value: f64::NAN,
        ci: None,
    };
    let mut terms: Vec<Term> = (0..d).map(|factor| Term::Factor { factor }).collect();
    terms.extend(pairs.iter().map(|&(a, b)| Term::Pair { a, b }));
    let values = (0..t_count)
        .map(|t| {
            let st = if t < d { est[3 * t_count + t] } else { nan };
            vec![est[t], est[t_count + t], est[2 * t_count + t], st]
        })
        .collect();
    Ok(IndexTable {
        method: METHOD,
        rows: n,
        columns: vec!["S", "Sa", "Sb", "ST"],
        terms,
        values,
        notes: Vec::new(),
    })
}
