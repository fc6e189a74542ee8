//! The analysis methods a sweep folder can be analysed by, as the command line names
//! them, which design each needs, and which ones a design gets by default.

use serde::{Deserialize, Serialize};

use crate::error::{Error, UsageError};
use crate::sweep::design::Method;

/// One sensitivity method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AnalysisMethod {
    /// Sobol indices from a Saltelli design.
    Sobol,
    /// Morris screening from Morris trajectories.
    Morris,
    /// eFAST from its search curves.
    Fast,
    /// RBD-FAST first orders from any sample.
    RbdFast,
    /// Borgonovo's delta (and S1) from any sample.
    Delta,
    /// PAWN from any sample.
    Pawn,
    /// DGSM from finite differences.
    Dgsm,
    /// Main effects of a two-level fractional factorial.
    Ff,
    /// HDMR from any sample.
    Hdmr,
    /// Regional sensitivity against limits, from any sample.
    Rsa,
}

impl AnalysisMethod {
    /// Every method, in the order the report lists them.
    pub const ALL: [AnalysisMethod; 10] = [
        AnalysisMethod::Sobol,
        AnalysisMethod::Morris,
        AnalysisMethod::Fast,
        AnalysisMethod::Dgsm,
        AnalysisMethod::Ff,
        AnalysisMethod::RbdFast,
        AnalysisMethod::Delta,
        AnalysisMethod::Pawn,
        AnalysisMethod::Hdmr,
        AnalysisMethod::Rsa,
    ];

    /// The given-data methods an lhs, sobol or grid sweep gets by default.
    pub const GIVEN_DATA: [AnalysisMethod; 4] = [
        AnalysisMethod::RbdFast,
        AnalysisMethod::Delta,
        AnalysisMethod::Pawn,
        AnalysisMethod::Hdmr,
    ];

    /// The name on the command line and in the report.
    pub fn name(&self) -> &'static str {
        match self {
            AnalysisMethod::Sobol => "sobol",
            AnalysisMethod::Morris => "morris",
            AnalysisMethod::Fast => "fast",
            AnalysisMethod::RbdFast => "rbd-fast",
            AnalysisMethod::Delta => "delta",
            AnalysisMethod::Pawn => "pawn",
            AnalysisMethod::Dgsm => "dgsm",
            AnalysisMethod::Ff => "ff",
            AnalysisMethod::Hdmr => "hdmr",
            AnalysisMethod::Rsa => "rsa",
        }
    }

    /// The method called `name` (case-insensitive), or an error listing the valid ones.
    pub fn parse(name: &str) -> Result<AnalysisMethod, Error> {
        let want = name.trim().to_ascii_lowercase();
        AnalysisMethod::ALL
            .into_iter()
            .find(|m| m.name() == want || (want == "rbd_fast" && *m == AnalysisMethod::RbdFast))
            .ok_or_else(|| {
                let shown: String = name.chars().take(40).collect();
                Error::from(UsageError::FlagValue {
                    flag: "--method".into(),
                    value: shown,
                    problem: format!(
                        "not a sensitivity method; valid: {}",
                        AnalysisMethod::ALL.map(|m| m.name()).join(", ")
                    ),
                })
            })
    }

    /// Methods from repeated and comma-separated names, each once, in the given order.
    pub fn parse_list(names: &[String]) -> Result<Vec<AnalysisMethod>, Error> {
        let mut out = Vec::new();
        for part in names.iter().flat_map(|n| n.split(',')) {
            if part.trim().is_empty() {
                continue;
            }
            let m = AnalysisMethod::parse(part)?;
            if !out.contains(&m) {
                out.push(m);
            }
        }
        Ok(out)
    }

    /// The design method this one needs (`method = "..."` in a sweep file), or `None`
    /// for a method that takes any sample.
    pub fn needs_design(&self) -> Option<&'static str> {
        match self {
            AnalysisMethod::Sobol => Some("saltelli"),
            AnalysisMethod::Morris => Some("morris"),
            AnalysisMethod::Fast => Some("fast"),
            AnalysisMethod::Dgsm => Some("finite_diff"),
            AnalysisMethod::Ff => Some("ff"),
            _ => None,
        }
    }

    /// What the analysis resamples, as the report names the units.
    pub fn unit_name(&self) -> &'static str {
        match self {
            AnalysisMethod::Sobol | AnalysisMethod::Dgsm => "base points",
            AnalysisMethod::Morris => "trajectories",
            AnalysisMethod::Fast => "curves",
            _ => "rows",
        }
    }

    /// The design's own method, or for a sample (grid, lhs, sobol) the given-data ones.
    pub fn defaults_for(method: &Method) -> Vec<AnalysisMethod> {
        match method {
            Method::Saltelli { .. } => vec![AnalysisMethod::Sobol],
            Method::Morris { .. } => vec![AnalysisMethod::Morris],
            Method::Fast { .. } => vec![AnalysisMethod::Fast],
            Method::FiniteDiff { .. } => vec![AnalysisMethod::Dgsm],
            Method::Ff => vec![AnalysisMethod::Ff],
            Method::Grid | Method::Lhs { .. } | Method::Sobol { .. } => {
                AnalysisMethod::GIVEN_DATA.to_vec()
            }
        }
    }

    /// Refuses a method that needs its own design on another one, saying what to run
    /// instead.
    pub fn check_design(&self, method: &Method) -> Result<(), Error> {
        let Some(need) = self.needs_design() else {
            return Ok(());
        };
        if method.name() == need {
            return Ok(());
        }
        let how = match self {
            AnalysisMethod::Sobol => "method = \"saltelli\", count = 1024",
            AnalysisMethod::Morris => "method = \"morris\", trajectories = 20, levels = 4",
            AnalysisMethod::Fast => "method = \"fast\", n = 1025, m = 4, resamples = 8",
            AnalysisMethod::Dgsm => "method = \"finite_diff\", count = 1024, step = 0.01",
            _ => "method = \"ff\"",
        };
        let given = AnalysisMethod::defaults_for(method)
            .iter()
            .map(|m| m.name())
            .collect::<Vec<_>>()
            .join(", ");
        Err(Error::from(UsageError::FlagValue { flag: "--method".into(), value: self.name().into(), problem: format!("needs the rows of a {need} design, but this sweep is a {} design; run a {need} sweep ([design] {how}) or analyse this one with {} (the given-data methods rbd-fast, delta, pawn and hdmr take any sample)", method.name(), if given.is_empty() { "rbd-fast".into() } else { given }) }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_lists_split_on_commas() {
        for m in AnalysisMethod::ALL {
            assert_eq!(AnalysisMethod::parse(m.name()).unwrap(), m);
        }
        let l =
            AnalysisMethod::parse_list(&["delta,pawn".into(), "RBD-FAST".into(), "delta".into()])
                .unwrap();
        assert_eq!(
            l,
            [
                AnalysisMethod::Delta,
                AnalysisMethod::Pawn,
                AnalysisMethod::RbdFast
            ]
        );
        let e = AnalysisMethod::parse("sobel").unwrap_err().to_string();
        assert!(e.contains("sobel") && e.contains("rbd-fast, delta"), "{e}");
    }

    #[test]
    fn a_method_on_the_wrong_design_says_what_to_run() {
        let lhs = Method::Lhs { count: 10, seed: 0 };
        let e = AnalysisMethod::Fast.check_design(&lhs).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        let e = e.to_string();
        assert!(
            e.contains("needs the rows of a fast design") && e.contains("rbd-fast, delta"),
            "{e}"
        );
        assert!(AnalysisMethod::Delta.check_design(&lhs).is_ok());
        assert!(AnalysisMethod::Ff.check_design(&Method::Ff).is_ok());
    }
}
