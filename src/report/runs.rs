//! Every model run the studies read, done once and in parallel (rayon): the simulation
//! cases of Figs. 9 and 12-15, the calibration, the trips of Figs. 10-11 and the eccentric
//! cases on the calibrated geometry; and what quick mode changes ([`Plan`]).

use rayon::prelude::*;

use crate::calibrate::{calibrate_with, Calibration, CalibrationOptions, Unknown};
use crate::error::Error;
use crate::excitation::Scenario;
use crate::metrics::Metrics;
use crate::modal::{self, Solver};
use crate::model::dofs::RopeSection;
use crate::model::Model;
use crate::params::{BrakeReading, Params};
use crate::simulate::{with_scenario, HistoryRow, Prepared};
use crate::travel::{simulate_travel_with, TravelOptions, TravelResult};

/// The three loads of Figs. 9, 12 and Table 4, and their names.
pub(super) const LOADS: [f64; 3] = [0.0, 0.5, 1.0];
pub(super) const LOAD_NAMES: [&str; 3] = ["no load", "half load", "full load"];

/// What a run computes: the full study, or quick mode's shorter version (CI, the tour).
#[derive(Debug, Clone)]
pub(super) struct Plan {
    pub quick: bool,
    /// The base with quick mode's shorter runs applied.
    pub base: Params,
    pub fig15_loads: Vec<f64>,
    pub segments: Vec<u32>,
    pub unknowns: Vec<Unknown>,
    pub calibration: CalibrationOptions,
    pub travel: TravelOptions,
}

impl Plan {
    pub fn new(base: &Params, quick: bool) -> Plan {
        let mut base = *base;
        if quick {
            base.sim.duration = 6.0;
            base.sim.settle = 1.0;
        }
        let mut unknowns = vec![
            Unknown::new("hoistway.travel", 8.0, 150.0),
            Unknown::new("hoistway.position", 0.0, 150.0),
        ];
        if !quick {
            unknowns.push(Unknown::new("tension_sheave.radius", 0.1, 1.0));
            unknowns.push(Unknown::new("hoistway.comp_car_offset", 0.5, 30.0));
        }
        Plan {
            quick,
            base,
            fig15_loads: if quick {
                vec![0.0, 0.2, 0.8, 1.0]
            } else {
                (0..=10).map(|i| i as f64 / 10.0).collect()
            },
            segments: if quick {
                vec![3, 5, 10]
            } else {
                vec![3, 5, 10, 20]
            },
            unknowns,
            calibration: CalibrationOptions {
                grid: 3,
                max_starts: if quick { 9 } else { 27 },
                max_iterations: if quick { 60 } else { 200 },
            },
            travel: TravelOptions {
                dz: if quick { 1.0 } else { 0.5 },
                ..TravelOptions::default()
            },
        }
    }

    /// The calibration's unknowns with the travel's lower bound raised to the shortest
    /// travel over which the motion profile reaches `run.speed` (and stops again).
    pub fn building_unknowns(&self) -> Vec<Unknown> {
        let r = &self.base.run;
        let need = travel_for_speed(r.speed, r.accel, r.jerk);
        self.unknowns
            .iter()
            .map(|u| {
                let mut u = u.clone();
                if u.key == "hoistway.travel" {
                    u.min = u.min.max(need);
                    if u.max <= u.min {
                        u.max = 2.0 * u.min;
                    }
                }
                u
            })
            .collect()
    }

    /// One line on what quick mode leaves out (the report and the terminal print it).
    pub const QUICK_TEXT: &'static str = "quick mode: runs of 6 s analysed after 1 s, 4 loads in \
        Fig. 15, n up to 10 in Table 1, a 2-unknown calibration with 9 starts, 1 m travel \
        bands and no band-width check; claims that need the full run are marked \"not judged\"";
}

/// One simulation case of the report.
#[derive(Debug, Clone, Copy)]
struct Case {
    scenario: Scenario,
    load: f64,
    speed: f64,
    record: bool,
    /// The braking torque read as a machine brake's (`excitation.braking.reading`).
    machine_brake: bool,
}

pub(super) struct CaseResult {
    pub metrics: Metrics,
    pub rows: Vec<HistoryRow>,
}

fn run_case(base: &Params, c: &Case) -> Result<CaseResult, Error> {
    let mut p = with_scenario(base, Some(c.scenario));
    p.car.load = c.load;
    p.run.speed = c.speed;
    if c.machine_brake {
        p.excitation.braking.reading = BrakeReading::MachineBrake;
    }
    let prep = Prepared::new(&p)?;
    if c.record {
        // About 2000 rows per run are plenty for a plot.
        let every = (prep.grid.steps / 4000).max(1);
        let (metrics, rows) = prep.run_recorded(every);
        Ok(CaseResult { metrics, rows })
    } else {
        Ok(CaseResult {
            metrics: prep.run(),
            rows: Vec::new(),
        })
    }
}

/// The results every study reads.
pub(super) struct Runs {
    /// Eccentric at [`LOADS`], recorded.
    pub ecc: Vec<CaseResult>,
    /// Braking at [`LOADS`], recorded (the torque added to the motor's).
    pub brk: Vec<CaseResult>,
    /// The same with the torque read as a machine brake's (motor torque off), recorded.
    pub brk_machine: Vec<CaseResult>,
    /// Rail joints at 2 m/s no load, 6 m/s no load, 6 m/s full load, recorded.
    pub rail: Vec<CaseResult>,
    /// All excitations combined at each of `Plan::fig15_loads`.
    pub comb: Vec<CaseResult>,
    /// Eccentric at [`LOADS`] on the calibrated geometry.
    pub ecc_cal: Vec<Metrics>,
    pub calibration: Calibration,
    /// The same fit with the travel held where the motion profile reaches the rated speed.
    pub calibration_building: Calibration,
    /// The trip parameters (travel scenario, half load).
    pub trip: Params,
    pub travel: TravelResult,
    /// The same trip with half the band width (full mode only).
    pub travel_half: Option<TravelResult>,
}

impl Runs {
    pub fn compute(plan: &Plan) -> Result<Runs, Error> {
        let base = &plan.base;
        let speed = base.run.speed;
        let case = |scenario, load, speed, record| Case {
            scenario,
            load,
            speed,
            record,
            machine_brake: false,
        };
        let mut cases: Vec<Case> = Vec::new();
        cases.extend(LOADS.map(|l| case(Scenario::Eccentric, l, speed, true)));
        cases.extend(LOADS.map(|l| case(Scenario::Braking, l, speed, true)));
        cases.extend(LOADS.map(|l| Case {
            machine_brake: true,
            ..case(Scenario::Braking, l, speed, true)
        }));
        for (v, load) in [(2.0, 0.0), (6.0, 0.0), (6.0, 1.0)] {
            cases.push(case(Scenario::Rail, load, v, true));
        }
        for &load in &plan.fig15_loads {
            cases.push(case(Scenario::Combined, load, speed, false));
        }
        let mut trip = *base;
        Scenario::Travel.apply(&mut trip);
        trip.car.load = 0.5;
        let travel_opts = plan.travel;
        let building = plan.building_unknowns();
        let ((calibration, results), (travel, travel_half)) = rayon::join(
            || {
                rayon::join(
                    || {
                        rayon::join(
                            || {
                                calibrate_with(
                                    base,
                                    &plan.unknowns,
                                    &super::paper::ADAMS,
                                    &plan.calibration,
                                )
                            },
                            || {
                                calibrate_with(
                                    base,
                                    &building,
                                    &super::paper::ADAMS,
                                    &plan.calibration,
                                )
                            },
                        )
                    },
                    || {
                        cases
                            .par_iter()
                            .map(|c| run_case(base, c))
                            .collect::<Result<Vec<_>, Error>>()
                    },
                )
            },
            || {
                rayon::join(
                    || simulate_travel_with(&trip, &travel_opts),
                    || -> Result<Option<TravelResult>, Error> {
                        if plan.quick {
                            return Ok(None);
                        }
                        let half = TravelOptions {
                            dz: travel_opts.dz / 2.0,
                            ..travel_opts
                        };
                        simulate_travel_with(&trip, &half).map(Some)
                    },
                )
            },
        );
        let (calibration, calibration_building) = (calibration.0?, calibration.1?);
        let mut results = results?;
        let travel = travel?;
        let travel_half = travel_half?;
        let comb = results.split_off(12);
        let rail = results.split_off(9);
        let brk_machine = results.split_off(6);
        let brk = results.split_off(3);
        let ecc = results;
        // The eccentric loads again on the calibrated geometry.
        let ecc_cal: Vec<Metrics> = LOADS
            .par_iter()
            .map(|&load| {
                run_case(
                    &calibration.params,
                    &case(Scenario::Eccentric, load, speed, false),
                )
                .map(|r| r.metrics)
            })
            .collect::<Result<_, _>>()?;
        Ok(Runs {
            ecc,
            brk,
            brk_machine,
            rail,
            comb,
            ecc_cal,
            calibration,
            calibration_building,
            trip,
            travel,
            travel_half,
        })
    }
}

/// Shortest travel over which the jerk-limited profile of [`crate::travel::Profile`]
/// reaches speed `v` and stops again, m: v (v/a + a/j) when the acceleration limit is
/// reached (v >= a^2/j), else 2 v sqrt(v/j) (each half is point-symmetric about v/2).
pub(super) fn travel_for_speed(v: f64, a: f64, j: f64) -> f64 {
    if v * j >= a * a {
        v * (v / a + a / j)
    } else {
        2.0 * v * (v / j).sqrt()
    }
}

/// Highest speed that profile reaches over `travel` (the inverse of
/// [`travel_for_speed`]), m/s: the positive root of v^2 + (a^2/j) v - a H = 0 when the
/// acceleration limit is reached (H >= 2 a^3 / j^2), else (H sqrt(j) / 2)^(2/3).
pub(super) fn top_speed(travel: f64, a: f64, j: f64) -> f64 {
    let b = a * a / j;
    if travel >= travel_for_speed(b, a, j) {
        0.5 * (-b + (b * b + 4.0 * a * travel).sqrt())
    } else {
        (0.5 * travel * j.sqrt()).powf(2.0 / 3.0)
    }
}

/// The first `count` elastic frequencies, Hz.
pub(super) fn frequencies(p: &Params, count: usize) -> Result<Vec<f64>, Error> {
    let m = Model::new(p)?;
    Ok(modal::solve(&m, Solver::Jacobi)?
        .frequencies_hz()
        .into_iter()
        .take(count)
        .collect())
}

/// Static stress at the top of the car-side hoist rope (the largest on that side), MPa.
pub(super) fn static_hoist_car_top(p: &Params) -> Result<f64, Error> {
    let m = Model::new(p)?;
    Ok(m.static_stress(RopeSection::HoistCar)
        .segments
        .first()
        .map_or(f64::NAN, |s| s.0)
        * 1e-6)
}

/// (min, max, dynamic P-P) stress of one rope section, MPa.
pub(super) fn section(m: &Metrics, s: RopeSection) -> (f64, f64, f64) {
    m.sections
        .iter()
        .find(|x| x.section == s)
        .map_or((f64::NAN, f64::NAN, f64::NAN), |x| {
            (x.stress_min_mpa, x.stress_max_mpa, x.stress_dyn_pp_mpa)
        })
}
