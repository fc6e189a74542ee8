//! Merging the shard folders of one sweep: every manifest verified and of one sweep
//! identity, every shard of 1..N present once and complete, every row verified (check,
//! id in the design and in its shard, no duplicate or gap), streamed in id order into
//! `out/variants.csv` with a fresh summary, columns file and manifest.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

use super::folder::{entries, remove_results};
use super::results::columns::write_columns;
use super::results::manifest::Manifest;
use super::results::rows::header_line;
use super::results::summary::{read_summary, write_summary, RunInfo, Summary};
use super::results::summary_builder::SummaryBuilder;
use super::results::verify::RowVerifier;
use super::shard::Shard;
use crate::error::Error;
use crate::io::lock::DirLock;

/// Merges the shard folders `dirs` of one sweep into `out` (`force`: replace what a
/// sweep wrote there).
pub fn merge(dirs: &[PathBuf], out: &Path, force: bool) -> Result<Summary, Error> {
    let manifests = read_manifests(dirs)?;
    let by_shard = index_shards(dirs, &manifests)?;
    let first = &manifests[0];
    let _lock = claim_out(out, dirs, force)?;
    // Every K of 1..=N is present exactly once, so the map holds N entries in K order.
    let mut inputs = Vec::with_capacity(by_shard.len());
    for &i in by_shard.values() {
        inputs.push(Input::open(&dirs[i], &manifests[i], &first.keys)?);
    }
    let builder = stream(&mut inputs, first, out)?;
    let (mut computed, mut copied) = (0, 0);
    for d in dirs {
        let s = read_summary(d)?;
        computed += s.computed;
        copied += s.copied;
    }
    let run = RunInfo {
        backend: "merged".into(),
        ..RunInfo::none()
    };
    let summary = builder.finish(computed, copied, run);
    write_columns(out, &first.keys)?;
    write_summary(out, &summary)?;
    let mut m = first.clone();
    m.shard = None;
    m.backend = "merged".into();
    m.threads = 0;
    let dt = builder.range_of("dt");
    m.dt_min = dt.map(|d| d.0);
    m.dt_max = dt.map(|d| d.1);
    m.complete = true;
    m.write(out)?;
    Ok(summary)
}

/// The verified manifest of each folder (at least one, each a folder).
fn read_manifests(dirs: &[PathBuf]) -> Result<Vec<Manifest>, Error> {
    if dirs.is_empty() {
        return Err(Error::Usage(
            "merge: give the shard folders to merge".into(),
        ));
    }
    for d in dirs {
        if !d.is_dir() {
            return Err(Error::Usage(format!(
                "merge: {} does not exist or is not a folder",
                d.display()
            )));
        }
    }
    dirs.iter().map(|d| Manifest::read(d)).collect()
}

/// Shard K -> the folder given for it, after checking that the folders are the complete
/// shards of one sweep, each once, with every shard of 1..=N there. A map: N comes from a
/// file, not from memory.
fn index_shards(dirs: &[PathBuf], manifests: &[Manifest]) -> Result<BTreeMap<u64, usize>, Error> {
    let first = &manifests[0];
    let n = Shard::of(first.shard).n();
    let mut by_shard: BTreeMap<u64, usize> = BTreeMap::new();
    for (i, (d, m)) in dirs.iter().zip(manifests).enumerate() {
        let diffs = first.identity.differences_as(
            &m.identity,
            &format!("in {}", dirs[0].display()),
            &format!("in {}", d.display()),
        );
        if !diffs.is_empty() {
            return Err(Error::Usage(format!(
                "merge: {} and {} are not shards of one sweep: {} (another sweep file?)",
                dirs[0].display(),
                d.display(),
                diffs.join("; ")
            )));
        }
        if !m.complete {
            return Err(Error::Usage(format!(
                "merge: {} is not complete (finish it with --resume)",
                d.display()
            )));
        }
        let shard = Shard::of(m.shard);
        if shard.n() != n {
            return Err(Error::Usage(format!(
                "merge: {} is shard {shard} but {} is one of {n} shards",
                d.display(),
                dirs[0].display()
            )));
        }
        let k = shard.k();
        if let Some(&j) = by_shard.get(&k) {
            return Err(Error::Usage(format!(
                "merge: shard {shard} is given twice ({} and {}): its variants would appear in more than one shard",
                dirs[j].display(),
                d.display()
            )));
        }
        by_shard.insert(k, i);
        let s = read_summary(d)?;
        let want = shard.len(m.variants_total);
        if s.variants != want {
            return Err(Error::Usage(format!(
                "merge: {}/summary.json counts {} variants, the shard has {want}",
                d.display(),
                s.variants
            )));
        }
    }
    let total = first.variants_total;
    if let Some(missing) = Shard::all(n).find(|s| !by_shard.contains_key(&s.k())) {
        let have: u64 = Shard::all(n)
            .filter(|s| by_shard.contains_key(&s.k()))
            .map(|s| s.len(total))
            .sum();
        let ids: Vec<u64> = missing.ids(total).take(5).collect();
        return Err(Error::Usage(format!(
            "merge: the shards cover {have} of {total} variants; shard {missing} is missing (ids include {ids:?})"
        )));
    }
    Ok(by_shard)
}

/// Creates and locks `out` (not one of the shards), empty of a sweep's files or, with
/// `force`, emptied of them.
fn claim_out(out: &Path, dirs: &[PathBuf], force: bool) -> Result<DirLock, Error> {
    let out_abs = std::fs::canonicalize(out).ok();
    if dirs
        .iter()
        .any(|d| out_abs.is_some() && std::fs::canonicalize(d).ok() == out_abs)
    {
        return Err(Error::Usage(format!(
            "merge: --out {} is one of the shards; choose another folder",
            out.display()
        )));
    }
    std::fs::create_dir_all(out)
        .map_err(|e| Error::io(format!("creating {}", out.display()), e))?;
    let lock = DirLock::acquire(out)?;
    crate::io::remove_stale_temps(out)?;
    if !entries(out)?.is_empty() {
        if !force {
            return Err(Error::Usage(format!(
                "{} already exists; use --force to overwrite",
                out.display()
            )));
        }
        remove_results(out)?;
    }
    Ok(lock)
}

/// One shard's `variants.csv`, read a line at a time and verified against its manifest.
struct Input {
    r: BufReader<File>,
    line: String,
    line_no: u64,
    v: RowVerifier,
    path: PathBuf,
}

impl Input {
    /// Opens the rows of shard folder `d` and checks their header is the sweep's.
    fn open(d: &Path, m: &Manifest, keys: &[String]) -> Result<Input, Error> {
        let path = d.join("variants.csv");
        let f = File::open(&path).map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                Error::Usage(format!("merge: {} has no variants.csv", d.display()))
            } else {
                Error::io(format!("opening {}", path.display()), e)
            }
        })?;
        let mut inp = Input {
            r: BufReader::with_capacity(1 << 16, f),
            line: String::new(),
            line_no: 1,
            v: m.row_verifier(path.display().to_string()),
            path,
        };
        inp.r
            .read_line(&mut inp.line)
            .map_err(|e| Error::io(format!("reading {}", inp.path.display()), e))?;
        if inp.line != header_line(keys) {
            return Err(Error::Usage(format!(
                "merge: {}: the header is not this sweep's",
                inp.path.display()
            )));
        }
        Ok(inp)
    }

    /// Reads the next line; `false` at the end of the file.
    fn next_line(&mut self) -> Result<bool, Error> {
        self.line.clear();
        let got = self
            .r
            .read_line(&mut self.line)
            .map_err(|e| Error::io(format!("reading {}", self.path.display()), e))?;
        self.line_no += 1;
        Ok(got > 0)
    }
}

/// Streams the shards' rows into `out/variants.csv` in id order (id i comes from shard
/// (i mod N) + 1, whose rows are in id order), verifying each, and returns the summary
/// accumulated on the way.
fn stream(inputs: &mut [Input], first: &Manifest, out: &Path) -> Result<SummaryBuilder, Error> {
    let n = inputs.len() as u64;
    let mut file = crate::io::AtomicFile::create(&out.join("variants.csv"))?;
    file.write(header_line(&first.keys).as_bytes())?;
    let mut builder = SummaryBuilder::new(&first.sweep, &first.keys, &first.axis_ranges);
    for id in 0..first.variants_total {
        let inp = &mut inputs[(id % n) as usize];
        if !inp.next_line()? {
            return Err(Error::Usage(format!(
                "merge: {}: variant {id} is missing (the file ends at line {})",
                inp.path.display(),
                inp.line_no - 1
            )));
        }
        let body = inp.line.strip_suffix('\n').ok_or_else(|| {
            Error::Usage(format!(
                "merge: {} line {}: cut short",
                inp.path.display(),
                inp.line_no
            ))
        })?;
        let row = inp.v.verify(body, inp.line_no)?;
        builder.add(&row);
        file.write(inp.line.as_bytes())?;
    }
    for inp in inputs.iter_mut() {
        if inp.next_line()? {
            let body = inp.line.trim_end_matches('\n').to_string();
            // The verifier names what the extra row is (a duplicate, outside the design).
            inp.v.verify(&body, inp.line_no)?;
            return Err(Error::Usage(format!(
                "merge: {} line {}: a row after the shard's last variant",
                inp.path.display(),
                inp.line_no
            )));
        }
        inp.v.finish()?;
    }
    file.commit()?;
    Ok(builder)
}
