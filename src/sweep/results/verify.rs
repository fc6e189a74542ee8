//! Verification of a stream of rows against a sweep: each row's check, and that the ids
//! are exactly those of one shard, in order. Names duplicates, ids outside the design or
//! the shard, gaps and edited rows.

use super::rows::{parse_row, ParsedRow};
use crate::error::Error;
use crate::sweep::identity::Identity;
use crate::sweep::shard::Shard;

/// Checks that rows are exactly the ids of one shard, in order, each with a valid check:
/// names duplicates, ids outside the design or the shard, gaps and edited rows.
pub struct RowVerifier {
    identity: String,
    nkeys: usize,
    total: u64,
    shard: Shard,
    /// Rows accepted so far.
    pub count: u64,
    /// Where the rows come from, for messages.
    source: String,
}

impl RowVerifier {
    pub fn new(
        identity: &Identity,
        nkeys: usize,
        total: u64,
        shard: Option<Shard>,
        source: String,
    ) -> RowVerifier {
        RowVerifier {
            identity: identity.sha256.clone(),
            nkeys,
            total,
            shard: Shard::of(shard),
            count: 0,
            source,
        }
    }

    /// The id the next row must carry.
    pub fn expected(&self) -> u64 {
        self.shard.id(self.count)
    }

    /// How many rows the shard has in all.
    pub fn shard_len(&self) -> u64 {
        self.shard.len(self.total)
    }

    /// Verifies the next row (`line` without its newline; `line_no` 1-based in its file).
    pub fn verify<'a>(&mut self, line: &'a str, line_no: u64) -> Result<ParsedRow<'a>, Error> {
        let at = format!("{} line {line_no}", self.source);
        let row = parse_row(line, self.nkeys, &self.identity)
            .map_err(|why| Error::Usage(format!("{at}: {why}")))?;
        let id = row.id;
        let want = self.expected();
        let shard = self.shard;
        let why = if id >= self.total {
            Some(format!(
                "variant {id} is outside the design ({} variants)",
                self.total
            ))
        } else if !shard.owns(id) {
            Some(format!("variant {id} does not belong to shard {shard}"))
        } else if id < want {
            Some(format!("variant {id} appears twice"))
        } else if id > want {
            Some(format!("variant {want} is missing (the next row is {id})"))
        } else {
            None
        };
        if let Some(why) = why {
            return Err(Error::Usage(format!("{at}: {why}")));
        }
        self.count += 1;
        Ok(row)
    }

    /// After the last row: every id of the shard was there.
    pub fn finish(&self) -> Result<(), Error> {
        if self.count != self.shard_len() {
            return Err(Error::Usage(format!(
                "{}: holds {} of the shard's {} rows (variant {} is the first missing)",
                self.source,
                self.count,
                self.shard_len(),
                self.expected()
            )));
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
                i,
                &[1.0],
                Scenario::Eccentric,
                &Err("x".into()),
            );
            s.trim_end().to_string()
        };
        let mut v = RowVerifier::new(&id, 1, 10, Shard::new(2, 3), "f".into());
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
