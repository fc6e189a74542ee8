//! `manifest.json`: where a results folder came from (the sweep, its identity, the
//! shard, the axes, the run and who made which rows), what elevib wrote into the folder
//! besides its core files, with a check over the whole file so an edited manifest is
//! refused.

use std::path::{Component, Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::rows::{MetricSet, CHECK_HEX};
use super::verify::RowVerifier;
use crate::error::{Error, FolderError};
use crate::excitation::Scenario;
use crate::io::hash::sha256_hex;
use crate::sweep::identity::{Identity, Maker, Part, RESULTS_FORMAT};
use crate::sweep::shard::Shard;
use crate::sweep::spec::SweepSpec;

/// `manifest.json`: where a results folder came from. The identity's parts are
/// top-level fields (`sweep_sha256`, `includes`, `base_sha256`, `elevib_version`,
/// `layout_version`, `results_format`, `identity_sha256`); `check` covers the whole
/// file, so an edited manifest (a changed `variants_total`, say) is refused. Fields an
/// older elevib did not write are left out when empty, so its manifests still verify.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub sweep: String,
    /// The sweep file as the run was given it (relative to the directory it ran in).
    pub sweep_file: String,
    #[serde(flatten)]
    pub identity: Identity,
    pub variants_total: u64,
    /// `--shard K/N` (`[K, N]`; null for the whole sweep).
    pub shard: Option<Shard>,
    pub keys: Vec<String>,
    /// The design's `[min, max]` of each axis (summary bins).
    pub axis_ranges: Vec<[f64; 2]>,
    pub scenarios: Vec<String>,
    /// `sim.dt` of the base ("auto" or seconds) and the range of steps actually used.
    pub dt: String,
    pub dt_min: Option<f64>,
    pub dt_max: Option<f64>,
    pub threads: usize,
    pub backend: String,
    /// The CPU kernel's lane scalar where it is not f64 (`--precision f32`; the parts
    /// say which rows it made).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub precision: Option<String>,
    pub complete: bool,
    /// How often `until_ci` doubled the sweep file's design (absent: the design as
    /// written); the rows are those of the doubled design.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub doublings: u32,
    /// The sweep file relative to this folder, so a reader finds it from anywhere.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sweep_file_from_folder: Option<String>,
    /// Who made which rows: the build and backend class of each run that added rows.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub parts: Vec<Part>,
    /// Variants integrated and copied from identical ones (a complete folder), so a
    /// restored `summary.json` says the same.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub computed: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub copied: Option<u64>,
    /// The shard folders a merge reads (a merged folder, or one being merged).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub merged_from: Vec<String>,
    /// Files elevib wrote into the folder besides the core files (the results page, its
    /// plots, a sensitivity analysis), relative to it: what `--force` removes.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub outputs: Vec<String>,
    /// A `--force` is removing the previous run's files (`outputs` lists them): a
    /// `--resume` finishes the removal and starts afresh.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub clearing: bool,
    pub check: String,
}

fn is_zero(v: &u32) -> bool {
    *v == 0
}

/// Runs `write` holding results folder `dir`'s lock and records the files it returns
/// in the folder's manifest (what `--force` removes): how the commands after a sweep
/// (the page, plots, an analysis) write into its folder.
pub fn writing_outputs<T>(
    dir: &Path,
    write: impl FnOnce() -> Result<(T, Vec<PathBuf>), Error>,
) -> Result<T, Error> {
    let mut lock = crate::io::lock::DirLock::acquire_tentative(dir)?;
    let (value, files) = write()?;
    lock.keep();
    Manifest::record_outputs(dir, &files)?;
    Ok(value)
}

/// Whether `rel` is a plain relative path inside a folder (no `..`, not absolute).
pub fn is_inside(rel: &str) -> bool {
    let p = Path::new(rel);
    !rel.is_empty() && p.components().all(|c| matches!(c, Component::Normal(_)))
}

/// `path` relative to folder `dir`, when both resolve (`../../sweeps/paper.toml`).
pub fn relative_to(path: &Path, dir: &Path) -> Option<String> {
    let path = std::fs::canonicalize(path).ok()?;
    let dir = std::fs::canonicalize(dir).ok()?;
    let (mut a, mut b) = (path.components().peekable(), dir.components().peekable());
    while let (Some(x), Some(y)) = (a.peek(), b.peek()) {
        if x != y {
            break;
        }
        a.next();
        b.next();
    }
    let mut rel = PathBuf::new();
    for _ in b {
        rel.push("..");
    }
    rel.extend(a);
    Some(rel.to_string_lossy().into_owned())
}

impl Manifest {
    /// The metric columns of the folder's rows: a results format before 3 kept every
    /// column; since, the ride report's only where a trip is among the scenarios.
    pub fn metric_set(&self) -> MetricSet {
        let trip = self.scenarios.iter().any(|s| s == Scenario::Travel.name());
        MetricSet::with_trip(trip || self.identity.results_format < 3)
    }

    fn computed_check(&self) -> Result<String, Error> {
        let mut m = self.clone();
        m.check = String::new();
        let text = serde_json::to_string(&m).map_err(|e| Error::serialising("the manifest", e))?;
        Ok(
            sha256_hex(format!("elevib-manifest\n{}\n{text}", self.identity.sha256).as_bytes())
                [..CHECK_HEX]
                .to_string(),
        )
    }

    /// A verifier of this folder's rows, read from `source` (named in its messages);
    /// with `design`, each row's swept values and scenario are compared with it.
    pub fn row_verifier<'a>(
        &self,
        source: String,
        design: Option<&'a SweepSpec>,
    ) -> RowVerifier<'a> {
        RowVerifier::new(
            &self.identity,
            self.keys.len(),
            self.metric_set(),
            self.variants_total,
            self.shard,
            source,
        )
        .against(design)
    }

    /// The maker of the rows a run would add next (the last part's).
    pub fn last_maker(&self) -> Option<&Maker> {
        self.parts.last().map(|p| &p.maker)
    }

    /// The sweep file of this folder `dir`: as the run was given it, else found from
    /// the folder (so a command run from another directory finds it); the one whose
    /// bytes are the identity's when both exist.
    pub fn sweep_path(&self, dir: &Path) -> Option<PathBuf> {
        let mut found = vec![PathBuf::from(&self.sweep_file)];
        if let Some(rel) = &self.sweep_file_from_folder {
            found.push(dir.join(rel));
        }
        let same = |p: &PathBuf| {
            crate::io::read_input(p, "a sweep file")
                .is_ok_and(|b| sha256_hex(&b) == self.identity.sweep_sha256)
        };
        found
            .iter()
            .find(|p| same(p))
            .or_else(|| found.iter().find(|p| p.is_file()))
            .cloned()
    }

    /// Reads and verifies `dir/manifest.json` (a missing one is bad input: exit 2).
    pub fn read(dir: &Path) -> Result<Manifest, Error> {
        let p = dir.join("manifest.json");
        let damaged = |problem: String| FolderError::Damaged {
            file: p.display().to_string(),
            problem,
        };
        let bytes = crate::io::read_input(&p, "a manifest").map_err(|e| match e {
            crate::error::ParamError::Io { source, .. }
                if source.kind() == std::io::ErrorKind::NotFound =>
            {
                Error::from(FolderError::Lacks {
                    dir: dir.display().to_string(),
                    file: "manifest.json",
                    hint: ": it is not a sweep results folder",
                })
            }
            other => Error::Param(other),
        })?;
        let m: Manifest = serde_json::from_slice(&bytes).map_err(|e| {
            damaged(format!(
                "not a manifest of this elevib's results format {RESULTS_FORMAT} ({e})"
            ))
        })?;
        if m.identity.computed_sha256() != m.identity.sha256 || m.computed_check()? != m.check {
            return Err(damaged(
                "the manifest was edited after elevib wrote it (its check does not match)".into(),
            )
            .into());
        }
        if let Some(bad) = m.outputs.iter().find(|o| !is_inside(o)) {
            return Err(damaged(format!("lists an output outside the folder: {bad}")).into());
        }
        Ok(m)
    }

    /// Writes `dir/manifest.json` atomically with a fresh check.
    pub fn write(&mut self, dir: &Path) -> Result<(), Error> {
        self.check = self.computed_check()?;
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| Error::serialising("the manifest", e))?;
        crate::io::write_atomic(&dir.join("manifest.json"), text.as_bytes())
    }

    /// Adds `files` (inside `dir`) to the outputs of `dir`'s manifest, if it has one.
    /// Call it holding the folder's lock.
    pub fn record_outputs(dir: &Path, files: &[PathBuf]) -> Result<(), Error> {
        if !dir.join("manifest.json").is_file() {
            return Ok(());
        }
        let mut m = Manifest::read(dir)?;
        let before = m.outputs.len();
        for f in files {
            let rel = f.strip_prefix(dir).unwrap_or(f);
            let rel = rel.to_string_lossy().into_owned();
            if is_inside(&rel) && !m.outputs.contains(&rel) {
                m.outputs.push(rel);
            }
        }
        if m.outputs.len() == before {
            return Ok(());
        }
        m.outputs.sort();
        m.write(dir)
    }
}
