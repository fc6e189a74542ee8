//! Morris screening: the elementary effect of factor `i` on trajectory `t` is the change
//! of the output when `i` alone moves up one step, divided by the step in unit space
//! (so it is in output units per full range of the factor, as SALib's), then
//! mu = mean EE, mu* = mean |EE| (Campolongo et al. 2007) and sigma = standard deviation
//! of EE (n - 1), with a percentile-bootstrap interval on mu* over trajectories.
//!
//! In a grouped design a step moves a whole group: each member gets the elementary
//! effect of that step over its own unit step, and a group's mu and mu* are the means
//! over its members (with mu*'s interval bootstrapped the same way), its sigma that of a
//! one-member group and undefined otherwise, as SALib reports groups.

use super::bootstrap::{bootstrap_terms, weighted_means};
use super::indices::{
    exclusion_of, Estimate, Exclusions, Indices, MorrisFactor, MorrisResult, OutputAnalysis,
};
use super::method::AnalysisMethod;
use super::samples::Samples;
use super::settings::Settings;
use crate::sweep::design::Design;

/// Elementary effects of one output, `ee[t * k + i]` for the usable trajectories, and
/// how many of them lie in the first half of the design.
fn effects(
    design: &Design,
    samples: &Samples,
    y: &[f64],
    ex: &mut Exclusions,
) -> (Vec<f64>, usize) {
    let k = design.axes().len();
    let (r, delta) = design.morris_shape().unwrap_or((0, 0.0));
    let r = r as usize;
    let per = design.units_per_step() + 1;
    let mut ee = Vec::with_capacity(r * k);
    let mut half = 0;
    for t in 0..r {
        if let Some(count) = exclusion_of(samples, y, t * per..(t + 1) * per) {
            count(ex);
            continue;
        }
        let Some(tr) = design.morris_trajectory(t as u64) else {
            ex.missing += 1;
            continue;
        };
        let start = ee.len();
        ee.resize(start + k, 0.0);
        let pts = &y[t * per..(t + 1) * per];
        for (i, &s) in tr.rank.iter().enumerate() {
            // The actual unit step (delta up to rounding), signed by the direction.
            let du = tr.unit(i, s + 1, delta) - tr.unit(i, s, delta);
            ee[start + i] = (pts[s + 1] - pts[s]) / du;
        }
        if t < r / 2 {
            half += 1;
        }
    }
    (ee, half)
}

/// mu and sigma (n - 1) of factor `i`'s elementary effects over `used` trajectories.
fn mu_sigma(ee: &[f64], k: usize, i: usize, used: usize) -> (f64, f64) {
    let col = || ee.chunks_exact(k).map(move |row| row[i]);
    let mu = col().sum::<f64>() / used as f64;
    let var = col().map(|e| (e - mu) * (e - mu)).sum::<f64>() / (used - 1) as f64;
    (mu, var.sqrt())
}

/// Morris statistics of one output (`y[p]` for design point `p`).
pub fn analyse_output(
    design: &Design,
    samples: &Samples,
    y: &[f64],
    name: &str,
    settings: &Settings,
) -> OutputAnalysis {
    let keys: Vec<String> = design.keys().iter().map(|s| s.to_string()).collect();
    let k = keys.len();
    let (r, delta) = design.morris_shape().unwrap_or((0, 0.0));
    let mut ex = Exclusions {
        units: r as usize,
        ..Exclusions::default()
    };
    let (ee, half) = effects(design, samples, y, &mut ex);
    let used = ee.len() / k.max(1);
    let mut out = OutputAnalysis::start(name, AnalysisMethod::Morris, ex, used, r as usize);
    if out.note.is_some() {
        return out;
    }
    // mu* is the mean of |EE|: bootstrap over trajectories on those terms.
    let abs: Vec<f64> = ee.iter().map(|e| e.abs()).collect();
    let mut ms = vec![0.0; k];
    weighted_means(&abs, k, None, used, &mut ms);
    let half_ok = half >= 2;
    let mut ms_half = vec![0.0; k];
    if half_ok {
        weighted_means(&abs, k, None, half, &mut ms_half);
    }
    let factors = match design.groups() {
        None => {
            let ci = bootstrap_terms(&abs, k, k, settings, |means, o| o.extend_from_slice(means));
            keys.iter()
                .enumerate()
                .map(|(i, key)| {
                    let (mu, sigma) = mu_sigma(&ee, k, i, used);
                    MorrisFactor {
                        factor: key.clone(),
                        mu,
                        mu_star: Estimate {
                            value: ms[i],
                            ci: ci.as_ref().map(|v| v[i]),
                        },
                        sigma,
                        mu_star_half: half_ok.then(|| ms_half[i]),
                    }
                })
                .collect()
        }
        Some(groups) => {
            let members: Vec<Vec<usize>> = (0..groups.count()).map(|g| groups.members(g)).collect();
            let mean_of =
                |v: &[f64], m: &[usize]| m.iter().map(|&i| v[i]).sum::<f64>() / m.len() as f64;
            let ci = bootstrap_terms(&abs, k, members.len(), settings, |means, o| {
                o.extend(members.iter().map(|m| mean_of(means, m)));
            });
            members
                .iter()
                .enumerate()
                .map(|(g, m)| {
                    let per: Vec<(f64, f64)> =
                        m.iter().map(|&i| mu_sigma(&ee, k, i, used)).collect();
                    MorrisFactor {
                        factor: groups.names[g].clone(),
                        mu: per.iter().map(|p| p.0).sum::<f64>() / m.len() as f64,
                        mu_star: Estimate {
                            value: mean_of(&ms, m),
                            ci: ci.as_ref().map(|v| v[g]),
                        },
                        sigma: if m.len() == 1 { per[0].1 } else { f64::NAN },
                        mu_star_half: half_ok.then(|| mean_of(&ms_half, m)),
                    }
                })
                .collect()
        }
    };
    out.indices = Some(Indices::Morris(MorrisResult {
        trajectories: used,
        half_trajectories: if half_ok { half } else { 0 },
        delta,
        factors,
    }));
    out
}
