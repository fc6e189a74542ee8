//! The validated design: it precomputes what its method needs (LHS permutations, Sobol
//! direction numbers, the chosen Morris trajectories, eFAST frequencies and phases) and
//! hands out point `id` by random access, through a [`Cursor`] that reuses its buffers.

use super::axis::{grid_value, map_unit, Axis};
use super::error::DesignError;
use super::fast::FastPlan;
use super::ff::FfPlan;
use super::finite_diff::stepped;
use super::groups::Groups;
use super::method::{morris_delta, Method, MAX_SOBOL_AXES};
use super::morris::{candidate, select_spread, Trajectory};
use super::random::{hash, lhs_permutations, unit_f64, DOMAIN_LHS_OFFSET, DOMAIN_SOBOL};
use super::sobol::{direction_numbers, owen_scramble, scrambled_point, sobol_u32};
use super::validate::{grid_len, point_count_grouped, saltelli_rows};

/// A validated design that hands out points by id.
#[derive(Debug, Clone)]
pub struct Design {
    axes: Vec<Axis>,
    method: Method,
    /// Groups of factors (Saltelli and Morris only) that move together.
    groups: Option<Groups>,
    len: u64,
    sampler: Sampler,
}

#[derive(Debug, Clone)]
enum Sampler {
    Grid {
        lens: Vec<u64>,
    },
    Lhs {
        seed: u64,
        /// Stratum of point `id` on axis `d` is `perms[d * len + id]`.
        perms: Vec<u32>,
    },
    /// Sobol and Saltelli (the latter over `2k` dimensions).
    Sobol {
        dirs: Vec<[u32; 32]>,
        /// Per-axis scramble keys derived from the seed.
        keys: Vec<u64>,
    },
    Morris {
        seed: u64,
        levels: usize,
        /// Candidate index of each kept trajectory, ascending.
        chosen: Vec<u64>,
    },
    Fast {
        plan: FastPlan,
        /// `omegas[i]`: the frequencies of every factor in factor `i`'s block.
        omegas: Vec<Vec<f64>>,
        /// `phases[r * k + i]`: the phase of block `i` of replicate `r`.
        phases: Vec<f64>,
    },
    /// Finite differences around Sobol base points over `k` dimensions.
    FiniteDiff {
        dirs: Vec<[u32; 32]>,
        keys: Vec<u64>,
        step: f64,
    },
    Ff {
        plan: FfPlan,
    },
}

/// Where a Saltelli point sits in its base point's block of rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SaltelliRow {
    A,
    /// A with column `i` from B (the columns of group `i` in a grouped design).
    AB(usize),
    /// B with column `i` from A (the columns of group `i` in a grouped design).
    BA(usize),
    B,
}

impl Design {
    /// Validate and precompute (LHS permutations, Sobol direction numbers,
    /// the Morris trajectory selection).
    pub fn new(axes: Vec<Axis>, method: Method) -> Result<Design, DesignError> {
        Design::with_groups(axes, method, None)
    }

    /// A design whose factors move in `groups` (Saltelli: a group's columns come from B
    /// together; Morris: one step moves a whole group); `None` is [`Design::new`].
    pub fn with_groups(
        axes: Vec<Axis>,
        method: Method,
        groups: Option<Groups>,
    ) -> Result<Design, DesignError> {
        let len = point_count_grouped(&axes, &method, groups.as_ref())?;
        let sobol = |dims: usize, seed: u64| -> Result<Sampler, DesignError> {
            let mut dirs = Vec::with_capacity(dims);
            for d in 0..dims {
                dirs.push(direction_numbers(d).ok_or_else(|| {
                    let key = axes.get(d).map_or_else(String::new, |a| a.key.clone());
                    DesignError::TooManySobolAxes {
                        key,
                        dimension: d + 1,
                        max: MAX_SOBOL_AXES,
                    }
                })?);
            }
            let keys = (0..dims as u64)
                .map(|d| hash(&[DOMAIN_SOBOL, seed, d]))
                .collect();
            Ok(Sampler::Sobol { dirs, keys })
        };
        let sampler = match method {
            Method::Grid => Sampler::Grid {
                lens: axes.iter().map(|a| grid_len(&a.values)).collect(),
            },
            Method::Lhs { seed, .. } => Sampler::Lhs {
                seed,
                perms: lhs_permutations(seed, len, axes.len())?,
            },
            Method::Sobol { seed, .. } => sobol(axes.len(), seed)?,
            Method::Saltelli { seed, .. } => sobol(2 * axes.len(), seed)?,
            Method::Morris {
                trajectories,
                levels,
                seed,
                candidates,
            } => {
                let k = axes.len();
                let chosen = match candidates {
                    Some(m) if m > trajectories => {
                        select_spread(seed, levels, k, groups.as_ref(), m, trajectories)
                    }
                    _ => (0..trajectories as u64).collect(),
                };
                Sampler::Morris {
                    seed,
                    levels,
                    chosen,
                }
            }
            Method::Fast {
                n,
                m,
                resamples,
                seed,
            } => {
                let plan = FastPlan {
                    n,
                    m,
                    factors: axes.len(),
                    resamples,
                    seed,
                };
                let k = axes.len();
                Sampler::Fast {
                    omegas: (0..k).map(|i| plan.block_omegas(i)).collect(),
                    phases: (0..resamples * k)
                        .map(|b| plan.phase(b / k, b % k))
                        .collect(),
                    plan,
                }
            }
            Method::FiniteDiff { step, seed, .. } => match sobol(axes.len(), seed)? {
                Sampler::Sobol { dirs, keys } => Sampler::FiniteDiff { dirs, keys, step },
                other => other,
            },
            Method::Ff => Sampler::Ff {
                plan: FfPlan::new(axes.len())?,
            },
        };
        Ok(Design {
            axes,
            method,
            groups,
            len,
            sampler,
        })
    }

    /// The same design with twice its sampling units (see [`Method::doubled`]): its
    /// first [`Design::len`] points are this design's, id for id. `None` for a method
    /// that does not extend.
    pub fn doubled(&self) -> Option<Result<Design, DesignError>> {
        let method = self.method.doubled()?;
        Some(Design::with_groups(
            self.axes.clone(),
            method,
            self.groups.clone(),
        ))
    }

    /// The groups of factors, if the design has them.
    pub fn groups(&self) -> Option<&Groups> {
        self.groups.as_ref()
    }

    /// What one Saltelli column block or Morris step moves: the factor count, or the
    /// group count of a grouped design.
    pub fn units_per_step(&self) -> usize {
        self.groups.as_ref().map_or(self.axes.len(), Groups::count)
    }

    /// eFAST only: the search-curve plan.
    pub fn fast_plan(&self) -> Option<FastPlan> {
        match &self.sampler {
            Sampler::Fast { plan, .. } => Some(*plan),
            _ => None,
        }
    }

    /// Finite differences only: base points, rows per base point (`k + 1`) and the
    /// unit step.
    pub fn finite_diff_shape(&self) -> Option<(u64, usize, f64)> {
        match self.method {
            Method::FiniteDiff { count, step, .. } => {
                Some((count as u64, self.axes.len() + 1, step))
            }
            _ => None,
        }
    }

    /// Fractional factorial only: its plan (columns padded to a power of two).
    pub fn ff_plan(&self) -> Option<FfPlan> {
        match &self.sampler {
            Sampler::Ff { plan } => Some(*plan),
            _ => None,
        }
    }

    /// Number of points.
    pub fn len(&self) -> u64 {
        self.len
    }

    /// True when there are no points (never, for a validated design).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Axis keys in axis order (the order of values in every point).
    pub fn keys(&self) -> Vec<&str> {
        self.axes.iter().map(|a| a.key.as_str()).collect()
    }

    /// The axes as given.
    pub fn axes(&self) -> &[Axis] {
        &self.axes
    }

    /// The method as given.
    pub fn method(&self) -> &Method {
        &self.method
    }

    /// Things that are valid but weaken the design (printed by the CLI).
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        match self.method {
            Method::Saltelli { count, .. } if !count.is_power_of_two() => w.push(format!(
                "saltelli: count = {count} base points is not a power of two, so the Sobol points lose their balance (net property) and the indices converge more slowly; use {} or {}",
                prev_power_of_two(count),
                count.next_power_of_two()
            )),
            Method::Sobol { count, .. } if !count.is_power_of_two() => w.push(format!(
                "sobol: count = {count} is not a power of two, so the points lose their balance (net property); use {} or {}",
                prev_power_of_two(count),
                count.next_power_of_two()
            )),
            Method::Morris { levels, .. } if !levels.is_multiple_of(2) => w.push(format!(
                "morris: levels = {levels} is odd, so the step delta = p / (2 (p - 1)) = {:.4} does not land on the level grid and the levels are not sampled equally; use an even number (4 is usual)",
                morris_delta(levels)
            )),
            Method::FiniteDiff { count, .. } if !count.is_power_of_two() => w.push(format!(
                "finite_diff: count = {count} base points is not a power of two, so the Sobol points lose their balance (net property); use {} or {}",
                prev_power_of_two(count),
                count.next_power_of_two()
            )),
            Method::Fast { resamples: 1, .. } => w.push(
                "fast: resamples = 1 (SALib's sample) gives the indices without intervals; use 2 or more replicates, each with fresh phases, for bootstrap intervals".to_string(),
            ),
            _ => {}
        }
        w
    }

    /// Saltelli only: base points `N` and points per base point.
    pub fn saltelli_shape(&self) -> Option<(u64, usize)> {
        match self.method {
            Method::Saltelli {
                count,
                second_order,
                ..
            } => Some((
                count as u64,
                saltelli_rows(self.units_per_step(), second_order),
            )),
            _ => None,
        }
    }

    /// Saltelli only: what row `r` (0-based) of a base point's block is.
    pub fn saltelli_row(&self, r: usize) -> Option<SaltelliRow> {
        let (_, rows) = self.saltelli_shape()?;
        let k = self.units_per_step();
        Some(match r {
            0 => SaltelliRow::A,
            r if r <= k => SaltelliRow::AB(r - 1),
            r if r + 1 < rows => SaltelliRow::BA(r - k - 1),
            r if r + 1 == rows => SaltelliRow::B,
            _ => return None,
        })
    }

    /// Morris only: trajectories and the unit step `delta`.
    pub fn morris_shape(&self) -> Option<(u64, f64)> {
        match self.method {
            Method::Morris {
                trajectories,
                levels,
                ..
            } => Some((trajectories as u64, morris_delta(levels))),
            _ => None,
        }
    }

    /// Morris only: trajectory `t` (0-based), or `None` past the last.
    pub fn morris_trajectory(&self, t: u64) -> Option<Trajectory> {
        match &self.sampler {
            Sampler::Morris {
                seed,
                levels,
                chosen,
            } => {
                let c = *chosen.get(usize::try_from(t).ok()?)?;
                Some(candidate(
                    *seed,
                    *levels,
                    self.axes.len(),
                    self.groups.as_ref(),
                    c,
                ))
            }
            _ => None,
        }
    }

    /// Point `id` (0-based): one value per axis, in axis order; `None` if
    /// `id >= len`. O(axes) for Grid and LHS, O(axes * 32) for Sobol.
    pub fn point(&self, id: u64) -> Option<Vec<f64>> {
        let mut out = vec![0.0; self.axes.len()];
        self.cursor().point_into(id, &mut out).then_some(out)
    }

    /// A reader of points that reuses its buffers (and, for Saltelli and Morris,
    /// the last base point or trajectory): no allocation per point.
    pub fn cursor(&self) -> Cursor<'_> {
        Cursor {
            design: self,
            cached: None,
            scratch: Vec::new(),
            trajectory: None,
        }
    }

    /// Unit coordinates of point `id` before mapping onto the axes (`None` for a grid,
    /// which has none, and past the last point).
    pub fn unit_point(&self, id: u64) -> Option<Vec<f64>> {
        let mut out = vec![0.0; self.axes.len()];
        self.cursor().unit_into(id, &mut out).then_some(out)
    }
}

/// See [`Design::cursor`].
pub struct Cursor<'a> {
    design: &'a Design,
    /// Base point (Saltelli) or trajectory (Morris) held in `scratch` / `trajectory`.
    cached: Option<u64>,
    scratch: Vec<f64>,
    trajectory: Option<Trajectory>,
}

impl Cursor<'_> {
    /// Writes point `id` into `out` (`out.len()` = axes); false if `id` is
    /// outside the design.
    pub fn point_into(&mut self, id: u64, out: &mut [f64]) -> bool {
        let design = self.design;
        if id >= design.len || out.len() != design.axes.len() {
            return false;
        }
        if let Sampler::Grid { lens } = &design.sampler {
            let mut rest = id;
            // Last axis fastest: peel mixed-radix digits from the back.
            for ((slot, axis), &len) in out.iter_mut().zip(&design.axes).zip(lens).rev() {
                *slot = grid_value(&axis.values, rest % len, len);
                rest /= len;
            }
            return true;
        }
        if !self.unit_into(id, out) {
            return false;
        }
        for (slot, axis) in out.iter_mut().zip(&design.axes) {
            *slot = map_unit(&axis.values, *slot);
        }
        true
    }

    /// Writes the unit coordinates of point `id` (in `[0, 1]`, before the axes' maps)
    /// into `out`; false for a grid or an `id` outside the design.
    pub fn unit_into(&mut self, id: u64, out: &mut [f64]) -> bool {
        let design = self.design;
        let n = design.len;
        if id >= n || out.len() != design.axes.len() {
            return false;
        }
        match &design.sampler {
            Sampler::Grid { .. } => false,
            Sampler::Lhs { seed, perms } => {
                for (d, slot) in out.iter_mut().enumerate() {
                    let d = d as u64;
                    let Some(&stratum) = usize::try_from(d * n + id)
                        .ok()
                        .and_then(|cell| perms.get(cell))
                    else {
                        return false;
                    };
                    let offset = unit_f64(hash(&[DOMAIN_LHS_OFFSET, *seed, d, id]));
                    *slot = in_stratum(f64::from(stratum), offset, n as f64);
                }
                true
            }
            Sampler::Sobol { dirs, keys } => {
                let Some((_, rows)) = design.saltelli_shape() else {
                    let Ok(index) = u32::try_from(id) else {
                        return false;
                    };
                    for ((slot, dir), &key) in out.iter_mut().zip(dirs).zip(keys) {
                        *slot = unit_f64(owen_scramble(sobol_u32(dir, index), key));
                    }
                    return true;
                };
                let (base, r) = (id / rows as u64, (id % rows as u64) as usize);
                if self.cached != Some(base) {
                    let Ok(index) = u32::try_from(base) else {
                        return false;
                    };
                    self.scratch.clear();
                    self.scratch.extend(
                        dirs.iter()
                            .zip(keys)
                            .map(|(dir, &key)| unit_f64(owen_scramble(sobol_u32(dir, index), key))),
                    );
                    self.cached = Some(base);
                }
                let k = out.len();
                let (a, b) = self.scratch.split_at(k);
                let Some(row) = design.saltelli_row(r) else {
                    return false;
                };
                // Column `i` of `from` into `out`: a factor, or every member of group `i`.
                let take = |out: &mut [f64], from: &[f64], i: usize| match &design.groups {
                    None => out[i] = from[i],
                    Some(g) => {
                        for (f, slot) in out.iter_mut().enumerate() {
                            if g.of_factor[f] == i {
                                *slot = from[f];
                            }
                        }
                    }
                };
                match row {
                    SaltelliRow::A => out.copy_from_slice(a),
                    SaltelliRow::B => out.copy_from_slice(b),
                    SaltelliRow::AB(i) => {
                        out.copy_from_slice(a);
                        take(out, b, i);
                    }
                    SaltelliRow::BA(i) => {
                        out.copy_from_slice(b);
                        take(out, a, i);
                    }
                }
                true
            }
            Sampler::Fast {
                plan,
                omegas,
                phases,
            } => {
                let (n, k) = (plan.n as u64, out.len());
                let block = (id / n) as usize;
                let (i, j) = (block % k, id % n);
                // The expression of `FastPlan::unit_rows`, so the values are its bits.
                let s = 2.0 * std::f64::consts::PI / plan.n as f64 * j as f64;
                let phi = phases[block];
                for (x, &w) in out.iter_mut().zip(&omegas[i]) {
                    *x = 0.5 + (1.0 / std::f64::consts::PI) * (w * s + phi).sin().asin();
                }
                true
            }
            Sampler::FiniteDiff { dirs, keys, step } => {
                let k = out.len();
                let per = k as u64 + 1;
                let (base, r) = (id / per, (id % per) as usize);
                if self.cached != Some(base) {
                    let Ok(index) = u32::try_from(base) else {
                        return false;
                    };
                    self.scratch.resize(k, 0.0);
                    scrambled_point(dirs, keys, index, &mut self.scratch);
                    self.cached = Some(base);
                }
                out.copy_from_slice(&self.scratch);
                if r > 0 {
                    out[r - 1] = stepped(out[r - 1], *step);
                }
                true
            }
            Sampler::Ff { plan } => {
                for (c, x) in out.iter_mut().enumerate() {
                    *x = (plan.level(id as usize, c) + 1.0) / 2.0;
                }
                true
            }
            Sampler::Morris { levels, .. } => {
                let k = design.units_per_step();
                let per = k as u64 + 1;
                let (t, s) = (id / per, (id % per) as usize);
                if self.cached != Some(t) {
                    self.trajectory = design.morris_trajectory(t);
                    self.cached = Some(t);
                }
                let Some(tr) = &self.trajectory else {
                    return false;
                };
                let delta = morris_delta(*levels);
                for (i, slot) in out.iter_mut().enumerate() {
                    *slot = tr.unit(i, s, delta);
                }
                true
            }
        }
    }
}

fn prev_power_of_two(n: usize) -> usize {
    if n == 0 {
        1
    } else {
        1 << (usize::BITS - 1 - n.leading_zeros())
    }
}

/// `(stratum + offset) / n`, kept inside `[stratum/n, (stratum+1)/n)` as
/// computed in f64, which rounding of the sum could otherwise leave.
pub(super) fn in_stratum(stratum: f64, offset: f64, n: f64) -> f64 {
    let lo = stratum / n;
    let hi = (stratum + 1.0) / n;
    let u = (stratum + offset) / n;
    if u >= hi {
        // hi > 0, so the next float down is its bit pattern minus one.
        f64::from_bits(hi.to_bits() - 1).max(lo)
    } else {
        u.max(lo)
    }
}
