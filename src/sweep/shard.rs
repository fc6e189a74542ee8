//! One shard of a sweep (`--shard K/N`) and all of its id arithmetic: parsing, the ids it
//! owns, their count, its default folder name. The ids are dealt round-robin (id mod N ==
//! K - 1) so every shard gets a similar mix of cheap and expensive variants.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::error::{Error, UsageError};

/// Shard K of N, 1 <= K <= N. A run without `--shard` is [`Shard::WHOLE`] in its
/// arithmetic but keeps `None` where the difference shows (the manifest, the folder name).
/// On disk it is the pair `[K, N]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "(u64, u64)", into = "(u64, u64)")]
pub struct Shard {
    k: u64,
    n: u64,
}

impl Shard {
    /// The whole sweep as one shard.
    pub const WHOLE: Shard = Shard { k: 1, n: 1 };

    /// Shard `k` of `n`, if 1 <= k <= n.
    pub fn new(k: u64, n: u64) -> Option<Shard> {
        (k >= 1 && k <= n).then_some(Shard { k, n })
    }

    /// The shard of a run: `None` is the whole sweep.
    pub fn of(shard: Option<Shard>) -> Shard {
        shard.unwrap_or(Shard::WHOLE)
    }

    /// Every shard of a sweep cut into `n`, in K order.
    pub fn all(n: u64) -> impl Iterator<Item = Shard> {
        (1..=n).map(move |k| Shard { k, n })
    }

    /// Parses `K/N` (1 <= K <= N).
    pub fn parse(s: &str) -> Result<Shard, Error> {
        let bad = || {
            Error::from(UsageError::Flag {
                flag: "--shard".into(),
                value: s.to_string(),
                valid: "use K/N with 1 <= K <= N, e.g. 2/8".into(),
            })
        };
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n): (u64, u64) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        Shard::new(k, n).ok_or_else(bad)
    }

    pub fn k(self) -> u64 {
        self.k
    }

    pub fn n(self) -> u64 {
        self.n
    }

    /// The shard's `i`-th id (0-based), saturating far beyond any design.
    pub fn id(self, i: u64) -> u64 {
        (self.k - 1).saturating_add(i.saturating_mul(self.n))
    }

    /// Whether variant `id` belongs to this shard.
    pub fn owns(self, id: u64) -> bool {
        id % self.n == self.k - 1
    }

    /// The ids this shard owns of a design of `total` variants, lazily, in order.
    pub fn ids(self, total: u64) -> impl Iterator<Item = u64> {
        (self.k - 1..total).step_by(usize::try_from(self.n).unwrap_or(usize::MAX))
    }

    /// How many ids this shard owns of a design of `total` variants, without counting them.
    pub fn len(self, total: u64) -> u64 {
        if total < self.k {
            0
        } else {
            (total - self.k) / self.n + 1
        }
    }

    /// The shard's folder under the sweep's results folder: `shard-K-of-N`.
    pub fn folder_name(self) -> String {
        format!("shard-{}-of-{}", self.k, self.n)
    }
}

/// `K/N`.
impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl TryFrom<(u64, u64)> for Shard {
    type Error = String;

    fn try_from((k, n): (u64, u64)) -> Result<Shard, String> {
        Shard::new(k, n).ok_or_else(|| format!("shard {k}/{n} is not K/N with 1 <= K <= N"))
    }
}

impl From<Shard> for (u64, u64) {
    fn from(s: Shard) -> (u64, u64) {
        (s.k, s.n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_count_and_ownership_agree_for_every_shard_of_small_designs() {
        for n in 1..6 {
            for total in 0..20 {
                let mut all: Vec<u64> = Vec::new();
                for s in Shard::all(n) {
                    let ids: Vec<u64> = s.ids(total).collect();
                    assert_eq!(ids.len() as u64, s.len(total), "{s} of {total}");
                    for (i, &id) in ids.iter().enumerate() {
                        assert_eq!(s.id(i as u64), id);
                        assert!(s.owns(id));
                    }
                    all.extend(ids);
                }
                all.sort_unstable();
                assert_eq!(all, (0..total).collect::<Vec<_>>());
            }
        }
    }

    #[test]
    fn parse_accepts_k_of_n_and_refuses_the_rest() {
        assert_eq!(Shard::parse("2/8").unwrap(), Shard::new(2, 8).unwrap());
        assert_eq!(Shard::parse(" 1 / 1 ").unwrap(), Shard::WHOLE);
        for bad in ["0/2", "3/2", "1/0", "2", "a/b", "1/2/3", ""] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
        assert_eq!(Shard::new(2, 8).unwrap().to_string(), "2/8");
        assert_eq!(Shard::new(2, 8).unwrap().folder_name(), "shard-2-of-8");
    }

    #[test]
    fn on_disk_it_is_the_pair_and_an_invalid_pair_is_refused() {
        let s = Shard::new(3, 4).unwrap();
        assert_eq!(serde_json::to_string(&Some(s)).unwrap(), "[3,4]");
        assert_eq!(serde_json::from_str::<Shard>("[3,4]").unwrap(), s);
        assert!(serde_json::from_str::<Shard>("[0,0]").is_err());
        assert!(serde_json::from_str::<Shard>("[5,4]").is_err());
    }
}
