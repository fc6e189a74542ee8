//! The threshold (cyclic) Jacobi eigenvalue method for real symmetric matrices, the
//! paper's solver (section 2.6): sweeps over all off-diagonal pairs in row order, rotating
//! only those above a threshold that shrinks as the matrix diagonalises.

use nalgebra::DMatrix;

/// Eigen-decomposition A = V diag(values) V^T, unsorted.
#[derive(Debug, Clone)]
pub struct JacobiEigen {
    pub values: Vec<f64>,
    pub vectors: DMatrix<f64>,
    /// Sweeps taken.
    pub sweeps: usize,
    /// Rotations applied (pairs below the threshold are skipped).
    pub rotations: usize,
}

/// Most sweeps before giving up; quadratic convergence needs 6-10 for the sizes here.
pub const MAX_SWEEPS: usize = 60;

/// Diagonalises the symmetric matrix `a` (only its upper triangle is read).
///
/// Threshold rule (Rutishauser; as in Numerical Recipes' `jacobi`): during the first three
/// sweeps a pair (p, q) is rotated only if |a_pq| > 0.2 S / n^2 with S the sum of
/// |off-diagonal| at the sweep's start; afterwards every non-negligible pair is rotated.
/// An element far below both diagonal entries is set to zero without a rotation.
/// Stops when the off-diagonal sum underflows relative to the diagonal, returns `None` if
/// it does not converge in [`MAX_SWEEPS`] or the input is not finite.
pub fn threshold_jacobi(a: &DMatrix<f64>) -> Option<JacobiEigen> {
    let n = a.nrows();
    if n != a.ncols() || a.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let mut m = a.clone();
    for i in 0..n {
        for j in 0..i {
            m[(i, j)] = m[(j, i)];
        }
    }
    let mut v = DMatrix::<f64>::identity(n, n);
    let mut rotations = 0;
    let scale: f64 = (0..n)
        .map(|i| m[(i, i)].abs())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    for sweep in 0..MAX_SWEEPS {
        let mut off = 0.0;
        for p in 0..n {
            for q in p + 1..n {
                off += m[(p, q)].abs();
            }
        }
        if off <= f64::EPSILON * f64::EPSILON * scale || off == 0.0 {
            let values = (0..n).map(|i| m[(i, i)]).collect();
            return Some(JacobiEigen {
                values,
                vectors: v,
                sweeps: sweep,
                rotations,
            });
        }
        let threshold = if sweep < 3 {
            0.2 * off / (n * n) as f64
        } else {
            0.0
        };
        for p in 0..n {
            for q in p + 1..n {
                let apq = m[(p, q)];
                let g = 100.0 * apq.abs();
                let (app, aqq) = (m[(p, p)], m[(q, q)]);
                // Negligible against both diagonal entries: drop it (after the warm-up).
                if sweep > 3 && app.abs() + g == app.abs() && aqq.abs() + g == aqq.abs() {
                    m[(p, q)] = 0.0;
                    m[(q, p)] = 0.0;
                    continue;
                }
                if apq.abs() <= threshold || apq == 0.0 {
                    continue;
                }
                // Rotation angle from theta = (a_qq - a_pp) / (2 a_pq), t = tan(phi),
                // the smaller root for stability.
                let h = aqq - app;
                let t = if h.abs() + g == h.abs() {
                    apq / h
                } else {
                    let theta = 0.5 * h / apq;
                    let t = 1.0 / (theta.abs() + (1.0 + theta * theta).sqrt());
                    if theta < 0.0 {
                        -t
                    } else {
                        t
                    }
                };
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = t * c;
                let tau = s / (1.0 + c);
                m[(p, p)] = app - t * apq;
                m[(q, q)] = aqq + t * apq;
                m[(p, q)] = 0.0;
                m[(q, p)] = 0.0;
                for r in 0..n {
                    if r != p && r != q {
                        let (arp, arq) = (m[(r, p)], m[(r, q)]);
                        let np = arp - s * (arq + tau * arp);
                        let nq = arq + s * (arp - tau * arq);
                        m[(r, p)] = np;
                        m[(p, r)] = np;
                        m[(r, q)] = nq;
                        m[(q, r)] = nq;
                    }
                    let (vrp, vrq) = (v[(r, p)], v[(r, q)]);
                    v[(r, p)] = vrp - s * (vrq + tau * vrp);
                    v[(r, q)] = vrq + s * (vrp - tau * vrq);
                }
                rotations += 1;
            }
        }
    }
    None
}
