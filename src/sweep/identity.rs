//! The identity of a sweep: the hash of everything that decides its rows (the sweep
//! file, its includes, the resolved base, the version, layout and results format), and how
//! two identities differ in words; and who made a folder's rows ([`Maker`]: the build of
//! elevib and the class of backend, recorded part by part in the manifest as [`Part`]s).
//! Resume and merge compare both; every row's check is keyed by the identity's hash, which
//! leaves the build out so two builds of the same model write the same bytes.

use serde::{Deserialize, Serialize};

use crate::io::hash::sha256_hex;
use crate::params::Params;

/// The format of the results files (bump on any change of the row, journal or manifest
/// format; it is part of the sweep identity).
pub const RESULTS_FORMAT: u32 = 3;

/// The environment variable that replaces this binary's build id (for tests that play
/// another build).
pub const BUILD_ID_VAR: &str = "ELEVIB_BUILD_ID";

/// This build of elevib: the crate version and the hash of its sources baked in by
/// `build.rs` (`0.1.0+1a2b3c4d5e6f7a8b`), or what [`BUILD_ID_VAR`] says.
pub fn build_id() -> String {
    match std::env::var(BUILD_ID_VAR) {
        Ok(b) if !b.trim().is_empty() => b.trim().to_string(),
        _ => format!("{}+{}", env!("CARGO_PKG_VERSION"), env!("ELEVIB_BUILD_ID")),
    }
}

/// Which arithmetic integrates the rows: the same model on two classes gives rows that
/// differ in their last digits, so a folder or merge never mixes them silently.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum BackendClass {
    /// The CPU kernel in f64.
    #[serde(rename = "cpu-f64")]
    CpuF64,
    /// The GPU kernel in f32 (the variants it cannot take run on the CPU in f64).
    #[serde(rename = "gpu-f32")]
    GpuF32,
    /// The CPU kernel in f32 (`--precision f32`; trips of the travel scenario run in f64).
    #[serde(rename = "cpu-f32")]
    CpuF32,
}

impl BackendClass {
    pub fn name(self) -> &'static str {
        match self {
            BackendClass::CpuF64 => "cpu-f64",
            BackendClass::GpuF32 => "gpu-f32",
            BackendClass::CpuF32 => "cpu-f32",
        }
    }
}

/// Who made rows: the build and the backend class (and the adapter, for people).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Maker {
    /// [`build_id`] of the binary that integrated them.
    pub build: String,
    pub backend: BackendClass,
    /// The backend as the run named it (`cpu`, `gpu (NVIDIA H100, vulkan)`).
    pub adapter: String,
    /// The CPU kernel of a CPU run (`avx512`, `avx2`, `portable`; absent where an older
    /// elevib did not record it). Said, not compared: the CPU kernels' rows agree to
    /// round-off (about 1e-12).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpu_kernel: Option<String>,
}

impl Maker {
    /// Whether rows of `self` and `other` may share a folder (same build and class; the
    /// adapter is only said).
    pub fn same_rows(&self, other: &Maker) -> bool {
        self.build == other.build && self.backend == other.backend
    }
}

impl std::fmt::Display for Maker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "build {} on {} ({}",
            self.build,
            self.backend.name(),
            self.adapter
        )?;
        match &self.cpu_kernel {
            Some(k) => write!(f, ", {k} kernel)"),
            None => write!(f, ")"),
        }
    }
}

/// Rows of a folder made by one [`Maker`]: the shard's rows from position `from` up to
/// the next part's `from` (or the end).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Part {
    /// The shard the rows belong to (set in a merged folder; a shard's own folder says it
    /// in its manifest).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<super::shard::Shard>,
    pub from: u64,
    #[serde(flatten)]
    pub maker: Maker,
    /// Set when the user accepted this part beside rows of another maker.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accepted: Option<String>,
}

/// What [`Part::accepted`] says.
pub const ACCEPTED: &str =
    "--accept-build: the user accepted these rows beside rows of another build or backend";

/// The parts in words, for a refusal: `rows 0 to 127 by build B on cpu-f64 (cpu)`;
/// `rows` is the count of the single folder's rows (`None` for a merged folder's parts).
pub fn describe_parts(parts: &[Part], rows: Option<u64>) -> String {
    if parts.is_empty() {
        return "its rows were made by an elevib that did not record its build".into();
    }
    let mut out = Vec::new();
    for (i, p) in parts.iter().enumerate() {
        let next = parts
            .get(i + 1)
            .filter(|n| n.shard == p.shard)
            .map(|n| n.from);
        let shard = p.shard.map_or(String::new(), |s| format!("shard {s}: "));
        let range = match next.or(rows) {
            Some(end) if end > p.from => format!("rows {} to {}", p.from, end - 1),
            _ if p.from > 0 => format!("rows from {} on", p.from),
            _ => "its rows".to_string(),
        };
        out.push(format!("{shard}{range} by {}", p.maker));
    }
    out.join("; ")
}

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
