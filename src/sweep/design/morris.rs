//! Morris trajectories: counter-based candidates and the spread optimisation.

use super::groups::Groups;
use super::method::morris_delta;
use super::random::{hash, SplitMix64};

/// One Morris trajectory in unit space: where it starts, which way each factor
/// moves and in which order.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// The lower of the two levels each factor takes (`x*` of Morris 1991).
    pub low: Vec<f64>,
    /// True when factor `i` starts low and steps up by `delta`.
    pub up: Vec<bool>,
    /// `order[s]` is the factor (the group, in a grouped design) that moves between
    /// points `s` and `s + 1`; a trajectory has `order.len() + 1` points.
    pub order: Vec<usize>,
    /// `rank[i]`: the step at which factor `i` moves (`order[rank[i]]` is `i`, or `i`'s
    /// group).
    pub rank: Vec<usize>,
}

impl Trajectory {
    /// Unit coordinate of factor `i` at point `s` (0..=k) of the trajectory.
    pub fn unit(&self, i: usize, s: usize, delta: f64) -> f64 {
        let moved = self.rank[i] < s;
        let high = moved == self.up[i];
        // Rounding of low + delta may pass 1 by an ulp; the axis map clamps.
        if high {
            (self.low[i] + delta).min(1.0)
        } else {
            self.low[i]
        }
    }
}

pub(super) const DOMAIN_MORRIS: u64 = 0x4D4F_5252_4953_5452; // "MORRISTR"
const DOMAIN_MORRIS_GROUPS: u64 = 0x4D4F_5252_4953_4752; // "MORRISGR"

/// Candidate trajectory `c` of a Morris design over `k` factors, or over `groups` of
/// them (counter-based: any candidate can be drawn alone).
pub(super) fn candidate(
    seed: u64,
    levels: usize,
    k: usize,
    groups: Option<&Groups>,
    c: u64,
) -> Trajectory {
    match groups {
        Some(g) => morris_group_candidate(seed, levels, g, c),
        None => morris_candidate(seed, levels, k, c),
    }
}

/// The starting (lower) level and the direction of each of `k` factors.
fn starts_and_directions(rng: &mut SplitMix64, levels: usize, k: usize) -> (Vec<f64>, Vec<bool>) {
    let delta = morris_delta(levels);
    // Starting levels: SALib's linspace(0, 1 - delta, floor(p / 2)); for even p
    // these are exactly the grid levels j / (p - 1).
    let starts = (levels / 2).max(1);
    let start = |j: u64| -> f64 {
        if levels.is_multiple_of(2) {
            j as f64 / (levels - 1) as f64
        } else if starts == 1 {
            0.0
        } else {
            j as f64 * (1.0 - delta) / (starts - 1) as f64
        }
    };
    let low: Vec<f64> = (0..k).map(|_| start(rng.below(starts as u64))).collect();
    let up: Vec<bool> = (0..k).map(|_| rng.next_u64() >> 63 == 1).collect();
    (low, up)
}

/// A Fisher-Yates permutation of `0..n`.
fn permutation(rng: &mut SplitMix64, n: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = rng.below(i as u64 + 1) as usize;
        order.swap(i, j);
    }
    order
}

/// Candidate trajectory `c` of an ungrouped Morris design.
pub(super) fn morris_candidate(seed: u64, levels: usize, k: usize, c: u64) -> Trajectory {
    let mut rng = SplitMix64(hash(&[DOMAIN_MORRIS, seed, c]));
    let (low, up) = starts_and_directions(&mut rng, levels, k);
    let order = permutation(&mut rng, k);
    let mut rank = vec![0; k];
    for (s, &i) in order.iter().enumerate() {
        rank[i] = s;
    }
    Trajectory {
        low,
        up,
        order,
        rank,
    }
}

/// Candidate trajectory `c` of a grouped Morris design (SALib's grouped B*): each factor
/// its own start and direction, the groups moved in a random order, all members of a
/// group in the same step.
pub(super) fn morris_group_candidate(
    seed: u64,
    levels: usize,
    groups: &Groups,
    c: u64,
) -> Trajectory {
    let k = groups.factors();
    let mut rng = SplitMix64(hash(&[DOMAIN_MORRIS_GROUPS, seed, c]));
    let (low, up) = starts_and_directions(&mut rng, levels, k);
    let order = permutation(&mut rng, groups.count());
    let mut step_of_group = vec![0; groups.count()];
    for (s, &g) in order.iter().enumerate() {
        step_of_group[g] = s;
    }
    let rank = groups.of_factor.iter().map(|&g| step_of_group[g]).collect();
    Trajectory {
        low,
        up,
        order,
        rank,
    }
}

/// Unit points of a trajectory, `(steps + 1) x k` row-major.
pub(super) fn trajectory_points(t: &Trajectory, delta: f64) -> Vec<f64> {
    let k = t.low.len();
    (0..=t.order.len())
        .flat_map(|s| (0..k).map(move |i| t.unit(i, s, delta)))
        .collect()
}

/// Campolongo et al. (2007) distance of two trajectories: the sum of the
/// Euclidean distances between every point of one and every point of the other.
pub(super) fn trajectory_distance(a: &[f64], b: &[f64], k: usize) -> f64 {
    let mut total = 0.0;
    for p in a.chunks_exact(k) {
        for q in b.chunks_exact(k) {
            let d2: f64 = p.iter().zip(q).map(|(x, y)| (x - y) * (x - y)).sum();
            total += d2.sqrt();
        }
    }
    total
}

/// The spread objective of a set of trajectories: sqrt of the sum of squared
/// pairwise distances (Campolongo 2007, eq. 3).
pub fn morris_spread(trajectories: &[Trajectory], delta: f64) -> f64 {
    let pts: Vec<Vec<f64>> = trajectories
        .iter()
        .map(|t| trajectory_points(t, delta))
        .collect();
    let k = trajectories.first().map_or(0, |t| t.low.len());
    let mut sum = 0.0;
    for i in 0..pts.len() {
        for j in i + 1..pts.len() {
            sum += trajectory_distance(&pts[i], &pts[j], k).powi(2);
        }
    }
    sum.sqrt()
}

/// Indices (ascending) of the `r` of `m` candidates with the largest spread: a
/// greedy start from the farthest pair, then single exchanges while one
/// increases the objective (a local optimum; the exact search is combinatorial).
pub(super) fn select_spread(
    seed: u64,
    levels: usize,
    k: usize,
    groups: Option<&Groups>,
    m: usize,
    r: usize,
) -> Vec<u64> {
    use rayon::prelude::*;
    let delta = morris_delta(levels);
    let pts: Vec<Vec<f64>> = (0..m as u64)
        .map(|c| trajectory_points(&candidate(seed, levels, k, groups, c), delta))
        .collect();
    // Squared distances, row by row in parallel (deterministic: each entry is
    // computed alone).
    let d2: Vec<Vec<f64>> = (0..m)
        .into_par_iter()
        .map(|i| {
            (0..m)
                .map(|j| {
                    if i == j {
                        0.0
                    } else {
                        trajectory_distance(&pts[i], &pts[j], k).powi(2)
                    }
                })
                .collect()
        })
        .collect();
    let mut best = (0, 1, f64::NEG_INFINITY);
    for (i, row) in d2.iter().enumerate() {
        for (j, &v) in row.iter().enumerate().skip(i + 1) {
            if v > best.2 {
                best = (i, j, v);
            }
        }
    }
    let mut chosen = vec![best.0, best.1];
    let mut inside = vec![false; m];
    inside[best.0] = true;
    inside[best.1] = true;
    // gain[c] = sum of d2[c][s] over the chosen s.
    let mut gain: Vec<f64> = (0..m).map(|c| d2[c][best.0] + d2[c][best.1]).collect();
    while chosen.len() < r {
        let next = (0..m)
            .filter(|&c| !inside[c])
            .fold(None, |acc: Option<usize>, c| match acc {
                Some(a) if gain[a] >= gain[c] => Some(a),
                _ => Some(c),
            });
        let Some(c) = next else { break };
        inside[c] = true;
        chosen.push(c);
        for (g, row) in gain.iter_mut().zip(&d2) {
            *g += row[c];
        }
    }
    // Exchange pass: swap a chosen s for an outside c when it raises the sum;
    // bounded so a pathological case cannot loop for long.
    for _ in 0..(4 * r).max(16) {
        let mut best_swap: Option<(usize, usize, f64)> = None;
        for (si, &s) in chosen.iter().enumerate() {
            for c in (0..m).filter(|&c| !inside[c]) {
                // Change of the objective's square: c's links minus s's links
                // to the others (c's link to s itself does not count).
                let delta_sum = (gain[c] - d2[c][s]) - gain[s];
                if delta_sum > 1e-12 * gain[s].max(1.0)
                    && best_swap.is_none_or(|(_, _, b)| delta_sum > b)
                {
                    best_swap = Some((si, c, delta_sum));
                }
            }
        }
        let Some((si, c, _)) = best_swap else { break };
        let s = chosen[si];
        inside[s] = false;
        inside[c] = true;
        chosen[si] = c;
        for (g, row) in gain.iter_mut().zip(&d2) {
            *g += row[c] - row[s];
        }
    }
    let mut out: Vec<u64> = chosen.into_iter().map(|c| c as u64).collect();
    out.sort_unstable();
    out
}
