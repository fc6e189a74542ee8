//! The result of analysing a sweep folder, as `sensitivity.json` holds it: the design
//! described, one [`MetricResult`] per (scenario, metric, method), the comparison of the
//! methods, the convergence of a sweep run until its intervals are narrow, the failures
//! and timings. The orchestrator ([`super::dir`]) builds it; the markdown
//! ([`super::report`]) and the SVGs ([`super::plot`]) read it. Fields that only some
//! designs or analyses have are left out of the JSON where absent.

use serde::{Deserialize, Serialize};

use super::indices::{Indices, OutputAnalysis};
use super::method::AnalysisMethod;
use super::summary::Summary;

/// One factor as the report describes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Factor {
    pub key: String,
    pub unit: String,
    /// e.g. `uniform [0, 0.2]`, `normal(mean 1, sd 0.1)`.
    pub distribution: String,
}

/// The design the results come from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DesignInfo {
    pub method: String,
    /// Saltelli base points N, or Morris trajectories r.
    pub units: u64,
    /// Design points (rows per scenario).
    pub points: u64,
    pub second_order: Option<bool>,
    pub levels: Option<usize>,
    pub delta: Option<f64>,
    pub candidates: Option<usize>,
    pub seed: u64,
    pub factors: Vec<Factor>,
    pub warnings: Vec<String>,
    /// eFAST: the interference factor M and the replicates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interference: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resamples: Option<usize>,
    /// Finite differences: the step in unit coordinates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step: Option<f64>,
    /// Groups of factors, with their members.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub groups: Vec<GroupInfo>,
}

/// A group of factors as the report lists it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupInfo {
    pub name: String,
    pub factors: Vec<String>,
}

impl DesignInfo {
    /// The method whose results carry no method name (Sobol for Saltelli, Morris for
    /// Morris; the others always name theirs).
    pub fn own_method(&self) -> AnalysisMethod {
        if self.method == "morris" {
            AnalysisMethod::Morris
        } else {
            AnalysisMethod::Sobol
        }
    }
}

/// One index at one stage of a sweep run until its intervals are narrow enough.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConvergencePoint {
    pub scenario: String,
    pub metric: String,
    pub factor: String,
    /// `S1`, `ST` (Sobol, eFAST) or `dgsm`.
    pub index: String,
    pub value: f64,
    pub lo: f64,
    pub hi: f64,
}

/// One stage: the design at one size, and its indices.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConvergenceStep {
    /// Base points (Saltelli, finite differences) or replicates (eFAST).
    pub units: u64,
    /// Design points (rows per scenario).
    pub points: u64,
    /// The widest interval of the indices followed (none yet: `None`), and which it is.
    pub widest: Option<f64>,
    pub widest_at: String,
    pub indices: Vec<ConvergencePoint>,
}

/// How a sweep run until every interval is narrower than `target` went.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Convergence {
    pub target: f64,
    /// The most design points (per scenario) it could grow to.
    pub budget: Option<u64>,
    /// Every followed interval narrower than `target` at the last stage.
    pub reached: bool,
    /// Why it stopped, in words.
    pub stopped: String,
    pub steps: Vec<ConvergenceStep>,
}

/// One analysed (scenario, metric).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricResult {
    pub scenario: String,
    pub metric: String,
    pub unit: String,
    pub meaning: String,
    #[serde(flatten)]
    pub analysis: OutputAnalysis,
}

/// A failed variant, as reported.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Failure {
    pub id: u64,
    pub error: String,
}

/// Seconds spent (not deterministic; kept out of sensitivity.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    pub read_s: f64,
    pub analyse_s: f64,
}

/// `sensitivity.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    pub sweep: String,
    pub sweep_file: String,
    pub design: DesignInfo,
    pub scenarios: Vec<String>,
    pub bootstrap: usize,
    pub confidence: f64,
    pub bootstrap_seed: u64,
    pub rows: u64,
    pub failed_rows: u64,
    pub missing_rows: u64,
    /// The first few failures per scenario.
    pub failures: Vec<Failure>,
    pub results: Vec<MetricResult>,
    /// The methods compared (reports of two methods or more, or with `--fix-below`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub summary: Option<Summary>,
    /// The stages of a sweep run with `--until-ci`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub convergence: Option<Convergence>,
    pub timing: Timing,
}

impl MetricResult {
    /// The method of this result (its design's own where the JSON leaves it out).
    pub fn method(&self, design: &DesignInfo) -> AnalysisMethod {
        self.analysis.method_or(design.own_method())
    }

    /// True for the design's own Sobol or Morris result, whose files keep their names.
    pub fn is_classic(&self) -> bool {
        matches!(
            self.analysis.indices,
            Some(Indices::Sobol(_)) | Some(Indices::Morris(_))
        ) || matches!(
            self.analysis.method,
            None | Some(AnalysisMethod::Sobol) | Some(AnalysisMethod::Morris)
        )
    }
}

/// Plot file name of one result: the SVG writer writes it, the markdown links to it.
/// Sobol and Morris results are `sensitivity_<metric>[_<scenario>].svg`, the other
/// methods add `_<method>` (and regional sensitivity the limit's place in the report).
pub fn plot_name(r: &MetricResult, several_scenarios: bool) -> String {
    let mut name = format!("sensitivity_{}", r.metric);
    if several_scenarios {
        name.push('_');
        name.push_str(&r.scenario);
    }
    if !r.is_classic() {
        if let Some(m) = r.analysis.method {
            name.push('_');
            name.push_str(m.name());
        }
        if let Some(split) = r
            .analysis
            .indices
            .as_ref()
            .and_then(|i| i.table())
            .and_then(|t| t.split.as_ref())
        {
            name.push_str(match split.limit.op {
                crate::limits::Op::AtMost => "_le_",
                crate::limits::Op::AtLeast => "_ge_",
            });
            name.push_str(&crate::sweep::design::short(split.limit.value).replace(['+', '-'], "m"));
        }
    }
    name.push_str(".svg");
    name
}

/// The convergence plot's file name.
pub fn convergence_plot_name(scenario: &str, metric: &str, several_scenarios: bool) -> String {
    if several_scenarios {
        format!("sensitivity_convergence_{metric}_{scenario}.svg")
    } else {
        format!("sensitivity_convergence_{metric}.svg")
    }
}
