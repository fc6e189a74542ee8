//! The travel scenario against exact answers: the ISO 18738-1 ride report on synthetic
//! jerk-limited profiles (written out here by hand, independent of `travel::Profile`),
//! and the start of a trip from the static equilibrium of the resting car.

use elevib::excitation::{input_vectors, Scenario};
use elevib::metrics::ride::ride_report;
use elevib::model::dofs::RopeSection;
use elevib::model::Model;
use elevib::reduced::layout::OUT_STRESS;
use elevib::reduced::physical_output_rows;
use elevib::travel::{simulate_travel_with, TravelOptions};
use elevib::Params;
use nalgebra::DVector;
use std::f64::consts::PI;

/// A rest-to-rest jerk-limited profile from its limits: the 7 phases' boundaries.
struct SCurve {
    a: f64,
    j: f64,
    /// Jerk phase, constant acceleration, constant speed, s.
    tj: f64,
    ta: f64,
    tc: f64,
}

impl SCurve {
    /// Distance `d` at top speed `v` (reached: d >= v (v/a + a/j)), acceleration `a` and
    /// jerk `j` (a constant-acceleration phase exists: v >= a^2 / j).
    fn new(d: f64, v: f64, a: f64, j: f64) -> SCurve {
        let tj = a / j;
        let ta = v / a - tj;
        let tc = d / v - (v / a + tj);
        assert!(ta > 0.0 && tc > 0.0);
        SCurve { a, j, tj, ta, tc }
    }

    fn cruise(&self) -> (f64, f64) {
        let t1 = 2.0 * self.tj + self.ta;
        (t1, t1 + self.tc)
    }

    fn duration(&self) -> f64 {
        2.0 * self.cruise().0 + self.tc
    }

    /// Acceleration along the travel at t.
    fn acc(&self, t: f64) -> f64 {
        let half = self.cruise().0;
        let (c0, c1) = self.cruise();
        let up = |t: f64| {
            if t <= 0.0 {
                0.0
            } else if t < self.tj {
                self.j * t
            } else if t < self.tj + self.ta {
                self.a
            } else if t < half {
                self.a - self.j * (t - self.tj - self.ta)
            } else {
                0.0
            }
        };
        if t < c0 {
            up(t)
        } else if t <= c1 {
            0.0
        } else {
            -up(t - c1)
        }
    }
}

/// The car is at rest for this long before the motion starts, s (as a recording starts
/// before the car moves).
const PRE: f64 = 1.0;

/// Samples `profile` along `direction` plus `extra(t)`, from rest [`PRE`] s before the
/// start to 2 s after the stop (t from the start of the record).
fn record(s: &SCurve, direction: f64, dt: f64, extra: impl Fn(f64) -> f64) -> Vec<f64> {
    let n = ((PRE + s.duration() + 2.0) / dt).ceil() as usize;
    (0..=n)
        .map(|i| {
            let t = i as f64 * dt;
            direction * s.acc(t - PRE) + extra(t)
        })
        .collect()
}

#[test]
fn ride_report_is_exact_on_a_synthetic_profile() {
    let dt = 1e-3;
    // Jerk phases of 0.75 s: longer than the 0.5 s jerk window, so its mean is the jerk.
    let s = SCurve::new(60.0, 4.0, 0.9, 1.2);
    let (c0, c1) = s.cruise();
    let (c0, c1) = (c0 + PRE, c1 + PRE);
    for direction in [1.0, -1.0] {
        // A 37 Hz ripple of 0.1 m/s^2 that only the 10 Hz low-pass removes: without it the
        // maxima would read 11 % high and the jerk 30 %.
        let a = record(&s, direction, dt, |t| 0.1 * (2.0 * PI * 37.0 * t).sin());
        let (r, sig) = ride_report(&a, dt, direction).unwrap();
        let rel = |got: f64, want: f64| (got / want - 1.0).abs();
        assert!(rel(r.acc_max, 0.9) < 0.01, "acc_max {}", r.acc_max);
        assert!(rel(r.dec_max, 0.9) < 0.01, "dec_max {}", r.dec_max);
        assert!(rel(r.jerk_max, 1.2) < 0.01, "jerk_max {}", r.jerk_max);
        // The boundaries of the constant-speed phase and of the motion, to 5 ms.
        let near = |got: Option<f64>, want: f64| got.is_some_and(|g| (g - want).abs() < 5e-3);
        assert!(near(r.cruise_start_s, c0), "{:?} vs {c0}", r.cruise_start_s);
        assert!(near(r.cruise_end_s, c1), "{:?} vs {c1}", r.cruise_end_s);
        assert!(near(r.trip_start_s, PRE), "{:?}", r.trip_start_s);
        assert!(near(r.trip_end_s, PRE + s.duration()), "{:?}", r.trip_end_s);
        // The low-passed signal follows the profile in the middle of the acceleration.
        let mid = ((PRE + s.tj + 0.5 * s.ta) / dt) as usize;
        assert!((sig.acc[mid] - direction * 0.9).abs() < 5e-3);
    }
}

#[test]
fn ride_report_weights_the_vibration_of_the_constant_speed_region() {
    let dt = 1e-3;
    let s = SCurve::new(80.0, 4.0, 0.9, 1.2);
    let (c0, c1) = s.cruise();
    let (c0, c1) = (c0 + PRE, c1 + PRE);
    // A 4 Hz vibration of 0.05 m/s^2 during the constant-speed phase only.
    let amp = 0.05;
    let vib = |t: f64| {
        if t > c0 && t < c1 {
            amp * (2.0 * PI * 4.0 * (t - c0)).sin()
        } else {
            0.0
        }
    };
    let a = record(&s, 1.0, dt, vib);
    let (r, _) = ride_report(&a, dt, 1.0).unwrap();
    // Its steady Wk-weighted peak-to-peak: 2 amp |Wk(4 Hz)| (ISO 2631-1: 0.967 at 4 Hz).
    let want = 2.0 * amp * elevib::metrics::signal::wk_magnitude(4.0);
    let a95 = r.cruise_wk_a95_pp.unwrap();
    assert!((a95 / want - 1.0).abs() < 0.02, "A95 {a95} vs {want}");
    // The boundaries do not move for a vibration this small against the profile.
    assert!((r.cruise_start_s.unwrap() - c0).abs() < 0.02);
    assert!((r.cruise_end_s.unwrap() - c1).abs() < 0.02);
    // Over the whole trip the Wk weighting also passes some of the profile's own
    // acceleration changes (its 0.4 Hz band limit), so the trip reads at least as much.
    assert!(r.trip_wk_max_pp >= r.cruise_wk_max_pp.unwrap());
}

/// A short trip from the bottom landing, recorded at every step.
fn short_trip(phase: f64) -> Params {
    let mut p = Params::paper();
    Scenario::Travel.apply(&mut p);
    p.run.start_height = 0.0;
    p.run.end_height = 3.0;
    p.excitation.eccentric.phase = phase;
    p
}

/// Largest static (gravity) + eccentric-deflection stress of each section at z, MPa, by
/// an independent route: the pseudo-inverse of K (SVD) on the resting sheave's force.
fn static_stress_under_eccentric(p: &Params, z: f64) -> [f64; 4] {
    let model = Model::at_position(p, z);
    let e = &p.excitation.eccentric;
    let u0 = p.machine.rubber_upper_k * e.eccentricity * e.phase.cos();
    let f = &input_vectors(&model)[0] * u0;
    let k = model.k.clone().svd(true, true);
    let x: DVector<f64> = k.solve(&f, 1e-9 * model.k.norm()).unwrap();
    assert!((&model.k * &x - &f).norm() <= 1e-8 * f.norm());
    let rows = physical_output_rows(&model);
    let n = p.hoistway.segments as usize;
    let mut out = [f64::NEG_INFINITY; 4];
    for (si, s) in RopeSection::ALL.into_iter().enumerate() {
        for (i, (top, _)) in model.static_stress(s).segments.into_iter().enumerate() {
            let dynamic = rows[OUT_STRESS + si * n + i].dot(&x);
            out[si] = out[si].max((top + dynamic) * 1e-6);
        }
    }
    out
}

#[test]
fn a_trip_starts_from_the_static_equilibrium_without_a_stress_jump() {
    for phase in [0.0, 2.0] {
        let p = short_trip(phase);
        let opts = TravelOptions {
            // Bands of 1 cm: the first band's model is the start position's within 0.3 %
            // of the shortest rope's length.
            dz: 0.01,
            tail: 0.0,
            record_every: 1,
            ..Default::default()
        };
        let r = simulate_travel_with(&p, &opts).unwrap();
        let want = static_stress_under_eccentric(&p, 0.0);
        // A start from zero deflection loads the structure with the resting sheave's
        // eccentric force as a step: the cwt-side hoist rope then swings by tens of MPa
        // within 4 ms. From the equilibrium only the profile's first 4 ms of jerk
        // (0.006 m/s^2 of acceleration) load it.
        for row in r.history.iter().take_while(|row| row.t <= 4e-3) {
            for (si, (got, want)) in row.stress_mpa.iter().zip(want).enumerate() {
                assert!(
                    (got - want).abs() < 0.05,
                    "phase {phase}, t = {}, section {si}: {got} vs static {want} MPa",
                    row.t,
                );
            }
        }
    }
}
