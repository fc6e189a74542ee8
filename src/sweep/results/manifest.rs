//! `manifest.json`: where a results folder came from (the sweep, its identity, the
//! shard, the axes and the run), with a check over the whole file so an edited manifest
//! is refused.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::rows::CHECK_HEX;
use super::verify::RowVerifier;
use crate::error::Error;
use crate::io::hash::sha256_hex;
use crate::sweep::identity::{Identity, RESULTS_FORMAT};
use crate::sweep::shard::Shard;

/// `manifest.json`: where a results folder came from. The identity's parts are
/// top-level fields (`sweep_sha256`, `includes`, `base_sha256`, `elevib_version`,
/// `layout_version`, `results_format`, `identity_sha256`); `check` covers the whole
/// file, so an edited manifest (a changed `variants_total`, say) is refused.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub sweep: String,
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
    pub complete: bool,
    /// How often `until_ci` doubled the sweep file's design (absent: the design as
    /// written); the rows are those of the doubled design.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub doublings: u32,
    pub check: String,
}

fn is_zero(v: &u32) -> bool {
    *v == 0
}

impl Manifest {
    fn computed_check(&self) -> Result<String, Error> {
        let mut m = self.clone();
        m.check = String::new();
        let text = serde_json::to_string(&m).map_err(|e| Error::Usage(e.to_string()))?;
        Ok(
            sha256_hex(format!("elevib-manifest\n{}\n{text}", self.identity.sha256).as_bytes())
                [..CHECK_HEX]
                .to_string(),
        )
    }

    /// A verifier of this folder's rows, read from `source` (named in its messages).
    pub fn row_verifier(&self, source: String) -> RowVerifier {
        RowVerifier::new(
            &self.identity,
            self.keys.len(),
            self.variants_total,
            self.shard,
            source,
        )
    }

    /// Reads and verifies `dir/manifest.json` (a missing one is bad input: exit 2).
    pub fn read(dir: &Path) -> Result<Manifest, Error> {
        let p = dir.join("manifest.json");
        let text = std::fs::read_to_string(&p).map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                Error::Usage(format!(
                    "{} has no manifest.json: it is not a sweep results folder",
                    dir.display()
                ))
            } else {
                Error::io(format!("reading {}", p.display()), e)
            }
        })?;
        let m: Manifest = serde_json::from_str(&text).map_err(|e| {
            Error::Usage(format!(
                "{}: not a manifest of this elevib's results format {RESULTS_FORMAT} ({e})",
                p.display()
            ))
        })?;
        if m.identity.computed_sha256() != m.identity.sha256 || m.computed_check()? != m.check {
            return Err(Error::Usage(format!(
                "{}: the manifest was edited after elevib wrote it (its check does not match)",
                p.display()
            )));
        }
        Ok(m)
    }

    /// Writes `dir/manifest.json` atomically with a fresh check.
    pub fn write(&mut self, dir: &Path) -> Result<(), Error> {
        self.check = self.computed_check()?;
        let text = serde_json::to_string_pretty(self).map_err(|e| Error::Usage(e.to_string()))?;
        crate::io::write_atomic(&dir.join("manifest.json"), text.as_bytes())
    }
}
