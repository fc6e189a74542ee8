//! Verification of a stream of rows against a sweep: each row's check, that the ids
//! are exactly those of one shard, in order, and (given the design) that each row's swept
//! values and scenario are the design's at its id. Names duplicates, ids outside the
//! design or the shard, gaps, edited rows and rows that are no design point.

use super::rows::{parse, MetricSet, ParsedRow};
use crate::error::{Error, FolderError, RowProblem};
use crate::sweep::identity::Identity;
use crate::sweep::shard::Shard;
use crate::sweep::spec::SweepSpec;

/// Checks that rows are exactly the ids of one shard, in order, each with a valid check:
/// names duplicates, ids outside the design or the shard, gaps and edited rows; with a
/// design, also rows whose values or scenario are not the design's.
pub struct RowVerifier<'a> {
    identity: String,
    nkeys: usize,
    set: MetricSet,
    total: u64,
    shard: Shard,
    design: Option<&'a SweepSpec>,
    /// The design's keys, in axis order.
    keys: Vec<String>,
    /// Rows accepted so far.
    pub count: u64,
    /// Where the rows come from, for messages.
    source: String,
}

impl<'a> RowVerifier<'a> {
    pub fn new(
        identity: &Identity,
        nkeys: usize,
        set: MetricSet,
        total: u64,
        shard: Option<Shard>,
        source: String,
    ) -> RowVerifier<'a> {
        RowVerifier {
            identity: identity.sha256.clone(),
            nkeys,
            set,
            total,
            shard: Shard::of(shard),
            design: None,
            keys: Vec::new(),
            count: 0,
            source,
        }
    }

    /// Compares each row's swept values and scenario with `design`'s point at its id.
    pub fn against(mut self, design: Option<&'a SweepSpec>) -> RowVerifier<'a> {
        self.design = design;
        self.keys = design.map_or_else(Vec::new, |d| d.keys());
        self
    }

    /// The id the next row must carry.
    pub fn expected(&self) -> u64 {
        self.shard.id(self.count)
    }

    /// How many rows the shard has in all.
    pub fn shard_len(&self) -> u64 {
        self.shard.len(self.total)
    }

    /// Where the rows come from.
    pub fn source(&self) -> &str {
        &self.source
    }

    fn refuse(&self, line: u64, problem: RowProblem) -> Error {
        FolderError::Row {
            file: self.source.clone(),
            line,
            problem,
        }
        .into()
    }

    /// Why `row` is not the design's point at its id, if it is not.
    fn not_the_design(&self, row: &ParsedRow<'_>) -> Option<RowProblem> {
        let spec = self.design?;
        let Some((values, scenario)) = spec.point(row.id) else {
            return Some(RowProblem::OutsideDesign {
                id: row.id,
                total: spec.len(),
            });
        };
        for ((key, &want), &got) in self.keys.iter().zip(&values).zip(&row.values) {
            if want.to_bits() != got.to_bits() {
                return Some(RowProblem::NotDesign {
                    id: row.id,
                    key: key.clone(),
                    value: format!("{got}"),
                    design: format!("{want}"),
                });
            }
        }
        (scenario != row.scenario).then(|| RowProblem::Scenario {
            id: row.id,
            scenario: row.scenario.name().to_string(),
            design: scenario.name().to_string(),
        })
    }

    /// Verifies the next row (`line` without its newline; `line_no` 1-based in its file).
    pub fn verify<'l>(&mut self, line: &'l str, line_no: u64) -> Result<ParsedRow<'l>, Error> {
        let row = parse(line, self.nkeys, self.set, &self.identity)
            .map_err(|p| self.refuse(line_no, p))?;
        let id = row.id;
        let want = self.expected();
        let shard = self.shard;
        let why = if id >= self.total {
            Some(RowProblem::OutsideDesign {
                id,
                total: self.total,
            })
        } else if !shard.owns(id) {
            Some(RowProblem::OtherShard {
                id,
                shard: shard.to_string(),
            })
        } else if id < want {
            Some(RowProblem::Twice { id })
        } else if id > want {
            Some(RowProblem::Missing { want, id })
        } else {
            self.not_the_design(&row)
        };
        if let Some(why) = why {
            return Err(self.refuse(line_no, why));
        }
        self.count += 1;
        Ok(row)
    }

    /// After the last row: every id of the shard was there.
    pub fn finish(&self) -> Result<(), Error> {
        if self.count != self.shard_len() {
            return Err(FolderError::Damaged {
                file: self.source.clone(),
                problem: format!(
                    "holds {} of the shard's {} rows (variant {} is the first missing)",
                    self.count,
                    self.shard_len(),
                    self.expected()
                ),
            }
            .into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::excitation::Scenario;
    use crate::sweep::results::rows::push_row;

    fn identity() -> Identity {
        Identity::new("s".repeat(64), Vec::new(), &crate::Params::paper())
    }

    #[test]
    fn the_verifier_names_duplicates_gaps_foreign_and_misplaced_rows() {
        let id = identity();
        let row = |i: u64| {
            let mut s = String::new();
            push_row(
                &mut s,
                &id.sha256,
                MetricSet::All,
                i,
                &[1.0],
                Scenario::Eccentric,
                &Err("x".into()),
            );
            s.trim_end().to_string()
        };
        let mut v = RowVerifier::new(&id, 1, MetricSet::All, 10, Shard::new(2, 3), "f".into());
        assert_eq!(v.shard_len(), 3); // ids 1, 4, 7
        v.verify(&row(1), 2).unwrap();
        let msg = |r: Result<ParsedRow<'_>, Error>| r.unwrap_err().to_string();
        assert!(msg(v.verify(&row(1), 3)).contains("variant 1 appears twice"));
        assert!(msg(v.verify(&row(5), 3)).contains("does not belong to shard 2/3"));
        assert!(msg(v.verify(&row(13), 3)).contains("outside the design"));
        assert!(msg(v.verify(&row(7), 3)).contains("variant 4 is missing"));
        v.verify(&row(4), 3).unwrap();
        assert!(v
            .finish()
            .unwrap_err()
            .to_string()
            .contains("2 of the shard's 3"));
        v.verify(&row(7), 4).unwrap();
        v.finish().unwrap();
    }
}
