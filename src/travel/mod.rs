//! A whole trip of the car (the paper's section 4.2, Figs. 10-11): a jerk-limited motion
//! profile, rope lengths / stiffnesses / masses that follow the car position, an eccentric
//! excitation whose frequency follows the speed, and rail joints fixed in the hoistway.
//!
//! # Method (frozen coefficients)
//! The trip is cut into bands of car travel `dz` (default 0.5 m). In each band the
//! linearised model is assembled at the band's centre and held fixed: the system is
//! treated as slowly varying, so the terms d/dt(M) x' and the drift of the static
//! equilibrium are neglected (the rope mass moved per second, rho v N ~ 45 kg/s, is small
//! against the loop mass ~1.2e4 kg). The state (deviations from the static equilibrium,
//! physical coordinates) is carried across band boundaries unchanged.
//!
//! Within a band the physical system x' = A x + B u is discretised **exactly** for a fixed
//! step h (matrix exponential with a first-order hold of the inputs, Van Loan's block
//! form), not by RK4. The stiff overdamped short-rope modes near the ends of travel
//! (docs/model.md section 5a, |lambda| ~ 7e4 1/s) are then integrated exactly at any step: no
//! mode is dropped, no `f_cut`, no 40 us step. The remaining errors are the input
//! interpolation (O(h^2), h = 1 ms against a 3.2 Hz excitation) and the band width;
//! [`TravelResult`] runs are compared at `dz` and `dz / 2` by the report.
//!
//! The drive imposes the profile on the rigid loop mode: the state is the deviation from
//! the nominal motion, loaded by the inertial pseudo-force -M r s'' plus the drive torque
//! that keeps that deviation from drifting (the braking channel's force direction). The
//! reported cabin acceleration is the vibration (deviation) part; the profile's own
//! acceleration is a separate column. Braking (`excitation.braking`) is not applied: the
//! profile's own deceleration replaces it on a trip.
//!
//! The state starts from the static equilibrium under the inputs at t = 0 (the car at
//! rest, the eccentric force of the resting sheave as a static load), so the first
//! samples carry no start-up step (docs/model.md section 9).
//!
//! The steps are separate modules: [`profile`] (the nominal motion) and `bands` (the frozen
//! bands, their exact propagators, the trip's inputs and the step loop); the ISO 18738-1
//! ride report of the recorded trip is signal processing that knows nothing of the model,
//! so it lives in [`ride`] under `metrics`. This module runs them and folds the samples
//! into [`Metrics`].

mod bands;
pub mod profile;

use serde::Serialize;

use crate::error::{Error, ModelError, ParamError, SimError, UsageError};
use crate::metrics::fatigue::FatigueSpec;
use crate::metrics::ride;
pub use crate::metrics::ride::RideReport;
use crate::metrics::signal::amplitude_spectrum;
use crate::metrics::{Accumulator, Metrics, WindowSpec};
use crate::model::dofs::RopeSection;
use crate::model::en81::RopeCode;
use crate::params::{Direction, Params};
use crate::reduced::layout::{OUT_CABIN, OUT_STRESS};
use crate::reduced::MAX_STEPS;
use bands::Trip;
pub use profile::Profile;

/// Knobs of a trip simulation that are not model parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TravelOptions {
    /// Car travel per frozen-coefficient band, m.
    pub dz: f64,
    /// Simulated time after the car stops, s.
    pub tail: f64,
    /// Record every k-th step in the history (the initial state is always recorded).
    pub record_every: u32,
    /// Load the structure with the profile's inertia (start / stop transients).
    pub profile_inertia: bool,
}

impl Default for TravelOptions {
    fn default() -> Self {
        TravelOptions {
            dz: 0.5,
            tail: 1.0,
            record_every: 10,
            profile_inertia: true,
        }
    }
}

/// One recorded instant of a trip (field names are the `--out` CSV columns).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TravelRow {
    pub t: f64,
    /// Car floor height, m.
    pub z: f64,
    /// Car speed, m/s.
    pub v: f64,
    /// Nominal (profile) acceleration of the car, physically up, m/s^2.
    pub profile_acc: f64,
    /// Cabin vibration acceleration (deviation from the profile), m/s^2.
    pub cabin_acc: f64,
    /// Cabin z acceleration (profile + vibration) after the ride report's 10 Hz low-pass.
    pub acc_lp10: f64,
    /// Jerk of the ride report (derivative of `acc_lp10` over 0.5 s), m/s^3.
    pub jerk: f64,
    /// Wk-weighted cabin z acceleration (profile + vibration), m/s^2.
    pub acc_wk: f64,
    /// Largest total stress of each section at this instant, MPa (loop order).
    pub stress_mpa: [f64; 4],
}

/// The result of [`simulate_travel`].
#[derive(Debug, Clone, Serialize)]
pub struct TravelResult {
    /// Metrics of the cabin vibration after `sim.settle`, stresses with the static stress
    /// of the car position at each instant, and the trip's ride report (`metrics.ride`,
    /// over the whole record).
    pub metrics: Metrics,
    #[serde(skip)]
    pub history: Vec<TravelRow>,
    /// Single-sided amplitude spectrum of the cabin vibration (Hann), (Hz, m/s^2), <= 25 Hz.
    #[serde(skip)]
    pub spectrum: Vec<(f64, f64)>,
    /// FFT bin width of the spectrum, Hz.
    pub bin_hz: f64,
    /// Theoretical eccentric frequency at the peak speed, v / (2 pi r1), Hz.
    pub eccentric_hz: f64,
    pub duration: f64,
    pub peak_speed: f64,
    pub start_height: f64,
    pub end_height: f64,
    pub bands: usize,
    pub dz: f64,
    /// The profile's own constant-speed phase, s (what the ride report's boundaries
    /// estimate from the signal).
    pub profile_cruise: Option<(f64, f64)>,
    /// RMS cabin vibration over the first and the last third of the constant-speed phase.
    pub cruise_rms_early: f64,
    pub cruise_rms_late: f64,
}

impl TravelResult {
    /// The trip's ride report (always present on a trip's metrics).
    pub fn ride(&self) -> Option<&RideReport> {
        self.metrics.ride.as_ref()
    }
}

/// Simulates the trip `run.start_height` -> `run.end_height` with default options.
pub fn simulate_travel(p: &Params) -> Result<TravelResult, Error> {
    simulate_travel_with(p, &TravelOptions::default())
}

/// The integration step of a trip: `sim.dt`, or (auto) 1 ms, >= 100 steps per eccentric
/// period and >= 20 per rail pulse at the peak speed. The exact discretisation has no
/// stability limit; the step only has to resolve the inputs.
fn trip_step(p: &Params, vmax: f64) -> f64 {
    match p.sim.dt {
        Some(dt) => dt,
        None => {
            let mut dt: f64 = 1e-3;
            dt = dt.min(2.0 * std::f64::consts::PI * p.sheave.radius / vmax / 100.0);
            if p.excitation.rail.enabled {
                dt = dt.min(p.excitation.rail.joint_length / vmax / 20.0);
            }
            dt
        }
    }
}

/// Checks what a trip needs beyond `Params::validate` and builds its profile.
fn plan(p: &Params, opts: &TravelOptions) -> Result<Profile, Error> {
    p.validate()?;
    let (z0, z1) = (p.run.start_height, p.run.end_height);
    for (key, v) in [("run.start_height", z0), ("run.end_height", z1)] {
        if v > p.hoistway.travel {
            return Err(ParamError::Relation {
                key: key.into(),
                value: v.to_string(),
                valid: format!("0 <= height <= hoistway.travel = {}", p.hoistway.travel),
            }
            .into());
        }
    }
    let dir = p.run.direction.sign();
    let wanted = match p.run.direction {
        Direction::Up => z1 > z0,
        Direction::Down => z1 < z0,
    };
    if !wanted {
        return Err(Error::from(ParamError::Relation {
            key: "run.direction".into(),
            value: (if dir > 0.0 { "up" } else { "down" }).into(),
            valid: format!(
                "run.end_height ({z1}) {} run.start_height ({z0})",
                if dir > 0.0 { ">" } else { "<" }
            ),
        }));
    }
    if !(opts.dz.is_finite() && opts.dz > 0.0 && opts.tail.is_finite() && opts.tail >= 0.0) {
        return Err(Error::from(UsageError::Argument {
            what: "travel options".into(),
            problem: format!("dz = {} must be > 0 and tail = {} >= 0", opts.dz, opts.tail),
        }));
    }
    Profile::new((z1 - z0).abs(), p.run.speed, p.run.accel, p.run.jerk)
}

/// The motion of a trip, its step and its step count.
struct TripPlan {
    profile: Profile,
    h: f64,
    steps: u64,
}

fn trip_plan(p: &Params, opts: &TravelOptions) -> Result<TripPlan, Error> {
    let profile = plan(p, opts)?;
    let total = profile.duration + opts.tail;
    let h = trip_step(p, profile.peak_speed);
    // Refuse a step the ride report cannot weight before any work is done.
    ride::wk_filter(h)?;
    let steps = (total / h).ceil() as u64;
    if steps > MAX_STEPS {
        return Err(SimError::TooManySteps {
            steps,
            duration: total,
            dt: h,
            limit: MAX_STEPS,
        }
        .into());
    }
    Ok(TripPlan { profile, h, steps })
}

/// The steps a trip integrates, its step and about how many bytes its time-history CSV
/// (every `opts.record_every`-th step) takes, before any work: what `--out` warns by.
pub fn history_size(p: &Params, opts: &TravelOptions) -> Result<(u64, f64, u64), Error> {
    let t = trip_plan(p, opts)?;
    let rows = t.steps / (opts.record_every as u64).max(1) + 1;
    // `{:e}` of an f64 is at most 24 characters and usually about 20, plus the comma.
    Ok((
        t.steps,
        t.h,
        rows * travel_history_header().len() as u64 * 21,
    ))
}

/// A model that cannot be analysed at some car position of the trip, or a step count
/// over the limit, with the key behind it where putting one key back to the paper
/// preset lets the trip be built (the cause the fixed-position runs give too).
fn blame_trip(p: &Params, opts: &TravelOptions, e: Error) -> Error {
    let builds = |q: &Params| {
        trip_plan(q, opts)
            .and_then(|t| {
                Trip::new(q, &t.profile, opts.dz, t.h, t.steps, opts.profile_inertia)?.start()
            })
            .is_ok()
    };
    match e {
        Error::Model(m) => match crate::diagnose::cause_of(p, builds) {
            Some(cause) => Error::Model(ModelError::Caused {
                inner: Box::new(m),
                cause,
            }),
            None => Error::Model(m),
        },
        Error::Sim(s @ SimError::TooManySteps { .. }) => match crate::diagnose::cause_of(p, builds)
        {
            Some(cause) => Error::Sim(SimError::Caused {
                inner: Box::new(s),
                cause,
            }),
            None => Error::Sim(s),
        },
        // An auto step too small for the ride report comes from the keys it is made of.
        Error::Param(ParamError::Invalid { key, value, valid })
            if key == "sim.dt" && p.sim.dt.is_none() =>
        {
            let valid = match crate::diagnose::cause_of(p, builds) {
                Some(cause) => format!("{valid} (the auto step; {cause})"),
                None => valid,
            };
            Error::Param(ParamError::Invalid { key, value, valid })
        }
        other => other,
    }
}

/// Simulates a trip (see the module docs for the method and its assumptions).
pub fn simulate_travel_with(p: &Params, opts: &TravelOptions) -> Result<TravelResult, Error> {
    let TripPlan { profile, h, steps } = trip_plan(p, opts).map_err(|e| blame_trip(p, opts, e))?;
    let vmax = profile.peak_speed;
    let trip = Trip::new(p, &profile, opts.dz, h, steps, opts.profile_inertia)
        .map_err(|e| blame_trip(p, opts, e))?;
    // The start state is checked here, where a failure can still be blamed on a key.
    trip.start().map_err(|e| blame_trip(p, opts, e))?;

    let n = p.hoistway.segments as usize;
    let window_start = ((p.sim.settle / h).ceil() as u64).max(1);
    let mut acc = Accumulator::new();
    acc.reset(WindowSpec {
        dt: h,
        steps,
        window_start,
        segments: n,
        periodic: true,
        onset: 0.0,
        rail_period: None,
        breaking_strength: p.hoist_rope.breaking_strength,
        fatigue: FatigueSpec::new(p, false),
        rope_code: RopeCode::new(p),
    });
    let every = opts.record_every.max(1) as u64;
    let mut history = Vec::with_capacity((steps / every) as usize + 2);
    // The record the ride report reads: profile + vibration at every sample.
    let mut acc_z = Vec::with_capacity(steps as usize + 1);
    let profile_cruise = profile.cruise();
    let t_cruise = profile_cruise.unwrap_or((0.0, 0.0));
    let mut cruise: Vec<(f64, f64)> = Vec::new();
    let mut win: Vec<f64> = Vec::with_capacity(steps.saturating_sub(window_start) as usize + 1);
    trip.run(|s| {
        let dstress = &s.y[OUT_STRESS..];
        let cabin = s.y[OUT_CABIN];
        acc_z.push(s.profile_acc + cabin);
        // Every step, so the Wk filter state runs through the lead-in; the accumulator
        // itself only records from the window on. The stress figures and the rainflow
        // take static + dynamic stress, and the static part follows the car.
        acc.follow_static_stress(&s.band.static_top, &s.band.static_bottom);
        acc.observe(s.step, s.y);
        if s.step >= window_start {
            win.push(cabin);
            if s.t >= t_cruise.0 && s.t <= t_cruise.1 {
                cruise.push((s.t, cabin));
            }
        }
        if s.step.is_multiple_of(every) {
            let mut inst = [f64::NEG_INFINITY; 4];
            for (k, &d) in dstress.iter().enumerate() {
                let si = k / n;
                inst[si] = inst[si].max((s.band.static_top[k] + d) * 1e-6);
            }
            history.push(TravelRow {
                t: s.t,
                z: s.z,
                v: s.v,
                profile_acc: s.profile_acc,
                cabin_acc: cabin,
                // Filled from the ride report's signals below.
                acc_lp10: f64::NAN,
                jerk: f64::NAN,
                acc_wk: f64::NAN,
                stress_mpa: inst,
            });
        }
    })?;
    if let Some(&bad) = acc_z.iter().find(|a| !a.is_finite()) {
        return Err(
            crate::diagnose::overflow("the car's acceleration on the trip".into(), bad, p).into(),
        );
    }
    let (report, signals) = ride::ride_report_with(&acc_z, h, p.run.direction.sign(), &p.ride)?;
    for row in &mut history {
        let i = (row.t / h).round() as usize;
        row.acc_lp10 = signals.acc[i];
        row.jerk = signals.jerk[i];
        row.acc_wk = signals.wk[i];
    }

    // The static stress followed the car (see `follow_static_stress`): no fixed one here.
    let mut metrics = acc.finish(&[], &[]);
    metrics.ride = Some(report);

    // The spectrum of the window's cabin vibration (the samples the metrics saw).
    let (spectrum, bin_hz) = amplitude_spectrum(&win, h);
    let third = |(t0, t1): (f64, f64), part: usize| {
        let len = (t1 - t0) / 3.0;
        let (a, b) = (t0 + part as f64 * len, t0 + (part + 1) as f64 * len);
        let sel: Vec<f64> = cruise
            .iter()
            .filter(|(t, _)| *t >= a && *t <= b)
            .map(|(_, x)| *x)
            .collect();
        rms(&sel)
    };
    Ok(TravelResult {
        metrics,
        history,
        spectrum,
        bin_hz,
        eccentric_hz: vmax / (2.0 * std::f64::consts::PI * p.sheave.radius),
        duration: profile.duration,
        peak_speed: vmax,
        start_height: p.run.start_height,
        end_height: p.run.end_height,
        bands: trip.bands.len(),
        dz: trip.band_len(),
        profile_cruise,
        cruise_rms_early: third(t_cruise, 0),
        cruise_rms_late: third(t_cruise, 2),
    })
}

fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// The `--out` CSV columns of a trip: the [`TravelRow`] fields, stresses per section, each
/// with its unit and meaning.
pub fn travel_history_columns() -> Vec<(String, &'static str, String)> {
    let mut c: Vec<(String, &'static str, String)> = [
        ("t", "s", "time from the start of the record"),
        ("z", "m", "car floor height"),
        ("v", "m/s", "car speed"),
        (
            "profile_acc",
            "m/s^2",
            "nominal (profile) acceleration of the car, physically up",
        ),
        (
            "cabin_acc",
            "m/s^2",
            "cabin vibration acceleration about the profile",
        ),
        (
            "acc_lp10",
            "m/s^2",
            "cabin z acceleration (profile + vibration) after the 10 Hz low-pass",
        ),
        (
            "jerk",
            "m/s^3",
            "jerk: derivative of acc_lp10 averaged over 0.5 s",
        ),
        (
            "acc_wk",
            "m/s^2",
            "Wk-weighted cabin z acceleration (profile + vibration)",
        ),
    ]
    .map(|(n, u, m)| (n.to_string(), u, m.to_string()))
    .to_vec();
    c.extend(RopeSection::ALL.map(|s| {
        (
            format!("stress_{}_mpa", s.name()),
            "MPa",
            format!(
                "largest total (static + dynamic) stress of the {} rope section",
                s.name()
            ),
        )
    }));
    c
}

/// The `--out` CSV header of a trip: the names of [`travel_history_columns`].
pub fn travel_history_header() -> Vec<String> {
    travel_history_columns().into_iter().map(|c| c.0).collect()
}

/// Writes a trip's time history as CSV (atomically), and its columns' units and meanings
/// beside it ([`crate::io::columns::columns_path`]).
pub fn write_travel_history(path: &std::path::Path, rows: &[TravelRow]) -> Result<(), Error> {
    let mut out = travel_history_header().join(",");
    out.push('\n');
    for r in rows {
        let fixed = [
            r.t,
            r.z,
            r.v,
            r.profile_acc,
            r.cabin_acc,
            r.acc_lp10,
            r.jerk,
            r.acc_wk,
        ];
        let cells: Vec<String> = fixed
            .iter()
            .chain(r.stress_mpa.iter())
            .map(|x| format!("{x:e}"))
            .collect();
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    crate::io::write_atomic(path, out.as_bytes())?;
    crate::io::columns::write_columns_beside(path, &travel_history_columns()).map(|_| ())
}

/// Writes the time-history plot of a trip (SVG): the cabin z acceleration after the
/// ride report's 10 Hz low-pass, the profile's acceleration and the Wk-weighted signal,
/// with the constant-speed region the report found shaded.
pub fn write_trip_plot(path: &std::path::Path, r: &TravelResult) -> Result<(), Error> {
    use crate::chart::{write_chart_with_spans, Chart, Series, Span, Style};
    let pick = |f: fn(&TravelRow) -> f64| r.history.iter().map(|row| (row.t, f(row))).collect();
    let ride = r.ride();
    let spans: Vec<Span> = ride
        .and_then(|rr| Some((rr.cruise_start_s?, rr.cruise_end_s?)))
        .map(|(a, b)| Span {
            x0: a,
            x1: b,
            label: format!("constant-speed region {a:.2} - {b:.2} s"),
        })
        .into_iter()
        .collect();
    let title = match ride {
        Some(rr) => format!(
            "Trip {} -> {} m: max acc {:.3}, max dec {:.3} m/s^2, max jerk {:.3} m/s^3",
            r.start_height, r.end_height, rr.acc_max, rr.dec_max, rr.jerk_max
        ),
        None => format!("Trip {} -> {} m", r.start_height, r.end_height),
    };
    write_chart_with_spans(
        path,
        &Chart {
            title,
            x_label: "t (s)".into(),
            y_label: "cabin z acceleration (m/s^2)".into(),
            series: vec![
                Series::new(
                    "profile + vibration, 10 Hz low-pass",
                    pick(|row| row.acc_lp10),
                    Style::Line,
                ),
                Series::new("profile", pick(|row| row.profile_acc), Style::Line),
                Series::new("Wk-weighted", pick(|row| row.acc_wk), Style::Line),
            ],
        },
        &spans,
    )
}
