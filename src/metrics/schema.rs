//! The metrics of one run as the public interface sees them: [`Metrics`] (its JSON
//! form), the scalar columns in CSV order with their units and meanings
//! ([`Metrics::COLUMNS`], the one list every table and plot reads) and the ride report's
//! columns.

use serde::Serialize;

use super::fatigue;
use super::ride::RideReport;
use crate::model::dofs::RopeSection;
use crate::model::en81::RopeCode;

/// Stress figures of one rope section, MPa.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SectionStress {
    pub section: RopeSection,
    pub stress_max_mpa: f64,
    pub stress_min_mpa: f64,
    pub stress_dyn_pp_mpa: f64,
}

/// The metrics of one run (names are the public JSON / CSV interface).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// max |a| of the cabin, m/s^2.
    pub acc_peak: f64,
    /// max a - min a, m/s^2.
    pub acc_pp: f64,
    pub acc_rms: f64,
    /// Largest Wk-weighted peak-to-peak between zero crossings (ISO 18738-1 style, the
    /// first and the last half-cycle included, hysteresis [`PP_HYSTERESIS`]), m/s^2; NaN
    /// when the Wk filter cannot be realised at the run's step.
    pub acc_wk_max_pp: f64,
    /// 95th percentile of those peak-to-peak values, m/s^2.
    pub acc_wk_a95_pp: f64,
    /// Frequency of the largest spectral peak at or above 0.5 Hz of the window's
    /// decimated cabin acceleration (Hann), Hz.
    pub dominant_freq_hz: Option<f64>,
    /// Time from the onset (braking start; end of the first rail pulse) until |a| stays
    /// below 10 % of its peak after the onset, s; `None` for a periodic (eccentric)
    /// excitation.
    pub vib_duration_s: Option<f64>,
    /// Static + dynamic stress extremes over all segments and the window, MPa.
    pub stress_max_mpa: f64,
    pub stress_min_mpa: f64,
    /// Largest dynamic stress range of any segment, MPa.
    pub stress_dyn_pp_mpa: f64,
    /// Hoist rope breaking strength / hoist stress_max.
    pub safety_factor_min: f64,
    /// The EN 81-20/-50 suspension rope check (from the parameters; every backend).
    #[serde(flatten)]
    pub rope_code: RopeCode,
    /// Rainflow + Miner damage; `None` where the backend does not count cycles (the GPU,
    /// for now), so its columns are empty.
    #[serde(flatten)]
    pub fatigue: Option<fatigue::FatigueSummary>,
    pub dt: f64,
    pub steps: u64,
    /// Per rope section (JSON only).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub sections: Vec<SectionStress>,
    /// The ISO 18738-1 ride report of a trip (travel scenario only). JSON: the `ride_*`
    /// columns (null off a trip) and, on a trip, the whole report as `ride`.
    #[serde(flatten, serialize_with = "ride_json")]
    pub ride: Option<RideReport>,
}

/// Number of `ride_*` columns, the last ones of [`Metrics::COLUMNS`].
pub const RIDE_COUNT: usize = 9;

/// The ride report's scalar columns, in [`Metrics::COLUMNS`] order (`None` off a trip).
fn ride_values(r: Option<&RideReport>) -> [Option<f64>; RIDE_COUNT] {
    [
        r.map(|r| r.acc_max),
        r.map(|r| r.dec_max),
        r.map(|r| r.jerk_max),
        r.and_then(|r| r.cruise_start_s),
        r.and_then(|r| r.cruise_end_s),
        r.and_then(|r| r.cruise_wk_max_pp),
        r.and_then(|r| r.cruise_wk_a95_pp),
        r.map(|r| r.trip_wk_max_pp),
        r.map(|r| r.trip_wk_a95_pp),
    ]
}

/// Writes a run's ride columns as JSON keys (every column is a key of the metrics
/// object) and, on a trip, the report itself as `ride`.
fn ride_json<S: serde::Serializer>(r: &Option<RideReport>, s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeMap;
    let mut map = s.serialize_map(None)?;
    let names = Metrics::names().filter(|n| Metrics::is_ride_column(n));
    for (name, value) in names.zip(ride_values(r.as_ref())) {
        map.serialize_entry(name, &value)?;
    }
    if let Some(report) = r {
        map.serialize_entry("ride", report)?;
    }
    map.end()
}

/// One scalar metric column: its CSV / JSON name, unit and meaning. [`Metrics::COLUMNS`] is
/// the one list: CSV headers, `columns.json`, terminal tables and plot labels read it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Column {
    pub name: &'static str,
    /// SI unit as printed (`""` for a dimensionless number or a count).
    pub unit: &'static str,
    pub meaning: &'static str,
}

const fn col(name: &'static str, unit: &'static str, meaning: &'static str) -> Column {
    Column {
        name,
        unit,
        meaning,
    }
}

impl Metrics {
    /// Scalar metrics in CSV order (the per-section list is not a column).
    pub const COLUMNS: &'static [Column] = &[
        col(
            "acc_peak",
            "m/s^2",
            "largest |cabin acceleration| in the window",
        ),
        col(
            "acc_pp",
            "m/s^2",
            "cabin acceleration max - min in the window",
        ),
        col("acc_rms", "m/s^2", "RMS cabin acceleration in the window"),
        col(
            "acc_wk_max_pp",
            "m/s^2",
            "largest Wk-weighted peak-to-peak between zero crossings (ISO 18738-1; first and last half-cycle counted, 1e-3 m/s^2 hysteresis)",
        ),
        col(
            "acc_wk_a95_pp",
            "m/s^2",
            "95th percentile of the Wk-weighted peak-to-peak values (A95)",
        ),
        col(
            "dominant_freq_hz",
            "Hz",
            "frequency of the largest spectral peak at or above 0.5 Hz of the cabin acceleration",
        ),
        col(
            "vib_duration_s",
            "s",
            "time from the event (braking start; end of a rail pulse) until the cabin vibration stays below 10 % of its peak",
        ),
        col(
            "stress_max_mpa",
            "MPa",
            "largest static + dynamic rope stress",
        ),
        col(
            "stress_min_mpa",
            "MPa",
            "smallest static + dynamic rope stress",
        ),
        col(
            "stress_dyn_pp_mpa",
            "MPa",
            "largest dynamic stress range of any rope segment",
        ),
        col(
            "safety_factor_min",
            "",
            "hoist rope breaking strength / largest hoist rope stress",
        ),
        col(
            "safety_factor_code",
            "",
            "EN 81-20 rope safety factor: breaking force / largest static hoist rope force, rated load, car at the lowest landing",
        ),
        col(
            "safety_factor_required",
            "",
            "max(EN 81-50 formula for D/d and N_equiv, EN 81-20 minimum: 12 for 3+ ropes, 16 for 2); empty where no design is permitted (D/d < 40, one rope)",
        ),
        col(
            "rope_code_ok",
            "",
            "1 if safety_factor_code >= safety_factor_required (EN 81-20/-50), else 0",
        ),
        col(
            "fatigue_damage",
            "",
            "Miner damage of the worst rope segment over the window (one event); empty if undefined (Goodman mean >= strength) or not computed (GPU)",
        ),
        col(
            "fatigue_life_events",
            "",
            "1 / fatigue_damage: events of this kind the rope survives; empty for zero damage (no finite life)",
        ),
        col(
            "fatigue_damage_rate",
            "1/s",
            "steady (eccentric-only) runs: damage per second of running; empty otherwise",
        ),
        col(
            "fatigue_life_hours",
            "h",
            "steady runs: running hours to fatigue failure, 1 / (3600 fatigue_damage_rate); empty for zero damage",
        ),
        col("dt", "s", "integration time step (RK4; a trip's exact band step)"),
        col(
            "steps",
            "",
            "time steps integrated (from the window opening when starting steady)",
        ),
        // The trip's ride report (travel only; empty for the other scenarios).
        col(
            "ride_acc_max",
            "m/s^2",
            "trip: largest acceleration along the travel, 10 Hz low-passed profile + vibration (ISO 18738-1)",
        ),
        col(
            "ride_dec_max",
            "m/s^2",
            "trip: largest deceleration, 10 Hz low-passed profile + vibration (ISO 18738-1)",
        ),
        col(
            "ride_jerk_max",
            "m/s^3",
            "trip: largest |jerk|, derivative of the 10 Hz low-passed acceleration over 0.5 s",
        ),
        col(
            "ride_cruise_start_s",
            "s",
            "trip: start of the constant-speed region (foot of the acceleration's falling edge)",
        ),
        col(
            "ride_cruise_end_s",
            "s",
            "trip: end of the constant-speed region (foot of the deceleration's rising edge)",
        ),
        col(
            "ride_cruise_wk_max_pp",
            "m/s^2",
            "trip: largest Wk-weighted z peak-to-peak in the constant-speed region",
        ),
        col(
            "ride_cruise_wk_a95_pp",
            "m/s^2",
            "trip: A95 of the Wk-weighted z peak-to-peak values in the constant-speed region",
        ),
        col(
            "ride_trip_wk_max_pp",
            "m/s^2",
            "trip: largest Wk-weighted z peak-to-peak from start to stop",
        ),
        col(
            "ride_trip_wk_a95_pp",
            "m/s^2",
            "trip: A95 of the Wk-weighted z peak-to-peak values from start to stop",
        ),
    ];

    /// Whether column `name` belongs to the trip's ride report (empty off a trip).
    pub fn is_ride_column(name: &str) -> bool {
        name.starts_with("ride_")
    }

    /// Number of scalar columns.
    pub const COUNT: usize = Metrics::COLUMNS.len();

    /// The column called `name`.
    pub fn column(name: &str) -> Option<&'static Column> {
        Metrics::COLUMNS.iter().find(|c| c.name == name)
    }

    /// Column names in CSV order.
    pub fn names() -> impl Iterator<Item = &'static str> {
        Metrics::COLUMNS.iter().map(|c| c.name)
    }

    /// The scalar metrics in [`Metrics::COLUMNS`] order (`None` for a missing value).
    pub fn values(&self) -> [Option<f64>; Metrics::COUNT] {
        // Every run's columns, then the ride report's.
        const BASE: usize = Metrics::COUNT - RIDE_COUNT;
        let base: [Option<f64>; BASE] = [
            Some(self.acc_peak),
            Some(self.acc_pp),
            Some(self.acc_rms),
            Some(self.acc_wk_max_pp),
            Some(self.acc_wk_a95_pp),
            self.dominant_freq_hz,
            self.vib_duration_s,
            Some(self.stress_max_mpa),
            Some(self.stress_min_mpa),
            Some(self.stress_dyn_pp_mpa),
            Some(self.safety_factor_min),
            Some(self.rope_code.safety_factor_code),
            self.rope_code.safety_factor_required,
            Some(if self.rope_code.rope_code_ok {
                1.0
            } else {
                0.0
            }),
            self.fatigue.as_ref().and_then(|f| f.fatigue_damage),
            self.fatigue.as_ref().and_then(|f| f.fatigue_life_events),
            self.fatigue.as_ref().and_then(|f| f.fatigue_damage_rate),
            self.fatigue.as_ref().and_then(|f| f.fatigue_life_hours),
            Some(self.dt),
            Some(self.steps as f64),
        ];
        let ride = ride_values(self.ride.as_ref());
        std::array::from_fn(|i| if i < BASE { base[i] } else { ride[i - BASE] })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::Accumulator;

    #[test]
    fn ride_columns_are_the_last_ones_and_json_keys() {
        let names: Vec<&str> = Metrics::names().collect();
        let first = names.len() - RIDE_COUNT;
        assert!(names[..first].iter().all(|n| !Metrics::is_ride_column(n)));
        assert!(names[first..].iter().all(|n| Metrics::is_ride_column(n)));
        // Off a trip every column is still a JSON key (null), and no `ride` object.
        let m = Accumulator::new().finish(&[], &[]);
        let v = serde_json::to_value(&m).unwrap();
        for n in names {
            assert!(v.get(n).is_some(), "missing {n}");
        }
        assert!(v["ride_acc_max"].is_null() && v.get("ride").is_none());
    }
}
