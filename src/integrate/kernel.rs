//! The step loop ([`run`], [`run_kernel`]; the body is `run_body`): a chunk of steps of
//! the state recursion, then the chunk's outputs for the observer, the eccentric phase by
//! rotations anchored every [`ANCHOR`] steps, input jumps taken exactly where they fall;
//! in either lane scalar ([`Precision`]: one loop, generic over it); and what a worker
//! keeps across variants ([`Scratch`]).

use super::arith::{Fused, Plain};
use super::jumps::take_jumps;
use super::lanes::{
    carry, F32x16, F32x8, F64x4, F64x8, Lane, Lanes, Line, Precision, Views, CHUNK,
};
use super::observer::{Observer, Rows, SteadyOutputs};
use super::product::{Product, Simd, Wanted};
use super::recursion::{advance, Forcing};
use super::steady::steady_state;
use crate::excitation::{Excitation, Jumps, INPUTS};
use crate::reduced::complex_modes::C64;
use crate::reduced::layout::{h, Layout};

/// Per-worker buffers, reused across variants.
#[derive(Debug, Default, Clone)]
pub struct Scratch {
    zre: Vec<f64>,
    zim: Vec<f64>,
    /// Outputs of one chunk of steps, [step][cz stride].
    y: Vec<f64>,
    /// The slots in lane order and their output rows (see [`Lanes`]), in f64 and, for a
    /// run in f32, rounded.
    lanes: Views,
    /// The states of one chunk of steps, group by group (see [`Lanes`]), two groups to
    /// a [`Line`].
    x: Vec<Line>,
    /// Inputs of one chunk of steps.
    u: Vec<[f64; INPUTS]>,
    /// Forcing of one chunk of steps: per active input its values at t and t + dt/2.
    f: Vec<Forcing>,
    /// Steady-state output amplitudes (see [`SteadyOutputs`]).
    amp: Vec<C64>,
    /// Output jump of one input jump (see [`Observer::jump`]).
    dy: Vec<f64>,
    /// The eccentric phase's rotations by m dt / 2, m = 0..=2 CHUNK (see `run_body`).
    turns: Vec<Phasor>,
    /// Start from the state already in `zre`/`zim` instead of rest (tests, free vibration).
    keep_state: bool,
}

impl Scratch {
    /// The complex modal state (re, im) after the last run.
    pub fn state(&self) -> (&[f64], &[f64]) {
        (&self.zre, &self.zim)
    }

    /// Sets an initial modal state for the next run (instead of rest). The state of a
    /// slot with a real eigenvalue is real: its imaginary part is not carried.
    pub fn set_initial_state(&mut self, zre: &[f64], zim: &[f64]) {
        self.zre = zre.to_vec();
        self.zim = zim.to_vec();
        self.keep_state = true;
    }
}

/// Why a packed buffer cannot be run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BadPacking;

/// Which arithmetic the step loop uses: `Portable` is plain multiply and add, compiled
/// for the baseline target, four f64 (eight f32) lanes to a group; `Fma` fuses every
/// a * b + c (one rounding) with the same groups and needs AVX2 + FMA; `Avx512` fuses
/// too, with eight f64 (sixteen f32) lanes to a group, and needs AVX-512F as well. All
/// run the same loop; they agree to round-off (a test holds them to 1e-12): the wider
/// groups add a slot's contributions to an output in another order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    Portable,
    Fma,
    Avx512,
}

impl Kernel {
    /// Every kernel, fastest first.
    pub const ALL: [Kernel; 3] = [Kernel::Avx512, Kernel::Fma, Kernel::Portable];

    /// The fastest kernel this CPU runs.
    pub fn best() -> Kernel {
        // ALL is fastest first and ends with the portable kernel, which every CPU runs.
        Kernel::ALL
            .into_iter()
            .find(|k| k.available())
            .unwrap_or(Kernel::Portable)
    }

    /// Whether this CPU can run the kernel.
    pub fn available(self) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            let fma = std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma");
            match self {
                Kernel::Portable => true,
                Kernel::Fma => fma,
                Kernel::Avx512 => fma && std::arch::is_x86_feature_detected!("avx512f"),
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            self == Kernel::Portable
        }
    }

    /// The kernel's name in figures (`elevib bench`).
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Portable => "portable",
            Kernel::Fma => "avx2",
            Kernel::Avx512 => "avx512",
        }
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
    run_precision(kernel, Precision::F64, packed, scratch, obs)
}

/// [`run_kernel`] in a chosen lane scalar.
pub fn run_precision<O: Observer>(
    kernel: Kernel,
    precision: Precision,
    packed: &[f64],
    scratch: &mut Scratch,
    obs: &mut O,
) -> Result<(), BadPacking> {
    let layout = Layout::from_header(packed).ok_or(BadPacking)?;
    let wide = kernel == Kernel::Avx512 && kernel.available();
    match (precision, wide) {
        (Precision::F64, false) => run_narrow::<F64x4, O>(kernel, packed, layout, scratch, obs),
        (Precision::F32, false) => run_narrow::<F32x8, O>(kernel, packed, layout, scratch, obs),
        (Precision::F64, true) => run_wide::<F64x8, O>(packed, layout, scratch, obs),
        (Precision::F32, true) => run_wide::<F32x16, O>(packed, layout, scratch, obs),
    }
    Ok(())
}

/// A run in an AVX2 format: fused where the CPU has AVX2 + FMA and the kernel asks for
/// it, else portable.
fn run_narrow<T: Simd, O: Observer>(
    kernel: Kernel,
    packed: &[f64],
    layout: Layout,
    scratch: &mut Scratch,
    obs: &mut O,
) {
    #[cfg(target_arch = "x86_64")]
    {
        if kernel != Kernel::Portable && Kernel::Fma.available() {
            // SAFETY: the CPU supports the features the function was compiled for.
            unsafe { run_fma::<T, O>(packed, layout, scratch, obs) };
            return;
        }
    }
    let _ = kernel;
    run_body::<Plain, T, O>(packed, layout, scratch, obs);
}

/// A run in an AVX-512 format (only where the CPU has AVX-512F: `run_precision`).
fn run_wide<T: Simd, O: Observer>(
    packed: &[f64],
    layout: Layout,
    scratch: &mut Scratch,
    obs: &mut O,
) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `run_precision` calls this only where the CPU has AVX-512F, AVX2 and FMA.
    unsafe {
        run_avx512::<T, O>(packed, layout, scratch, obs)
    };
    #[cfg(not(target_arch = "x86_64"))]
    run_body::<Plain, T, O>(packed, layout, scratch, obs);
}

/// The loop compiled with AVX2 + FMA (4-wide f64 or 8-wide f32 lanes, fused
/// multiply-add). AVX-512 is not enabled here: the 4-wide loop runs slower with it
/// (1.7x on Zen 4); the AVX-512 kernel is [`run_avx512`], with its own formats.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_fma<T: Simd, O: Observer>(
    packed: &[f64],
    layout: Layout,
    scratch: &mut Scratch,
    obs: &mut O,
) {
    run_body::<Fused, T, O>(packed, layout, scratch, obs)
}

/// The loop compiled with AVX-512F (8-wide f64 or 16-wide f32 lanes, fused
/// multiply-add): half the vector instructions of [`run_fma`] per variant-step.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,avx512f")]
unsafe fn run_avx512<T: Simd, O: Observer>(
    packed: &[f64],
    layout: Layout,
    scratch: &mut Scratch,
    obs: &mut O,
) {
    run_body::<Fused, T, O>(packed, layout, scratch, obs)
}

/// Rotates (cos, sin) of the eccentric phase by fixed angles: two sin/cos per step would
/// cost more than the whole state update.
#[derive(Debug, Default, Clone, Copy)]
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

/// Steps between exact evaluations of the eccentric phase, from the run's first step
/// (see `run_body`): a multiple of [`CHUNK`]; a sin and a cos per anchor cost nothing
/// per step.
const ANCHOR: u64 = 64 * CHUNK as u64;

/// What turns a chunk of buffered states into outputs for the observer. A method, not a
/// closure: a closure would not inherit `run_fma`'s target features (its `mul_add`
/// would become a library call).
struct Chunk<'a, T: Lane> {
    lanes: &'a Lanes<T>,
    outputs: usize,
    dt: f64,
}

impl<T: Simd> Chunk<'_, T> {
    /// The outputs of the `n` buffered steps ending at `last`, handed to `obs` in order.
    /// Before the observer needs them (an accumulator before the window) only the
    /// accelerations are computed.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn flush<A: Product, O: Observer>(
        &self,
        n: usize,
        last: u64,
        x: &[T::Group],
        uc: &[[f64; INPUTS]],
        yc: &mut [f64],
        obs: &mut O,
    ) {
        if n == 0 {
            return;
        }
        let (stride, o) = (self.lanes.ystride, self.outputs);
        // Before the observer needs them only the accelerations.
        let want = Wanted {
            stresses: obs.needs_all_outputs(last),
            frame: obs.needs_frame(),
        };
        A::chunk_outputs::<T>(self.lanes, x, uc, (want, n), yc);
        let rows = Rows::new(&yc[..n * stride], stride, o);
        obs.observe_chunk(last + 1 - n as u64, self.dt, rows, &uc[..n]);
    }
}

/// The run: packs the lane view, sets the initial state, then steps chunk by chunk (the
/// eccentric-only fast path, then the general loop that takes input jumps exactly) and
/// leaves the final state in `scratch`.
///
/// One function, as the hot kernel: the loop state (the eccentric phase's base and its
/// rotations, the jump cursor, the chunk's fill counters `n` / `done`, the carried
/// inputs) lives in locals, in registers, across the whole run; split, it would travel
/// through a struct or a dozen `&mut` parameters on the per-step path. Inlined into
/// `run_fma`, all of it is compiled with AVX2 + FMA. Generic over the lane scalar `T`:
/// the f64 view (`wide`) converts the modal state in and out, the `T` view (`lanes`)
/// steps it.
#[inline(always)]
fn run_body<A: Product, T: Simd, O: Observer>(
    d: &[f64],
    l: Layout,
    scratch: &mut Scratch,
    obs: &mut O,
) {
    let (s, o) = (l.slots, l.outputs);
    let dt = d[h::DT];
    let steps = d[h::STEPS] as u64;
    let first = (d[h::FIRST_STEP] as u64).min(steps);
    let exc = Excitation::from_header(d);
    scratch.amp.clear();
    scratch.amp.resize(o, C64::new(0.0, 0.0));
    scratch.dy.clear();
    scratch.dy.resize(o, 0.0);
    scratch.lanes.prepare::<T>(d, l);
    let x_len = T::view(&scratch.lanes).groups() * (CHUNK + 1);
    scratch.x.clear();
    let group_bytes = std::mem::size_of::<T::Group>();
    scratch.x.resize(
        (x_len * group_bytes).div_ceil(std::mem::size_of::<Line>()),
        Line::default(),
    );
    scratch.y.clear();
    scratch.y.resize(CHUNK * scratch.lanes.wide.ystride, 0.0);
    scratch.u.clear();
    scratch.u.resize(CHUNK, [0.0; INPUTS]);
    scratch.f.clear();
    scratch.f.resize(CHUNK, [[0.0; 2]; INPUTS]);
    let half = 0.5 * exc.omega * dt;
    scratch.turns.clear();
    scratch
        .turns
        .extend((0..=2 * CHUNK).map(|m| Phasor::at(m as f64 * half)));
    start(d, first, s, scratch, obs);
    let (wide, lanes) = (&scratch.lanes.wide, T::view(&scratch.lanes));
    let zre = &mut scratch.zre[..s];
    let zim = &mut scratch.zim[..s];
    let x: &mut [T::Group] = &mut bytemuck::cast_slice_mut(&mut scratch.x[..])[..x_len];
    let (yc, uc) = (&mut scratch.y[..], &mut scratch.u[..]);
    let fc = &mut scratch.f[..];
    let dy = &mut scratch.dy[..o];
    let chunk = Chunk {
        lanes,
        outputs: o,
        dt,
    };

    // The eccentric phase at the step `base` (moved on every CHUNK steps, by one rotation
    // or, at multiples of ANCHOR, exactly, so round-off cannot drift it) and its
    // rotations by m dt / 2, m = 0..=2 CHUNK: each step's phases at its middle and end
    // are one rotation of the base each. A rotation step by step put two complex
    // products per step on one dependency chain.
    let turns = &scratch.turns[..];
    let t_start = first as f64 * dt;
    let ph = Phasor::at(exc.eccentric_angle(t_start));
    let (mut base, mut ph_base) = (first, ph);
    // The base phase at step `at` (a multiple of CHUNK after the first) from the one
    // CHUNK steps before.
    let next_base = |prev: Phasor, at: u64| {
        if (at - first).is_multiple_of(ANCHOR) {
            Phasor::at(exc.eccentric_angle(at as f64 * dt))
        } else {
            prev.rotate(turns[2 * CHUNK])
        }
    };
    let ecc = |p: Phasor| exc.ecc_k * p.c - exc.ecc_c * p.s;
    // Every jump at or before the start is already in the levels; later ones are taken
    // exactly in the step that contains them.
    let mut jumps = Jumps::new(&exc, t_start);
    let signals = |t: f64, p: Phasor, j: &Jumps| {
        let [_, torque, k3, k4] = exc.signals_between_jumps(t, j);
        let e = if exc.eccentric { ecc(p) } else { 0.0 };
        [e, torque, k3, k4]
    };
    // The inputs at the start of the chunk's first step (later steps start where the
    // previous row of `uc` ends). Each step's end values are written straight into `uc`
    // and read back scalar by scalar: a copy of a freshly built array would load it
    // 4-wide from four 8-byte stores, which the CPU cannot forward (a stall per step).
    let mut u_carry = signals(t_start, ph, &jumps);
    wide.put::<T>(x, 0, zre, zim, &u_carry);
    // Steps 0..n of the chunk have their inputs; the states up to `done` are computed.
    let (mut n, mut done) = (0, 0);
    // Without braking and rail inputs there are no jumps, and the eccentric input (the
    // only one, if any) needs no time: whole chunks, each one's inputs in one loop
    // straight from the phasor (the same values `signals` gives, without its
    // bookkeeping), then its states and its outputs.
    let mut from = first;
    if !exc.braking && !exc.rail {
        while from < steps {
            let len = ((steps - from) as usize).min(CHUNK);
            if from > first {
                ph_base = next_base(ph_base, from);
            }
            if exc.eccentric {
                // The only active input, at each step's start, middle and end.
                let mut u0 = u_carry[0];
                let rows = fc[..len].iter_mut().zip(&mut uc[..len]).enumerate();
                for (k, (fk, uk)) in rows {
                    let (uh, u1) = (
                        ecc(ph_base.rotate(turns[2 * k + 1])),
                        ecc(ph_base.rotate(turns[2 * k + 2])),
                    );
                    fk[0] = [u0, uh];
                    *uk = [u1, 0.0, 0.0, 0.0];
                    u0 = u1;
                }
            } else {
                uc[..len].fill([0.0; INPUTS]);
            }
            if len < CHUNK {
                // The last steps: the end below takes them.
                n = len;
                break;
            }
            from += CHUNK as u64;
            advance::<A, T>(lanes, x, (0, CHUNK), fc);
            chunk.flush::<A, O>(CHUNK, from, x, uc, yc, obs);
            carry(x, CHUNK, 0);
            u_carry = uc[CHUNK - 1];
        }
        from = steps;
    }
    for step in from + 1..=steps {
        if step - base > CHUNK as u64 {
            base += CHUNK as u64;
            ph_base = next_base(ph_base, base);
        }
        let m = 2 * (step - base) as usize;
        let (ph_h, ph_1) = (ph_base.rotate(turns[m - 1]), ph_base.rotate(turns[m]));
        let (t0, t1) = ((step - 1) as f64 * dt, step as f64 * dt);
        // In a step with a jump, uh and u1 continue the input across it (the jump
        // itself is added exactly by `take_jumps` below).
        let uh = signals(t0 + 0.5 * dt, ph_h, &jumps);
        uc[n] = signals(t1, ph_1, &jumps);
        let u0 = if n == 0 { &u_carry } else { &uc[n - 1] };
        for (fk, &i) in fc[n].iter_mut().zip(&lanes.inputs) {
            *fk = [u0[i], uh[i]];
        }
        if jumps.next_time() <= t1 {
            // The observer hears of the jump after the steps before it and before this one.
            advance::<A, T>(lanes, x, (done, n + 1), fc);
            chunk.flush::<A, O>(n, step - 1, x, uc, yc, obs);
            carry(x, n + 1, 1);
            // The state after the step, with the input continued across the jump (what
            // the recursion's shift used), corrected by the jump, then shifted by the
            // input after it.
            wide.get::<T>(x, 1, zre, zim, &uc[n]);
            (n, done) = (0, 1);
            take_jumps(d, l, &exc, &mut jumps, (step, t1, dt), zre, zim, dy, obs);
            uc[0] = signals(t1, ph_1, &jumps);
            wide.put::<T>(x, 1, zre, zim, &uc[0]);
        }
        n += 1;
        if n == CHUNK {
            advance::<A, T>(lanes, x, (done, n), fc);
            chunk.flush::<A, O>(n, step, x, uc, yc, obs);
            carry(x, CHUNK, 0);
            u_carry = uc[CHUNK - 1];
            (n, done) = (0, 0);
        }
    }
    advance::<A, T>(lanes, x, (done, n), fc);
    chunk.flush::<A, O>(n, steps, x, uc, yc, obs);
    let u_end = if n == 0 { u_carry } else { uc[n - 1] };
    wide.get::<T>(x, n, zre, zim, &u_end);
}
