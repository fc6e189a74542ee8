//! One run of one variant: parameters -> model -> modes -> reduced model -> time grid ->
//! packed layout -> RK4 with metrics (and optionally a time history). The sweeper and the
//! GPU path reuse [`Prepared`].

use serde::Serialize;

use crate::error::{Error, SimError};
use crate::excitation::{Scenario, INPUTS};
use crate::integrate::{self, Observer, Scratch};
use crate::metrics::fatigue::{CountedCycle, FatigueSpec};
use crate::metrics::signal::{WkFilter, WK_MIN_SAMPLE_RATE};
use crate::metrics::{Accumulator, Metrics, WindowSpec};
use crate::model::en81::RopeCode;
use crate::params::Params;
use crate::reduced::layout::{OUT_CABIN, OUT_FRAME, OUT_STRESS};
use crate::reduced::{Reduced, TimeGrid};

/// A variant ready to integrate.
#[derive(Debug, Clone)]
pub struct Prepared {
    pub params: Params,
    pub reduced: Reduced,
    pub grid: TimeGrid,
    pub packed: Vec<f64>,
}

impl Prepared {
    /// Builds everything a run needs. `params` must already carry the scenario's flags.
    pub fn new(params: &Params) -> Result<Prepared, Error> {
        // A failing model check names the key that caused it.
        let reduced = crate::diagnose::reduce(params)?;
        Prepared::from_reduced(params, reduced)
    }

    /// Reuses a reduced model built for the same [`model_key`]: only the excitation,
    /// breaking strength, time grid and packing are redone.
    pub fn from_reduced(params: &Params, mut reduced: Reduced) -> Result<Prepared, Error> {
        reduced.excitation = crate::excitation::Excitation::new(params);
        reduced.breaking_strength = params.hoist_rope.breaking_strength;
        if !reduced.excitation.any() {
            return Err(SimError::NoExcitation.into());
        }
        let grid = TimeGrid::choose(&reduced, &params.sim)?;
        // The Wk metrics are never silently unweighted: refuse a step the filter cannot
        // be designed for (the auto step, <= 1 ms, always can be).
        if WkFilter::new(grid.dt).is_none() {
            return Err(SimError::WkDt {
                dt: grid.dt,
                max_dt: 1.0 / WK_MIN_SAMPLE_RATE,
            }
            .into());
        }
        let packed = reduced.pack(&grid);
        if grid.steady && reduced.excitation.eccentric {
            let (s, o) = (reduced.slots(), reduced.outputs());
            let zero = crate::reduced::complex_modes::C64::new(0.0, 0.0);
            let (mut zre, mut zim, mut amp) = (vec![0.0; s], vec![0.0; s], vec![zero; o]);
            integrate::steady_state(&packed, grid.first_step, &mut zre, &mut zim, &mut amp)
                .ok_or(SimError::NoSteadyState)?;
        }
        Ok(Prepared {
            params: *params,
            reduced,
            grid,
            packed,
        })
    }

    /// What the metrics accumulator needs about this variant.
    pub fn window(&self) -> WindowSpec {
        let e = &self.reduced.excitation;
        // Steady: the eccentricity alone (a periodic response with nothing on top).
        let steady = e.eccentric && !e.braking && !e.rail;
        let g = &self.grid;
        // The window's samples span whole periods (to within half a step): its history
        // repeats exactly, so the rainflow residue may be closed as repeating.
        let span = g.steps.saturating_sub(g.window_start) as f64 * g.dt;
        let period = std::f64::consts::TAU / e.omega;
        let periods = (span / period).round();
        let repeats = steady && periods >= 1.0 && (span - periods * period).abs() <= 0.5 * g.dt;
        WindowSpec {
            dt: self.grid.dt,
            steps: self.grid.steps,
            window_start: self.grid.window_start,
            segments: self.reduced.segments,
            periodic: e.eccentric,
            onset: e.onset(),
            // The car rings freely from the end of the first pulse to the next joint.
            rail_period: (!e.braking && e.rail).then_some(e.period - e.pulse),
            breaking_strength: self.reduced.breaking_strength,
            fatigue: FatigueSpec::for_window(&self.params, steady, repeats),
            rope_code: RopeCode::new(&self.params),
        }
    }

    /// Resets the accumulator for this variant, static stresses included.
    fn start(&self, acc: &mut Accumulator) {
        acc.reset(self.window());
        acc.set_static_stress(&self.reduced.static_top);
    }

    /// Integrates with a caller-owned accumulator and scratch (the sweeper's inner loop).
    pub fn run_with(&self, acc: &mut Accumulator, scratch: &mut Scratch) -> Metrics {
        self.run_on(integrate::Kernel::best(), acc, scratch)
    }

    /// [`Prepared::run_with`] on a chosen kernel (tests compare the kernels).
    pub fn run_on(
        &self,
        kernel: integrate::Kernel,
        acc: &mut Accumulator,
        scratch: &mut Scratch,
    ) -> Metrics {
        self.run_in(kernel, integrate::Precision::F64, acc, scratch)
    }

    /// [`Prepared::run_on`] in a chosen lane scalar.
    pub fn run_in(
        &self,
        kernel: integrate::Kernel,
        precision: integrate::Precision,
        acc: &mut Accumulator,
        scratch: &mut Scratch,
    ) -> Metrics {
        self.start(acc);
        // The packing was produced by `Reduced::pack` just above, so it is well formed.
        let _ = integrate::run_precision(kernel, precision, &self.packed, scratch, acc);
        acc.finish(&self.reduced.static_top, &self.reduced.static_bottom)
    }

    /// The accumulator this variant's run starts from (window, static stresses set).
    pub fn accumulator(&self) -> Accumulator {
        let mut acc = Accumulator::new();
        self.start(&mut acc);
        acc
    }

    pub fn run(&self) -> Metrics {
        self.run_with(&mut Accumulator::new(), &mut Scratch::default())
    }
}

/// The parameters that shape the reduced model (matrices, modes, input directions, static
/// stresses): everything except speed, motion profile, excitation, timing, strength, the
/// fatigue curve and the code-check geometry.
/// Variants with equal keys share one modal decomposition.
pub fn model_key(p: &Params) -> Params {
    let d = Params::paper();
    let mut k = *p;
    k.run.speed = d.run.speed;
    k.run.accel = d.run.accel;
    k.run.jerk = d.run.jerk;
    k.run.start_height = d.run.start_height;
    k.run.end_height = d.run.end_height;
    k.excitation = d.excitation;
    k.sim.duration = d.sim.duration;
    k.sim.settle = d.sim.settle;
    k.sim.initial = d.sim.initial;
    k.sim.dt = d.sim.dt;
    k.sim.output_every = d.sim.output_every;
    k.hoist_rope.breaking_strength = d.hoist_rope.breaking_strength;
    // Fatigue and code-check inputs act after the run, not on the modes.
    k.comp_rope.breaking_strength = d.comp_rope.breaking_strength;
    k.hoist_rope.diameter = d.hoist_rope.diameter;
    k.hoist_rope.equivalent_pulleys = d.hoist_rope.equivalent_pulleys;
    k.fatigue = d.fatigue;
    k
}

/// Applies a scenario (if any) to a copy of the parameters.
pub fn with_scenario(params: &Params, scenario: Option<Scenario>) -> Params {
    let mut p = *params;
    if let Some(s) = scenario {
        s.apply(&mut p);
    }
    p
}

/// One row of a time history.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HistoryRow {
    pub t: f64,
    pub cabin_acc: f64,
    pub frame_acc: f64,
    /// Largest total stress of each section at this instant, MPa (loop order).
    pub stress_mpa: [f64; 4],
    /// The input signals at t (see `excitation::Input`).
    pub inputs: [f64; INPUTS],
}

/// Records every k-th integrated step while the metrics accumulate.
pub struct Recorder<'a> {
    pub acc: &'a mut Accumulator,
    pub every: u64,
    pub segments: usize,
    pub static_top: &'a [f64],
    pub rows: Vec<HistoryRow>,
    /// First step integrated (set by `begin`): rows are steps first - 1 + k every.
    pub first: u64,
}

impl Observer for Recorder<'_> {
    fn begin(&mut self, first: u64, steady: Option<integrate::SteadyOutputs<'_>>) {
        self.first = first.max(1);
        self.acc.begin(first, steady);
    }

    fn jump(&mut self, _step: u64, after: f64, dy: &[f64]) {
        self.acc.jump(after, dy);
    }

    fn observe(&mut self, step: u64, t: f64, y: &[f64], u: &[f64; INPUTS]) {
        self.acc.observe(step, y);
        if !(step + 1 - self.first).is_multiple_of(self.every) {
            return;
        }
        let n = self.segments;
        let mut stress = [f64::NEG_INFINITY; 4];
        for (si, s) in stress.iter_mut().enumerate() {
            for k in si * n..(si + 1) * n {
                *s = s.max((self.static_top[k] + y[OUT_STRESS + k]) * 1e-6);
            }
        }
        self.rows.push(HistoryRow {
            t,
            cabin_acc: y[OUT_CABIN],
            frame_acc: y[OUT_FRAME],
            stress_mpa: stress,
            inputs: *u,
        });
    }
}

impl Prepared {
    /// Integrates and records every `every`-th integrated step (for `--out FILE.csv`; from
    /// the window opening when the run starts steady).
    pub fn run_recorded(&self, every: u64) -> (Metrics, Vec<HistoryRow>) {
        let (m, rows, _) = self.run_inspected(Some(every), false);
        (m, rows)
    }

    /// Integrates and keeps every counted rainflow cycle (for `--cycles FILE.csv`).
    pub fn run_counted(&self) -> (Metrics, Vec<CountedCycle>) {
        let (m, _, cycles) = self.run_inspected(None, true);
        (m, cycles)
    }

    /// Integrates, recording every `every`-th step (if any) and the counted cycles (if
    /// asked), in one run.
    pub fn run_inspected(
        &self,
        every: Option<u64>,
        cycles: bool,
    ) -> (Metrics, Vec<HistoryRow>, Vec<CountedCycle>) {
        let mut acc = Accumulator::new();
        self.start(&mut acc);
        if cycles {
            acc.record_cycles();
        }
        // No rows at all when `every` is None: no step is a multiple of u64::MAX.
        let every = every.map_or(u64::MAX, |e| e.max(1));
        let mut rec = Recorder {
            acc: &mut acc,
            every,
            segments: self.reduced.segments,
            static_top: &self.reduced.static_top,
            rows: Vec::with_capacity((self.grid.integrated() / every.max(1)) as usize + 1),
            first: 1,
        };
        let _ = integrate::run(&self.packed, &mut Scratch::default(), &mut rec);
        let rows = std::mem::take(&mut rec.rows);
        let m = acc.finish(&self.reduced.static_top, &self.reduced.static_bottom);
        let counted = acc.take_cycles();
        (m, rows, counted)
    }
}

/// One trip of a sweep: the travel integrator with its default bands, no history.
pub fn run_trip(params: &Params) -> Result<Metrics, Error> {
    let opts = crate::travel::TravelOptions {
        record_every: u32::MAX,
        ..Default::default()
    };
    Ok(crate::travel::simulate_travel_with(params, &opts)?.metrics)
}

/// Convenience: simulate `params` under `scenario` (or its own `enabled` flags).
pub fn simulate(params: &Params, scenario: Option<Scenario>) -> Result<Metrics, Error> {
    Ok(Prepared::new(&with_scenario(params, scenario))?.run())
}

/// Writes counted rainflow cycles as CSV (atomically): section, segment, range and mean
/// (MPa), count (1 or 0.5) and the cycle's Miner damage (empty where undefined).
pub fn write_cycles(path: &std::path::Path, cycles: &[CountedCycle]) -> Result<(), Error> {
    let mut out = String::from("section,segment,range_mpa,mean_mpa,count,damage\n");
    for c in cycles {
        out.push_str(&format!(
            "{},{},{:e},{:e},{},{}\n",
            c.section.name(),
            c.segment,
            c.cycle.range * 1e-6,
            c.cycle.mean * 1e-6,
            c.cycle.count,
            c.damage.map_or(String::new(), |d| format!("{d:e}"))
        ));
    }
    crate::io::write_atomic(path, out.as_bytes())
}

/// Columns of a time history CSV ([`write_history`]).
pub const HISTORY_COLUMNS: usize = 3 + 4 + crate::excitation::INPUTS;

/// About how many bytes [`write_history`] writes for `p` recording every `every`-th step:
/// each cell a `{:e}` number of about 21 characters with its separator, the inputs the
/// scenario leaves off `0e0` (4).
pub fn history_bytes(p: &Prepared, every: u64) -> u64 {
    let off = crate::excitation::Excitation::new(&p.params)
        .active()
        .iter()
        .filter(|a| !**a)
        .count() as u64;
    let row = (HISTORY_COLUMNS as u64 - off) * 21 + off * 4;
    (p.grid.integrated() / every.max(1) + 1) * row
}

/// The columns of a time-history CSV: name, unit, meaning.
pub fn history_columns() -> Vec<(String, &'static str, String)> {
    use crate::model::dofs::RopeSection;
    let mut c = vec![
        ("t".to_string(), "s", "time".to_string()),
        (
            "cabin_acc".into(),
            "m/s^2",
            "cabin vertical vibration acceleration".into(),
        ),
        (
            "frame_acc".into(),
            "m/s^2",
            "car frame vertical vibration acceleration".into(),
        ),
    ];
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
    c.extend(
        [
            (
                "u_eccentric",
                "N",
                "generalised force of the sheave eccentricity (k2 u + c2 u')",
            ),
            ("u_braking", "N m", "braking torque of the machine brake"),
            (
                "u_rail_cabin",
                "N",
                "rail-irregularity force on the cabin (k3 u_r + c3 u_r')",
            ),
            (
                "u_rail_frame",
                "N",
                "rail-irregularity force on the car frame (k4 u_r + c4 u_r')",
            ),
        ]
        .map(|(n, u, m)| (n.to_string(), u, m.to_string())),
    );
    c
}

/// Writes a time history as CSV (atomically), and what its columns mean and their units
/// beside it ([`crate::io::columns::columns_path`]).
pub fn write_history(path: &std::path::Path, rows: &[HistoryRow]) -> Result<(), Error> {
    let columns = history_columns();
    let mut w = csv::Writer::from_writer(Vec::new());
    let header: Vec<&str> = columns.iter().map(|c| c.0.as_str()).collect();
    let csv_err = |e: csv::Error| {
        Error::io(
            format!("writing {}", path.display()),
            std::io::Error::other(e),
        )
    };
    w.write_record(&header).map_err(csv_err)?;
    for r in rows {
        let mut rec = vec![r.t, r.cabin_acc, r.frame_acc];
        rec.extend(r.stress_mpa);
        rec.extend(r.inputs);
        w.write_record(rec.iter().map(|x| format!("{x:e}")))
            .map_err(csv_err)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| Error::io("csv buffer", std::io::Error::other(e.to_string())))?;
    crate::io::write_atomic(path, &bytes)?;
    crate::io::columns::write_columns_beside(path, &columns).map(|_| ())
}
