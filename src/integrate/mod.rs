//! The fixed-step RK4 integrator over one packed reduced model (layout in
//! `reduced::layout`). Each step is O(slots) for the state and O(slots x outputs) for the
//! outputs; nothing is allocated per step and the outputs go to an [`Observer`]
//! (the metrics accumulator, optionally a time-history recorder), step by step in order.
//! The outputs of a chunk of steps are computed together by one register-blocked product
//! over output rows repacked per variant into the worker's [`Scratch`] (real slots give
//! one row, complex slots two), with fused multiply-add where the CPU has it ([`Kernel`]).
//!
//! Two pieces sit beside the step loop: the initial state ([`steady_state`]: the exact
//! periodic steady state of the RK4 recursion under the eccentric input, or rest), and
//! the jump step ([`take_jumps`]: an input jump inside a step is integrated exactly,
//! the continuous rest of the input by RK4).

use crate::excitation::{Excitation, Jumps, INPUTS};
use crate::reduced::complex_modes::C64;
use crate::reduced::layout::{h, Layout, Weight, OUTPUT_BLOCK};

/// The periodic steady state of the outputs at the start of a run: output k after step n
/// is Re(amp\[k\] rot^(n - first)), `first` the first step integrated.
#[derive(Debug, Clone, Copy)]
pub struct SteadyOutputs<'a> {
    /// e^{i Omega dt}: the eccentric phasor's turn per step.
    pub rot: C64,
    pub amp: &'a [C64],
}

/// Receives the outputs after every step.
pub trait Observer {
    /// Called once before the first step: steps `first..=last` follow. `steady` is `Some`
    /// when the run starts from the periodic steady state (a filter on the outputs can
    /// then start in its own steady state).
    fn begin(&mut self, _first: u64, _steady: Option<SteadyOutputs<'_>>) {}
    /// Whether `observe(step, ..)` reads every output; `false` lets the integrator skip
    /// all but the first [`OUTPUT_BLOCK`] outputs (the accelerations; the rest hold
    /// stale values) for the chunk of steps ending at `step`. Must be monotone in `step`.
    fn needs_all_outputs(&self, _step: u64) -> bool {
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
}

impl Observer for crate::metrics::Accumulator {
    fn begin(&mut self, first: u64, steady: Option<SteadyOutputs<'_>>) {
        crate::metrics::Accumulator::begin(self, first, steady);
    }

    fn jump(&mut self, _step: u64, after: f64, dy: &[f64]) {
        crate::metrics::Accumulator::jump(self, after, dy);
    }

    fn needs_all_outputs(&self, step: u64) -> bool {
        crate::metrics::Accumulator::needs_stresses(self, step)
    }

    #[inline(always)]
    fn observe(&mut self, step: u64, _t: f64, y: &[f64], _u: &[f64; INPUTS]) {
        crate::metrics::Accumulator::observe(self, step, y);
    }
}

/// Per-worker buffers, reused across variants.
#[derive(Debug, Default, Clone)]
pub struct Scratch {
    zre: Vec<f64>,
    zim: Vec<f64>,
    /// Outputs of one chunk of steps, [step][cz stride].
    y: Vec<f64>,
    /// Output rows repacked for the chunked product (see `pack_rows`).
    w: Vec<f64>,
    /// States of one chunk of steps (see `chunk_outputs`).
    x: Vec<f64>,
    /// Inputs of one chunk of steps.
    u: Vec<[f64; INPUTS]>,
    /// Slots with a complex eigenvalue (their imaginary parts are output rows).
    im_slots: Vec<usize>,
    /// Steady-state output amplitudes (see [`SteadyOutputs`]).
    amp: Vec<C64>,
    /// Output jump of one input jump (see [`Observer::jump`]).
    dy: Vec<f64>,
    /// Start from the state already in `zre`/`zim` instead of rest (tests, free vibration).
    keep_state: bool,
}

impl Scratch {
    /// The complex modal state (re, im) after the last run.
    pub fn state(&self) -> (&[f64], &[f64]) {
        (&self.zre, &self.zim)
    }

    /// Sets an initial modal state for the next run (instead of rest).
    pub fn set_initial_state(&mut self, zre: &[f64], zim: &[f64]) {
        self.zre = zre.to_vec();
        self.zim = zim.to_vec();
        self.keep_state = true;
    }
}

impl Excitation {
    /// Reads the excitation constants back from a packed header.
    pub fn from_header(d: &[f64]) -> Excitation {
        Excitation {
            eccentric: d[h::ECC_ON] != 0.0,
            ecc_k: d[h::ECC_K],
            ecc_c: d[h::ECC_C],
            omega: d[h::OMEGA],
            phase: d[h::PHASE],
            phase_t0: d[h::ECC_T0],
            braking: d[h::BRK_ON] != 0.0,
            torque_max: d[h::TORQUE],
            brake_start: d[h::BRK_START],
            rise: d[h::RISE],
            hold_end: d[h::HOLD],
            end: d[h::END],
            decay: d[h::DECAY],
            rail: d[h::RAIL_ON] != 0.0,
            step: d[h::STEP],
            rail_start: d[h::RAIL_START],
            period: d[h::PERIOD],
            pulse: d[h::PULSE],
            rectangular: d[h::RECT] != 0.0,
            k3: d[h::K3],
            c3: d[h::C3],
            k4: d[h::K4],
            c4: d[h::C4],
        }
    }
}

/// Why a packed buffer cannot be run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BadPacking;

/// Which arithmetic the step loop uses: `Fma` fuses every a * b + c (one rounding) and
/// needs AVX2 + FMA; `Portable` is plain multiply and add, compiled for the baseline
/// target. Both run the same loop; they agree to round-off (a test holds them to 1e-12).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    Portable,
    Fma,
}

impl Kernel {
    /// The fastest kernel this CPU runs.
    pub fn best() -> Kernel {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                return Kernel::Fma;
            }
        }
        Kernel::Portable
    }

    /// Whether this CPU can run the kernel.
    pub fn available(self) -> bool {
        self == Kernel::Portable || Kernel::best() == Kernel::Fma
    }
}

/// Integrates one packed variant from its initial state (rest, or the periodic steady
/// state: header STEADY / FIRST_STEP), calling `obs` after every step.
pub fn run<O: Observer>(
    packed: &[f64],
    scratch: &mut Scratch,
    obs: &mut O,
) -> Result<(), BadPacking> {
    run_kernel(Kernel::best(), packed, scratch, obs)
}

/// [`run`] on a chosen kernel; a kernel this CPU lacks runs the portable one.
pub fn run_kernel<O: Observer>(
    kernel: Kernel,
    packed: &[f64],
    scratch: &mut Scratch,
    obs: &mut O,
) -> Result<(), BadPacking> {
    let layout = Layout::from_header(packed).ok_or(BadPacking)?;
    #[cfg(target_arch = "x86_64")]
    {
        if kernel == Kernel::Fma && kernel.available() {
            // SAFETY: the CPU supports the features the function was compiled for.
            unsafe { run_fma(packed, layout, scratch, obs) };
            return Ok(());
        }
    }
    let _ = kernel;
    run_body::<Plain, O>(packed, layout, scratch, obs);
    Ok(())
}

/// The loop compiled with AVX2 + FMA (4-wide lanes, fused multiply-add). AVX-512 is not
/// enabled: an AVX-512 build measured 1.7x slower on a Zen 4 test machine.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_fma<O: Observer>(packed: &[f64], layout: Layout, scratch: &mut Scratch, obs: &mut O) {
    run_body::<Fused, O>(packed, layout, scratch, obs)
}

/// a * b + c, fused or not: the one place the two kernels differ.
trait Madd {
    fn madd(a: f64, b: f64, c: f64) -> f64;
}

/// One rounding (`mul_add` becomes one vfmadd inside `run_fma`; outside a function
/// compiled with FMA it would be a slow library call, so only `run_fma` uses it).
struct Fused;

impl Madd for Fused {
    #[inline(always)]
    fn madd(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
}

struct Plain;

impl Madd for Plain {
    #[inline(always)]
    fn madd(a: f64, b: f64, c: f64) -> f64 {
        a * b + c
    }
}

/// Rotates (cos, sin) of the eccentric phase by fixed angles: two sin/cos per step would
/// cost more than the whole state update.
#[derive(Clone, Copy)]
struct Phasor {
    c: f64,
    s: f64,
}

impl Phasor {
    fn at(angle: f64) -> Phasor {
        Phasor {
            c: angle.cos(),
            s: angle.sin(),
        }
    }

    #[inline(always)]
    fn rotate(self, by: Phasor) -> Phasor {
        Phasor {
            c: self.c * by.c - self.s * by.s,
            s: self.s * by.c + self.c * by.s,
        }
    }
}

/// The exact periodic steady state of the RK4 recursion z+ = P z + A0 u0 + Ah uh + A1 u1
/// of every slot under the eccentric input u = Re(W(t)), W = (k2 e + i c2 e Omega)
/// e^{i theta(t)}, at step `n` (t = n dt). With q = e^{i Omega dt / 2} the recursion maps
/// z = alpha W + beta conj(W) onto itself when
///
/// alpha = (A0 + Ah q + A1 q^2) / (2 (q^2 - P)),  beta = (A0 + Ah / q + A1 / q^2) / (2 (q^-2 - P)),
///
/// (both the e^{+i Omega t} and the e^{-i Omega t} part of the real input), so a run started
/// there is periodic from its first step: this is the discrete, not the continuous, steady
/// state. Writes z into `zre` / `zim` (slots long) and the outputs' complex amplitudes at
/// step n + 1 into `amp` (outputs long; see [`SteadyOutputs`]); returns e^{i Omega dt}.
/// All zero when the eccentricity is off. `None` for a malformed packing or when a mode
/// resonates exactly (q^2 = P), where no steady state exists.
pub fn steady_state(
    d: &[f64],
    n: u64,
    zre: &mut [f64],
    zim: &mut [f64],
    amp: &mut [C64],
) -> Option<C64> {
    let l = Layout::from_header(d)?;
    let (s, o) = (l.slots, l.outputs);
    if zre.len() < s || zim.len() < s || amp.len() < o {
        return None;
    }
    let exc = Excitation::from_header(d);
    let dt = d[h::DT];
    zre[..s].fill(0.0);
    zim[..s].fill(0.0);
    amp[..o].fill(C64::new(0.0, 0.0));
    if !exc.eccentric {
        return Some(C64::new(1.0, 0.0));
    }
    let q = C64::from_polar(1.0, 0.5 * exc.omega * dt);
    let (q2, qi, qi2) = (q * q, q.conj(), (q * q).conj());
    let w =
        C64::new(exc.ecc_k, exc.ecc_c) * C64::from_polar(1.0, exc.eccentric_angle(n as f64 * dt));
    let w_next = w * q2;
    let weight =
        |which: Weight, j: usize| C64::new(d[l.a(which, 0, false) + j], d[l.a(which, 0, true) + j]);
    let stride = l.cz_stride();
    for k in 0..o {
        amp[k] = C64::new(d[l.d() + k], 0.0);
    }
    for j in 0..s {
        let p = C64::new(d[l.p_re() + j], d[l.p_im() + j]);
        let (a0, ah, a1) = (
            weight(Weight::Start, j),
            weight(Weight::Half, j),
            weight(Weight::End, j),
        );
        let alpha = (a0 + ah * q + a1 * q2) / ((q2 - p) * 2.0);
        let beta = (a0 + ah * qi + a1 * qi2) / ((qi2 - p) * 2.0);
        // Only a resonance (q^2 = P) has no steady state; a non-finite input amplitude
        // gives a non-finite state, which the run carries into non-finite metrics that
        // `diagnose::check_finite` reports with the input behind them.
        if !(alpha.re.is_finite()
            && alpha.im.is_finite()
            && beta.re.is_finite()
            && beta.im.is_finite())
        {
            return None;
        }
        let z = alpha * w + beta * w.conj();
        zre[j] = z.re;
        zim[j] = z.im;
        // Re(cz (alpha W + beta conj W)) = Re((cz alpha + conj(cz beta)) W).
        for k in 0..o {
            let cz = C64::new(d[l.cz_re() + j * stride + k], d[l.cz_im() + j * stride + k]);
            amp[k] += cz * alpha + (cz * beta).conj();
        }
    }
    for a in &mut amp[..o] {
        *a *= w_next;
    }
    Some(q2)
}

/// (e^{x} - 1) without cancellation for small |x|.
fn expm1(x: C64) -> C64 {
    let (sin, cos) = x.im.sin_cos();
    let half = (0.5 * x.im).sin();
    C64::new(x.re.exp_m1() * cos - 2.0 * half * half, x.re.exp() * sin)
}

/// Takes every input jump in (t1 - dt, t1] (see `excitation::Jumps`): the forced response
/// of a step du at time ta is exact, b du (e^{lambda (t1 - ta)} - 1) / lambda per slot, with
/// b = (6 / dt) A1 the slot's input coefficient. The step's RK4 update has already used the
/// input continued across the jump, so the two add up to the response to the actual input.
/// Tells `obs` where the outputs jump (see [`Observer::jump`]). Rare (two steps per joint,
/// one per braking event), so the exp per slot is affordable.
#[cold]
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn take_jumps<O: Observer>(
    d: &[f64],
    l: Layout,
    exc: &Excitation,
    jumps: &mut Jumps,
    (step, t1, dt): (u64, f64, f64),
    zre: &mut [f64],
    zim: &mut [f64],
    dy: &mut [f64],
    obs: &mut O,
) {
    let (s, o) = (l.slots, l.outputs);
    while jumps.next_time() <= t1 {
        let jump = jumps.take(exc);
        let tau = (t1 - jump.t).clamp(0.0, dt);
        dy.fill(0.0);
        for (i, &du) in jump.du.iter().enumerate() {
            if du != 0.0 {
                let di = &d[l.d() + i * o..l.d() + (i + 1) * o];
                for (y, &dk) in dy.iter_mut().zip(di) {
                    *y += dk * du;
                }
            }
        }
        obs.jump(step, tau / dt, dy);
        for j in 0..s {
            let lam = C64::new(d[l.lam_re() + j], d[l.lam_im() + j]);
            let phi = if lam.norm() == 0.0 {
                C64::new(tau, 0.0)
            } else {
                expm1(lam * tau) / lam
            };
            for (i, &du) in jump.du.iter().enumerate() {
                if du == 0.0 {
                    continue;
                }
                let a1 = C64::new(
                    d[l.a(Weight::End, i, false) + j],
                    d[l.a(Weight::End, i, true) + j],
                );
                let dz = a1 * (6.0 / dt) * du * phi;
                zre[j] += dz.re;
                zim[j] += dz.im;
            }
        }
    }
}

/// Puts the initial state at step `first` into `scratch` and tells `obs`: the state set by
/// [`Scratch::set_initial_state`], else the periodic steady state (header STEADY), else
/// rest.
fn start<O: Observer>(d: &[f64], first: u64, slots: usize, scratch: &mut Scratch, obs: &mut O) {
    if std::mem::take(&mut scratch.keep_state) {
        scratch.zre.resize(slots, 0.0);
        scratch.zim.resize(slots, 0.0);
        obs.begin(first + 1, None);
        return;
    }
    scratch.zre.clear();
    scratch.zim.clear();
    scratch.zre.resize(slots, 0.0);
    scratch.zim.resize(slots, 0.0);
    let rot = if d[h::STEADY] != 0.0 {
        steady_state(
            d,
            first,
            &mut scratch.zre,
            &mut scratch.zim,
            &mut scratch.amp,
        )
    } else {
        None
    };
    match rot {
        Some(rot) => {
            let steady = SteadyOutputs {
                rot,
                amp: &scratch.amp,
            };
            obs.begin(first + 1, Some(steady));
        }
        None => {
            // Rest (or no steady state: `Prepared` refuses that before a run).
            scratch.zre.fill(0.0);
            scratch.zim.fill(0.0);
            obs.begin(first + 1, None);
        }
    }
}

/// Steps whose outputs are computed together: the state recursion fills a chunk, then
/// one small matrix product gives all its outputs (each row of the output matrix is then
/// loaded once per [`STEP_BLOCK`] steps instead of once per step).
const CHUNK: usize = 48;
/// Steps of one register block of the output product (times [`OUTPUT_BLOCK`] outputs:
/// 6 x 8 accumulators, twelve 4-wide registers).
const STEP_BLOCK: usize = 6;
const _: () = assert!(CHUNK.is_multiple_of(STEP_BLOCK));

/// Repacks the variant's output rows for the chunked product (per worker, reused): rows
/// are the slots' real parts, then the imaginary parts of the complex slots only (a real
/// eigenvalue's state stays real: its P, lambda and input weights have zero imaginary
/// parts), y = sum_rows w_row x_row, with x = (Re z, Im z of complex slots) and
/// w = (cz_re, -cz_im). Stored block by block of [`OUTPUT_BLOCK`] outputs:
/// `w[(b * rows + row) * OUTPUT_BLOCK + k]`. Returns the row count.
fn pack_rows(d: &[f64], l: Layout, scratch: &mut Scratch) -> usize {
    let (s, stride) = (l.slots, l.cz_stride());
    scratch.im_slots.clear();
    scratch
        .im_slots
        .extend((0..s).filter(|&j| d[l.lam_im() + j] != 0.0 || d[l.p_im() + j] != 0.0));
    let rows = s + scratch.im_slots.len();
    let blocks = stride / OUTPUT_BLOCK;
    scratch.w.clear();
    scratch.w.resize(blocks * rows * OUTPUT_BLOCK, 0.0);
    for b in 0..blocks {
        let k0 = b * OUTPUT_BLOCK;
        let wb = &mut scratch.w[b * rows * OUTPUT_BLOCK..(b + 1) * rows * OUTPUT_BLOCK];
        for (row, dst) in wb.chunks_exact_mut(OUTPUT_BLOCK).enumerate() {
            let (src, sign) = match row.checked_sub(s) {
                None => (l.cz_re() + row * stride + k0, 1.0),
                Some(c) => (l.cz_im() + scratch.im_slots[c] * stride + k0, -1.0),
            };
            for (w, &c) in dst.iter_mut().zip(&d[src..src + OUTPUT_BLOCK]) {
                *w = sign * c;
            }
        }
    }
    rows
}

/// Outputs of `tblocks` step blocks for output blocks `0..blocks`: `y[t * stride + k]` for
/// step t of the chunk. `x[(tb * rows + row) * STEP_BLOCK + t]` is the state of row `row`
/// at step `tb * STEP_BLOCK + t`. The accumulators of one step block and one output block
/// stay in registers while the rows stream past.
#[inline(always)]
fn chunk_outputs<A: Madd>(
    w: &[f64],
    x: &[f64],
    rows: usize,
    (blocks, tblocks, stride): (usize, usize, usize),
    y: &mut [f64],
) {
    let (w, _) = w.as_chunks::<OUTPUT_BLOCK>();
    let (x, _) = x.as_chunks::<STEP_BLOCK>();
    for b in 0..blocks {
        let wb = &w[b * rows..(b + 1) * rows];
        for tb in 0..tblocks {
            let xb = &x[tb * rows..(tb + 1) * rows];
            let mut acc = [[0.0; OUTPUT_BLOCK]; STEP_BLOCK];
            for (wr, xr) in wb.iter().zip(xb) {
                for t in 0..STEP_BLOCK {
                    for k in 0..OUTPUT_BLOCK {
                        acc[t][k] = A::madd(wr[k], xr[t], acc[t][k]);
                    }
                }
            }
            for (t, a) in acc.iter().enumerate() {
                let at = (tb * STEP_BLOCK + t) * stride + b * OUTPUT_BLOCK;
                y[at..at + OUTPUT_BLOCK].copy_from_slice(a);
            }
        }
    }
}

/// What turns a chunk of buffered states into outputs for the observer. A method, not a
/// closure: a closure would not inherit `run_fma`'s target features (its `mul_add`
/// would become a library call).
struct Chunk<'a> {
    w: &'a [f64],
    rows: usize,
    stride: usize,
    outputs: usize,
    dt: f64,
    active: [bool; INPUTS],
    /// Feedthrough, [input][output].
    d: &'a [f64],
}

impl Chunk<'_> {
    /// The outputs of the `n` buffered steps ending at `last`, handed to `obs` in order.
    /// Before the observer needs them (an accumulator before the window) only the first
    /// output block (the accelerations) is computed.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn flush<A: Madd, O: Observer>(
        &self,
        n: usize,
        last: u64,
        x: &[f64],
        uc: &[[f64; INPUTS]],
        yc: &mut [f64],
        obs: &mut O,
    ) {
        if n == 0 {
            return;
        }
        let (stride, o) = (self.stride, self.outputs);
        let blocks = if obs.needs_all_outputs(last) {
            stride / OUTPUT_BLOCK
        } else {
            1
        };
        let tblocks = n.div_ceil(STEP_BLOCK);
        chunk_outputs::<A>(self.w, x, self.rows, (blocks, tblocks, stride), yc);
        for t in 0..n {
            let y = &mut yc[t * stride..t * stride + o];
            let u = &uc[t];
            for (i, &ui) in u.iter().enumerate() {
                if self.active[i] {
                    for (yk, &dk) in y.iter_mut().zip(&self.d[i * o..(i + 1) * o]) {
                        *yk = A::madd(dk, ui, *yk);
                    }
                }
            }
            let step = last + 1 - (n - t) as u64;
            obs.observe(step, step as f64 * self.dt, y, u);
        }
    }
}

#[inline(always)]
fn run_body<A: Madd, O: Observer>(d: &[f64], l: Layout, scratch: &mut Scratch, obs: &mut O) {
    let (s, o) = (l.slots, l.outputs);
    let stride = l.cz_stride();
    let dt = d[h::DT];
    let steps = d[h::STEPS] as u64;
    let first = (d[h::FIRST_STEP] as u64).min(steps);
    let exc = Excitation::from_header(d);
    scratch.amp.clear();
    scratch.amp.resize(o, C64::new(0.0, 0.0));
    scratch.dy.clear();
    scratch.dy.resize(o, 0.0);
    let rows = pack_rows(d, l, scratch);
    scratch.x.clear();
    scratch.x.resize(CHUNK * rows, 0.0);
    scratch.y.clear();
    scratch.y.resize(CHUNK * stride, 0.0);
    scratch.u.clear();
    scratch.u.resize(CHUNK, [0.0; INPUTS]);
    start(d, first, s, scratch, obs);
    let zre = &mut scratch.zre[..s];
    let zim = &mut scratch.zim[..s];
    let (w, x, yc, uc) = (
        &scratch.w[..],
        &mut scratch.x[..],
        &mut scratch.y[..],
        &mut scratch.u[..],
    );
    let im_slots = &scratch.im_slots[..];
    let dy = &mut scratch.dy[..o];
    let pre = &d[l.p_re()..l.p_re() + s];
    let pim = &d[l.p_im()..l.p_im() + s];
    let active = exc.active();
    let a = |w: Weight, i: usize, im: bool| &d[l.a(w, i, im)..l.a(w, i, im) + s];
    let chunk = Chunk {
        w,
        rows,
        stride,
        outputs: o,
        dt,
        active,
        d: &d[l.d()..l.d() + INPUTS * o],
    };

    // Eccentric phase at t, and its rotations by dt/2.
    let half = Phasor::at(0.5 * exc.omega * dt);
    let t_start = first as f64 * dt;
    let mut ph = Phasor::at(exc.eccentric_angle(t_start));
    let ecc = |p: Phasor| exc.ecc_k * p.c - exc.ecc_c * p.s;
    // Every jump at or before the start is already in the levels; later ones are taken
    // exactly in the step that contains them.
    let mut jumps = Jumps::new(&exc, t_start);
    let signals = |t: f64, p: Phasor, j: &Jumps| {
        let mut u = exc.signals_between_jumps(t, j);
        if exc.eccentric {
            u[0] = ecc(p);
        }
        u
    };
    let mut u0 = signals(t_start, ph, &jumps);
    let mut n = 0;
    for step in first + 1..=steps {
        let t0 = (step - 1) as f64 * dt;
        let ph_h = ph.rotate(half);
        let mut ph_1 = ph_h.rotate(half);
        // Re-anchor the rotated phasor now and then so round-off cannot drift its length.
        if step % 4096 == 0 {
            ph_1 = Phasor::at(exc.eccentric_angle(step as f64 * dt));
        }
        let t1 = step as f64 * dt;
        // In a step with a jump, uh and u1 continue the input across it (the jump itself
        // is added exactly by `take_jumps` below).
        let jump = jumps.next_time() <= t1;
        let uh = signals(t0 + 0.5 * dt, ph_h, &jumps);
        let mut u1 = signals(t1, ph_1, &jumps);
        for j in 0..s {
            let (r, i) = (zre[j], zim[j]);
            zre[j] = A::madd(pre[j], r, -(pim[j] * i));
            zim[j] = A::madd(pre[j], i, pim[j] * r);
        }
        for i in 0..INPUTS {
            if !active[i] {
                continue;
            }
            let (f0, fh, f1) = (u0[i], uh[i], u1[i]);
            let (a0r, a0i) = (a(Weight::Start, i, false), a(Weight::Start, i, true));
            let (ahr, ahi) = (a(Weight::Half, i, false), a(Weight::Half, i, true));
            let (a1r, a1i) = (a(Weight::End, i, false), a(Weight::End, i, true));
            for j in 0..s {
                zre[j] += A::madd(a0r[j], f0, A::madd(ahr[j], fh, a1r[j] * f1));
                zim[j] += A::madd(a0i[j], f0, A::madd(ahi[j], fh, a1i[j] * f1));
            }
        }
        if jump {
            // The observer hears of the jump after the steps before it and before this one.
            chunk.flush::<A, O>(n, step - 1, x, uc, yc, obs);
            n = 0;
            take_jumps(d, l, &exc, &mut jumps, (step, t1, dt), zre, zim, dy, obs);
            u1 = signals(t1, ph_1, &jumps);
        }
        let (tb, t) = (n / STEP_BLOCK, n % STEP_BLOCK);
        let xb = &mut x[tb * rows * STEP_BLOCK..(tb + 1) * rows * STEP_BLOCK];
        for (xr, &z) in xb.chunks_exact_mut(STEP_BLOCK).zip(zre.iter()) {
            xr[t] = z;
        }
        for (xr, &j) in xb[s * STEP_BLOCK..]
            .chunks_exact_mut(STEP_BLOCK)
            .zip(im_slots)
        {
            xr[t] = zim[j];
        }
        uc[n] = u1;
        n += 1;
        if n == CHUNK {
            chunk.flush::<A, O>(n, step, x, uc, yc, obs);
            n = 0;
        }
        u0 = u1;
        ph = ph_1;
    }
    chunk.flush::<A, O>(n, steps, x, uc, yc, obs);
}
