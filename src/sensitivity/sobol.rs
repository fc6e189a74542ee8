//! Sobol indices from a Saltelli design (rows per base point A, AB_1..AB_k,
//! [BA_1..BA_k], B): S1 by Saltelli et al. (2010), ST by Jansen (1999), S2 by Saltelli
//! (2002), all normalised by the variance of the A and B rows, as SALib's `sobol.analyze`.
//! The output is standardised first (Saltelli-type estimators are biased for an
//! uncentred output, e.g. a rope stress of 350 MPa varying by 1 MPa). A grouped design
//! gives the same indices per group (a group's columns move together in `AB_g`).

use super::bootstrap::{bootstrap_terms, weighted_means};
use super::indices::{
    exclusion_of, Estimate, Exclusions, Indices, OutputAnalysis, SobolFactor, SobolPair,
    SobolResult,
};
use super::method::AnalysisMethod;
use super::samples::Samples;
use super::settings::Settings;
use crate::sweep::design::Design;

/// Index layout: S1 (k), ST (k), S2 (k (k - 1) / 2 when second order), sum of S1; and
/// the per-base-point terms they are functions of.
struct Layout {
    k: usize,
    rows: usize,
    second: bool,
}

impl Layout {
    fn pairs(&self) -> usize {
        if self.second {
            self.k * (self.k - 1) / 2
        } else {
            0
        }
    }

    /// Estimates per analysis.
    fn len(&self) -> usize {
        2 * self.k + self.pairs() + 1
    }

    /// Terms per base point: a + b, a^2 + b^2, b (AB_i - a) (k), (a - AB_i)^2 (k), and with
    /// second order a b and BA_i AB_j (i < j).
    fn terms(&self) -> usize {
        2 + 2 * self.k + if self.second { 1 + self.pairs() } else { 0 }
    }

    /// Appends the terms of one base point's rows `r` (A, AB.., [BA..], B).
    fn push_terms(&self, r: &[f64], out: &mut Vec<f64>) {
        let (k, rows) = (self.k, self.rows);
        let (a, b) = (r[0], r[rows - 1]);
        out.push(a + b);
        out.push(a * a + b * b);
        out.extend((0..k).map(|i| b * (r[1 + i] - a)));
        out.extend((0..k).map(|i| (a - r[1 + i]) * (a - r[1 + i])));
        if self.second {
            out.push(a * b);
            for i in 0..k {
                let bai = r[1 + k + i];
                out.extend((i + 1..k).map(|j| bai * r[1 + j]));
            }
        }
    }

    /// The estimators from the terms' means: S1 = mean b (AB_i - a) / V (Saltelli 2010),
    /// ST = mean (a - AB_i)^2 / 2V (Jansen 1999), S2 = (mean BA_i AB_j - mean a b) / V
    /// minus S1_i and S1_j (Saltelli 2002), V the variance of the A and B rows together.
    /// All NaN when V is not positive.
    fn finish(&self, means: &[f64], out: &mut Vec<f64>) {
        let k = self.k;
        let mean = means[0] / 2.0;
        let var = means[1] / 2.0 - mean * mean;
        if var.is_nan() || var <= 0.0 {
            out.extend(std::iter::repeat_n(f64::NAN, self.len()));
            return;
        }
        let start = out.len();
        out.extend(means[2..2 + k].iter().map(|v| v / var));
        out.extend(means[2 + k..2 + 2 * k].iter().map(|v| 0.5 * v / var));
        if self.second {
            let ab = means[2 + 2 * k];
            let mut p = 3 + 2 * k;
            for i in 0..k {
                for j in i + 1..k {
                    let s2 = (means[p] - ab) / var - out[start + i] - out[start + j];
                    out.push(s2);
                    p += 1;
                }
            }
        }
        let sum = out[start..start + k].iter().sum();
        out.push(sum);
    }
}

/// Sobol indices of one output (`y[p]` for design point `p`).
pub fn analyse_output(
    design: &Design,
    samples: &Samples,
    y: &[f64],
    name: &str,
    settings: &Settings,
) -> OutputAnalysis {
    // A grouped design's columns are its groups: the same estimators on their blocks.
    let keys: Vec<String> = match design.groups() {
        Some(g) => g.names.clone(),
        None => design.keys().iter().map(|s| s.to_string()).collect(),
    };
    let (n_base, rows) = design.saltelli_shape().unwrap_or((0, 0));
    let n_base = n_base as usize;
    let lay = Layout {
        k: keys.len(),
        rows,
        second: rows == 2 * keys.len() + 2,
    };
    let mut ex = Exclusions {
        units: n_base,
        ..Exclusions::default()
    };
    // Gather the usable base points contiguously and standardise them.
    let mut data = Vec::with_capacity(n_base * rows);
    let mut half = 0;
    for j in 0..n_base {
        match exclusion_of(samples, y, j * rows..(j + 1) * rows) {
            Some(count) => count(&mut ex),
            None => {
                data.extend_from_slice(&y[j * rows..(j + 1) * rows]);
                if j < n_base / 2 {
                    half += 1;
                }
            }
        }
    }
    let used = data.len() / rows.max(1);
    let mut out = OutputAnalysis::start(name, AnalysisMethod::Sobol, ex, used, n_base);
    if out.note.is_some() {
        return out;
    }
    let m = data.iter().sum::<f64>() / data.len() as f64;
    let sd = (data.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / data.len() as f64).sqrt();
    if sd.is_nan() || sd <= 0.0 {
        out.note = Some(format!(
            "{name} is constant ({m}) over the design: no factor changes it"
        ));
        return out;
    }
    for v in &mut data {
        *v = (*v - m) / sd;
    }
    // A and B rows' own mean and variance, in the output's units.
    let (mut ab_sum, mut ab_sum2) = (0.0, 0.0);
    for r in data.chunks_exact(rows) {
        for v in [r[0], r[rows - 1]] {
            let x = v * sd + m;
            ab_sum += x;
            ab_sum2 += x * x;
        }
    }
    let ab_mean = ab_sum / (2 * used) as f64;
    let ab_var = ab_sum2 / (2 * used) as f64 - ab_mean * ab_mean;
    let mut terms = Vec::with_capacity(used * lay.terms());
    for r in data.chunks_exact(rows) {
        lay.push_terms(r, &mut terms);
    }
    let m = lay.terms();
    let mut means = vec![0.0; m];
    let mut point = Vec::with_capacity(lay.len());
    weighted_means(&terms, m, None, used, &mut means);
    lay.finish(&means, &mut point);
    if !point[0].is_finite() {
        out.note = Some(format!(
            "{name} does not vary over the A and B rows: the indices are undefined"
        ));
        return out;
    }
    // Convergence: the usable base points among the first N/2 come first in `terms`.
    let mut halfv = Vec::with_capacity(lay.len());
    if half >= 2 {
        weighted_means(&terms, m, None, half, &mut means);
        lay.finish(&means, &mut halfv);
    }
    let half_ok = halfv.first().is_some_and(|v| v.is_finite());
    let ci = bootstrap_terms(&terms, m, lay.len(), settings, |means, o| {
        lay.finish(means, o)
    });
    let est = |c: usize| Estimate {
        value: point[c],
        ci: ci.as_ref().map(|v| v[c]),
    };
    let k = lay.k;
    let factors = keys
        .iter()
        .enumerate()
        .map(|(i, key)| SobolFactor {
            factor: key.clone(),
            s1: est(i),
            st: est(k + i),
            s1_half: half_ok.then(|| halfv[i]),
            st_half: half_ok.then(|| halfv[k + i]),
        })
        .collect();
    let mut pairs = Vec::new();
    if lay.second {
        let mut c = 2 * k;
        for i in 0..k {
            for j in i + 1..k {
                pairs.push(SobolPair {
                    a: keys[i].clone(),
                    b: keys[j].clone(),
                    s2: est(c),
                });
                c += 1;
            }
        }
    }
    out.indices = Some(Indices::Sobol(SobolResult {
        base_points: used,
        half_base_points: if half_ok { half } else { 0 },
        mean: ab_mean,
        variance: ab_var,
        factors,
        pairs,
        sum_s1: est(lay.len() - 1),
    }));
    out
}
