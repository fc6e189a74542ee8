//! One variant of a results folder rebuilt exactly as the sweep ran it: the sweep file
//! the manifest names (checked against the folder's identity), its `[base]` and `[set]`,
//! the design point and scenario of the id; and the row it gave, so a rerun can show it
//! reproduces that row bit for bit (the same shortest round-trip text, check included).

use std::io::BufRead;
use std::path::{Path, PathBuf};

use super::folder::as_found;
use super::results::manifest::Manifest;
use super::results::rows::push_result;
use super::spec::SweepSpec;
use crate::error::{Error, FolderError, UsageError};
use crate::excitation::Scenario;
use crate::metrics::Metrics;
use crate::params::Params;

/// A variant of a folder, ready to run again.
#[derive(Debug, Clone)]
pub struct Rerun {
    pub dir: PathBuf,
    pub id: u64,
    /// The sweep file found for the folder.
    pub sweep_file: PathBuf,
    pub manifest: Manifest,
    pub spec: SweepSpec,
    pub values: Vec<f64>,
    pub scenario: Scenario,
    /// The variant's parameters (base, `[set]`, the design point, the scenario's flags).
    pub params: Params,
    /// The folder's row of the variant (without its newline); `None` when this folder
    /// (a shard) does not hold it.
    pub row: Option<String>,
}

/// The sweep file a manifest names: as recorded (relative to where the sweep ran), else
/// beside the results folder's parent (`results/NAME` run from the checkout's root).
fn find_sweep_file(dir: &Path, recorded: &str) -> Result<PathBuf, Error> {
    let given = PathBuf::from(recorded);
    let mut tried = vec![given.clone()];
    if given.is_relative() {
        if let Some(root) = dir.parent().and_then(Path::parent) {
            tried.push(root.join(&given));
        }
    }
    tried.iter().find(|p| p.is_file()).cloned().ok_or_else(|| {
        Error::from(FolderError::Damaged { file: dir.display().to_string(), problem: format!("its sweep file {recorded} is not here (looked for {}); run from the folder the sweep ran in", tried.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")) })
    })
}

/// The row of variant `id` in `dir/variants.csv`, without its newline.
fn find_row(dir: &Path, id: u64) -> Result<Option<String>, Error> {
    let path = dir.join("variants.csv");
    let f = std::fs::File::open(&path)
        .map_err(|e| Error::io(format!("opening {}", path.display()), e))?;
    let prefix = format!("{id},");
    for line in std::io::BufReader::with_capacity(1 << 16, f).lines() {
        let line = line.map_err(|e| Error::io(format!("reading {}", path.display()), e))?;
        if line.starts_with(&prefix) {
            return Ok(Some(line));
        }
    }
    Ok(None)
}

/// The `[set]` entries of a sweep file as `key = value` (nested tables flattened).
fn set_entries(t: &toml::Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(sub) => set_entries(sub, &key, out),
            other => out.push(format!("{key} = {other}")),
        }
    }
}

impl Rerun {
    /// Variant `id` of the results folder `dir`.
    pub fn of(dir: &Path, id: u64) -> Result<Rerun, Error> {
        let manifest = Manifest::read(dir)?;
        let sweep_file = find_sweep_file(dir, &manifest.sweep_file)?;
        let spec = SweepSpec::load(&sweep_file)?;
        let diffs = manifest.identity.differences(&spec.identity);
        if !diffs.is_empty() {
            return Err(Error::from(FolderError::Damaged { file: dir.display().to_string(), problem: format!("{} is not the sweep file these rows came from ({}); restore it to rerun a variant", sweep_file.display(), diffs.join("; ")) }));
        }
        let spec = as_found(&spec, dir)?;
        let (values, scenario) = spec.point(id).ok_or_else(|| {
            Error::from(UsageError::FlagValue {
                flag: "--id".into(),
                value: id.to_string(),
                problem: format!(
                    "the sweep {} has variants 0..{} (the id column of variants.csv)",
                    manifest.sweep,
                    spec.len().saturating_sub(1)
                ),
            })
        })?;
        let params = spec.params(&values, scenario)?;
        let row = find_row(dir, id)?;
        Ok(Rerun {
            dir: dir.to_path_buf(),
            id,
            sweep_file,
            manifest,
            spec,
            values,
            scenario,
            params,
            row,
        })
    }

    /// What the variant ran with, for people: the base, the sweep file's `[set]`, the
    /// design point and the scenario, and the same as `simulate` flags.
    pub fn overrides(&self) -> Vec<String> {
        let mut out = vec![format!(
            "variant {} of {} (sweep file {}), scenario {}",
            self.id,
            self.dir.display(),
            self.sweep_file.display(),
            self.scenario.name()
        )];
        let table = std::fs::read_to_string(&self.sweep_file)
            .ok()
            .and_then(|t| t.parse::<toml::Table>().ok())
            .unwrap_or_default();
        if let Some(b) = table.get("base").and_then(toml::Value::as_table) {
            for (k, v) in b {
                out.push(format!("  [base] {k} = {v}"));
            }
        }
        let mut set = Vec::new();
        if let Some(s) = table.get("set").and_then(toml::Value::as_table) {
            set_entries(s, "", &mut set);
        }
        for s in &set {
            out.push(format!("  [set]  {s}"));
        }
        for (k, v) in self.spec.keys().iter().zip(&self.values) {
            out.push(format!("  design {k} = {v}"));
        }
        out
    }

    /// The row this rerun's metrics make, in the folder's format (check included).
    pub fn row_of(&self, metrics: &Metrics) -> String {
        let mut s = String::new();
        push_result(
            &mut s,
            &self.manifest.identity.sha256,
            self.manifest.metric_set(),
            self.id,
            &self.values,
            self.scenario,
            Ok(metrics),
        );
        s.trim_end_matches('\n').to_string()
    }

    /// The columns where the folder's row and `now` differ, `(column, there, now)`; empty
    /// when they are the same bytes.
    pub fn differences(&self, now: &str) -> Vec<(String, String, String)> {
        let Some(there) = &self.row else {
            return Vec::new();
        };
        if there == now {
            return Vec::new();
        }
        let header = super::results::rows::header(&self.spec.keys(), self.manifest.metric_set());
        let a: Vec<&str> = there.split(',').collect();
        let b: Vec<&str> = now.split(',').collect();
        header
            .iter()
            .enumerate()
            .filter(|(i, _)| a.get(*i) != b.get(*i))
            .map(|(i, h)| {
                (
                    h.clone(),
                    a.get(i).unwrap_or(&"").to_string(),
                    b.get(i).unwrap_or(&"").to_string(),
                )
            })
            .collect()
    }
}
