//! The selection of `elevib query`, streamed: rows that meet every condition pass through
//! in file order, or are kept only as far as the question needs (the best N of a sort in
//! a bounded heap; the non-dominated set of a pareto pair), so a 1e7-row file is read
//! in memory bounded by N or the front, not by the rows.

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::path::Path;

use super::filter::{Condition, Key};
use super::rows::{Layout, Rows};
use crate::error::{Error, UsageError};

/// Most rows a `--sort` without `--top` holds (it must hold them all to order them).
pub const MAX_SORTED: usize = 2_000_000;

/// What to select, as the user wrote it (resolved against the file's columns by [`run`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Query {
    pub conditions: Vec<String>,
    pub sort: Option<String>,
    pub top: Option<usize>,
    /// Two metrics, each `NAME` (smaller is better) or `NAME:max`.
    pub pareto: Option<String>,
    /// Rows whose variant failed to run are left out unless asked for.
    pub failed: bool,
}

/// What a query read and chose.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    pub read: u64,
    pub matched: u64,
    /// Matching rows left out of a sort or pareto for want of a value.
    pub no_value: u64,
    pub shown: u64,
}

/// A kept row, ordered by its rank then its place in the file.
struct Ranked {
    rank: f64,
    seq: u64,
    record: csv::StringRecord,
}

impl PartialEq for Ranked {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Ranked {}
impl PartialOrd for Ranked {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Ranked {
    fn cmp(&self, o: &Self) -> Ordering {
        self.rank.total_cmp(&o.rank).then(self.seq.cmp(&o.seq))
    }
}

/// A point of the pareto front: both ranks (smaller is better) and the row.
struct FrontPoint {
    a: f64,
    b: f64,
    record: csv::StringRecord,
}

/// Whether `p` is at least as good in both and better in one than `q`.
fn dominates(p: (f64, f64), q: (f64, f64)) -> bool {
    p.0 <= q.0 && p.1 <= q.1 && (p.0 < q.0 || p.1 < q.1)
}

enum Mode {
    Stream(Option<usize>),
    Top(Key, usize, BinaryHeap<Ranked>),
    Sort(Key, Vec<Ranked>),
    Pareto(Key, Key, Vec<FrontPoint>),
}

/// Runs `q` over `dir/variants.csv`: `header` is called once with the layout, `row` for
/// each selected row in the order to show them.
pub fn run(
    dir: &Path,
    q: &Query,
    header: &mut dyn FnMut(&Layout) -> Result<(), Error>,
    row: &mut dyn FnMut(&csv::StringRecord) -> Result<(), Error>,
) -> Result<Counts, Error> {
    let mut rows = Rows::open(dir)?;
    let layout = rows.layout().clone();
    let conditions = q
        .conditions
        .iter()
        .map(|c| Condition::parse(c, &layout))
        .collect::<Result<Vec<_>, _>>()?;
    let mut mode = match (&q.pareto, &q.sort) {
        (Some(_), Some(_)) => {
            return Err(UsageError::Needs {
                flag: "--pareto".into(),
                needs: "orders its front by the first metric: drop --sort".into(),
            }
            .into())
        }
        (Some(p), None) => {
            let parts: Vec<&str> = p.split(',').collect();
            let [a, b] = parts.as_slice() else {
                return Err(UsageError::FlagValue {
                    flag: "--pareto".into(),
                    value: format!("`{p}`"),
                    problem: "give two metrics, e.g. --pareto acc_wk_max_pp,stress_max_mpa (add :max to one where larger is better)".into(),
                }
                .into());
            };
            Mode::Pareto(
                Key::parse(a, &layout, "--pareto")?,
                Key::parse(b, &layout, "--pareto")?,
                Vec::new(),
            )
        }
        (None, Some(s)) => {
            let k = Key::parse(s, &layout, "--sort")?;
            match q.top {
                Some(n) => Mode::Top(k, n, BinaryHeap::with_capacity(n.min(1 << 16) + 1)),
                None => Mode::Sort(k, Vec::new()),
            }
        }
        (None, None) => Mode::Stream(q.top),
    };
    header(&layout)?;
    let mut c = Counts::default();
    let mut seq = 0u64;
    while let Some(r) = rows.next_row()? {
        c.read += 1;
        if (!q.failed && !r.ok()) || !conditions.iter().all(|k| k.holds(r.record)) {
            continue;
        }
        c.matched += 1;
        seq += 1;
        let record = r.record;
        match &mut mode {
            Mode::Stream(top) => {
                if top.is_some_and(|n| c.shown >= n as u64) {
                    break;
                }
                c.shown += 1;
                row(record)?;
            }
            Mode::Top(k, n, heap) => {
                let Some(rank) = k.rank(record) else {
                    c.no_value += 1;
                    continue;
                };
                // The heap's top is the worst kept row: a row no better is not copied.
                if heap.len() == *n && heap.peek().is_none_or(|w| rank >= w.rank) {
                    continue;
                }
                heap.push(Ranked {
                    rank,
                    seq,
                    record: record.clone(),
                });
                if heap.len() > *n {
                    heap.pop();
                }
            }
            Mode::Sort(k, all) => {
                let Some(rank) = k.rank(record) else {
                    c.no_value += 1;
                    continue;
                };
                if all.len() >= MAX_SORTED {
                    return Err(UsageError::FlagValue {
                        flag: "--sort".into(),
                        value: k.column.clone(),
                        problem: format!("more than {MAX_SORTED} rows match, too many to hold in memory to order; add --top N (kept in memory bounded by N) or narrow --where"),
                    }
                    .into());
                }
                all.push(Ranked {
                    rank,
                    seq,
                    record: record.clone(),
                });
            }
            Mode::Pareto(ka, kb, front) => {
                let (Some(a), Some(b)) = (ka.rank(record), kb.rank(record)) else {
                    c.no_value += 1;
                    continue;
                };
                if front.iter().any(|p| dominates((p.a, p.b), (a, b))) {
                    continue;
                }
                front.retain(|p| !dominates((a, b), (p.a, p.b)));
                front.push(FrontPoint {
                    a,
                    b,
                    record: record.clone(),
                });
            }
        }
    }
    let kept: Vec<csv::StringRecord> = match mode {
        Mode::Stream(_) => Vec::new(),
        Mode::Top(_, _, heap) => heap
            .into_sorted_vec()
            .into_iter()
            .map(|r| r.record)
            .collect(),
        Mode::Sort(_, mut all) => {
            all.sort();
            all.into_iter().map(|r| r.record).collect()
        }
        Mode::Pareto(_, _, mut front) => {
            front.sort_by(|p, q| p.a.total_cmp(&q.a).then(p.b.total_cmp(&q.b)));
            let n = q.top.unwrap_or(usize::MAX);
            front.into_iter().take(n).map(|p| p.record).collect()
        }
    };
    for r in &kept {
        c.shown += 1;
        row(r)?;
    }
    Ok(c)
}
