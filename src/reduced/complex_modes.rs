//! Complex (damped) modes of the modal second-order system q'' + C_r q' + diag(w^2) q = g(t),
//! via the symmetric linearisation A s' + B s = [g; 0], A = [[C_r, I], [I, 0]],
//! B = [[W^2, 0], [0, -I]] (s = [q; q']). Eigenvectors s_j = [v_j; lambda_j v_j] are
//! A-orthogonal under the plain (non-conjugate) transpose, so the decoupled modal
//! equations are z_j' = lambda_j z_j + v_j^T g / a_j with a_j = s_j^T A s_j: no inverse of
//! the eigenvector matrix is needed.
//!
//! nalgebra has no nonsymmetric eigenvector routine: eigenvalues come from its real Schur
//! form, eigenvectors from inverse iteration on the n x n quadratic pencil
//! Q(lambda) = lambda^2 I + lambda C_r + W^2, with A-orthogonalisation inside clusters.

use nalgebra::{Complex, DMatrix, DVector};

use crate::error::ModelError;

pub type C64 = Complex<f64>;

/// One decoupled complex mode (one member of a conjugate pair, or a real mode).
#[derive(Debug, Clone)]
pub struct ComplexMode {
    pub lambda: C64,
    /// Right eigenvector v (modal-coordinate part), normalised to max |v_i| = 1.
    pub v: DVector<C64>,
    /// a = v^T C_r v + 2 lambda v^T v.
    pub a: C64,
    /// 2 for a conjugate pair (the partner is implied), 1 for a real eigenvalue.
    pub weight: f64,
}

fn cdot(a: &DVector<C64>, b: &DVector<C64>) -> C64 {
    a.iter().zip(b.iter()).map(|(x, y)| x * y).sum()
}

/// s_j^T A s_k for s = [v; lambda v].
fn a_form(c: &DMatrix<C64>, vj: &DVector<C64>, lj: C64, vk: &DVector<C64>, lk: C64) -> C64 {
    cdot(vj, &(c * vk)) + (lj + lk) * cdot(vj, vk)
}

/// Complex modes of q'' + C q' + diag(omega2) q. `c` must be symmetric.
pub fn complex_modes(omega2: &[f64], c: &DMatrix<f64>) -> Result<Vec<ComplexMode>, ModelError> {
    let n = omega2.len();
    if n == 0 {
        return Ok(Vec::new());
    }
    // Balanced coordinates [w q; q'] give A' = [[0, W], [-W, -C]]: similar to the
    // first-order matrix, entries of one scale, and skew-symmetric when undamped.
    let mut a = DMatrix::<f64>::zeros(2 * n, 2 * n);
    for i in 0..n {
        let w = omega2[i].max(0.0).sqrt();
        a[(i, n + i)] = w;
        a[(n + i, i)] = -w;
        for j in 0..n {
            a[(n + i, n + j)] = -c[(i, j)];
        }
    }
    // A real shift: nalgebra's deflation test is relative to the diagonal, which is zero
    // for an undamped system (it would never deflate); eigenvalues move by exactly sigma.
    let sigma = omega2
        .iter()
        .fold(0.0_f64, |m, &w| m.max(w.max(0.0).sqrt()));
    for i in 0..2 * n {
        a[(i, i)] += sigma;
    }
    let schur = nalgebra::Schur::try_new(a, f64::EPSILON, 10_000).ok_or_else(|| {
        ModelError::ComplexModes {
            reason: "the real Schur iteration did not converge".into(),
        }
    })?;
    let mut lambdas: Vec<C64> = schur
        .complex_eigenvalues()
        .iter()
        .map(|l| l - sigma)
        .filter(|l| l.im >= 0.0)
        .collect();
    // Schur's 1x1 blocks give exactly real eigenvalues; 2x2 blocks give conjugate pairs.
    lambdas.sort_by(|x, y| x.norm().total_cmp(&y.norm()));
    let cc: DMatrix<C64> = c.map(|x| C64::new(x, 0.0));
    let scale = omega2.iter().fold(1.0_f64, |m, &w| m.max(w.abs()));
    let mut modes: Vec<ComplexMode> = Vec::with_capacity(lambdas.len());
    for &lambda in &lambdas {
        let mut v = inverse_iteration(omega2, &cc, lambda, scale)?;
        // Inside a cluster, inverse iteration can return (nearly) the same vector twice:
        // remove the components along earlier cluster members in the A-form.
        for prev in &modes {
            if (prev.lambda - lambda).norm() <= 1e-6 * lambda.norm().max(1.0) {
                let proj = a_form(&cc, &prev.v, prev.lambda, &v, lambda) / prev.a;
                v -= &prev.v * proj;
            }
        }
        let vmax = v.iter().fold(0.0_f64, |m, x| m.max(x.norm()));
        if !(vmax.is_finite() && vmax > 0.0) {
            return Err(ModelError::ComplexModes {
                reason: format!("no eigenvector found for lambda = {lambda}"),
            });
        }
        v /= C64::new(vmax, 0.0);
        let am = a_form(&cc, &v, lambda, &v, lambda);
        if !(am.norm().is_finite() && am.norm() > 1e-300) {
            return Err(ModelError::ComplexModes {
                reason: format!("degenerate (defective) mode at lambda = {lambda}"),
            });
        }
        modes.push(ComplexMode {
            lambda,
            v,
            a: am,
            weight: if lambda.im > 0.0 { 2.0 } else { 1.0 },
        });
    }
    let count: f64 = modes.iter().map(|m| m.weight).sum();
    if count as usize != 2 * n {
        return Err(ModelError::ComplexModes {
            reason: format!("found {count} eigenvalues for a {}-state system", 2 * n),
        });
    }
    Ok(modes)
}

/// Solves Q(sigma) x = rhs twice with sigma the (Schur-accurate) eigenvalue.
fn inverse_iteration(
    omega2: &[f64],
    c: &DMatrix<C64>,
    lambda: C64,
    scale: f64,
) -> Result<DVector<C64>, ModelError> {
    let n = omega2.len();
    // A shift a hair off the eigenvalue keeps the LU factor finite; the solve still
    // amplifies the wanted direction by ~1e10.
    let sigma = lambda + C64::new(1e-11, 1e-11) * lambda.norm().max(scale.sqrt() * 1e-6);
    let mut q = c * sigma;
    for i in 0..n {
        q[(i, i)] += sigma * sigma + C64::new(omega2[i], 0.0);
    }
    let lu = q.lu();
    // A start vector with no special symmetry.
    let mut x = DVector::from_fn(n, |i, _| C64::new(1.0 + 0.37 * (i as f64 * 1.3).sin(), 0.0));
    for _ in 0..2 {
        let y = lu.solve(&x).ok_or_else(|| ModelError::ComplexModes {
            reason: format!("singular pencil at lambda = {lambda}"),
        })?;
        let norm = y.iter().fold(0.0_f64, |m, z| m.max(z.norm()));
        if !(norm.is_finite() && norm > 0.0) {
            return Err(ModelError::ComplexModes {
                reason: format!("inverse iteration failed at lambda = {lambda}"),
            });
        }
        x = y / C64::new(norm, 0.0);
    }
    Ok(x)
}
