//! Groups of factors, as SALib's `groups` (the partition itself is
//! [`crate::sweep::design::Groups`]): the Sobol and Morris designs move a whole group
//! where they would move one factor, and the indices are per group. Here: the grouped
//! Saltelli rows from A and B, grouped Sobol indices from their outputs, and grouped
//! Morris statistics from any grouped trajectories.
//!
//! Sobol: per base point `A`, `AB_g` for each group `g` (`A` with group `g`'s columns
//! from `B`), then `BA_g` with second order, then `B` (SALib's `saltelli.sample` with
//! groups); `S1_g` (Saltelli 2010), `ST_g` (Jansen 1999), `S2_gh` (Saltelli 2002) on the
//! standardised output, as the ungrouped analysis computes them. Morris: a step moves all
//! of one group's factors; each member gets the elementary effect `dy / dx_i`, and the
//! group's `mu` and `mu*` are the means over its members, `sigma` that of a
//! single-member group (NaN otherwise), as SALib reports them.

use super::{
    check_output, estimates, Bootstrap, Estimate, EstimatorError, IndexTable, Inputs, Term,
};
use crate::sensitivity::{bootstrap_terms, weighted_means};
pub use crate::sweep::design::Groups;

/// Rows per base point of a grouped Saltelli design.
pub fn saltelli_rows_per_point(groups: &Groups, second_order: bool) -> usize {
    if second_order {
        2 * groups.count() + 2
    } else {
        groups.count() + 2
    }
}

/// The grouped Saltelli rows from base matrices `a` and `b` (row-major `N x D` each).
pub fn saltelli_group_rows(a: &[f64], b: &[f64], groups: &Groups, second_order: bool) -> Vec<f64> {
    let d = groups.factors();
    let mut out = Vec::with_capacity(a.len() * saltelli_rows_per_point(groups, second_order));
    for (ra, rb) in a.chunks_exact(d).zip(b.chunks_exact(d)) {
        out.extend_from_slice(ra);
        let mix = |out: &mut Vec<f64>, from: &[f64], into: &[f64], g: usize| {
            out.extend((0..d).map(|i| {
                if groups.of_factor[i] == g {
                    from[i]
                } else {
                    into[i]
                }
            }));
        };
        for g in 0..groups.count() {
            mix(&mut out, rb, ra, g);
        }
        if second_order {
            for g in 0..groups.count() {
                mix(&mut out, ra, rb, g);
            }
        }
        out.extend_from_slice(rb);
    }
    out
}

/// Grouped Sobol indices of outputs `y` in the layout of [`saltelli_group_rows`]: terms
/// `Group` (columns `S1`, `ST`) and with second order `Pair` of groups (column `S2`).
pub fn sobol(
    y: &[f64],
    groups: &Groups,
    second_order: bool,
    boot: &Bootstrap,
) -> Result<IndexTable, EstimatorError> {
    const METHOD: &str = "sobol (groups)";
    boot.validate(METHOD)?;
    let g = groups.count();
    let rows = saltelli_rows_per_point(groups, second_order);
    if !y.len().is_multiple_of(rows) {
        return Err(EstimatorError::Layout {
            method: METHOD,
            design: "grouped saltelli",
            reason: format!(
                "{} outputs are not whole base points of {rows} rows",
                y.len()
            ),
        });
    }
    let base = y.len() / rows;
    super::check_rows(
        METHOD,
        base,
        2,
        "use at least 2 base points; thousands give tight intervals",
    )?;
    check_output(METHOD, y)?;
    let n = y.len() as f64;
    let mean = y.iter().sum::<f64>() / n;
    let sd = (y.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n).sqrt();
    let pairs: Vec<(usize, usize)> = if second_order {
        (0..g)
            .flat_map(|i| (i + 1..g).map(move |j| (i, j)))
            .collect()
    } else {
        Vec::new()
    };
    // Terms per base point: a + b, a^2 + b^2, b (AB_g - a), (a - AB_g)^2, [a b, BA_g AB_h].
    let m = 2 + 2 * g + if second_order { 1 + pairs.len() } else { 0 };
    let mut terms = Vec::with_capacity(base * m);
    for r in y.chunks_exact(rows) {
        let z = |v: f64| (v - mean) / sd;
        let (a, b) = (z(r[0]), z(r[rows - 1]));
        let ab = |i: usize| z(r[1 + i]);
        terms.push(a + b);
        terms.push(a * a + b * b);
        terms.extend((0..g).map(|i| b * (ab(i) - a)));
        terms.extend((0..g).map(|i| (a - ab(i)) * (a - ab(i))));
        if second_order {
            terms.push(a * b);
            terms.extend(pairs.iter().map(|&(i, j)| z(r[1 + g + i]) * ab(j)));
        }
    }
    let finish = |t: &[f64], out: &mut Vec<f64>| {
        let mu = t[0] / 2.0;
        let var = t[1] / 2.0 - mu * mu;
        let s1: Vec<f64> = (0..g).map(|i| t[2 + i] / var).collect();
        out.extend_from_slice(&s1);
        out.extend((0..g).map(|i| 0.5 * t[2 + g + i] / var));
        for (p, &(i, j)) in pairs.iter().enumerate() {
            out.push((t[3 + 2 * g + p] - t[2 + 2 * g]) / var - s1[i] - s1[j]);
        }
    };
    let comps = 2 * g + pairs.len();
    let mut means = vec![0.0; m];
    weighted_means(&terms, m, None, base, &mut means);
    let mut point = Vec::with_capacity(comps);
    finish(&means, &mut point);
    let ci = bootstrap_terms(&terms, m, comps, &boot.settings(), finish);
    let est = estimates(&point, ci.as_deref());
    let nan = Estimate {
        value: f64::NAN,
        ci: None,
    };
    let mut table_terms: Vec<Term> = (0..g).map(|group| Term::Group { group }).collect();
    let mut values: Vec<Vec<Estimate>> = (0..g).map(|i| vec![est[i], est[g + i], nan]).collect();
    for (p, &(a, b)) in pairs.iter().enumerate() {
        table_terms.push(Term::Pair { a, b });
        values.push(vec![nan, nan, est[2 * g + p]]);
    }
    Ok(IndexTable {
        method: "sobol",
        rows: y.len(),
        columns: vec!["S1", "ST", "S2"],
        terms: table_terms,
        values,
        notes: if second_order {
            vec!["pairs are pairs of groups".into()]
        } else {
            Vec::new()
        },
    })
}

/// Grouped Morris statistics from trajectories of `G + 1` rows, each step moving the
/// factors of one group (any order, any direction): terms `Group`, columns `mu`, `mu_star`
/// (with its bootstrap interval over trajectories) and `sigma`.
pub fn morris(
    x: &Inputs,
    y: &[f64],
    groups: &Groups,
    boot: &Bootstrap,
) -> Result<IndexTable, EstimatorError> {
    const METHOD: &str = "morris (groups)";
    boot.validate(METHOD)?;
    let (g, d) = (groups.count(), groups.factors());
    if x.factors() != d || x.rows() != y.len() {
        return Err(EstimatorError::Lengths {
            method: METHOD,
            inputs: x.rows(),
            outputs: y.len(),
        });
    }
    let per = g + 1;
    if !y.len().is_multiple_of(per) {
        return Err(EstimatorError::Layout {
            method: METHOD,
            design: "grouped morris",
            reason: format!("{} rows are not whole trajectories of {per} rows", y.len()),
        });
    }
    let r = y.len() / per;
    super::check_rows(
        METHOD,
        r,
        2,
        "use at least 2 trajectories; 20 or more are usual",
    )?;
    check_output(METHOD, y)?;
    // ee[t * d + i]: elementary effect of factor i on trajectory t.
    let mut ee = vec![0.0; r * d];
    for t in 0..r {
        let mut moved_groups = vec![false; g];
        for s in 0..g {
            let (p, q) = (x.row(t * per + s), x.row(t * per + s + 1));
            let changed: Vec<usize> = (0..d).filter(|&i| p[i] != q[i]).collect();
            let group = changed.first().map(|&i| groups.of_factor[i]);
            let whole = group.is_some_and(|gr| changed == groups.members(gr) && !moved_groups[gr]);
            let Some(gr) = group.filter(|_| whole) else {
                return Err(EstimatorError::Layout {
                    method: METHOD,
                    design: "grouped morris",
                    reason: format!(
                        "step {s} of trajectory {t} must move exactly the factors of one group not moved before"
                    ),
                });
            };
            moved_groups[gr] = true;
            let dy = y[t * per + s + 1] - y[t * per + s];
            for &i in &changed {
                ee[t * d + i] = dy / (q[i] - p[i]);
            }
        }
    }
    let abs: Vec<f64> = ee.iter().map(|e| e.abs()).collect();
    let group_mean = |per_factor: &[f64], out: &mut Vec<f64>| {
        out.extend((0..g).map(|gr| {
            let mem = groups.members(gr);
            mem.iter().map(|&i| per_factor[i]).sum::<f64>() / mem.len() as f64
        }));
    };
    let mut mu_star_f = vec![0.0; d];
    weighted_means(&abs, d, None, r, &mut mu_star_f);
    let mut mu_f = vec![0.0; d];
    weighted_means(&ee, d, None, r, &mut mu_f);
    let (mut mu, mut mu_star) = (Vec::new(), Vec::new());
    group_mean(&mu_f, &mut mu);
    group_mean(&mu_star_f, &mut mu_star);
    let ci = bootstrap_terms(&abs, d, g, &boot.settings(), group_mean);
    let ms = estimates(&mu_star, ci.as_deref());
    let values = (0..g)
        .map(|gr| {
            let mem = groups.members(gr);
            let sigma = if mem.len() == 1 {
                let i = mem[0];
                let ss: f64 = (0..r).map(|t| (ee[t * d + i] - mu_f[i]).powi(2)).sum();
                (ss / (r - 1) as f64).sqrt()
            } else {
                f64::NAN
            };
            vec![
                Estimate {
                    value: mu[gr],
                    ci: None,
                },
                ms[gr],
                Estimate {
                    value: sigma,
                    ci: None,
                },
            ]
        })
        .collect();
    Ok(IndexTable {
        method: "morris",
        rows: y.len(),
        columns: vec!["mu", "mu_star", "sigma"],
        terms: (0..g).map(|group| Term::Group { group }).collect(),
        values,
        notes: Vec::new(),
    })
}
