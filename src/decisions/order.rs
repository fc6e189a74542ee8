//! The order an engineer reads a sweep's metrics in: ride first, then rope stress and
//! safety, then fatigue, with the bookkeeping columns (time step, steps, row check) apart;
//! and which end of each metric is the bad one.

use crate::metrics::Metrics;

/// What a metric column tells.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Group {
    /// Cabin acceleration and the trip's ride report (ISO 18738-1).
    Ride,
    /// Rope stress and the safety factors (EN 81-20/-50).
    Stress,
    /// Rope fatigue (Miner damage and lives).
    Fatigue,
    /// How the run was integrated, not a property of the design.
    Bookkeeping,
}

impl Group {
    pub fn title(&self) -> &'static str {
        match self {
            Group::Ride => "ride",
            Group::Stress => "stress and safety",
            Group::Fatigue => "fatigue",
            Group::Bookkeeping => "bookkeeping",
        }
    }
}

/// The ride metrics an engineer reads first, in this order; the other ride columns follow.
const RIDE_FIRST: &[&str] = &[
    "acc_wk_max_pp",
    "acc_wk_a95_pp",
    "ride_cruise_wk_max_pp",
    "ride_cruise_wk_a95_pp",
    "ride_trip_wk_max_pp",
    "ride_trip_wk_a95_pp",
    "acc_pp",
    "acc_peak",
    "acc_rms",
];

/// The group of column `name`.
pub fn group_of(name: &str) -> Group {
    match name {
        "dt" | "steps" | "check" => Group::Bookkeeping,
        n if n.starts_with("fatigue_") => Group::Fatigue,
        n if n.starts_with("stress_") || n.starts_with("safety_factor") || n == "rope_code_ok" => {
            Group::Stress
        }
        _ => Group::Ride,
    }
}

/// Whether the smaller value is the worse one (a safety factor, a life, the slack-rope
/// side of the stress); for every other metric the larger is worse.
pub fn lower_is_worse(name: &str) -> bool {
    matches!(
        name,
        "safety_factor_min"
            | "safety_factor_code"
            | "rope_code_ok"
            | "fatigue_life_events"
            | "fatigue_life_hours"
            | "stress_min_mpa"
    )
}

/// The metric columns in reading order: by group, the headline ride metrics first, else
/// in [`Metrics::COLUMNS`] order.
pub fn reading_order() -> Vec<&'static str> {
    let rank = |n: &str| {
        RIDE_FIRST
            .iter()
            .position(|r| *r == n)
            .unwrap_or(RIDE_FIRST.len())
    };
    let mut names: Vec<(usize, &'static str)> = Metrics::names().enumerate().collect();
    names.sort_by_key(|&(i, n)| (group_of(n), rank(n), i));
    names.into_iter().map(|(_, n)| n).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ride_comes_first_and_bookkeeping_last() {
        let order = reading_order();
        assert_eq!(&order[..2], &["acc_wk_max_pp", "acc_wk_a95_pp"]);
        assert_eq!(order.len(), Metrics::COUNT);
        let groups: Vec<Group> = order.iter().map(|n| group_of(n)).collect();
        assert!(groups.windows(2).all(|w| w[0] <= w[1]), "{order:?}");
        assert_eq!(&order[order.len() - 2..], &["dt", "steps"]);
        assert!(lower_is_worse("safety_factor_min") && !lower_is_worse("stress_max_mpa"));
    }
}
