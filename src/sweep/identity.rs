//! The identity of a sweep: the hash of everything that decides its rows (the sweep
//! file, its includes, the resolved base, the build and the results format), and how two
//! identities differ in words. Resume and merge compare it; every row's check is keyed
//! by it.

use serde::{Deserialize, Serialize};

use crate::io::hash::sha256_hex;
use crate::params::Params;

/// The format of the results files (bump on any change of the row, journal or manifest
/// format; it is part of the sweep identity).
pub const RESULTS_FORMAT: u32 = 2;

/// A file a sweep file includes (`[base] config`), as written there, and its hash.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Include {
    pub path: String,
    pub sha256: String,
}

/// The identity of a sweep: the hash of everything that decides its rows. Resume and
/// merge refuse results whose identity differs and say which part does; each row's
/// check is keyed by `sha256`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Identity {
    /// The sweep file's bytes.
    pub sweep_sha256: String,
    /// Every included file's bytes (`[base] config`).
    pub includes: Vec<Include>,
    /// The resolved base parameters (preset, included config and `[set]`), by their
    /// exact `Debug` form: a changed default or preset changes it too.
    pub base_sha256: String,
    pub elevib_version: String,
    /// `reduced::layout::LAYOUT_VERSION`.
    pub layout_version: u32,
    /// [`RESULTS_FORMAT`]: the results files' own format.
    pub results_format: u32,
    /// SHA-256 over all of the above.
    #[serde(rename = "identity_sha256")]
    pub sha256: String,
}

impl Identity {
    /// The identity of a sweep file with these includes and resolved base, made by this
    /// build of elevib.
    pub fn new(sweep_sha256: String, includes: Vec<Include>, base: &Params) -> Identity {
        let mut id = Identity {
            sweep_sha256,
            includes,
            base_sha256: sha256_hex(format!("{base:?}").as_bytes()),
            elevib_version: env!("CARGO_PKG_VERSION").to_string(),
            layout_version: crate::reduced::layout::LAYOUT_VERSION,
            results_format: RESULTS_FORMAT,
            sha256: String::new(),
        };
        id.sha256 = id.computed_sha256();
        id
    }

    /// The hash of the parts (what `sha256` must be).
    pub fn computed_sha256(&self) -> String {
        let mut text = String::from("elevib sweep identity 1\n");
        text.push_str(&format!("sweep_sha256={}\n", self.sweep_sha256));
        for inc in &self.includes {
            text.push_str(&format!("include={:?} {}\n", inc.path, inc.sha256));
        }
        text.push_str(&format!(
            "base_sha256={}\nelevib_version={}\nlayout_version={}\nresults_format={}\n",
            self.base_sha256, self.elevib_version, self.layout_version, self.results_format
        ));
        sha256_hex(text.as_bytes())
    }

    /// What differs between `self` (found on disk) and `now`, in words; empty when they
    /// are the same sweep.
    pub fn differences(&self, now: &Identity) -> Vec<String> {
        self.differences_as(now, "there", "now")
    }

    /// [`Identity::differences`] with the two sides named (`in a/`, `in b/`).
    pub fn differences_as(&self, now: &Identity, there: &str, here: &str) -> Vec<String> {
        let short = |h: &str| h.get(..12).unwrap_or(h).to_string();
        let mut d = Vec::new();
        if self.sweep_sha256 != now.sweep_sha256 {
            d.push(format!(
                "the sweep file differs (sha256 {} {there}, {} {here})",
                short(&self.sweep_sha256),
                short(&now.sweep_sha256)
            ));
        }
        if self.includes != now.includes {
            let paths = |v: &[Include]| v.iter().map(|i| i.path.clone()).collect::<Vec<_>>();
            if paths(&self.includes) != paths(&now.includes) {
                d.push(format!(
                    "the included files differ ({:?} {there}, {:?} {here})",
                    paths(&self.includes),
                    paths(&now.includes)
                ));
            } else {
                for (a, b) in self.includes.iter().zip(&now.includes) {
                    if a.sha256 != b.sha256 {
                        d.push(format!(
                            "base config {} differs (sha256 {} {there}, {} {here})",
                            a.path,
                            short(&a.sha256),
                            short(&b.sha256)
                        ));
                    }
                }
            }
        }
        if self.base_sha256 != now.base_sha256 && d.is_empty() {
            d.push("the resolved base parameters differ (a preset or a default changed)".into());
        }
        if self.elevib_version != now.elevib_version {
            d.push(format!(
                "elevib version {} {there}, {} {here}",
                self.elevib_version, now.elevib_version
            ));
        }
        if self.layout_version != now.layout_version {
            d.push(format!(
                "layout version {} {there}, {} {here}",
                self.layout_version, now.layout_version
            ));
        }
        if self.results_format != now.results_format {
            d.push(format!(
                "results format {} {there}, {} {here}",
                self.results_format, now.results_format
            ));
        }
        if d.is_empty() && self.sha256 != now.sha256 {
            d.push(format!(
                "the identity hash differs ({} {there}, {} {here})",
                short(&self.sha256),
                short(&now.sha256)
            ));
        }
        d
    }
}
