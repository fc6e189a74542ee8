//! Complex (damped) modes of the modal second-order system q'' + C_r q' + diag(w^2) q = g(t),
//! via the symmetric linearisation A s' + B s = [g; 0], A = [[C_r, I], [I, 0]],
//! B = [[W^2, 0], [0, -I]] (s = [q; q']). Eigenvectors s_j = [v_j; lambda_j v_j] are
//! A-orthogonal under the plain (non-conjugate) transpose, so the decoupled modal
//! equations are z_j' = lambda_j z_j + v_j^T g / a_j with a_j = s_j^T A s_j: no inverse of
//! the eigenvector matrix is needed.
//!
//! All eigenpairs come from one real Schur form F = Q T Q^T of the first-order matrix
//! ([`super::schur`]): the eigenvectors of the quasi-triangular T by back substitution, as
//! LAPACK's `dtrevc` does, then all of them mapped back by one product Q X. That is O(N^3)
//! in all (the Schur form dominates). nalgebra has no nonsymmetric eigenvector routine, and
//! faer's (which has one) was no faster at the sizes used here, see [`complex_modes`].
//! Each eigenpair's residual ||Q(lambda) v|| on the quadratic pencil
//! Q(lambda) = lambda^2 I + lambda C_r + W^2 is checked, so an inaccurate pair is an error,
//! never a silently wrong mode.

use nalgebra::{Complex, DMatrix, DVector};

use crate::error::ModelError;

pub type C64 = Complex<f64>;

/// One decoupled complex mode (one member of a conjugate pair, or a real mode).
#[derive(Debug, Clone)]
pub struct ComplexMode {
    pub lambda: C64,
    /// Right eigenvector v (modal-coordinate part), normalised to max |v_i| = 1.
    /// Exactly real (zero imaginary parts) for a real eigenvalue.
    pub v: DVector<C64>,
    /// a = v^T C_r v + 2 lambda v^T v.
    pub a: C64,
    /// 2 for a conjugate pair (the partner is implied), 1 for a real eigenvalue.
    pub weight: f64,
}

/// Eigenvalues closer than this (relative to |lambda|, or absolute below 1) form a
/// cluster, whose eigenvectors are made A-orthogonal explicitly (for distinct eigenvalues
/// exact eigenvectors are A-orthogonal already).
pub const CLUSTER_TOLERANCE: f64 = 1e-6;

/// Largest accepted residual ||Q(lambda) v||_inf / (|lambda|^2 + |lambda| ||C_r||_inf +
/// max w^2) of a max-normalised eigenvector. A backward-stable Schur form gives ~1e-14.
pub const RESIDUAL_TOLERANCE: f64 = 1e-8;

/// Components are rescaled when a back substitution grows past this (overflow guard for
/// nearly singular pivots, as in LAPACK's `dlatrs`).
const GROWTH_LIMIT: f64 = 1e100;

/// A diagonal block of the quasi-triangular Schur factor, by its first row.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Block {
    /// 1 x 1: one real eigenvalue.
    Real(usize),
    /// 2 x 2: a complex-conjugate pair.
    Pair(usize),
}

fn block_start(b: Block) -> usize {
    match b {
        Block::Real(i) | Block::Pair(i) => i,
    }
}

/// The diagonal blocks of a quasi-upper-triangular `t` (exact zeros below them, as
/// [`super::schur::real_schur`] leaves them).
fn blocks_of(t: &DMatrix<f64>) -> Vec<Block> {
    let m = t.nrows();
    let mut out = Vec::with_capacity(m);
    let mut i = 0;
    while i < m {
        if i + 1 < m && t[(i + 1, i)] != 0.0 {
            out.push(Block::Pair(i));
            i += 2;
        } else {
            out.push(Block::Real(i));
            i += 1;
        }
    }
    out
}

/// The eigenvalue with positive imaginary part of the 2 x 2 block at `i` (the formula of
/// nalgebra's own `complex_eigenvalues`).
fn pair_eigenvalue(t: &DMatrix<f64>, i: usize) -> Option<C64> {
    let (a, b, c, d) = (t[(i, i)], t[(i, i + 1)], t[(i + 1, i)], t[(i + 1, i + 1)]);
    let half = 0.5 * (a - d);
    let disc = b * c + half * half;
    (disc < 0.0).then(|| C64::new(0.5 * (a + d), (-disc).sqrt()))
}

/// |re| + |im|: the magnitude LAPACK's back substitution compares (no `hypot`).
fn abs1(z: C64) -> f64 {
    z.re.abs() + z.im.abs()
}

/// `d`, moved away from zero to at least `smin` in magnitude (the perturbation LAPACK's
/// back substitution uses for a (nearly) repeated eigenvalue).
fn pivot(d: C64, smin: f64) -> C64 {
    if abs1(d) < smin {
        C64::new(smin, 0.0)
    } else {
        d
    }
}

/// Solves the 2 x 2 system a x = b by complete pivoting, perturbing tiny pivots to `smin`.
fn solve2(a: [[C64; 2]; 2], b: [C64; 2], smin: f64) -> [C64; 2] {
    let (mut p, mut q) = (0, 0);
    for (r, row) in a.iter().enumerate() {
        for (c, v) in row.iter().enumerate() {
            if abs1(*v) > abs1(a[p][q]) {
                (p, q) = (r, c);
            }
        }
    }
    let (p2, q2) = (1 - p, 1 - q);
    let u11 = pivot(a[p][q], smin);
    let l = a[p2][q] / u11;
    let u22 = pivot(a[p2][q2] - l * a[p][q2], smin);
    let xq2 = (b[p2] - l * b[p]) / u22;
    let xq = (b[p] - a[p][q2] * xq2) / u11;
    let mut x = [C64::new(0.0, 0.0); 2];
    x[q] = xq;
    x[q2] = xq2;
    x
}

/// Scales `x` down when `newest` (the components just solved) grew past the limit.
fn guard_growth<T: Copy + std::ops::MulAssign<f64>>(x: &mut [T], newest: f64) {
    if newest > GROWTH_LIMIT {
        let s = 1.0 / newest;
        for v in x.iter_mut() {
            *v *= s;
        }
    }
}

/// Eigenvector of `t` (m x m, column-major slice) for the real eigenvalue `mu` of the 1 x 1
/// block at `k`, written into `x` (length m, zero below row k): x_k = 1, rows above by back
/// substitution over the blocks `above`, column by column (axpy, contiguous).
fn back_substitute_real(
    t: &[f64],
    m: usize,
    above: &[Block],
    k: usize,
    mu: f64,
    smin: f64,
    x: &mut [f64],
) {
    x[k] = 1.0;
    for (xi, ti) in x[..k].iter_mut().zip(&t[k * m..k * m + k]) {
        *xi = -ti;
    }
    for &b in above.iter().rev() {
        match b {
            Block::Real(i) => {
                let d = pivot(C64::new(t[i * m + i] - mu, 0.0), smin).re;
                let xi = x[i] / d;
                x[i] = xi;
                for (xr, tr) in x[..i].iter_mut().zip(&t[i * m..i * m + i]) {
                    *xr -= tr * xi;
                }
                guard_growth(&mut x[..=k], xi.abs());
            }
            Block::Pair(i) => {
                let r = |v: f64| C64::new(v, 0.0);
                let s = solve2(
                    [
                        [r(t[i * m + i] - mu), r(t[(i + 1) * m + i])],
                        [r(t[i * m + i + 1]), r(t[(i + 1) * m + i + 1] - mu)],
                    ],
                    [r(x[i]), r(x[i + 1])],
                    smin,
                );
                let (x0, x1) = (s[0].re, s[1].re);
                x[i] = x0;
                x[i + 1] = x1;
                let (c0, c1) = (&t[i * m..i * m + i], &t[(i + 1) * m..(i + 1) * m + i]);
                for ((xr, t0), t1) in x[..i].iter_mut().zip(c0).zip(c1) {
                    *xr -= t0 * x0 + t1 * x1;
                }
                guard_growth(&mut x[..=k], x0.abs().max(x1.abs()));
            }
        }
    }
}

/// Eigenvector of `t` for the complex eigenvalue `mu` of the 2 x 2 block at `k`, in `x`
/// (length k + 2): the block's null vector, then back substitution as in the real case.
fn back_substitute_complex(
    t: &[f64],
    m: usize,
    above: &[Block],
    k: usize,
    mu: C64,
    smin: f64,
    x: &mut [C64],
) {
    let (a, b, c, d) = (
        t[k * m + k],
        t[(k + 1) * m + k],
        t[k * m + k + 1],
        t[(k + 1) * m + k + 1],
    );
    // (a - mu) x0 + b x1 = 0 or c x0 + (d - mu) x1 = 0: the better-scaled of the two rows.
    let r1 = [C64::new(b, 0.0), mu - a];
    let r2 = [mu - d, C64::new(c, 0.0)];
    let norm = |v: &[C64; 2]| abs1(v[0]).max(abs1(v[1]));
    let top = if norm(&r1) >= norm(&r2) { r1 } else { r2 };
    x[k] = top[0];
    x[k + 1] = top[1];
    let (c0, c1) = (&t[k * m..k * m + k], &t[(k + 1) * m..(k + 1) * m + k]);
    for ((xr, t0), t1) in x[..k].iter_mut().zip(c0).zip(c1) {
        *xr = -(top[0] * t0 + top[1] * t1);
    }
    for &blk in above.iter().rev() {
        match blk {
            Block::Real(i) => {
                let xi = x[i] / pivot(C64::new(t[i * m + i], 0.0) - mu, smin);
                x[i] = xi;
                for (xr, tr) in x[..i].iter_mut().zip(&t[i * m..i * m + i]) {
                    *xr -= xi * tr;
                }
                guard_growth(&mut x[..k + 2], abs1(xi));
            }
            Block::Pair(i) => {
                let r = |v: f64| C64::new(v, 0.0);
                let s = solve2(
                    [
                        [r(t[i * m + i]) - mu, r(t[(i + 1) * m + i])],
                        [r(t[i * m + i + 1]), r(t[(i + 1) * m + i + 1]) - mu],
                    ],
                    [x[i], x[i + 1]],
                    smin,
                );
                x[i] = s[0];
                x[i + 1] = s[1];
                let (c0, c1) = (&t[i * m..i * m + i], &t[(i + 1) * m..(i + 1) * m + i]);
                for ((xr, t0), t1) in x[..i].iter_mut().zip(c0).zip(c1) {
                    *xr -= s[0] * t0 + s[1] * t1;
                }
                guard_growth(&mut x[..k + 2], abs1(s[0]).max(abs1(s[1])));
            }
        }
    }
}

fn failure(reason: String) -> ModelError {
    ModelError::ComplexModes { reason }
}

/// Real Schur form of F + sigma I: (sigma, Q, T). The first try is unshifted (sigma = 0):
/// [`super::schur`], with its exceptional shifts, converges on undamped systems, which
/// nalgebra's Schur form, used before, did not without a shift (a unit test checks the
/// exact frequencies of a rotated undamped system). Should the QR iteration still fail to
/// converge, one retry with the real shift sigma = w_min moves every eigenvalue by exactly
/// sigma (the caller takes it back) and so changes the iteration's path.
fn shifted_schur(
    f: &DMatrix<f64>,
    w: &[f64],
) -> Result<(f64, DMatrix<f64>, DMatrix<f64>), ModelError> {
    let m = f.nrows();
    let wmin = w.iter().fold(f64::INFINITY, |a, &b| a.min(b));
    for sigma in [0.0, wmin] {
        if !(sigma.is_finite() && sigma >= 0.0) {
            continue;
        }
        let mut a = f.clone();
        for i in 0..m {
            a[(i, i)] += sigma;
        }
        if let Some((q, t)) = super::schur::real_schur(&a) {
            return Ok((sigma, q, t));
        }
    }
    Err(failure(
        "the real Schur iteration did not converge (very heavy damping: lower \
         hoist_rope.damping_beta / comp_rope.damping_beta, or set sim.f_cut)"
            .into(),
    ))
}

/// Complex modes of q'' + C q' + diag(omega2) q, sorted by |lambda|. `c` must be symmetric.
///
/// The eigenproblem is solved by this crate's real Schur form ([`super::schur`]) rather
/// than a dense nonsymmetric eigensolver crate (faer): at the sizes sweeps use (n <= 40,
/// 2N <= 330) it is the faster of the two, and it adds nothing to the build.
///
/// The steps: the balanced first-order matrix and its shifted Schur form, the
/// eigenvectors of the Schur form ([`schur_vectors`]), their modal parts sorted by
/// |lambda| ([`modal_parts`]), then the modes normalised and checked
/// ([`normalised_modes`]).
pub fn complex_modes(omega2: &[f64], c: &DMatrix<f64>) -> Result<Vec<ComplexMode>, ModelError> {
    let n = omega2.len();
    if n == 0 {
        return Ok(Vec::new());
    }
    if c.nrows() != n || c.ncols() != n {
        return Err(failure(format!(
            "damping matrix is {} x {} for {n} modes",
            c.nrows(),
            c.ncols()
        )));
    }
    let w: Vec<f64> = omega2.iter().map(|&x| x.max(0.0).sqrt()).collect();
    let m = 2 * n;
    // Balanced coordinates [w q; q'] give F = [[0, W], [-W, -C]]: similar to the
    // first-order matrix, entries of one scale, and skew-symmetric when undamped.
    let mut f = DMatrix::<f64>::zeros(m, m);
    for i in 0..n {
        f[(i, n + i)] = w[i];
        f[(n + i, i)] = -w[i];
        for j in 0..n {
            f[(n + i, n + j)] = -c[(i, j)];
        }
    }
    let (sigma, q, t) = shifted_schur(&f, &w)?;
    let (x, eig) = schur_vectors(&t)?;
    let y = &q * &x;
    let (lambdas, vre, vim) = modal_parts(&w, sigma, &y, eig);
    normalised_modes(omega2, c, &lambdas, &vre, &vim)
}

/// Eigenvectors of a Schur form: the columns X, and (shifted eigenvalue, first column) of
/// each eigenvalue (a conjugate pair's (re, im) parts are two adjacent columns).
type SchurVectors = (DMatrix<f64>, Vec<(C64, usize)>);

/// The eigenvectors of the real Schur form `t` by back substitution: one column of X per
/// real eigenvalue, a (re, im) pair of columns per conjugate pair (2N columns in all),
/// and (shifted eigenvalue, column) of each.
fn schur_vectors(t: &DMatrix<f64>) -> Result<SchurVectors, ModelError> {
    let m = t.nrows();
    let blocks = blocks_of(t);
    let ts = t.as_slice();
    let mut x = DMatrix::<f64>::zeros(m, m);
    let mut eig: Vec<(C64, usize)> = Vec::with_capacity(m);
    let mut col = 0;
    let mut work = vec![C64::new(0.0, 0.0); m];
    for (bi, &b) in blocks.iter().enumerate() {
        let k = block_start(b);
        match b {
            Block::Real(_) => {
                let mu = ts[k * m + k];
                let smin = (f64::EPSILON * mu.abs()).max(f64::MIN_POSITIVE);
                let xc = &mut x.as_mut_slice()[col * m..(col + 1) * m];
                back_substitute_real(ts, m, &blocks[..bi], k, mu, smin, xc);
                eig.push((C64::new(mu, 0.0), col));
                col += 1;
            }
            Block::Pair(_) => {
                let mu = pair_eigenvalue(t, k).ok_or_else(|| {
                    failure(format!(
                        "a 2 x 2 Schur block at row {k} has real eigenvalues"
                    ))
                })?;
                let smin = (f64::EPSILON * abs1(mu)).max(f64::MIN_POSITIVE);
                let xw = &mut work[..k + 2];
                back_substitute_complex(ts, m, &blocks[..bi], k, mu, smin, xw);
                for (r, z) in xw.iter().enumerate() {
                    x[(r, col)] = z.re;
                    x[(r, col + 1)] = z.im;
                }
                eig.push((mu, col));
                col += 2;
            }
        }
    }
    Ok((x, eig))
}

/// The modal part v of each eigenvector y = [W v; lambda v] of the balanced first-order
/// matrix (columns of `y` as `eig` gives them, eigenvalues shifted by `sigma`), sorted by
/// |lambda|: the eigenvalues and the (re, im) parts of V (N x slots).
fn modal_parts(
    w: &[f64],
    sigma: f64,
    y: &DMatrix<f64>,
    eig: Vec<(C64, usize)>,
) -> (Vec<C64>, DMatrix<f64>, DMatrix<f64>) {
    let n = w.len();
    // Modal part of each eigenvector: y = [W v; lambda v]. Each component is read from the
    // half with the larger factor (w_i or |lambda|), where its relative error is smallest.
    // (lambda, |lambda|, column), sorted by |lambda|.
    let mut eig: Vec<(C64, f64, usize)> = eig
        .into_iter()
        .map(|(mu, col)| {
            let lambda = C64::new(mu.re - sigma, mu.im);
            (lambda, lambda.norm(), col)
        })
        .collect();
    eig.sort_by(|a, b| a.1.total_cmp(&b.1));
    let slots = eig.len();
    let mut lambdas = Vec::with_capacity(slots);
    let mut vre = DMatrix::<f64>::zeros(n, slots);
    let mut vim = DMatrix::<f64>::zeros(n, slots);
    for (j, &(lambda, ln, col)) in eig.iter().enumerate() {
        let complex = lambda.im != 0.0;
        for i in 0..n {
            let (row, div) = if w[i] >= ln {
                (i, C64::new(w[i], 0.0))
            } else {
                (n + i, lambda)
            };
            if complex {
                let z = C64::new(y[(row, col)], y[(row, col + 1)]) / div;
                vre[(i, j)] = z.re;
                vim[(i, j)] = z.im;
            } else {
                vre[(i, j)] = y[(row, col)] / div.re;
            }
        }
        lambdas.push(lambda);
    }
    (lambdas, vre, vim)
}

/// The complex modes from the eigenvalues and eigenvectors (V = `vre` + i `vim`) of
/// q'' + C q' + diag(omega2) q: A-orthogonal inside clusters, scaled, each checked by
/// its residual, and the count checked against the 2N states.
fn normalised_modes(
    omega2: &[f64],
    c: &DMatrix<f64>,
    lambdas: &[C64],
    vre: &DMatrix<f64>,
    vim: &DMatrix<f64>,
) -> Result<Vec<ComplexMode>, ModelError> {
    let (n, slots, m) = (omega2.len(), lambdas.len(), 2 * omega2.len());
    let cvre = c * vre;
    let cvim = c * vim;

    let cnorm = (0..n)
        .map(|i| c.row(i).iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let w2max = omega2.iter().fold(0.0_f64, |a, &b| a.max(b.abs()));
    let col_of = |mre: &DMatrix<f64>, mim: &DMatrix<f64>, j: usize| -> Vec<C64> {
        (0..n).map(|i| C64::new(mre[(i, j)], mim[(i, j)])).collect()
    };
    let mut modes: Vec<ComplexMode> = Vec::with_capacity(slots);
    // (v, C v) of the modes so far, for the cluster projections.
    let mut kept: Vec<(Vec<C64>, Vec<C64>)> = Vec::with_capacity(slots);
    for (j, &lambda) in lambdas.iter().enumerate() {
        let mut v = col_of(vre, vim, j);
        let mut cv = col_of(&cvre, &cvim, j);
        let real = lambda.im == 0.0;
        let cluster2 = (CLUSTER_TOLERANCE * lambda.norm().max(1.0)).powi(2);
        // Inside a cluster the computed vectors need not be A-orthogonal: remove the
        // components along earlier members in the A-form (same kind only, so a real
        // mode stays real).
        let mut projected = false;
        for (prev, (pv, pcv)) in modes.iter().zip(&kept) {
            let same_kind = (prev.lambda.im == 0.0) == real;
            if same_kind && (prev.lambda - lambda).norm_sqr() <= cluster2 {
                let form = dot(pv, &cv) + (prev.lambda + lambda) * dot(pv, &v);
                let proj = form / prev.a;
                for i in 0..n {
                    v[i] -= pv[i] * proj;
                    cv[i] -= pcv[i] * proj;
                }
                projected = true;
            }
        }
        if projected && real {
            // Round-off in proj's imaginary part must not make a real mode complex.
            for i in 0..n {
                v[i].im = 0.0;
                cv[i].im = 0.0;
            }
        }
        let vmax = v.iter().fold(0.0_f64, |a, z| a.max(z.norm_sqr())).sqrt();
        if !(vmax.is_finite() && vmax > 0.0) {
            return Err(failure(format!(
                "no eigenvector found for lambda = {lambda}"
            )));
        }
        let s = 1.0 / vmax;
        for i in 0..n {
            v[i] *= s;
            cv[i] *= s;
        }
        let a = dot(&v, &cv) + lambda * 2.0 * dot(&v, &v);
        if !(a.norm().is_finite() && a.norm() > 1e-300) {
            return Err(failure(format!(
                "degenerate (defective) mode at lambda = {lambda}"
            )));
        }
        let residual = (0..n)
            .map(|i| (lambda * lambda * v[i] + lambda * cv[i] + v[i] * omega2[i]).norm_sqr())
            .fold(0.0, f64::max)
            .sqrt();
        let scale = lambda.norm_sqr() + lambda.norm() * cnorm + w2max;
        if residual.is_nan() || residual > RESIDUAL_TOLERANCE * scale {
            return Err(failure(format!(
                "inaccurate eigenpair at lambda = {lambda} (relative residual {:.2e})",
                residual / scale
            )));
        }
        modes.push(ComplexMode {
            lambda,
            v: DVector::from_vec(v.clone()),
            a,
            weight: if real { 1.0 } else { 2.0 },
        });
        kept.push((v, cv));
    }
    let count: f64 = modes.iter().map(|m| m.weight).sum();
    if count as usize != m {
        return Err(failure(format!(
            "found {count} eigenvalues for a {m}-state system"
        )));
    }
    Ok(modes)
}

fn dot(a: &[C64], b: &[C64]) -> C64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solve2_pivots_and_solves() {
        let c = |re: f64, im: f64| C64::new(re, im);
        let a = [[c(1e-3, 0.0), c(2.0, 1.0)], [c(3.0, -1.0), c(4.0, 0.5)]];
        let x = [c(0.3, -0.2), c(-1.5, 0.7)];
        let b = [
            a[0][0] * x[0] + a[0][1] * x[1],
            a[1][0] * x[0] + a[1][1] * x[1],
        ];
        let got = solve2(a, b, 1e-300);
        for i in 0..2 {
            assert!((got[i] - x[i]).norm() < 1e-14, "{got:?}");
        }
    }

    #[test]
    fn back_substitution_gives_eigenvectors_of_a_quasi_triangular_matrix() {
        // Blocks: real 2, pair (1 +- 2i via [[1, 4], [-1, 1]]), real -3, and 2 again
        // (a repeat of the first: its back substitution needs the perturbed pivot).
        let t = DMatrix::from_row_slice(
            5,
            5,
            &[
                2.0, 0.5, -1.0, 0.3, 0.2, //
                0.0, 1.0, 4.0, 0.7, -0.4, //
                0.0, -1.0, 1.0, 0.1, 0.9, //
                0.0, 0.0, 0.0, -3.0, 0.6, //
                0.0, 0.0, 0.0, 0.0, 2.0, //
            ],
        );
        let blocks = blocks_of(&t);
        assert_eq!(
            blocks,
            vec![
                Block::Real(0),
                Block::Pair(1),
                Block::Real(3),
                Block::Real(4)
            ]
        );
        let ts = t.as_slice();
        let tc = t.map(|v| C64::new(v, 0.0));
        for (bi, &b) in blocks.iter().enumerate() {
            let k = block_start(b);
            let (mu, xv) = match b {
                Block::Real(_) => {
                    let mut x = vec![0.0; 5];
                    let mu = t[(k, k)];
                    back_substitute_real(ts, 5, &blocks[..bi], k, mu, 1e-15, &mut x);
                    (
                        C64::new(mu, 0.0),
                        x.iter().map(|&v| C64::new(v, 0.0)).collect(),
                    )
                }
                Block::Pair(_) => {
                    let mu = pair_eigenvalue(&t, k).unwrap();
                    assert!((mu - C64::new(1.0, 2.0)).norm() < 1e-15);
                    let mut x = vec![C64::new(0.0, 0.0); 5];
                    back_substitute_complex(ts, 5, &blocks[..bi], k, mu, 1e-15, &mut x[..k + 2]);
                    (mu, x)
                }
            };
            let xv = DVector::from_vec(xv);
            let r = &tc * &xv - &xv * mu;
            // The repeated eigenvalue's vector has a huge component along the first
            // one (this T is defective there), so judge relative to |x|.
            assert!(
                r.norm() <= 1e-12 * xv.norm(),
                "block {b:?}: residual {}",
                r.norm()
            );
        }
    }
}
