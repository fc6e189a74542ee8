//! Merging the shard folders of one sweep: every manifest verified and of one sweep
//! identity, made by one build and backend class (unless the user accepts a mix), every
//! shard of 1..N present once and complete, every row verified (check, id in the design
//! and in its shard, its swept values and scenario the design's, no duplicate or gap),
//! streamed in id order into `out/variants.csv` with a fresh summary, columns file and
//! manifest. The manifest is written first, marked incomplete and naming the shards, so a
//! killed merge never leaves a finished-looking folder: the same merge again replaces it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::folder::{entries, remove_results};
use super::identity::{describe_parts, Part, ACCEPTED};
use super::results::columns::write_columns;
use super::results::manifest::Manifest;
use super::results::read::VerifiedRows;
use super::results::rows::header_line;
use super::results::summary::{read_summary, write_summary, RunInfo, Summary};
use super::results::summary_builder::SummaryBuilder;
use super::shard::Shard;
use super::spec::SweepSpec;
use crate::error::{Error, FolderError, UsageError};
use crate::io::lock::DirLock;

/// How a merge runs.
#[derive(Debug, Clone, Default)]
pub struct MergeOptions {
    /// Replace what a sweep wrote into the output folder.
    pub force: bool,
    /// Merge shards made by different builds or backend classes (the manifest says so).
    pub accept_build: bool,
    /// The sweep file (default: the one the shards' manifests name), whose design every
    /// row is checked against.
    pub sweep: Option<PathBuf>,
    /// Limits beside the sweep file's `[limits]` and the built-in rope check, and an
    /// objective over the file's: what `summary.json`'s decisions judge the rows by.
    pub limits: Vec<crate::limits::Limit>,
    pub objective: Option<crate::decisions::Objective>,
}

fn refuse(problem: String) -> Error {
    FolderError::Damaged {
        file: "merge".into(),
        problem,
    }
    .into()
}

/// Merges the shard folders `dirs` of one sweep into `out`.
pub fn merge(dirs: &[PathBuf], out: &Path, opts: &MergeOptions) -> Result<Summary, Error> {
    let manifests = read_manifests(dirs)?;
    let by_shard = index_shards(dirs, &manifests)?;
    let parts = merged_parts(dirs, &manifests, opts.accept_build)?;
    let spec = design_of(dirs, &manifests[0], opts.sweep.as_deref())?;
    let existed = out.exists();
    let r = claim_out(out, dirs, &manifests[0], opts.force).and_then(|mut lock| {
        let r = merge_into(dirs, &manifests, &by_shard, parts, &spec, opts, out);
        match &r {
            Ok(_) => lock.keep(),
            // A refusal (a bad row) leaves nothing of the merge behind; a kill leaves
            // the incomplete manifest, which the same merge replaces.
            Err(_) => {
                let _ = remove_results(out, &[], false);
            }
        }
        r
    });
    if r.is_err() && !existed {
        let _ = std::fs::remove_dir(out);
    }
    r
}

fn merge_into(
    dirs: &[PathBuf],
    manifests: &[Manifest],
    by_shard: &BTreeMap<u64, usize>,
    parts: Vec<Part>,
    spec: &SweepSpec,
    opts: &MergeOptions,
    out: &Path,
) -> Result<Summary, Error> {
    let first = &manifests[0];
    let mut m = first.clone();
    m.shard = None;
    m.backend = "merged".into();
    m.threads = 0;
    m.complete = false;
    m.parts = parts;
    m.computed = None;
    m.copied = None;
    m.outputs.clear();
    m.clearing = false;
    m.sweep_file_from_folder = first
        .sweep_path(&dirs[0])
        .and_then(|p| super::results::manifest::relative_to(&p, out));
    m.merged_from = shard_names(dirs);
    m.write(out)?;
    // Every K of 1..=N is present exactly once, so the map holds N entries in K order.
    let mut inputs = Vec::with_capacity(by_shard.len());
    for &i in by_shard.values() {
        inputs.push(VerifiedRows::open(&dirs[i], &manifests[i], Some(spec))?);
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
    let mut summary = builder.finish(computed, copied, run);
    let objective = opts.objective.clone().or_else(|| spec.objective.clone());
    let criteria = crate::decisions::Criteria::new(&spec.limits, &opts.limits, objective);
    summary.decisions = Some(crate::decisions::judge_dir(out, &criteria)?);
    write_columns(out, &first.keys, first.metric_set())?;
    write_summary(out, &summary)?;
    let dt = builder.range_of("dt");
    m.dt_min = dt.map(|d| d.0);
    m.dt_max = dt.map(|d| d.1);
    m.computed = Some(computed);
    m.copied = Some(copied);
    m.complete = true;
    m.write(out)?;
    Ok(summary)
}

/// The verified manifest of each folder (at least one, each a folder).
fn read_manifests(dirs: &[PathBuf]) -> Result<Vec<Manifest>, Error> {
    if dirs.is_empty() {
        return Err(refuse("give the shard folders to merge".into()));
    }
    for d in dirs {
        if !d.is_dir() {
            return Err(refuse(format!(
                "{} does not exist or is not a folder",
                d.display()
            )));
        }
    }
    dirs.iter().map(|d| Manifest::read(d)).collect()
}

/// The parts of the merged folder: every shard's, each marked with its shard. Shards
/// made by different builds or backend classes are refused, naming who made which,
/// unless `accept` (then the parts of other makers than the first say so).
fn merged_parts(
    dirs: &[PathBuf],
    manifests: &[Manifest],
    accept: bool,
) -> Result<Vec<Part>, Error> {
    let mut parts = Vec::new();
    for m in manifests {
        for p in &m.parts {
            parts.push(Part {
                shard: m.shard,
                ..p.clone()
            });
        }
    }
    let unrecorded = manifests.iter().any(|m| m.parts.is_empty());
    let first = parts.first().map(|p| p.maker.clone());
    let mixed = (unrecorded && !parts.is_empty())
        || parts
            .iter()
            .any(|p| first.as_ref().is_some_and(|f| !f.same_rows(&p.maker)));
    if !mixed {
        return Ok(parts);
    }
    if !accept {
        let made: Vec<String> = dirs
            .iter()
            .zip(manifests)
            .map(|(d, m)| {
                let shard = Shard::of(m.shard);
                let of = m.parts.iter().map(|p| Part {
                    shard: m.shard,
                    ..p.clone()
                });
                let text =
                    describe_parts(&of.collect::<Vec<_>>(), Some(shard.len(m.variants_total)));
                if m.parts.is_empty() {
                    format!("shard {shard} ({}): {text}", d.display())
                } else {
                    format!("{text} ({})", d.display())
                }
            })
            .collect();
        return Err(FolderError::OtherMaker {
            what: "merge".into(),
            made: made.join("; "),
            now: "the merged folder would hold both".into(),
        }
        .into());
    }
    for p in parts.iter_mut() {
        if first.as_ref().is_some_and(|f| !f.same_rows(&p.maker)) {
            p.accepted = Some(ACCEPTED.into());
        }
    }
    Ok(parts)
}

/// The sweep the shards ran, for checking every row against its design: `given`, else
/// the file the first manifest names. Its bytes must be the ones the shards ran.
fn design_of(dirs: &[PathBuf], first: &Manifest, given: Option<&Path>) -> Result<SweepSpec, Error> {
    let path = match given {
        Some(p) => p.to_path_buf(),
        None => first.sweep_path(&dirs[0]).ok_or_else(|| {
            Error::from(UsageError::Needs {
                flag: "merge".into(),
                needs: format!(
                    "checks every row against the sweep's design, but the sweep file {} the shards name is not there: give it with --sweep FILE",
                    first.sweep_file
                ),
            })
        })?,
    };
    let spec = SweepSpec::load(&path)?;
    if spec.identity.sweep_sha256 != first.identity.sweep_sha256 {
        return Err(UsageError::Needs {
            flag: "merge".into(),
            needs: format!(
                "checks every row against the sweep's design, but {} is not the sweep file the shards ran (its bytes differ): give that one with --sweep FILE",
                path.display()
            ),
        }
        .into());
    }
    Ok(spec)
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
            return Err(refuse(format!(
                "{} and {} are not shards of one sweep: {} (another sweep file?)",
                dirs[0].display(),
                d.display(),
                diffs.join("; ")
            )));
        }
        if !m.complete {
            return Err(refuse(format!(
                "{} is not complete (finish it with --resume)",
                d.display()
            )));
        }
        let shard = Shard::of(m.shard);
        if shard.n() != n {
            return Err(refuse(format!(
                "{} is shard {shard} but {} is one of {n} shards",
                d.display(),
                dirs[0].display()
            )));
        }
        let k = shard.k();
        if let Some(&j) = by_shard.get(&k) {
            return Err(refuse(format!(
                "shard {shard} is given twice ({} and {}): its variants would appear in more than one shard",
                dirs[j].display(),
                d.display()
            )));
        }
        by_shard.insert(k, i);
        let s = read_summary(d)?;
        let want = shard.len(m.variants_total);
        if s.variants != want {
            return Err(refuse(format!(
                "{}/summary.json counts {} variants, the shard has {want}",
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
        return Err(refuse(format!(
            "the shards cover {have} of {total} variants; shard {missing} is missing (ids include {ids:?})"
        )));
    }
    Ok(by_shard)
}

/// The shard folders as a merged manifest names them.
fn shard_names(dirs: &[PathBuf]) -> Vec<String> {
    dirs.iter().map(|d| d.display().to_string()).collect()
}

/// Creates and locks `out` (not one of the shards), empty of a sweep's files or, with
/// `force`, emptied of them; what a merge of these shards left (killed or finished) is
/// replaced without `force`.
fn claim_out(
    out: &Path,
    dirs: &[PathBuf],
    first: &Manifest,
    force: bool,
) -> Result<DirLock, Error> {
    let out_abs = std::fs::canonicalize(out).ok();
    if dirs
        .iter()
        .any(|d| out_abs.is_some() && std::fs::canonicalize(d).ok() == out_abs)
    {
        return Err(refuse(format!(
            "--out {} is one of the shards; choose another folder",
            out.display()
        )));
    }
    std::fs::create_dir_all(out)
        .map_err(|e| Error::io(format!("creating {}", out.display()), e))?;
    let lock = DirLock::acquire_tentative(out)?;
    crate::io::remove_stale_temps(out)?;
    if !entries(out)?.is_empty() {
        // The same merge again (these shards, this sweep), finished or killed: its
        // result is the same, so it is replaced without --force.
        let old = Manifest::read(out).ok();
        let same_merge = old
            .as_ref()
            .is_some_and(|m| m.merged_from == shard_names(dirs) && m.identity == first.identity);
        if !force && !same_merge {
            return Err(FolderError::Exists {
                dir: out.display().to_string(),
            }
            .into());
        }
        let outputs = old.map(|m| m.outputs).unwrap_or_default();
        remove_results(out, &outputs, false)?;
    }
    Ok(lock)
}

/// Streams the shards' rows into `out/variants.csv` in id order (id i comes from shard
/// (i mod N) + 1, whose rows are in id order), verifying each, and returns the summary
/// accumulated on the way.
fn stream(
    inputs: &mut [VerifiedRows<'_>],
    first: &Manifest,
    out: &Path,
) -> Result<SummaryBuilder, Error> {
    let n = inputs.len() as u64;
    let mut file = crate::io::AtomicFile::create(&out.join("variants.csv"))?;
    file.write(header_line(&first.keys, first.metric_set()).as_bytes())?;
    let mut builder = SummaryBuilder::new(&first.sweep, &first.keys, &first.axis_ranges);
    for id in 0..first.variants_total {
        let inp = &mut inputs[(id % n) as usize];
        match inp.next_row()? {
            Some((line, row)) => {
                builder.add(&row);
                file.write(line.as_bytes())?;
            }
            None => {
                return Err(refuse(format!(
                    "{}: variant {id} is missing (the file ends at line {})",
                    inp.path().display(),
                    inp.line_no() - 1
                )))
            }
        }
    }
    for inp in inputs.iter_mut() {
        // The verifier names what an extra row is (a duplicate, outside the design).
        if inp.next_row()?.is_some() {
            return Err(refuse(format!(
                "{} line {}: a row after the shard's last variant",
                inp.path().display(),
                inp.line_no()
            )));
        }
        inp.finish()?;
    }
    file.commit()?;
    Ok(builder)
}
