//! Matrix Market export (`coordinate real symmetric`, lower triangle, 1-based), readable
//! by `scipy.io.mmread`. Hand-written: the format is a header line and one line per
//! non-zero, less code than adapting a crate's sparse type.

use nalgebra::DMatrix;

/// The Matrix Market text of a symmetric matrix (lower triangle only).
pub fn to_matrix_market(a: &DMatrix<f64>, comment: &str) -> String {
    let n = a.nrows();
    let mut entries = Vec::new();
    for j in 0..n {
        for i in j..n {
            let v = a[(i, j)];
            if v != 0.0 {
                entries.push((i + 1, j + 1, v));
            }
        }
    }
    let mut s = String::with_capacity(32 * entries.len() + 128);
    s.push_str("%%MatrixMarket matrix coordinate real symmetric\n");
    for line in comment.lines() {
        s.push_str(&format!("% {line}\n"));
    }
    s.push_str(&format!("{n} {n} {}\n", entries.len()));
    for (i, j, v) in entries {
        // {:e} round-trips f64 exactly.
        s.push_str(&format!("{i} {j} {v:e}\n"));
    }
    s
}

/// Parses what [`to_matrix_market`] writes (for tests and round trips).
pub fn from_matrix_market(text: &str) -> Option<DMatrix<f64>> {
    let mut lines = text.lines().filter(|l| !l.starts_with('%'));
    let dims: Vec<usize> = lines
        .next()?
        .split_whitespace()
        .filter_map(|x| x.parse().ok())
        .collect();
    let (n, m) = (*dims.first()?, *dims.get(1)?);
    let mut a = DMatrix::zeros(n, m);
    for l in lines {
        let f: Vec<&str> = l.split_whitespace().collect();
        let (i, j, v): (usize, usize, f64) = (
            f.first()?.parse().ok()?,
            f.get(1)?.parse().ok()?,
            f.get(2)?.parse().ok()?,
        );
        a[(i - 1, j - 1)] = v;
        a[(j - 1, i - 1)] = v;
    }
    Some(a)
}
