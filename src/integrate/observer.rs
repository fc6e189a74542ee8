//! The seam between the integrator and whatever reads its outputs: the [`Observer`]
//! trait the step loop calls after every step (or chunk of steps), and the row types it
//! hands over ([`Rows`], [`SteadyOutputs`]). The metrics accumulator and the time-history
//! recorder implement it; the integrator knows nothing of them.

use crate::excitation::INPUTS;
use crate::reduced::complex_modes::C64;

/// The periodic steady state of the outputs at the start of a run: output k after step n
/// is Re(amp\[k\] rot^(n - first)), `first` the first step integrated.
#[derive(Debug, Clone, Copy)]
pub struct SteadyOutputs<'a> {
    /// e^{i Omega dt}: the eccentric phasor's turn per step.
    pub rot: C64,
    pub amp: &'a [C64],
}

/// The outputs of consecutive steps: row t is `y[t * stride..][..outputs]`.
#[derive(Debug, Clone, Copy)]
pub struct Rows<'a> {
    y: &'a [f64],
    stride: usize,
    outputs: usize,
}

impl<'a> Rows<'a> {
    /// `y` holds whole rows of `stride` (>= `outputs`) values.
    pub fn new(y: &'a [f64], stride: usize, outputs: usize) -> Rows<'a> {
        let stride = stride.max(outputs).max(1);
        Rows {
            y: &y[..y.len() / stride * stride],
            stride,
            outputs,
        }
    }

    pub fn len(&self) -> usize {
        self.y.len() / self.stride
    }

    pub fn is_empty(&self) -> bool {
        self.y.is_empty()
    }

    /// The rows from row `from` on.
    pub fn from(&self, from: usize) -> Rows<'a> {
        let at = (from * self.stride).min(self.y.len());
        Rows {
            y: &self.y[at..],
            ..*self
        }
    }

    /// Outputs per row.
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// The rows in order, `outputs` values each.
    pub fn iter(&self) -> impl Iterator<Item = &'a [f64]> + 'a {
        let outputs = self.outputs;
        self.y.chunks_exact(self.stride).map(move |r| &r[..outputs])
    }
}

/// Receives the outputs after every step.
pub trait Observer {
    /// Called once before the first step: steps `first..=last` follow. `steady` is `Some`
    /// when the run starts from the periodic steady state (a filter on the outputs can
    /// then start in its own steady state).
    fn begin(&mut self, _first: u64, _steady: Option<SteadyOutputs<'_>>) {}
    /// Whether `observe(step, ..)` reads every output; `false` lets the integrator skip
    /// all but the accelerations (the outputs before `OUT_STRESS`; the rest hold
    /// stale values) for the chunk of steps ending at `step`. Must be monotone in `step`.
    fn needs_all_outputs(&self, _step: u64) -> bool {
        true
    }
    /// Whether the observer ever reads the frame acceleration (`OUT_FRAME`); `false` lets
    /// the integrator skip it (it then holds a stale value): one output of the product
    /// fewer.
    fn needs_frame(&self) -> bool {
        true
    }
    /// Called before `observe(step, ..)`, once per input jump inside the step, in time
    /// order: the outputs jump by `dy` (the feedthrough D du; the modal part is
    /// continuous) at t1 - `after` dt, `after` in [0, 1]. The sample at t1 holds the
    /// value after every jump; this is what a filter or an integral over the outputs
    /// needs to place each jump at its true time instead of at a step boundary.
    fn jump(&mut self, _step: u64, _after: f64, _dy: &[f64]) {}
    /// `step` is 1-based: the state after it is at t = step * dt. `u` are the inputs at t.
    fn observe(&mut self, step: u64, t: f64, y: &[f64], u: &[f64; INPUTS]);
    /// The outputs of the steps `first..first + rows.len()` at once (row t after step
    /// first + t, `u[t]` the inputs then); jumps (see [`Observer::jump`]) come only
    /// before a chunk, never inside one. The default hands the rows to
    /// [`Observer::observe`] one by one; an observer that can work across steps (the
    /// metrics' stress envelope and rainflow test, channel by channel) overrides it.
    #[inline(always)]
    fn observe_chunk(&mut self, first: u64, dt: f64, rows: Rows<'_>, u: &[[f64; INPUTS]]) {
        for (t, (y, u)) in rows.iter().zip(u).enumerate() {
            let step = first + t as u64;
            self.observe(step, step as f64 * dt, y, u);
        }
    }
}
