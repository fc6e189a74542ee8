//! Borgonovo's (2007) moment-independent delta from any sample, estimated as Plischke,
//! Borgonovo & Smith (2013) and SALib's `delta.analyze` do: split the rows into `M`
//! equal-count classes of factor `i` (SALib's `M(N)`, at most 48), and
//! `delta = sum_j n_j / (2N) * integral |f_Y - f_Y|class j|`, both densities Gaussian
//! KDEs with Silverman's bandwidth; the reported `delta` is bias-reduced,
//! `2 delta_hat - mean(bootstrap)` (eq. 30). Beside it, SALib's first-order `S1` from the
//! same classes (the variance of the class means over the output variance).
//!
//! What differs from SALib, and why:
//! * The KDEs are binned: the rows are linearly binned onto nested grids over
//!   `[min Y, max Y]` with a spacing between `h / 8` and `h / 4` of each density's
//!   bandwidth, and the L1 distance is the trapezoid rule on the class's grid. SALib
//!   evaluates exact KDEs at 100 points, which misses classes narrower than its grid
//!   step; on smooth outputs the two agree to about 1e-3.
//! * The bootstrap is the Poisson bootstrap of the rows (Hanley & MacGibbon 2006) with
//!   the classes fixed by the full-data ranks: then a replicate only changes how many
//!   rows fall in each (class, grid interval) cell, an independent Poisson draw per
//!   cell, so 1000 replicates cost as many cell draws as there are cells, not rows.
//!   SALib re-ranks each replicate (equal-size classes of the replicate); the two agree
//!   as the row count grows.
//! * `S1` is computed on all rows (SALib's current version computes it on one
//!   bootstrap draw); its interval is the percentile interval of the same replicates.

use super::resample::{percentile, poisson_draws, reflected};
use super::{check_xy, sort_order, Bootstrap, Estimate, EstimatorError, IndexTable, Inputs, Term};

const METHOD: &str = "delta";

/// Kernel support in bandwidths (the Gaussian mass beyond is 6e-7).
const REACH: f64 = 5.0;
/// Finest grid level (2^18 intervals over the output's range).
const MAX_LEVEL: u32 = 18;

/// SALib's class count for `n` rows: `min(ceil(n^e), 48)`, `e = 2 / (7 + tanh((1500 - n) / 500))`.
pub fn class_count(n: usize) -> usize {
    let nf = n as f64;
    let e = 2.0 / (7.0 + ((1500.0 - nf) / 500.0).tanh());
    (nf.powf(e).ceil() as usize).clamp(1, 48)
}

/// Silverman's bandwidth as `scipy.stats.gaussian_kde(bw_method="silverman")` sets it in
/// one dimension: `(3 n / 4)^(-1/5)` times the standard deviation (`ddof = 1`).
fn silverman(n: f64, sd: f64) -> f64 {
    (n * 0.75).powf(-0.2) * sd
}

/// The grid level whose spacing `range / 2^a` lies in `(h / 8, h / 4]`.
fn level_for(range: f64, h: f64) -> u32 {
    let a = (4.0 * range / h).log2().ceil();
    if a.is_finite() {
        a.clamp(3.0, f64::from(MAX_LEVEL)) as u32
    } else {
        MAX_LEVEL
    }
}

/// One (class, grid interval) cell: where its rows sit and their first two moments.
#[derive(Debug, Clone, Copy)]
struct Cell {
    /// Interval index at the class's cell level.
    t: u32,
    /// Mean position of the rows inside the interval, in `[0, 1]`.
    frac: f64,
    /// Mean y and mean y^2 of the rows.
    y1: f64,
    y2: f64,
}

#[derive(Debug, Clone)]
struct Class {
    cells: std::ops::Range<usize>,
    /// Grid level of the class density, and of its cells (the finer of it and f_Y's).
    level: u32,
    cell_level: u32,
    /// All its rows have one output value (SALib skips such a class).
    flat: bool,
}

/// The binned problem of one factor: cells, classes and the output's grid.
struct Binned {
    range: f64,
    y_level: u32,
    cells: Vec<Cell>,
    counts: Vec<u32>,
    classes: Vec<Class>,
}

impl Binned {
    fn new(x: &[f64], y: &[f64]) -> Binned {
        let n = y.len();
        let order = sort_order(x);
        let (ymin, ymax) = y
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let range = ymax - ymin;
        let sd = |v: &mut dyn Iterator<Item = f64>| {
            let (mut c, mut s, mut s2) = (0.0, 0.0, 0.0);
            for x in v {
                c += 1.0;
                s += x;
                s2 += x * x;
            }
            (c, ((s2 - s * s / c) / (c - 1.0)).max(0.0).sqrt())
        };
        let (nf, sd_y) = sd(&mut y.iter().copied());
        let y_level = level_for(range, silverman(nf, sd_y));
        // Classes: ordinal ranks r = q + 1 in (edge_j, edge_j+1], edges numpy.linspace(0, n, M + 1).
        let m = class_count(n);
        let step = n as f64 / m as f64;
        let edge = |j: usize| if j == m { n as f64 } else { j as f64 * step };
        let mut bounds = Vec::with_capacity(m);
        let mut q = 0;
        for j in 0..m {
            let start = q;
            while q < n && ((q + 1) as f64) <= edge(j + 1) {
                q += 1;
            }
            bounds.push(start..q);
        }
        let mut cells = Vec::new();
        let mut counts = Vec::new();
        let mut classes = Vec::with_capacity(m);
        let mut rows: Vec<(u32, f64, f64)> = Vec::new();
        for b in bounds {
            let ids = &order[b];
            let (cn, sd_c) = sd(&mut ids.iter().map(|&r| y[r as usize]));
            let first = ids.first().map(|&r| y[r as usize]);
            let flat = ids.iter().all(|&r| Some(y[r as usize]) == first);
            let level = if cn >= 2.0 && sd_c > 0.0 {
                level_for(range, silverman(cn, sd_c))
            } else {
                y_level
            };
            let cell_level = level.max(y_level);
            let width = range / f64::from(1u32 << cell_level);
            let last = (1u32 << cell_level) - 1;
            rows.clear();
            rows.extend(ids.iter().map(|&r| {
                let v = y[r as usize];
                let pos = (v - ymin) / width;
                let t = (pos.floor().max(0.0) as u32).min(last);
                (t, (pos - f64::from(t)).clamp(0.0, 1.0), v)
            }));
            rows.sort_by_key(|r| r.0);
            let start = cells.len();
            for group in rows.chunk_by(|a, b| a.0 == b.0) {
                let c = group.len() as f64;
                cells.push(Cell {
                    t: group[0].0,
                    frac: group.iter().map(|g| g.1).sum::<f64>() / c,
                    y1: group.iter().map(|g| g.2).sum::<f64>() / c,
                    y2: group.iter().map(|g| g.2 * g.2).sum::<f64>() / c,
                });
                counts.push(group.len() as u32);
            }
            classes.push(Class {
                cells: start..cells.len(),
                level,
                cell_level,
                flat,
            });
        }
        Binned {
            range,
            y_level,
            cells,
            counts,
            classes,
        }
    }

    /// Adds the cells' counts `w`, linearly binned, to the nodes of the grid of `level`
    /// (the cells are intervals of the finer `cell_level`).
    fn bin(
        &self,
        cells: std::ops::Range<usize>,
        cell_level: u32,
        level: u32,
        w: &[u32],
        out: &mut [f64],
    ) {
        let shift = cell_level - level;
        let sub = f64::from(1u32 << shift);
        let mask = (1u32 << shift) - 1;
        for c in cells {
            let wc = f64::from(w[c]);
            if wc == 0.0 {
                continue;
            }
            let cell = &self.cells[c];
            let t = (cell.t >> shift) as usize;
            let u = (f64::from(cell.t & mask) + cell.frac) / sub;
            out[t] += wc * (1.0 - u);
            out[t + 1] += wc * u;
        }
    }

    /// `(delta_hat, S1)` for the counts `w` (the data's own counts give the estimate).
    fn evaluate(&self, w: &[u32], s: &mut Scratch) -> [f64; 2] {
        let ny = 1usize << self.y_level;
        let dy = self.range / ny as f64;
        // Moments of the whole (resampled) output and of each class.
        let (mut n_all, mut s1_all, mut s2_all) = (0.0, 0.0, 0.0);
        s.moments.clear();
        for class in &self.classes {
            let (mut c, mut a, mut b) = (0.0, 0.0, 0.0);
            for k in class.cells.clone() {
                let wk = f64::from(w[k]);
                c += wk;
                a += wk * self.cells[k].y1;
                b += wk * self.cells[k].y2;
            }
            s.moments.push([c, a, b]);
            n_all += c;
            s1_all += a;
            s2_all += b;
        }
        if n_all < 2.0 {
            return [f64::NAN; 2];
        }
        let mean = s1_all / n_all;
        let var0 = (s2_all / n_all - mean * mean).max(0.0);
        let sd1 = (var0 * n_all / (n_all - 1.0)).sqrt();
        // f_Y on its grid.
        s.fy.clear();
        s.fy.resize(ny + 1, 0.0);
        s.fy_weights.clear();
        s.fy_weights.resize(ny + 1, 0.0);
        for class in &self.classes {
            self.bin(
                class.cells.clone(),
                class.cell_level,
                self.y_level,
                w,
                &mut s.fy_weights,
            );
        }
        kde(
            &s.fy_weights,
            0,
            ny,
            silverman(n_all, sd1),
            dy,
            n_all,
            &mut s.kernel,
            &mut s.fy,
        );
        let total_fy = trapezoid(&s.fy, dy);
        let mut delta = 0.0;
        let mut between = 0.0;
        for (class, &[c, a, b]) in self.classes.iter().zip(&s.moments) {
            if c == 0.0 {
                continue;
            }
            between += c * (a / c - mean) * (a / c - mean);
            if class.flat || c < 2.0 {
                continue;
            }
            let var = ((b - a * a / c) / (c - 1.0)).max(0.0);
            if var <= 0.0 {
                continue;
            }
            let h = silverman(c, var.sqrt());
            let nodes = 1usize << class.level;
            let dx = self.range / nodes as f64;
            let reach = (REACH * h / dx).ceil() as usize;
            // The class's support on its grid, widened by the kernel's reach.
            let shift = class.cell_level - class.level;
            let (lo_t, hi_t) =
                class
                    .cells
                    .clone()
                    .filter(|&k| w[k] > 0)
                    .fold((usize::MAX, 0), |(lo, hi), k| {
                        let t = (self.cells[k].t >> shift) as usize;
                        (lo.min(t), hi.max(t + 1))
                    });
            let lo = lo_t.saturating_sub(reach);
            let hi = (hi_t + reach).min(nodes);
            // `weights` stays zero outside the support between classes, so only the
            // support is written and cleared (a fine grid has 2^18 nodes).
            if s.weights.len() < nodes + 1 {
                s.weights.resize(nodes + 1, 0.0);
            }
            if s.fc.len() < nodes + 1 {
                s.fc.resize(nodes + 1, 0.0);
            }
            self.bin(
                class.cells.clone(),
                class.cell_level,
                class.level,
                w,
                &mut s.weights,
            );
            kde(
                &s.weights[..=nodes],
                lo,
                hi,
                h,
                dx,
                c,
                &mut s.kernel,
                &mut s.fc,
            );
            s.weights[lo_t..=hi_t].iter_mut().for_each(|v| *v = 0.0);
            // f_Y at the class's nodes: the same nodes, a subset, or interpolated.
            let (mut inside_y, mut l1) = (0.0, 0.0);
            for t in lo..=hi {
                let fy = sample_at(&s.fy, t, class.level, self.y_level);
                let wt = if t == lo || t == hi { 0.5 } else { 1.0 };
                inside_y += wt * fy;
                l1 += wt * (fy - s.fc[t]).abs();
            }
            let outside = (total_fy - inside_y * dx).max(0.0);
            delta += c / (2.0 * n_all) * (l1 * dx + outside);
        }
        [delta, between / n_all / var0]
    }
}

/// Reusable buffers of one evaluation.
#[derive(Default)]
struct Scratch {
    moments: Vec<[f64; 3]>,
    fy_weights: Vec<f64>,
    weights: Vec<f64>,
    kernel: Vec<f64>,
    fy: Vec<f64>,
    fc: Vec<f64>,
}

/// Density at nodes `lo..=hi` of a grid of spacing `dx` from node weights summing to `n`.
#[allow(clippy::too_many_arguments)]
fn kde(
    weights: &[f64],
    lo: usize,
    hi: usize,
    h: f64,
    dx: f64,
    n: f64,
    kernel: &mut Vec<f64>,
    out: &mut [f64],
) {
    let reach = (REACH * h / dx).ceil() as usize;
    let norm = 1.0 / (n * h * (2.0 * std::f64::consts::PI).sqrt());
    kernel.clear();
    kernel.extend((0..=reach).map(|d| {
        let z = d as f64 * dx / h;
        norm * (-0.5 * z * z).exp()
    }));
    let last = weights.len() - 1;
    for (t, o) in out.iter_mut().enumerate().take(hi + 1).skip(lo) {
        let a = t.saturating_sub(reach);
        let b = (t + reach).min(last);
        *o = (a..=b).map(|j| weights[j] * kernel[t.abs_diff(j)]).sum();
    }
}

fn trapezoid(f: &[f64], dx: f64) -> f64 {
    let n = f.len();
    if n < 2 {
        return 0.0;
    }
    (f.iter().sum::<f64>() - 0.5 * (f[0] + f[n - 1])) * dx
}

/// `f` (nodes of level `from`) at node `t` of level `to`: the same node when `to <=
/// from`, a Catmull-Rom interpolation between coarser nodes when `to > from`.
fn sample_at(f: &[f64], t: usize, to: u32, from: u32) -> f64 {
    if to <= from {
        return f[t << (from - to)];
    }
    let sub = 1usize << (to - from);
    let i = t / sub;
    let u = (t % sub) as f64 / sub as f64;
    if u == 0.0 {
        return f[i];
    }
    let last = f.len() - 1;
    let at = |j: isize| f[j.clamp(0, last as isize) as usize];
    let i = i as isize;
    let (p0, p1, p2, p3) = (at(i - 1), at(i), at(i + 1), at(i + 2));
    let v = p1
        + 0.5
            * u
            * (p2 - p0
                + u * (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3 + u * (3.0 * (p1 - p2) + p3 - p0)));
    v.max(0.0)
}

/// Delta (bias-reduced), the plain estimate `delta_raw` and `S1` of every factor.
pub fn analyse(x: &Inputs, y: &[f64], boot: &Bootstrap) -> Result<IndexTable, EstimatorError> {
    boot.validate(METHOD)?;
    check_xy(
        METHOD,
        x,
        y,
        50,
        "the class densities need at least 50; sweep more rows (a few thousand give stable indices)",
    )?;
    let k = x.factors();
    let mut values = Vec::with_capacity(k);
    for i in 0..k {
        let binned = Binned::new(&x.column(i), y);
        let mut scratch = Scratch::default();
        let point = binned.evaluate(&binned.counts, &mut scratch);
        let row = if boot.resamples > 0 {
            let draws = poisson_draws(&binned.counts, boot, i as u64, |w, out| {
                let mut s = Scratch::default();
                out.extend(binned.evaluate(w, &mut s));
            });
            let (reduced, dci) = reflected(&point[..1], &draws, boot.confidence);
            let pci = percentile(&draws, 2, boot.confidence);
            vec![
                Estimate {
                    value: reduced[0],
                    ci: Some(dci[0]),
                },
                Estimate {
                    value: point[0],
                    ci: Some(pci[0]),
                },
                Estimate {
                    value: point[1],
                    ci: Some(pci[1]),
                },
            ]
        } else {
            vec![
                Estimate {
                    value: point[0],
                    ci: None,
                },
                Estimate {
                    value: point[0],
                    ci: None,
                },
                Estimate {
                    value: point[1],
                    ci: None,
                },
            ]
        };
        values.push(row);
    }
    Ok(IndexTable {
        method: METHOD,
        rows: y.len(),
        columns: vec!["delta", "delta_raw", "S1"],
        terms: (0..k).map(|factor| Term::Factor { factor }).collect(),
        values,
        notes: Vec::new(),
    })
}
