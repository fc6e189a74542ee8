//! A sweep's results folder as files: their names, what a folder holds when a run starts
//! (nothing, an interrupted or a complete run of this sweep, a previous run's files to
//! replace, or something to refuse), and removing a previous run's files for `--force`.

use std::path::Path;

use super::options::SweepOptions;
use super::results::manifest::{is_inside, Manifest};
use super::shard::Shard;
use super::spec::SweepSpec;
use crate::error::{Error, FolderError};
use crate::io::lock::LOCK_FILE;

/// The journal of an unfinished run.
pub const JOURNAL: &str = "variants.partial";
/// The files a sweep writes into its folder.
pub const RESULT_FILES: &[&str] = &[
    "variants.csv",
    "summary.json",
    "columns.json",
    "manifest.json",
    JOURNAL,
    // Written by elevib before results format 2.
    "variants.partial.csv",
];
/// What the commands after a sweep write into its folder (the results page, a
/// sensitivity analysis); their plots go to [`PLOTS`].
pub const OUTPUT_FILES: &[&str] = &["index.html", "sensitivity.md", "sensitivity.json"];
/// The folder of a results folder's plots (SVG files only).
pub const PLOTS: &str = "plots";

/// What a results folder holds when a run starts.
pub enum Found {
    /// Nothing of a sweep (missing, empty, or only a lock file and temporaries).
    Nothing,
    /// A previous run's files, to remove before this run writes (`--force`, an
    /// interrupted `--force`, or the results page and plots alone); `outputs` are the
    /// extra files its manifest listed.
    Replace { outputs: Vec<String> },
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

fn remove(p: &Path) -> Result<(), Error> {
    match std::fs::remove_file(p) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(Error::io(format!("removing {}", p.display()), e)),
    }
}

/// Removes what a sweep and the commands after it wrote into `dir`: the `outputs` a
/// manifest listed, the results page and analysis, every SVG in `plots/` (and the
/// folder, once empty), the sweep's own files, and the manifest last unless
/// `keep_manifest` (a `--force` keeps the new run's).
pub fn remove_results(dir: &Path, outputs: &[String], keep_manifest: bool) -> Result<(), Error> {
    for o in outputs.iter().filter(|o| is_inside(o)) {
        let p = dir.join(o);
        if std::fs::symlink_metadata(&p).is_ok_and(|m| !m.is_dir()) {
            remove(&p)?;
        }
    }
    for f in OUTPUT_FILES {
        remove(&dir.join(f))?;
    }
    let plots = dir.join(PLOTS);
    if let Ok(rd) = std::fs::read_dir(&plots) {
        for e in rd.flatten() {
            let svg = e.path().extension().is_some_and(|x| x == "svg");
            if svg && e.file_type().is_ok_and(|t| t.is_file()) {
                remove(&e.path())?;
            }
        }
        // Kept if something else lives there.
        let _ = std::fs::remove_dir(&plots);
    }
    for f in RESULT_FILES.iter().filter(|f| **f != "manifest.json") {
        remove(&dir.join(f))?;
    }
    if !keep_manifest {
        remove(&dir.join("manifest.json"))?;
    }
    crate::io::sync_dir(dir);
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

/// Whether every entry is one elevib writes beside the rows (the page, plots, analysis,
/// columns and summary): what an interrupted `--force` or merge of an older elevib left.
fn only_leftovers(present: &[String]) -> bool {
    present.iter().all(|n| {
        OUTPUT_FILES.contains(&n.as_str())
            || ["plots", "columns.json", "summary.json"].contains(&n.as_str())
    })
}

/// What `opts.out` holds for a run of `spec`: nothing, a previous run to replace
/// (`--force`), this sweep's interrupted or complete run (`--resume`), or else a refusal
/// that says why and what to do.
pub fn inspect(spec: &SweepSpec, opts: &SweepOptions) -> Result<Found, Error> {
    let dir = &opts.out;
    let show = || dir.display().to_string();
    let present = entries(dir)?;
    if present.is_empty() {
        return Ok(Found::Nothing);
    }
    let has_manifest = present.iter().any(|n| n == "manifest.json");
    if opts.force {
        // The previous run's list of extra files, where its manifest can still be read.
        let outputs = if has_manifest {
            Manifest::read(dir).map(|m| m.outputs).unwrap_or_default()
        } else {
            Vec::new()
        };
        return Ok(Found::Replace { outputs });
    }
    if !opts.resume {
        return Err(FolderError::Exists { dir: show() }.into());
    }
    if !has_manifest {
        if only_leftovers(&present) {
            return Ok(Found::Replace {
                outputs: Vec::new(),
            });
        }
        return Err(FolderError::NotResults {
            dir: show(),
            present: present
                .iter()
                .take(3)
                .cloned()
                .collect::<Vec<_>>()
                .join(", "),
        }
        .into());
    }
    let old = Manifest::read(dir)?;
    let diffs = old.identity.differences(&spec.identity);
    if !diffs.is_empty() {
        return Err(FolderError::OtherSweep {
            what: "--resume",
            dir: show(),
            differences: diffs,
            advice: "rerun with the original files, or use --force to start over",
        }
        .into());
    }
    if old.shard != opts.shard {
        let show_shard = |s: Option<Shard>| s.map_or("none".into(), |s| s.to_string());
        return Err(FolderError::OtherShard {
            dir: show(),
            there: show_shard(old.shard),
            here: show_shard(opts.shard),
        }
        .into());
    }
    if !old.merged_from.is_empty() && !old.complete {
        return Err(FolderError::Damaged {
            file: show(),
            problem: format!(
                "holds an interrupted merge; finish it with `elevib merge {} --out {}`",
                old.merged_from.join(" "),
                show()
            ),
        }
        .into());
    }
    Ok(if old.clearing {
        Found::Replace {
            outputs: old.outputs,
        }
    } else if old.complete {
        Found::Complete(old)
    } else {
        Found::Interrupted(old)
    })
}
