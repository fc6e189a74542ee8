//! A sweep's results folder as files: their names, what a folder holds when a run starts
//! (nothing, an interrupted or a complete run of this sweep, or something to refuse), and
//! removing a previous run's files for `--force`.

use std::path::Path;

use super::options::SweepOptions;
use super::results::manifest::Manifest;
use super::shard::Shard;
use super::spec::SweepSpec;
use crate::error::Error;
use crate::io::lock::LOCK_FILE;

/// The journal of an unfinished run.
pub const JOURNAL: &str = "variants.partial";
/// The files a sweep writes into its folder (what `--force` removes).
pub const RESULT_FILES: &[&str] = &[
    "variants.csv",
    "summary.json",
    "columns.json",
    "manifest.json",
    JOURNAL,
    // Written by elevib before results format 2.
    "variants.partial.csv",
];

/// What a results folder holds when a run starts.
pub enum Found {
    /// Nothing of a sweep (missing, empty, or only a lock file and temporaries).
    Nothing,
    /// An interrupted run of this sweep.
    Interrupted(Manifest),
    /// A finished run of this sweep.
    Complete(Manifest),
}

/// Entries of `dir` other than the lock file and temporaries.
pub fn entries(dir: &Path) -> Result<Vec<String>, Error> {
    let rd = match std::fs::read_dir(dir) {
        Ok(rd) => rd,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(Error::io(format!("listing {}", dir.display()), e)),
    };
    Ok(rd
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n != LOCK_FILE && !crate::io::is_temp_name(n))
        .collect())
}

/// Removes what a sweep wrote (for `--force`).
pub fn remove_results(dir: &Path) -> Result<(), Error> {
    for f in RESULT_FILES {
        let p = dir.join(f);
        match std::fs::remove_file(&p) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(Error::io(format!("removing {}", p.display()), e)),
        }
    }
    Ok(())
}

/// How often `until_ci` doubled the design of the run of `spec` that `--resume` would
/// continue in `opts.out` (`None`: no such run there).
pub fn doublings_found(spec: &SweepSpec, opts: &SweepOptions) -> Result<Option<u32>, Error> {
    if opts.force || !opts.resume || !opts.out.join("manifest.json").exists() {
        return Ok(None);
    }
    let m = Manifest::read(&opts.out)?;
    Ok(m.identity
        .differences(&spec.identity)
        .is_empty()
        .then_some(m.doublings))
}

/// `spec` as the results in `dir` hold it: doubled as often as `until_ci` grew the
/// folder's design (`spec` itself for any other folder).
pub fn as_found(spec: &SweepSpec, dir: &Path) -> Result<SweepSpec, Error> {
    let Ok(m) = Manifest::read(dir) else {
        return Ok(spec.clone());
    };
    if m.doublings > spec.doublings && m.identity.differences(&spec.identity).is_empty() {
        spec.doubled(m.doublings - spec.doublings)
    } else {
        Ok(spec.clone())
    }
}

/// What `opts.out` holds for a run of `spec`: nothing (or, with `--force`, nothing any
/// more), this sweep's interrupted or complete run (`--resume`), or else a refusal that
/// says why.
pub fn inspect(spec: &SweepSpec, opts: &SweepOptions) -> Result<Found, Error> {
    let dir = &opts.out;
    let present = entries(dir)?;
    if present.is_empty() {
        return Ok(Found::Nothing);
    }
    if opts.force {
        remove_results(dir)?;
        return Ok(Found::Nothing);
    }
    if !opts.resume {
        return Err(Error::Usage(format!(
            "results folder {} already exists; use --force to overwrite or --resume to continue",
            dir.display()
        )));
    }
    if !present.iter().any(|n| n == "manifest.json") {
        return Err(Error::Usage(format!(
            "--resume: {} holds files ({}) but no manifest.json, so it is not a sweep results folder; use --force to overwrite it or choose another --out",
            dir.display(),
            present.iter().take(3).cloned().collect::<Vec<_>>().join(", ")
        )));
    }
    let old = Manifest::read(dir)?;
    let diffs = old.identity.differences(&spec.identity);
    if !diffs.is_empty() {
        return Err(Error::Usage(format!(
            "--resume: {} holds results of a different sweep: {}; rerun with the original files, or use --force to start over",
            dir.display(),
            diffs.join("; ")
        )));
    }
    if old.shard != opts.shard {
        let show = |s: Option<Shard>| s.map_or("none".into(), |s| s.to_string());
        return Err(Error::Usage(format!(
            "--resume: {} holds shard {} but this run asks for shard {}; use the same --shard, or --force",
            dir.display(),
            show(old.shard),
            show(opts.shard)
        )));
    }
    Ok(if old.complete {
        Found::Complete(old)
    } else {
        Found::Interrupted(old)
    })
}
