//! The order in which an engineer reads a sweep's metrics: ride comfort first, then rope
//! stress and safety, then fatigue, then anything else; the bookkeeping columns (`dt`,
//! `steps`, `check`) apart at the end. Also each metric's short name for an axis.

/// What a metric column is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Topic {
    Ride,
    Stress,
    Fatigue,
    /// A metric this table does not name (a new one), after the known ones.
    Other,
    /// How the run was made, not a result: time step, steps, the row's check.
    Bookkeeping,
}

impl Topic {
    /// The heading of the topic on the page.
    pub fn heading(self) -> &'static str {
        match self {
            Topic::Ride => "Ride",
            Topic::Stress => "Stress and safety",
            Topic::Fatigue => "Fatigue",
            Topic::Other => "Other",
            Topic::Bookkeeping => "Bookkeeping",
        }
    }
}

/// Every known column in reading order, with its topic and short axis name.
const ORDER: &[(&str, Topic, &str)] = &[
    ("acc_wk_max_pp", Topic::Ride, "Wk max P-P"),
    ("acc_wk_a95_pp", Topic::Ride, "Wk A95 P-P"),
    ("ride_trip_wk_max_pp", Topic::Ride, "trip Wk max P-P"),
    ("ride_trip_wk_a95_pp", Topic::Ride, "trip Wk A95 P-P"),
    ("ride_cruise_wk_max_pp", Topic::Ride, "cruise Wk max P-P"),
    ("ride_cruise_wk_a95_pp", Topic::Ride, "cruise Wk A95 P-P"),
    ("ride_acc_max", Topic::Ride, "trip max acceleration"),
    ("ride_dec_max", Topic::Ride, "trip max deceleration"),
    ("ride_jerk_max", Topic::Ride, "trip max jerk"),
    ("acc_pp", Topic::Ride, "acceleration P-P"),
    ("acc_peak", Topic::Ride, "peak |acceleration|"),
    ("acc_rms", Topic::Ride, "RMS acceleration"),
    ("dominant_freq_hz", Topic::Ride, "dominant frequency"),
    ("vib_duration_s", Topic::Ride, "vibration duration"),
    ("ride_cruise_start_s", Topic::Ride, "cruise start"),
    ("ride_cruise_end_s", Topic::Ride, "cruise end"),
    ("stress_max_mpa", Topic::Stress, "max rope stress"),
    ("safety_factor_min", Topic::Stress, "min safety factor"),
    ("stress_dyn_pp_mpa", Topic::Stress, "dynamic stress range"),
    ("stress_min_mpa", Topic::Stress, "min rope stress"),
    ("safety_factor_code", Topic::Stress, "EN 81 safety factor"),
    (
        "safety_factor_required",
        Topic::Stress,
        "required safety factor",
    ),
    ("rope_code_ok", Topic::Stress, "EN 81 rope check passed"),
    ("fatigue_damage", Topic::Fatigue, "Miner damage per event"),
    ("fatigue_life_events", Topic::Fatigue, "fatigue life"),
    ("fatigue_damage_rate", Topic::Fatigue, "damage rate"),
    ("fatigue_life_hours", Topic::Fatigue, "fatigue life"),
    ("dt", Topic::Bookkeeping, "time step"),
    ("steps", Topic::Bookkeeping, "time steps"),
    ("check", Topic::Bookkeeping, "row check"),
];

/// The topic of metric column `name`.
pub fn topic(name: &str) -> Topic {
    ORDER
        .iter()
        .find(|(n, ..)| *n == name)
        .map_or(Topic::Other, |(_, t, _)| *t)
}

/// The short name of a metric for an axis (`max rope stress`), if it is a known one.
pub fn short_label(name: &str) -> Option<&'static str> {
    ORDER.iter().find(|(n, ..)| *n == name).map(|(.., s)| *s)
}

/// `items` sorted into reading order by `name_of` (known columns by the table, unknown
/// ones after them in their own order; stable).
pub fn in_reading_order<T>(items: &mut [T], name_of: impl Fn(&T) -> &str) {
    let rank = |name: &str| {
        let t = topic(name);
        let i = ORDER
            .iter()
            .position(|(n, ..)| *n == name)
            .unwrap_or(usize::MAX);
        (t, i)
    };
    items.sort_by_key(|x| rank(name_of(x)));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ride_comes_first_and_bookkeeping_last() {
        let mut v = vec![
            "dt",
            "fatigue_damage",
            "new_metric",
            "stress_max_mpa",
            "acc_pp",
            "acc_wk_max_pp",
            "steps",
        ];
        in_reading_order(&mut v, |s| s);
        assert_eq!(
            v,
            [
                "acc_wk_max_pp",
                "acc_pp",
                "stress_max_mpa",
                "fatigue_damage",
                "new_metric",
                "dt",
                "steps"
            ]
        );
        assert_eq!(topic("check"), Topic::Bookkeeping);
    }
}
