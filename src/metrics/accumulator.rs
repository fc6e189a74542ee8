//! The metrics accumulator: running figures of one run's window, fed step by step or
//! chunk by chunk as the integrator's [`Observer`], finished into [`Metrics`]. Nothing of
//! the time history is kept but the decimated cabin record (spectrum) and, for transient
//! runs, the window's cabin acceleration (vibration duration).

use super::envelope::Envelope;
use super::fatigue;
use super::fold::{StressFold, WindowFigures};
use super::schema::Metrics;
use super::signal::{
    vibration_duration, Decimator, HalfCyclePp, Spectrum, WkFilter, PP_HYSTERESIS,
};
use crate::excitation::INPUTS;
use crate::integrate::observer::{Observer, Rows, SteadyOutputs};
use crate::model::en81::RopeCode;
use crate::reduced::layout::{OUT_CABIN, OUT_STRESS};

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
    /// The window's dynamic stress of every segment.
    dynamic: Envelope,
    /// Where the static stress moves during the run ([`Accumulator::follow_static_stress`]):
    /// the window's total stress of every segment, and the static stress now.
    moving: Option<MovingStatic>,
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

/// The static stress of a run where it moves (see [`Accumulator::follow_static_stress`])
/// and the window's total stress envelope under it.
#[derive(Debug, Clone)]
struct MovingStatic {
    total: Envelope,
    top: Vec<f64>,
    bottom: Vec<f64>,
}

impl Default for Accumulator {
    fn default() -> Self {
        Accumulator::new()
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
            dynamic: Envelope::default(),
            moving: None,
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
        self.dynamic.reset(4 * spec.segments);
        self.moving = None;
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
    /// Pa (zero after `reset`). The stress figures add the static stress that `finish`
    /// is given.
    pub fn set_static_stress(&mut self, static_top: &[f64]) {
        self.fatigue.set_static(static_top);
    }

    /// The static stress of each segment now, Pa, where it moves during the run (a trip:
    /// it follows the car, band by band): from here on the fatigue counter adds
    /// `static_top`, and every window sample widens an envelope of the total stress
    /// (`static_top` + dynamic for the maximum, `static_bottom` + dynamic for the
    /// minimum), which `finish` folds instead of its static stresses plus the dynamic
    /// extremes. Called before the steps it applies to; `reset` ends it.
    pub fn follow_static_stress(&mut self, static_top: &[f64], static_bottom: &[f64]) {
        self.fatigue.set_static(static_top);
        let segments = self.dynamic.segments();
        let m = self.moving.get_or_insert_with(|| {
            let mut total = Envelope::default();
            total.reset(segments);
            MovingStatic {
                total,
                top: Vec::new(),
                bottom: Vec::new(),
            }
        });
        m.top.clear();
        m.top.extend_from_slice(static_top);
        m.bottom.clear();
        m.bottom.extend_from_slice(static_bottom);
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
            let stresses = &y[OUT_STRESS..OUT_STRESS + self.dynamic.segments()];
            self.dynamic.widen(stresses);
            if let Some(m) = &mut self.moving {
                m.total.widen_total(stresses, &m.top, &m.bottom);
            }
            self.fatigue.observe(stresses);
        }
    }

    /// [`Accumulator::observe`] of the steps `first..first + rows.len()`, the same result
    /// (the same operations on each value, in the same order), pass by pass over the
    /// chunk: the cabin acceleration through the Wk filter (skewed across its sections,
    /// see [`WkFilter::run`]), the window's cabin figures with their running values in
    /// locals, then the stresses of the steps inside the window four segments at a time
    /// across the steps (their state stays in registers), so no running value is stored
    /// and reloaded in every step's chain, as it is step by step.
    ///
    /// Out of line, once per chunk, and built for AVX2 where the CPU has it (the passes
    /// are the same operations either way: no fused multiply-adds): inlined into the
    /// integrator's step loop, its passes would compete with the whole step for registers.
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
                let (max, min) = self.dynamic.extremes_mut();
                if !self
                    .fatigue
                    .observe_rows_with_extremes(rows, from, OUT_STRESS, max, min)
                {
                    self.dynamic.widen_rows(rows, from);
                    self.fatigue.observe_rows(rows, from, OUT_STRESS);
                }
                if let Some(m) = &mut self.moving {
                    let n = self.dynamic.segments();
                    for y in rows.from(from).iter() {
                        let stresses = &y[OUT_STRESS..OUT_STRESS + n];
                        m.total.widen_total(stresses, &m.top, &m.bottom);
                    }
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

    /// Final metrics; `static_top` / `static_bottom` are the segments' static stresses, Pa
    /// (unused where the static stress moved: see [`Accumulator::follow_static_stress`]).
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
        let wk_pp = self.wk.is_some().then_some((pp.max_pp, pp.a95_pp));
        let dynamic = |k: usize| self.dynamic.get(k);
        let stress = match &self.moving {
            Some(m) => {
                let segment = |k: usize| {
                    let ((tmax, tmin), (dmax, dmin)) = (m.total.get(k), dynamic(k));
                    (tmax, tmin, dmax - dmin)
                };
                StressFold::from_segments(spec.segments, segment, spec.breaking_strength)
            }
            None => StressFold::new(
                spec.segments,
                static_top,
                static_bottom,
                dynamic,
                spec.breaking_strength,
            ),
        };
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
        Metrics::from_window(WindowFigures {
            acc_max: self.acc_max,
            acc_min: self.acc_min,
            acc_sq: self.acc_sq,
            count: self.count,
            wk_pp,
            dominant_freq_hz,
            vib_duration_s,
            stress,
            // The window holds `count` samples, one per step of dt.
            fatigue: self.fatigue.finish(self.count as f64 * spec.dt),
            rope_code: spec.rope_code,
            dt: spec.dt,
            steps: spec.steps.saturating_sub(self.first - 1),
        })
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
    use crate::params::Params;

    const SEGMENTS: usize = 2;
    const OUTPUTS: usize = OUT_STRESS + 4 * SEGMENTS;
    const STEPS: usize = 200;

    fn spec() -> WindowSpec {
        let p = Params::paper();
        WindowSpec {
            dt: 1e-3,
            steps: STEPS as u64,
            window_start: 20,
            segments: SEGMENTS,
            periodic: true,
            onset: 0.0,
            rail_period: None,
            breaking_strength: p.hoist_rope.breaking_strength,
            fatigue: fatigue::FatigueSpec::new(&p, false),
            rope_code: RopeCode::new(&p),
        }
    }

    /// Outputs of `STEPS` steps: a cabin acceleration and dynamic stresses of a few MPa.
    fn outputs() -> Vec<f64> {
        (0..STEPS * OUTPUTS)
            .map(|i| {
                let (t, k) = ((i / OUTPUTS) as f64, (i % OUTPUTS) as f64);
                let x = (0.05 * t * (1.0 + 0.3 * k)).sin() + 0.2 * (0.31 * t + k).cos();
                if (k as usize) < OUT_STRESS {
                    x
                } else {
                    2e6 * x
                }
            })
            .collect()
    }

    /// The static stress of band `b` (a trip's moves with the car).
    fn statics(b: usize) -> (Vec<f64>, Vec<f64>) {
        let top: Vec<f64> = (0..4 * SEGMENTS)
            .map(|k| 3e8 + 1e6 * k as f64 - 2e5 * b as f64)
            .collect();
        let bottom = top.iter().map(|t| t - 4e5).collect();
        (top, bottom)
    }

    #[test]
    fn a_static_stress_that_does_not_move_folds_as_a_fixed_one() {
        let (y, (top, bottom)) = (outputs(), statics(0));
        let mut fixed = Accumulator::new();
        fixed.reset(spec());
        fixed.set_static_stress(&top);
        let mut moving = Accumulator::new();
        moving.reset(spec());
        for (t, row) in y.chunks_exact(OUTPUTS).enumerate() {
            fixed.observe(t as u64 + 1, row);
            moving.follow_static_stress(&top, &bottom);
            moving.observe(t as u64 + 1, row);
        }
        // Rounding is monotone, so max(top + d) is top + max(d) exactly.
        let (a, b) = (fixed.finish(&top, &bottom), moving.finish(&[], &[]));
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
    }

    #[test]
    fn a_moving_static_stress_folds_the_same_by_steps_and_by_chunks() {
        let (y, band) = (outputs(), 50);
        let (mut steps, mut chunks) = (Accumulator::new(), Accumulator::new());
        steps.reset(spec());
        chunks.reset(spec());
        for (b, part) in y.chunks(band * OUTPUTS).enumerate() {
            let (top, bottom) = statics(b);
            for (t, row) in part.chunks_exact(OUTPUTS).enumerate() {
                steps.follow_static_stress(&top, &bottom);
                steps.observe((b * band + t) as u64 + 1, row);
            }
            chunks.follow_static_stress(&top, &bottom);
            let rows = Rows::new(part, OUTPUTS, OUTPUTS);
            chunks.observe_chunk((b * band) as u64 + 1, rows);
        }
        let (a, b) = (steps.finish(&[], &[]), chunks.finish(&[], &[]));
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
        // The band's static stress moved the maximum: not the first band's plus the
        // dynamic maximum.
        let (top0, bottom0) = statics(0);
        let mut fixed = Accumulator::new();
        fixed.reset(spec());
        for (t, row) in y.chunks_exact(OUTPUTS).enumerate() {
            fixed.observe(t as u64 + 1, row);
        }
        let c = fixed.finish(&top0, &bottom0);
        assert!(a.stress_max_mpa < c.stress_max_mpa, "{a:?} {c:?}");
        assert!(a.stress_min_mpa < c.stress_min_mpa, "{a:?} {c:?}");
        assert_eq!(a.stress_dyn_pp_mpa, c.stress_dyn_pp_mpa);
    }
}
