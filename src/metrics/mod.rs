//! Ride and rope metrics accumulated on the fly over the analysis window (no full time
//! history is kept: a decimated cabin acceleration for the spectrum, and for transient
//! runs the window's cabin acceleration for the duration), and their JSON / CSV names.
//! Signal processing (Wk, P-P, spectrum) lives in [`signal`], the ISO 18738-1 ride report
//! of a recorded trip in [`ride`], rope fatigue (rainflow + Miner) in [`fatigue`]; the
//! EN 81 rope check is `model::en81`.

pub mod fatigue;
pub mod ride;
pub mod signal;

use serde::Serialize;

use crate::excitation::INPUTS;
use crate::integrate::observer::{Observer, Rows, SteadyOutputs};
use crate::model::dofs::RopeSection;
use crate::model::en81::RopeCode;
use crate::reduced::layout::{OUT_CABIN, OUT_STRESS};
use ride::RideReport;
pub use signal::PP_HYSTERESIS;
use signal::{vibration_duration, Decimator, HalfCyclePp, Spectrum, WkFilter};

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
const RIDE_COUNT: usize = 9;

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

/// The stress metrics from per-segment dynamic extremes and static stresses (Pa), shared
/// by the CPU accumulator and the GPU read-back: a segment's maximum uses the static
/// stress at its upper end, its minimum the one at its lower end.
#[derive(Debug, Clone, PartialEq)]
pub struct StressFold {
    pub sections: Vec<SectionStress>,
    pub max_mpa: f64,
    pub min_mpa: f64,
    pub dyn_pp_mpa: f64,
    /// Breaking strength / largest hoist-rope stress.
    pub safety_factor: f64,
}

impl StressFold {
    /// `dynamic(k)` gives segment k's (max, min) dynamic stress, Pa, k in loop order.
    pub fn new(
        segments: usize,
        static_top: &[f64],
        static_bottom: &[f64],
        dynamic: impl Fn(usize) -> (f64, f64),
        breaking_strength: f64,
    ) -> StressFold {
        let mpa = 1e-6;
        let mut sections = Vec::with_capacity(4);
        let mut hoist_max = f64::NEG_INFINITY;
        for (si, section) in RopeSection::ALL.into_iter().enumerate() {
            let mut smax = f64::NEG_INFINITY;
            let mut smin = f64::INFINITY;
            let mut dpp = 0.0_f64;
            for k in si * segments..(si + 1) * segments {
                let (dmax, dmin) = dynamic(k);
                smax = smax.max(static_top[k] + dmax);
                smin = smin.min(static_bottom[k] + dmin);
                dpp = dpp.max(dmax - dmin);
            }
            if section.is_hoist() {
                hoist_max = hoist_max.max(smax);
            }
            sections.push(SectionStress {
                section,
                stress_max_mpa: smax * mpa,
                stress_min_mpa: smin * mpa,
                stress_dyn_pp_mpa: dpp * mpa,
            });
        }
        let fold = |f: fn(&SectionStress) -> f64, init: f64, pick: fn(f64, f64) -> f64| {
            sections.iter().map(f).fold(init, pick)
        };
        StressFold {
            max_mpa: fold(|s| s.stress_max_mpa, f64::NEG_INFINITY, f64::max),
            min_mpa: fold(|s| s.stress_min_mpa, f64::INFINITY, f64::min),
            dyn_pp_mpa: fold(|s| s.stress_dyn_pp_mpa, 0.0, f64::max),
            safety_factor: breaking_strength / hoist_max,
            sections,
        }
    }
}

/// What the accumulator needs to know about the variant.
#[derive(Debug, Clone, Copy)]
pub struct WindowSpec {
    pub dt: f64,
    pub steps: u64,
    pub window_start: u64,
    pub segments: usize,
    /// Periodic excitation present (no vibration duration).
    pub periodic: bool,
    /// Absolute time from which the vibration duration is measured, s.
    pub onset: f64,
    /// For a rail-only run the duration is measured within this span after the onset, s
    /// (the quiet part of the first joint interval).
    pub rail_period: Option<f64>,
    pub breaking_strength: f64,
    pub fatigue: fatigue::FatigueSpec,
    pub rope_code: RopeCode,
}

/// Running extremes; reused across variants by one worker (allocation only on growth).
pub struct Accumulator {
    spec: Option<WindowSpec>,
    wk: Option<WkFilter>,
    pp: HalfCyclePp,
    acc_max: f64,
    acc_min: f64,
    acc_sq: f64,
    count: u64,
    dyn_max: Vec<f64>,
    dyn_min: Vec<f64>,
    /// Cabin acceleration over the window at the step rate, for the vibration duration
    /// (kept for transient runs only).
    history: Vec<f64>,
    /// Block means of the window's cabin acceleration, for the spectrum.
    decimated: Decimator,
    spectrum: Spectrum,
    /// First step integrated (see [`Accumulator::begin`]).
    first: u64,
    /// The jumps of the cabin acceleration inside the next step (see
    /// [`Accumulator::jump`]).
    jumps: StepJumps,
    /// Streaming rainflow of every segment's static + dynamic stress.
    fatigue: fatigue::Counter,
    /// [`Accumulator::observe_chunk`]'s buffers: the chunk's cabin acceleration, the Wk
    /// filter's input and its output (capacity kept across chunks and variants).
    cabin: Vec<f64>,
    wk_in: Vec<f64>,
    wk_out: Vec<f64>,
}

/// The cabin acceleration's jumps inside one step, in O(1): enough to place them at their
/// true times in the sums over samples. A sum of right-end samples h sum f(t_n) misses,
/// to first order, (after - 1/2) h df at a jump df of the integrand f that lies `after`
/// steps before the sample (Euler-Maclaurin on each smooth piece); the bilinear Wk filter
/// integrates its input by the trapezoid rule, which misses the same. So the Wk input
/// gets sum (after - 1/2) dy and the square a^2 gets sum (after - 1/2) d(a^2), where, with
/// P the jumps before this one and S all of the step's, the acceleration just after a
/// jump is a1 - (S - P - dy): d(a^2) = 2 (a1 - S) dy + 2 P dy + dy^2.
#[derive(Debug, Clone, Copy, Default)]
struct StepJumps {
    /// Any jump in the step.
    any: bool,
    /// K1 = sum w dy, w = after - 1/2: the Wk input correction.
    k1: f64,
    /// K2 = sum w (2 P dy + dy^2).
    k2: f64,
    /// S: the jumps so far.
    sum: f64,
}

impl StepJumps {
    fn add(&mut self, after: f64, dy: f64) {
        let w = after.clamp(0.0, 1.0) - 0.5;
        self.k1 += w * dy;
        self.k2 += w * (2.0 * self.sum * dy + dy * dy);
        self.sum += dy;
        self.any = true;
    }

    /// The corrected a^2 sample given the step's end value a1.
    fn square(&self, a1: f64) -> f64 {
        a1 * a1 + 2.0 * self.k1 * (a1 - self.sum) + self.k2
    }
}

impl Default for Accumulator {
    fn default() -> Self {
        Accumulator::new()
    }
}

/// Widens the envelope (`max`, `min`) by one sample per segment, four segments at a time
/// (fixed groups vectorise without the run-time overlap checks a slice loop gets). A NaN
/// sample leaves the envelope as it is, as `f64::max` / `f64::min` do.
#[inline(always)]
fn envelope(max: &mut [f64], min: &mut [f64], y: &[f64]) {
    let n = max.len().min(min.len()).min(y.len());
    let (max4, max_r) = max[..n].as_chunks_mut::<4>();
    let (min4, min_r) = min[..n].as_chunks_mut::<4>();
    let (y4, y_r) = y[..n].as_chunks::<4>();
    for ((mx, mn), v) in max4.iter_mut().zip(min4).zip(y4) {
        for k in 0..4 {
            fatigue::widen(&mut mx[k], &mut mn[k], v[k]);
        }
    }
    for ((mx, mn), &v) in max_r.iter_mut().zip(min_r).zip(y_r) {
        *mx = mx.max(v);
        *mn = mn.min(v);
    }
}

/// [`envelope`] of the stresses of `rows` from row `from` on, four segments at a time
/// across the rows.
#[inline(always)]
fn envelope_rows(max: &mut [f64], min: &mut [f64], rows: Rows<'_>, from: usize) {
    let n = max.len().min(min.len());
    if !n.is_multiple_of(4) || OUT_STRESS + n > rows.outputs() {
        for y in rows.iter().skip(from) {
            envelope(max, min, &y[OUT_STRESS.min(y.len())..]);
        }
        return;
    }
    let (max4, min4) = (max.as_chunks_mut::<4>().0, min.as_chunks_mut::<4>().0);
    for (g, (mx, mn)) in max4.iter_mut().zip(min4).enumerate() {
        let (mut hi, mut lo) = (*mx, *mn);
        let at = OUT_STRESS + 4 * g;
        for y in rows.from(from).iter() {
            let Some(v) = y[at..].first_chunk::<4>() else {
                break;
            };
            for k in 0..4 {
                fatigue::widen(&mut hi[k], &mut lo[k], v[k]);
            }
        }
        (*mx, *mn) = (hi, lo);
    }
}

impl Accumulator {
    pub fn new() -> Accumulator {
        Accumulator {
            spec: None,
            wk: None,
            pp: HalfCyclePp::with_band(PP_HYSTERESIS),
            acc_max: f64::NEG_INFINITY,
            acc_min: f64::INFINITY,
            acc_sq: 0.0,
            count: 0,
            dyn_max: Vec::new(),
            dyn_min: Vec::new(),
            history: Vec::new(),
            decimated: Decimator::default(),
            spectrum: Spectrum::new(),
            first: 1,
            jumps: StepJumps::default(),
            fatigue: fatigue::Counter::new(),
            cabin: Vec::new(),
            wk_in: Vec::new(),
            wk_out: Vec::new(),
        }
    }

    /// Prepares for a new variant.
    pub fn reset(&mut self, spec: WindowSpec) {
        self.wk = WkFilter::new(spec.dt);
        self.pp.reset();
        self.acc_max = f64::NEG_INFINITY;
        self.acc_min = f64::INFINITY;
        self.acc_sq = 0.0;
        self.count = 0;
        let stresses = 4 * spec.segments;
        self.dyn_max.clear();
        self.dyn_max.resize(stresses, f64::NEG_INFINITY);
        self.dyn_min.clear();
        self.dyn_min.resize(stresses, f64::INFINITY);
        self.history.clear();
        if !spec.periodic {
            self.history
                .reserve((spec.steps.saturating_sub(spec.window_start) + 1) as usize);
        }
        self.decimated.reset(spec.dt);
        self.first = 1;
        self.jumps = StepJumps::default();
        self.fatigue.reset(spec.segments, spec.fatigue);
        self.spec = Some(spec);
    }

    /// Sets the static stress the fatigue counter adds to each segment's dynamic stress,
    /// Pa (zero after `reset`; the travel scenario moves it band by band).
    pub fn set_static_stress(&mut self, static_top: &[f64]) {
        self.fatigue.set_static(static_top);
    }

    /// Keeps every counted cycle of this run (after `reset`; for `simulate --cycles`).
    pub fn record_cycles(&mut self) {
        self.fatigue.record();
    }

    /// The cycles kept since [`Accumulator::record_cycles`].
    pub fn take_cycles(&mut self) -> Vec<fatigue::CountedCycle> {
        self.fatigue.take_recorded()
    }

    /// The run integrates from step `first` on (the `steps` metric counts those); with
    /// `steady`, it starts from the periodic steady state, and the Wk filter starts in its
    /// own steady state for the cabin acceleration, so the weighted signal has no
    /// start-up transient either. Optional: without it a run is taken to start at step 1
    /// from rest.
    pub fn begin(&mut self, first: u64, steady: Option<SteadyOutputs<'_>>) {
        self.first = first.max(1);
        if let (Some(f), Some(s)) = (&mut self.wk, steady) {
            f.reset();
            if let Some(&amp) = s.amp.get(OUT_CABIN) {
                f.set_steady(amp, s.rot.arg());
            }
        }
    }

    /// The outputs of the next observed step jump by `dy` at `after` dt before its end
    /// (see `integrate::Observer::jump`; jumps come in time order). The cabin's jump is
    /// placed at its true time, not at a step boundary, in the Wk filter's input, the
    /// mean square and the spectrum's block means, to first order in dt (see
    /// `StepJumps`): with it, a signal with jumps converges at second order. (The sampled
    /// extremes need nothing: a jump's plateau is sampled.)
    pub fn jump(&mut self, after: f64, dy: &[f64]) {
        if let Some(&d) = dy.get(OUT_CABIN) {
            self.jumps.add(after, d);
        }
    }

    /// Records the outputs after step `step` (1-based).
    /// Whether [`observe`](Self::observe) at `step` reads the stress outputs (only inside
    /// the window: before it only the cabin acceleration feeds the Wk filter).
    #[inline]
    pub fn needs_stresses(&self, step: u64) -> bool {
        self.spec.as_ref().is_none_or(|s| step >= s.window_start)
    }

    /// Inlined into the integrator's loop, so inside its AVX2 build the per-output work
    /// (stress extremes, the fatigue reversal test) runs 4-wide.
    #[inline(always)]
    pub fn observe(&mut self, step: u64, y: &[f64]) {
        let mut wk = self.wk;
        let inside = self.observe_cabin(&mut wk, step, y[OUT_CABIN]);
        self.wk = wk;
        if inside {
            let stresses = &y[OUT_STRESS..OUT_STRESS + self.dyn_max.len()];
            envelope(&mut self.dyn_max, &mut self.dyn_min, stresses);
            self.fatigue.observe(stresses);
        }
    }

    /// [`Accumulator::observe`] of the steps `first..first + rows.len()`, the same result
    /// (the same operations on each value, in the same order), pass by pass over the
    /// chunk: the cabin acceleration through the Wk filter (skewed across its sections,
    /// see [`WkFilter::run`]), the window's cabin figures with their running values in
    /// locals, then the stresses of the steps inside the window four segments at a time
    /// across the steps (their state stays in registers). Step by step, each of these
    /// made a store and a reload of its running value part of every step's chain.
    ///
    /// Out of line, once per chunk, and built for AVX2 where the CPU has it (the passes
    /// are the same operations either way: no fused multiply-adds): inlined into the
    /// integrator's step loop, its passes competed for registers with the whole step and
    /// their running values were spilled.
    #[inline(never)]
    pub fn observe_chunk(&mut self, first: u64, rows: Rows<'_>) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked above).
            unsafe { self.observe_chunk_avx2(first, rows) };
            return;
        }
        self.observe_chunk_inline(first, rows);
    }

    /// [`Accumulator::observe_chunk`] built for AVX2.
    ///
    /// # Safety
    /// The CPU has AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn observe_chunk_avx2(&mut self, first: u64, rows: Rows<'_>) {
        self.observe_chunk_inline(first, rows);
    }

    #[inline(always)]
    fn observe_chunk_inline(&mut self, first: u64, rows: Rows<'_>) {
        let n = rows.len();
        if n == 0 {
            return;
        }
        let (mut cabin, mut wk_in, mut wk_out) = (
            std::mem::take(&mut self.cabin),
            std::mem::take(&mut self.wk_in),
            std::mem::take(&mut self.wk_out),
        );
        cabin.clear();
        cabin.extend(rows.iter().map(|y| y[OUT_CABIN]));
        // Jumps come before a chunk's first step (the integrator ends a chunk at each).
        let (kick, square) = if self.jumps.any {
            let j = std::mem::take(&mut self.jumps);
            (j.k1, j.square(cabin[0]))
        } else {
            (0.0, cabin[0] * cabin[0])
        };
        wk_in.clear();
        wk_in.extend_from_slice(&cabin);
        wk_in[0] += kick;
        wk_out.clear();
        wk_out.resize(n, f64::NAN);
        if let Some(f) = &mut self.wk {
            f.run(&wk_in, &mut wk_out);
        }
        if let Some(spec) = self.spec {
            let from = spec.window_start.saturating_sub(first).min(n as u64) as usize;
            if from < n {
                self.observe_cabin_rows(&cabin, &wk_in, &wk_out, from, square, spec.periodic);
                let (max, min) = (&mut self.dyn_max[..], &mut self.dyn_min[..]);
                if !self
                    .fatigue
                    .observe_rows_with_extremes(rows, from, OUT_STRESS, max, min)
                {
                    envelope_rows(max, min, rows, from);
                    self.fatigue.observe_rows(rows, from, OUT_STRESS);
                }
            }
        }
        (self.cabin, self.wk_in, self.wk_out) = (cabin, wk_in, wk_out);
    }

    /// The window's cabin figures of a chunk's steps `from..` (`cabin` the acceleration,
    /// `wk_in` / `wk_out` the Wk filter's input and output; `square0` the first step's
    /// corrected a^2, see [`StepJumps`]), as [`Accumulator::observe_cabin`] would add
    /// them step by step.
    #[inline(always)]
    fn observe_cabin_rows(
        &mut self,
        cabin: &[f64],
        wk_in: &[f64],
        wk_out: &[f64],
        from: usize,
        square0: f64,
        periodic: bool,
    ) {
        let (mut hi, mut lo, mut sq) = (self.acc_max, self.acc_min, self.acc_sq);
        for (t, &a) in cabin.iter().enumerate().skip(from) {
            hi = hi.max(a);
            lo = lo.min(a);
            sq += if t == 0 { square0 } else { a * a };
        }
        (self.acc_max, self.acc_min, self.acc_sq) = (hi, lo, sq);
        self.count += (cabin.len() - from) as u64;
        self.pp.push_all(&wk_out[from..]);
        if !periodic {
            self.history.extend_from_slice(&cabin[from..]);
        }
        self.decimated.push_all(&wk_in[from..]);
    }

    /// The cabin acceleration `a` after step `step` (`wk`: the Wk filter, taken out of
    /// `self` by the caller); true inside the window.
    #[inline(always)]
    fn observe_cabin(&mut self, wk: &mut Option<WkFilter>, step: u64, a: f64) -> bool {
        let (kick, square) = if self.jumps.any {
            let j = std::mem::take(&mut self.jumps);
            (j.k1, j.square(a))
        } else {
            (0.0, a * a)
        };
        let weighted = match wk {
            Some(f) => f.step(a + kick),
            None => f64::NAN,
        };
        let Some(spec) = &self.spec else {
            return false;
        };
        if step < spec.window_start {
            return false;
        }
        self.acc_max = self.acc_max.max(a);
        self.acc_min = self.acc_min.min(a);
        self.acc_sq += square;
        self.count += 1;
        self.pp.push(weighted);
        if !spec.periodic {
            self.history.push(a);
        }
        self.decimated.push(a + kick);
        true
    }

    /// Final metrics; `static_top` / `static_bottom` are the segments' static stresses, Pa.
    pub fn finish(&mut self, static_top: &[f64], static_bottom: &[f64]) -> Metrics {
        let spec = self.spec.unwrap_or_else(|| {
            let p = crate::params::Params::paper();
            WindowSpec {
                dt: 0.0,
                steps: 0,
                window_start: 0,
                segments: 0,
                periodic: true,
                onset: 0.0,
                rail_period: None,
                breaking_strength: f64::NAN,
                fatigue: fatigue::FatigueSpec::new(&p, false),
                rope_code: RopeCode::new(&p),
            }
        });
        let pp = self.pp.finish();
        // Never an unweighted value under a weighted name.
        let (wk_max, wk_a95) = if self.wk.is_some() {
            (pp.max_pp, pp.a95_pp)
        } else {
            (f64::NAN, f64::NAN)
        };
        let stress = StressFold::new(
            spec.segments,
            static_top,
            static_bottom,
            |k| (self.dyn_max[k], self.dyn_min[k]),
            spec.breaking_strength,
        );
        let window_t0 = spec.window_start as f64 * spec.dt;
        let vib_duration_s = if spec.periodic {
            None
        } else {
            // The first sample at or after the onset (a rail pulse's feedthrough ends
            // there), and the duration from the onset time itself.
            let from = ((spec.onset - window_t0) / spec.dt - 1e-9).ceil().max(0.0);
            let onset_index = from as usize;
            let end = match spec.rail_period {
                Some(span) => {
                    let last_t = spec.onset + span;
                    let n = ((last_t - window_t0) / spec.dt + 1e-9).floor().max(0.0) as usize + 1;
                    n.min(self.history.len())
                }
                None => self.history.len(),
            };
            let lag = window_t0 + from * spec.dt - spec.onset;
            // Transient excitations decay to zero force, so the final level is exactly 0.
            self.history
                .get(..end)
                .and_then(|h| vibration_duration(h, spec.dt, onset_index, 0.0, 0.1))
                .map(|d| d + lag)
        };
        let rate = 1.0 / (self.decimated.block() as f64 * spec.dt);
        let dominant_freq_hz = self
            .spectrum
            .dominant_frequency(self.decimated.record(), rate);
        let count = self.count.max(1) as f64;
        Metrics {
            acc_peak: self.acc_max.abs().max(self.acc_min.abs()),
            acc_pp: self.acc_max - self.acc_min,
            acc_rms: (self.acc_sq / count).sqrt(),
            acc_wk_max_pp: wk_max,
            acc_wk_a95_pp: wk_a95,
            dominant_freq_hz,
            vib_duration_s,
            stress_max_mpa: stress.max_mpa,
            stress_min_mpa: stress.min_mpa,
            stress_dyn_pp_mpa: stress.dyn_pp_mpa,
            safety_factor_min: stress.safety_factor,
            rope_code: spec.rope_code,
            // The window holds `count` samples, one per step of dt.
            fatigue: Some(self.fatigue.finish(self.count as f64 * spec.dt)),
            dt: spec.dt,
            steps: spec.steps.saturating_sub(self.first - 1),
            sections: stress.sections,
            ride: None,
        }
    }
}

/// The accumulator is what a sweep's run observes.
impl Observer for Accumulator {
    fn begin(&mut self, first: u64, steady: Option<SteadyOutputs<'_>>) {
        Accumulator::begin(self, first, steady);
    }

    fn jump(&mut self, _step: u64, after: f64, dy: &[f64]) {
        Accumulator::jump(self, after, dy);
    }

    fn needs_all_outputs(&self, step: u64) -> bool {
        Accumulator::needs_stresses(self, step)
    }

    /// The metrics read the cabin acceleration and the stresses only.
    fn needs_frame(&self) -> bool {
        false
    }

    #[inline(always)]
    fn observe(&mut self, step: u64, _t: f64, y: &[f64], _u: &[f64; INPUTS]) {
        Accumulator::observe(self, step, y);
    }

    fn observe_chunk(&mut self, first: u64, _dt: f64, rows: Rows<'_>, _u: &[[f64; INPUTS]]) {
        Accumulator::observe_chunk(self, first, rows);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
