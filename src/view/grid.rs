//! The streamed state behind a sweep's heat maps: for pairs of swept keys that take few
//! values (grid axes), the largest value of every metric in each pair of levels, over
//! every row. Memory is bounded by [`MAX_MAP_LEVELS`] per key and [`MAX_MAP_AXES`] keys;
//! a key with more distinct values is no grid axis and its pairs are dropped.

/// A key with more distinct values than this is not drawn as a map axis.
pub const MAX_MAP_LEVELS: usize = 64;
/// Maps are kept for pairs among the first this many swept keys (15 pairs).
pub const MAX_MAP_AXES: usize = 6;

/// The distinct values of one key, in the order they first came, up to
/// [`MAX_MAP_LEVELS`].
#[derive(Debug, Clone, Default)]
pub(super) struct Levels {
    /// (value, arrival index), sorted by value for the lookup.
    sorted: Vec<(f64, u8)>,
    /// More than [`MAX_MAP_LEVELS`] values came.
    pub(super) overflow: bool,
}

impl Levels {
    /// The arrival index of `v`, adding it when new; `None` once there are too many.
    fn index_of(&mut self, v: f64) -> Option<u8> {
        if self.overflow {
            return None;
        }
        match self.sorted.binary_search_by(|p| p.0.total_cmp(&v)) {
            Ok(i) => Some(self.sorted[i].1),
            Err(_) if self.sorted.len() >= MAX_MAP_LEVELS => {
                self.overflow = true;
                self.sorted = Vec::new();
                None
            }
            Err(i) => {
                let idx = self.sorted.len() as u8;
                self.sorted.insert(i, (v, idx));
                Some(idx)
            }
        }
    }

    /// The values in increasing order with their arrival indexes.
    pub(super) fn sorted(&self) -> &[(f64, u8)] {
        &self.sorted
    }

    pub(super) fn len(&self) -> usize {
        self.sorted.len()
    }
}

/// One pair of keys (`a < b`, column indexes into the swept keys): per pair of levels
/// (by arrival index), the largest value of each metric (`-inf`: none yet).
#[derive(Debug, Clone)]
pub(super) struct PairMap {
    pub(super) a: usize,
    pub(super) b: usize,
    /// `cells[ia * MAX_MAP_LEVELS + ib]`, made on the first row with that pair.
    cells: Vec<Option<Box<[f64]>>>,
    /// Dropped: one of its keys is no grid axis.
    pub(super) dead: bool,
}

impl PairMap {
    /// The largest value of metric `m` at levels `(ia, ib)` (arrival indexes), if any
    /// row with those levels had one.
    pub(super) fn max(&self, ia: u8, ib: u8, m: usize) -> Option<f64> {
        let c = self.cells.get(ia as usize * MAX_MAP_LEVELS + ib as usize)?;
        c.as_ref().map(|v| v[m]).filter(|v| v.is_finite())
    }

    /// Whether some row had levels `(ia, ib)`.
    pub(super) fn has(&self, ia: u8, ib: u8) -> bool {
        self.cells
            .get(ia as usize * MAX_MAP_LEVELS + ib as usize)
            .is_some_and(Option::is_some)
    }

    /// Cells made.
    pub(super) fn cells(&self) -> usize {
        self.cells.iter().filter(|c| c.is_some()).count()
    }
}

/// The maps of one scenario's rows.
#[derive(Debug, Clone)]
pub(super) struct GridAcc {
    pub(super) levels: Vec<Levels>,
    pub(super) pairs: Vec<PairMap>,
    metrics: usize,
    /// Level of each of the first keys in the current row (reused).
    row: Vec<Option<u8>>,
}

impl GridAcc {
    pub(super) fn new(keys: usize, metrics: usize) -> GridAcc {
        let n = keys.min(MAX_MAP_AXES);
        let pairs = (0..n)
            .flat_map(|a| (a + 1..n).map(move |b| (a, b)))
            .map(|(a, b)| PairMap {
                a,
                b,
                cells: vec![None; MAX_MAP_LEVELS * MAX_MAP_LEVELS],
                dead: false,
            })
            .collect();
        GridAcc {
            levels: vec![Levels::default(); n],
            pairs,
            metrics,
            row: vec![None; n],
        }
    }

    /// Adds one row: its swept values and each metric's value (`None`: empty cell).
    pub(super) fn add(&mut self, values: &[f64], ys: &[Option<f64>]) {
        for (k, (l, r)) in self.levels.iter_mut().zip(&mut self.row).enumerate() {
            *r = l.index_of(values[k]);
        }
        for p in &mut self.pairs {
            if p.dead {
                continue;
            }
            let (Some(ia), Some(ib)) = (self.row[p.a], self.row[p.b]) else {
                // A key just overflowed: no grid, free the cells.
                p.dead = true;
                p.cells = Vec::new();
                continue;
            };
            let cell = p.cells[ia as usize * MAX_MAP_LEVELS + ib as usize]
                .get_or_insert_with(|| vec![f64::NEG_INFINITY; self.metrics].into());
            for (c, y) in cell.iter_mut().zip(ys) {
                if let Some(y) = y {
                    *c = c.max(*y);
                }
            }
        }
    }

    /// The most cells one live pair holds.
    pub(super) fn cells_max(&self) -> usize {
        self.pairs
            .iter()
            .filter(|p| !p.dead)
            .map(PairMap::cells)
            .max()
            .unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_grid_pair_keeps_the_max_and_a_dense_key_drops_its_pairs() {
        let mut g = GridAcc::new(3, 1);
        // Key 0: 3 levels, key 1: 2 levels, key 2: dense.
        let mut n = 0;
        for a in [0.5, 0.0, 1.0] {
            for b in [10.0, 20.0] {
                for rep in 0..40 {
                    n += 1;
                    let y = a * 100.0 + b + rep as f64;
                    g.add(&[a, b, n as f64], &[Some(y)]);
                }
            }
        }
        let p01 = g.pairs.iter().find(|p| (p.a, p.b) == (0, 1)).unwrap();
        assert!(!p01.dead);
        assert_eq!(p01.cells(), 6);
        // a = 1.0 came third (index 2), b = 20 second (index 1): 100 + 20 + 39.
        assert_eq!(p01.max(2, 1, 0), Some(159.0));
        assert!(g.pairs.iter().filter(|p| p.b == 2).all(|p| p.dead));
        assert!(g.levels[2].overflow);
        assert_eq!(g.levels[0].len(), 3);
        assert_eq!(g.cells_max(), 6);
    }
}
