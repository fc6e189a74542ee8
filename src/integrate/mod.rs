//! The fixed-step RK4 integrator over one packed reduced model (layout in
//! `reduced::layout`). Each step is O(slots) for the state and O(slots x outputs) for the
//! outputs; nothing is allocated per step and the outputs go to an [`Observer`]
//! (the metrics accumulator, optionally a time-history recorder), step by step in order.
//! The steps of a chunk run in two passes: the modal recursion, lane group by lane group
//! with the state in registers across the chunk's steps, then one register-blocked
//! product for all the chunk's outputs (the feedthrough added before each block is
//! stored; only the outputs the observer reads), over output weights repacked per variant
//! into the worker's [`Scratch`] (real slots give one row, complex slots two). Where the CPU has
//! AVX2 + FMA ([`Kernel`]) both use fused multiply-add, the product as intrinsics.
//!
//! Two pieces sit beside the step loop: the initial state ([`steady_state`]: the exact
//! periodic steady state of the RK4 recursion under the eccentric input, or rest), and
//! the jump step ([`take_jumps`]: an input jump inside a step is integrated exactly,
//! the continuous rest of the input by RK4).

pub mod observer;

pub use observer::{Observer, Rows, SteadyOutputs};

use crate::excitation::{Excitation, Jumps, INPUTS};
use crate::reduced::complex_modes::C64;
use crate::reduced::layout::{h, Layout, Weight, OUT_STRESS};

/// Per-worker buffers, reused across variants.
#[derive(Debug, Default, Clone)]
pub struct Scratch {
    zre: Vec<f64>,
    zim: Vec<f64>,
    /// Outputs of one chunk of steps, [step][cz stride].
    y: Vec<f64>,
    /// The slots in lane order and their output rows (see [`Lanes`]).
    lanes: Lanes,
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

/// a * b + c, fused or not: where the two kernels differ.
trait Madd {
    fn madd(a: f64, b: f64, c: f64) -> f64;

    /// The outputs of a chunk ([`chunk_outputs`]); the fused kernel's are written with
    /// intrinsics, the same operations in the same order.
    #[inline(always)]
    fn chunk_outputs(
        lanes: &Lanes,
        x: &[Group],
        u: &[[f64; INPUTS]],
        want: (Wanted, usize),
        y: &mut [f64],
    ) where
        Self: Sized,
    {
        chunk_outputs::<Self>(lanes, x, u, want, y)
    }
}

/// One rounding (`mul_add` becomes one vfmadd inside `run_fma`; outside a function
/// compiled with FMA it would be a slow library call, so only `run_fma` uses it).
struct Fused;

impl Madd for Fused {
    #[inline(always)]
    fn madd(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }

    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn chunk_outputs(
        lanes: &Lanes,
        x: &[Group],
        u: &[[f64; INPUTS]],
        want: (Wanted, usize),
        y: &mut [f64],
    ) {
        // SAFETY: `Fused` is only used by `run_fma`, which runs only where the CPU has
        // AVX2 and FMA (`Kernel::available`).
        unsafe { chunk_outputs_fma(lanes, x, u, want, y) }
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
/// Steps the output product takes together: every block of them (their states stay in
/// L1 while the weights stream past).
const PRODUCT_STEPS: usize = 12;
/// Steps of one register block of the stress quads (times [`QUAD`] outputs: 3 x 4
/// accumulators of 4 lanes, twelve 4-wide registers).
const STEP_BLOCK: usize = 3;
/// Outputs of one register block of the stresses (four per segment, so no padding).
const QUAD: usize = 4;
/// The accelerations' block, the outputs before `OUT_STRESS` (cabin and frame): 2 x 6
/// accumulators, or the cabin alone over [`PRODUCT_STEPS`] steps where the observer
/// does not read the frame (a sweep's metrics do not).
const PAIR: usize = 2;
const PAIR_STEPS: usize = 6;
const _: () = assert!(
    CHUNK.is_multiple_of(PRODUCT_STEPS)
        && PRODUCT_STEPS.is_multiple_of(PAIR_STEPS)
        && PRODUCT_STEPS.is_multiple_of(STEP_BLOCK)
        && OUT_STRESS == PAIR
);
/// Steps between exact evaluations of the eccentric phase, from the run's first step
/// (see `run_body`): a multiple of [`CHUNK`]; a sin and a cos per anchor cost nothing
/// per step.
const ANCHOR: u64 = 64 * CHUNK as u64;
/// Lane groups the state recursion advances together (see [`advance_passes`]).
const PASS: usize = 4;
// `advance_passes` spells out the remainders 1..PASS.
const _: () = assert!(PASS == 4);
/// Slots per lane group: one 4-wide vector of the state recursion.
const LANES: usize = 4;
/// A lane group's state at one step.
type Group = [f64; LANES];

/// Two lane groups on one cache line: the chunk buffer's storage ([`Scratch::x`]). A
/// `Vec<Group>` is aligned to 16 bytes only, so every other 4-wide load or store of a
/// group straddled two lines (an extra load or store each, in the product's and the
/// recursion's inner loops).
#[derive(Debug, Default, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C, align(64))]
struct Line([Group; 2]);

/// The weights of one output block on one lane group ([`Lanes::w`]), cache-line aligned
/// for the same reason as [`Line`].
#[derive(Debug, Default, Clone, Copy)]
#[repr(C, align(64))]
struct Weights([Group; QUAD]);

impl std::ops::Deref for Weights {
    type Target = [Group; QUAD];
    fn deref(&self) -> &[Group; QUAD] {
        &self.0
    }
}

impl std::ops::DerefMut for Weights {
    fn deref_mut(&mut self) -> &mut [Group; QUAD] {
        &mut self.0
    }
}

/// The step loop's view of one variant, rebuilt per variant in the worker's scratch.
///
/// The state is held in rows of real numbers, [`LANES`] rows to a group: first the
/// complex slots, each as two adjacent rows (real part on an even row, imaginary part on
/// the odd one after it), then the real slots (a real eigenvalue's state stays real: its
/// P, lambda and input weights have zero imaginary parts), one row each; the last group
/// is padded with zero rows. Rows are dense, so the output product (the dominant cost)
/// does no work on padding but the last group's.
///
/// The rows hold the shifted state x = z - A1 u (z the modal state, u the inputs at the
/// same time, A1 the RK4 weight of the step's end input): from z+ = P z + A0 u0 + Ah uh +
/// A1 u1 it follows that x+ = P x + (A0 + P A1) u0 + Ah uh, one forcing term fewer per
/// step, and the outputs Re(cz z) + D u = Re(cz x) + (D + Re(cz A1)) u take the A1 term
/// into their feedthrough ([`Lanes::d`]). `put` and `get` convert at the run's
/// boundaries (start, input jumps, end). One step of a row is
/// x' = pb x_pair + (pa x + forcing), x_pair the other row of its pair (a lane swap):
/// pa = Re P and pb = -Im P on a real-part row, +Im P on an imaginary-part row, zero on
/// a real slot's row (the groups of real slots only, after the complex ones, skip the
/// swap). The forcing is computed first, off the step-to-step chain, which is then two
/// fused multiply-adds. The chunk buffer (`Scratch::x`) holds each group's state at the
/// steps of one chunk, contiguous in time: `x[g * (CHUNK + 1) + t]`, t = 0 the state
/// before the chunk's first step. The recursion writes whole groups (4-wide stores) and the output
/// product reads them as whole vectors, [`STEP_BLOCK`] steps of a group from one place:
/// the state is never copied between the two.
#[derive(Debug, Default, Clone)]
struct Lanes {
    /// Slot of each entry: the complex slots (entry e on rows 2 e, 2 e + 1), then the
    /// real ones (entry e on row e + complex).
    order: Vec<usize>,
    complex: usize,
    /// Groups holding a complex pair (the last may also hold real slots).
    pair_groups: usize,
    groups: usize,
    /// What one step of each group needs (see [`StepCoef`]).
    coef: Vec<StepCoef>,
    /// Per group and input, A1 of each row (the real part's on a real-part row, the
    /// imaginary part's on an imaginary-part row): the shift between the modal state and
    /// the rows.
    a1: Vec<[Group; INPUTS]>,
    /// The feedthrough of the shifted state, D + Re(cz A1): per active input (in input
    /// order) a row of `ystride` outputs, zero on the pad outputs.
    d: Vec<f64>,
    /// Stress quads (the output blocks after the accelerations' one).
    stress_quads: usize,
    /// Row stride of the chunk's outputs (`Scratch::y`): the packed cz stride, or more
    /// where the stress quads run past it.
    ystride: usize,
    /// Active inputs, in input order.
    inputs: Vec<usize>,
    /// Output weights by block and group: `w[b * groups + g][k]` is the weight on each
    /// row of group g of output k of block b (see [`Lanes::block_of`]; zero on pad rows
    /// and pad outputs); y = sum over rows of w x, w = cz_re on a real-part or real
    /// slot's row and -cz_im on an imaginary-part row.
    w: Vec<Weights>,
}

/// What one step of a lane group needs, row by row: `p` = [pa, pb], and per active input
/// (the first `inputs.len()` entries of `a`, in input order) the weights of the shifted
/// recursion (see [`Lanes`]), A0 + P A1 and Ah, of each row (the real part's on a
/// real-part row, the imaginary part's on an imaginary-part row); zero on pad rows. A
/// fixed size, so the step loop reads them at constant offsets instead of copying them
/// out per pass; cache-line aligned for the reason given at [`Line`].
#[derive(Debug, Default, Clone, Copy)]
#[repr(C, align(64))]
struct StepCoef {
    p: [Group; 2],
    a: [[Group; 2]; INPUTS],
}

/// Which part of a slot's state a row holds.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Row {
    Re,
    Im,
    Real,
}

impl Lanes {
    fn groups(&self) -> usize {
        self.groups
    }

    /// The rows of the state: (row, slot, part), in row order.
    fn rows(&self) -> impl Iterator<Item = (usize, usize, Row)> + '_ {
        let c = self.complex;
        self.order.iter().enumerate().flat_map(move |(e, &j)| {
            let parts = if e < c {
                [Some((2 * e, j, Row::Re)), Some((2 * e + 1, j, Row::Im))]
            } else {
                [Some((e + c, j, Row::Real)), None]
            };
            parts.into_iter().flatten()
        })
    }

    /// Where row r of step t lies in the chunk buffer: (group entry, lane).
    fn at(r: usize, t: usize) -> (usize, usize) {
        ((r / LANES) * (CHUNK + 1) + t, r % LANES)
    }

    /// The output block of output `k` and its place in it: block 0 holds the
    /// accelerations (outputs before `OUT_STRESS`), block 1 + q the stresses
    /// `OUT_STRESS + 4 q..`.
    fn block_of(k: usize) -> (usize, usize) {
        match k.checked_sub(OUT_STRESS) {
            None => (0, k),
            Some(s) => (1 + s / QUAD, s % QUAD),
        }
    }

    /// The first output of block b.
    fn block_start(b: usize) -> usize {
        match b {
            0 => 0,
            _ => OUT_STRESS + (b - 1) * QUAD,
        }
    }

    /// Builds the lane view of the packed variant `d`.
    fn pack(&mut self, d: &[f64], l: Layout) {
        let (s, stride) = (l.slots, l.cz_stride());
        let complex = |j: &usize| d[l.lam_im() + j] != 0.0 || d[l.p_im() + j] != 0.0;
        self.order.clear();
        self.order.extend((0..s).filter(complex));
        let c = self.order.len();
        self.order.extend((0..s).filter(|j| !complex(j)));
        self.complex = c;
        self.pair_groups = (2 * c).div_ceil(LANES);
        self.groups = (s + c).div_ceil(LANES);
        let active = Excitation::from_header(d).active();
        self.inputs.clear();
        self.inputs.extend((0..INPUTS).filter(|&i| active[i]));
        let groups = self.groups;
        let o = l.outputs;
        self.stress_quads = o.saturating_sub(OUT_STRESS).div_ceil(QUAD);
        let blocks = 1 + self.stress_quads;
        self.ystride = stride.max(Lanes::block_start(blocks).next_multiple_of(QUAD));
        let ys = self.ystride;
        let mut coef = std::mem::take(&mut self.coef);
        let mut a1 = std::mem::take(&mut self.a1);
        let mut w = std::mem::take(&mut self.w);
        coef.clear();
        coef.resize(groups, StepCoef::default());
        a1.clear();
        a1.resize(groups, [[0.0; LANES]; INPUTS]);
        w.clear();
        w.resize(blocks * groups, Weights::default());
        for (r, j, part) in self.rows() {
            let (g, lane) = (r / LANES, r % LANES);
            let cg = &mut coef[g];
            cg.p[0][lane] = d[l.p_re() + j];
            cg.p[1][lane] = match part {
                Row::Re => -d[l.p_im() + j],
                Row::Im => d[l.p_im() + j],
                Row::Real => 0.0,
            };
            let weight = |wt: Weight, i: usize| {
                let at = |im: bool| d[l.a(wt, i, im) + j];
                C64::new(at(false), at(true))
            };
            let p = C64::new(d[l.p_re() + j], d[l.p_im() + j]);
            let part_of = |c: C64| if part == Row::Im { c.im } else { c.re };
            for (m, &i) in self.inputs.iter().enumerate() {
                let end = weight(Weight::End, i);
                cg.a[m][0][lane] = part_of(weight(Weight::Start, i) + p * end);
                cg.a[m][1][lane] = part_of(weight(Weight::Half, i));
            }
            for (i, a) in a1[g].iter_mut().enumerate() {
                a[lane] = part_of(weight(Weight::End, i));
            }
            for k in 0..o {
                let (b, kk) = Lanes::block_of(k);
                let at = j * stride + k;
                w[b * groups + g][kk][lane] = match part {
                    Row::Im => -d[l.cz_im() + at],
                    _ => d[l.cz_re() + at],
                };
            }
        }
        // D + Re(cz A1) = D + sum over rows of w A1, output by output, for the active
        // inputs (zero on the pad outputs up to the stride).
        let mut dd = std::mem::take(&mut self.d);
        dd.clear();
        dd.resize(self.inputs.len() * ys, 0.0);
        for (di, &i) in dd.chunks_exact_mut(ys).zip(&self.inputs) {
            for (k, dk) in di[..o].iter_mut().enumerate() {
                let (b, kk) = Lanes::block_of(k);
                *dk = d[l.d() + i * o + k];
                for (g, a) in a1.iter().enumerate() {
                    let wg = &w[b * groups + g][kk];
                    *dk += (0..LANES).map(|r| wg[r] * a[i][r]).sum::<f64>();
                }
            }
        }
        self.coef = coef;
        self.a1 = a1;
        self.w = w;
        self.d = dd;
    }

    /// Copies a modal state (original slot order), at a time with inputs `u`, into step t
    /// of the chunk buffer `x`, shifted (see [`Lanes`]).
    fn put(&self, x: &mut [Group], t: usize, zre: &[f64], zim: &[f64], u: &[f64; INPUTS]) {
        for (r, j, part) in self.rows() {
            let (at, lane) = Lanes::at(r, t);
            let z = if part == Row::Im { zim[j] } else { zre[j] };
            x[at][lane] = z - self.shift(r, u);
        }
    }

    /// The inverse of [`Lanes::put`] (a real slot's imaginary part is zero).
    fn get(&self, x: &[Group], t: usize, zre: &mut [f64], zim: &mut [f64], u: &[f64; INPUTS]) {
        for (r, j, part) in self.rows() {
            let (at, lane) = Lanes::at(r, t);
            let z = x[at][lane] + self.shift(r, u);
            match part {
                Row::Im => zim[j] = z,
                Row::Re => zre[j] = z,
                Row::Real => {
                    zre[j] = z;
                    zim[j] = 0.0;
                }
            }
        }
    }

    /// A1 u on row r.
    fn shift(&self, r: usize, u: &[f64; INPUTS]) -> f64 {
        let (g, lane) = (r / LANES, r % LANES);
        self.inputs
            .iter()
            .map(|&i| self.a1[g][i][lane] * u[i])
            .sum()
    }
}

/// Moves every group's state at step `from` of the chunk buffer to step `to`.
fn carry(x: &mut [Group], from: usize, to: usize) {
    for g in x.chunks_exact_mut(CHUNK + 1) {
        g[to] = g[from];
    }
}

/// a * b + c lane by lane.
#[inline(always)]
fn madd4<A: Madd>(a: &Group, b: &Group, c: &Group) -> Group {
    [
        A::madd(a[0], b[0], c[0]),
        A::madd(a[1], b[1], c[1]),
        A::madd(a[2], b[2], c[2]),
        A::madd(a[3], b[3], c[3]),
    ]
}

/// Which outputs of a chunk the observer reads (see [`Observer::needs_all_outputs`] and
/// [`Observer::needs_frame`]); the cabin acceleration always.
#[derive(Debug, Clone, Copy)]
struct Wanted {
    stresses: bool,
    frame: bool,
}

/// The wanted outputs of the chunk's steps `0..n` (rounded up to [`PRODUCT_STEPS`];
/// the others hold stale values): `y[t * ystride + k]` for step t of the chunk, from the
/// states at t + 1 in the chunk buffer `x` and the inputs `u[t]` at the same time (the
/// feedthrough [`Lanes::d`]). Twelve steps at a time, every block of them. Each
/// accumulator sums one output at one step lane-wise over the groups (whole-vector loads
/// of weights and states, no broadcasts); the four lanes are added at the end, then the
/// feedthrough of each active input in input order, before the block is stored (a
/// separate pass over the stored outputs cost about a sixth of the product). Each
/// output's sum is the same whatever block computes it.
#[inline(always)]
fn chunk_outputs<A: Madd>(
    lanes: &Lanes,
    x: &[Group],
    u: &[[f64; INPUTS]],
    (want, n): (Wanted, usize),
    y: &mut [f64],
) {
    let (groups, ys) = (lanes.groups(), lanes.ystride);
    let quads = if want.stresses { lanes.stress_quads } else { 0 };
    let block = |b: usize| {
        let first = Lanes::block_start(b);
        (
            Block {
                w: &lanes.w[b * groups..(b + 1) * groups],
                d: &lanes.d[first..],
                inputs: &lanes.inputs,
                stride: ys,
            },
            first,
        )
    };
    for t0 in (0..n.div_ceil(PRODUCT_STEPS)).map(|b| b * PRODUCT_STEPS) {
        let (head, _) = block(0);
        if want.frame {
            for t in (t0..t0 + PRODUCT_STEPS).step_by(PAIR_STEPS) {
                head.run::<A, PAIR_STEPS, PAIR>(x, &u[t..], t, &mut y[t * ys..]);
            }
        } else {
            head.run::<A, PRODUCT_STEPS, 1>(x, &u[t0..], t0, &mut y[t0 * ys..]);
        }
        for q in 0..quads {
            let (b, first) = block(1 + q);
            for t in (t0..t0 + PRODUCT_STEPS).step_by(STEP_BLOCK) {
                b.run::<A, STEP_BLOCK, QUAD>(x, &u[t..], t, &mut y[t * ys + first..]);
            }
        }
    }
}

/// One register block of [`chunk_outputs`]: a block's weights `w` (by group), its
/// feedthrough `d` (from the block's first output, a row of `stride` per active input).
struct Block<'a> {
    w: &'a [Weights],
    d: &'a [f64],
    inputs: &'a [usize],
    stride: usize,
}

impl Block<'_> {
    /// The first K outputs of the block at the chunk's steps t0..t0 + S (inputs `u` from
    /// step t0), into `y[t * stride + k]` (t, k from 0).
    #[inline(always)]
    fn run<A: Madd, const S: usize, const K: usize>(
        &self,
        x: &[Group],
        u: &[[f64; INPUTS]],
        t0: usize,
        y: &mut [f64],
    ) {
        let stride = self.stride;
        let mut acc = [[[0.0; LANES]; K]; S];
        for (g, w) in self.w.iter().enumerate() {
            let at = g * (CHUNK + 1) + 1 + t0;
            for (a, xt) in acc.iter_mut().zip(&x[at..at + S]) {
                for (ak, wk) in a.iter_mut().zip(&w[..K]) {
                    *ak = madd4::<A>(wk, xt, ak);
                }
            }
        }
        for ((t, a), ut) in acc.iter().enumerate().zip(u) {
            for (k, (yk, ak)) in y[t * stride..t * stride + K].iter_mut().zip(a).enumerate() {
                let mut v = (ak[0] + ak[1]) + (ak[2] + ak[3]);
                for (m, &i) in self.inputs.iter().enumerate() {
                    v = A::madd(self.d[m * stride + k], ut[i], v);
                }
                *yk = v;
            }
        }
    }
}

/// [`chunk_outputs`] with AVX2 + FMA intrinsics (LLVM vectorises the portable loop
/// across the outputs, shuffles per multiply-add, instead of across the lanes): the same
/// blocks, the same operations in the same order.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn chunk_outputs_fma(
    lanes: &Lanes,
    x: &[Group],
    u: &[[f64; INPUTS]],
    (want, n): (Wanted, usize),
    y: &mut [f64],
) {
    let (groups, ys) = (lanes.groups(), lanes.ystride);
    let quads = if want.stresses { lanes.stress_quads } else { 0 };
    let steps = n.div_ceil(PRODUCT_STEPS) * PRODUCT_STEPS;
    let inputs = &lanes.inputs[..];
    // The bounds, checked once for the raw reads and writes below.
    assert!(
        x.len() >= groups * (CHUNK + 1)
            && steps <= CHUNK
            && u.len() >= steps
            && lanes.w.len() >= (1 + quads) * groups
            && lanes.d.len() >= inputs.len() * ys
            && inputs.iter().all(|&i| i < INPUTS)
            && y.len() >= steps * ys
            && Lanes::block_start(1 + quads) <= ys
    );
    let (xp, wp, dp, up, yp) = (
        x.as_ptr().cast::<f64>(),
        lanes.w.as_ptr().cast::<f64>(),
        lanes.d.as_ptr(),
        u.as_ptr().cast::<f64>(),
        y.as_mut_ptr(),
    );
    // Block b's weights, and its feedthrough and outputs from step t on.
    // SAFETY (of the offsets): inside `lanes.w`, `lanes.d`, `u` and `y` for the blocks
    // and steps used below (asserted).
    let at = |b: usize, t: usize| {
        let first = Lanes::block_start(b);
        let feed = Feed {
            d: dp.add(first),
            u: up.add(t * INPUTS),
            inputs,
            stride: ys,
        };
        (
            wp.add(b * groups * QUAD * LANES),
            feed,
            yp.add(t * ys + first),
        )
    };
    for t0 in (0..steps).step_by(PRODUCT_STEPS) {
        // SAFETY: the blocks' weights and feedthrough, the states at steps t + 1.., the
        // inputs and the outputs of steps t.. lie inside `lanes.w`, `lanes.d`, `x`, `u`
        // and `y` (asserted).
        if want.frame {
            for t in (t0..t0 + PRODUCT_STEPS).step_by(PAIR_STEPS) {
                let (w, f, yt) = at(0, t);
                block_fma::<PAIR_STEPS, PAIR>(w, xp, groups, t, &f, yt);
            }
        } else {
            let (w, f, yt) = at(0, t0);
            block_fma::<PRODUCT_STEPS, 1>(w, xp, groups, t0, &f, yt);
        }
        for q in 0..quads {
            for t in (t0..t0 + PRODUCT_STEPS).step_by(STEP_BLOCK) {
                let (w, f, yt) = at(1 + q, t);
                block_fma::<STEP_BLOCK, QUAD>(w, xp, groups, t, &f, yt);
            }
        }
    }
}

/// What [`block_fma`] adds to its sums: the feedthrough of the block's first output
/// (`d`, a row of `stride` per active input) times the inputs of its first step (`u`,
/// [`INPUTS`] per step).
#[cfg(target_arch = "x86_64")]
struct Feed<'a> {
    d: *const f64,
    u: *const f64,
    inputs: &'a [usize],
    stride: usize,
}

/// [`Block::run`] with intrinsics, from raw pointers: `wq` the block's weights of
/// group 0, `y` the first output of step t0 (the row stride is the feedthrough's). S <= K
/// keeps the states in registers and streams the weights, S > K the other way round:
/// twelve accumulators either way.
///
/// # Safety
/// AVX2 + FMA; `groups` groups of weights from `wq`, states of steps t0 + 1..=t0 + S
/// of every group in `x`, K feedthrough values per active input and S steps of inputs in
/// `f`, and S rows of K outputs from `y` in bounds.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn block_fma<const S: usize, const K: usize>(
    wq: *const f64,
    x: *const f64,
    groups: usize,
    t0: usize,
    f: &Feed,
    y: *mut f64,
) {
    use std::arch::x86_64::*;
    let stride = f.stride;
    let mut acc = [[_mm256_setzero_pd(); K]; S];
    for g in 0..groups {
        let xg = x.add((g * (CHUNK + 1) + 1 + t0) * LANES);
        let wg = wq.add(g * QUAD * LANES);
        if S <= K {
            let xv: [__m256d; S] = std::array::from_fn(|t| _mm256_loadu_pd(xg.add(t * LANES)));
            for k in 0..K {
                let wv = _mm256_loadu_pd(wg.add(k * LANES));
                for (a, &v) in acc.iter_mut().zip(&xv) {
                    a[k] = _mm256_fmadd_pd(wv, v, a[k]);
                }
            }
        } else {
            let wv: [__m256d; K] = std::array::from_fn(|k| _mm256_loadu_pd(wg.add(k * LANES)));
            for (t, a) in acc.iter_mut().enumerate() {
                let v = _mm256_loadu_pd(xg.add(t * LANES));
                for (ak, &w) in a.iter_mut().zip(&wv) {
                    *ak = _mm256_fmadd_pd(w, v, *ak);
                }
            }
        }
    }
    for (t, a) in acc.iter().enumerate() {
        let (out, ut) = (y.add(t * stride), f.u.add(t * INPUTS));
        match a[..] {
            [a0, a1, a2, a3] => {
                // [a0_0 + a0_1, a1_0 + a1_1, a0_2 + a0_3, a1_2 + a1_3] and the same of
                // a2, a3: the halves added give (a_k0 + a_k1) + (a_k2 + a_k3), as the
                // portable sum.
                let h01 = _mm256_hadd_pd(a0, a1);
                let h23 = _mm256_hadd_pd(a2, a3);
                let lo = _mm256_permute2f128_pd::<0x20>(h01, h23);
                let hi = _mm256_permute2f128_pd::<0x31>(h01, h23);
                let mut v = _mm256_add_pd(lo, hi);
                for (m, &i) in f.inputs.iter().enumerate() {
                    let d = _mm256_loadu_pd(f.d.add(m * stride));
                    v = _mm256_fmadd_pd(d, _mm256_broadcast_sd(&*ut.add(i)), v);
                }
                _mm256_storeu_pd(out, v);
            }
            [a0, a1] => {
                let h = _mm256_hadd_pd(a0, a1);
                let mut v = _mm_add_pd(_mm256_castpd256_pd128(h), _mm256_extractf128_pd::<1>(h));
                for (m, &i) in f.inputs.iter().enumerate() {
                    let d = _mm_loadu_pd(f.d.add(m * stride));
                    v = _mm_fmadd_pd(d, _mm_set1_pd(*ut.add(i)), v);
                }
                _mm_storeu_pd(out, v);
            }
            [a0] => {
                let h = _mm256_hadd_pd(a0, a0);
                let sum = _mm_add_pd(_mm256_castpd256_pd128(h), _mm256_extractf128_pd::<1>(h));
                let mut v = _mm_cvtsd_f64(sum);
                for (m, &i) in f.inputs.iter().enumerate() {
                    v = (*f.d.add(m * stride)).mul_add(*ut.add(i), v);
                }
                *out = v;
            }
            _ => unreachable!("register blocks are 4, 2 or 1 outputs wide"),
        }
    }
}

/// What turns a chunk of buffered states into outputs for the observer. A method, not a
/// closure: a closure would not inherit `run_fma`'s target features (its `mul_add`
/// would become a library call).
struct Chunk<'a> {
    lanes: &'a Lanes,
    outputs: usize,
    dt: f64,
}

impl Chunk<'_> {
    /// The outputs of the `n` buffered steps ending at `last`, handed to `obs` in order.
    /// Before the observer needs them (an accumulator before the window) only the
    /// accelerations are computed.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn flush<A: Madd, O: Observer>(
        &self,
        n: usize,
        last: u64,
        x: &[Group],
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
        A::chunk_outputs(self.lanes, x, uc, (want, n), yc);
        let rows = Rows::new(&yc[..n * stride], stride, o);
        obs.observe_chunk(last + 1 - n as u64, self.dt, rows, &uc[..n]);
    }
}

/// Per active input (in input order) its values at t and t + dt/2 of one step (the
/// shifted state needs no value at t + dt; see [`Lanes`]).
type Forcing = [[f64; 2]; INPUTS];

/// RK4 steps `from..to` of every slot: the (shifted, see [`Lanes`]) state at step t + 1
/// of the chunk buffer from the state at t and the forcing `f[t]`. Group after group
/// ([`PASS`] at a time) with the state in registers across the steps.
#[inline(always)]
fn advance<A: Madd>(lanes: &Lanes, x: &mut [Group], (from, to): (usize, usize), f: &[Forcing]) {
    if from >= to {
        return;
    }
    match lanes.inputs.len() {
        0 => advance_m::<A, 0>(lanes, x, (from, to), f),
        1 => advance_m::<A, 1>(lanes, x, (from, to), f),
        2 => advance_m::<A, 2>(lanes, x, (from, to), f),
        3 => advance_m::<A, 3>(lanes, x, (from, to), f),
        _ => advance_m::<A, INPUTS>(lanes, x, (from, to), f),
    }
}

/// [`advance`] with `M` active inputs.
#[inline(always)]
fn advance_m<A: Madd, const M: usize>(
    lanes: &Lanes,
    x: &mut [Group],
    span: (usize, usize),
    f: &[Forcing],
) {
    // The groups with complex pairs first (rows are ordered so), then the real ones.
    let (p, n) = (lanes.pair_groups, lanes.groups);
    advance_passes::<A, M, true>(lanes, x, (0, p), span, f);
    advance_passes::<A, M, false>(lanes, x, (p, n), span, f);
}

/// [`advance_m`] of the groups `from..to`, [`PASS`] at a time: a step of one group waits
/// on its previous step (two fused multiply-adds, about eight cycles), and four groups'
/// independent work fills that wait. A remainder of one joins the last
/// pass (five groups) rather than running alone at the full latency.
#[inline(always)]
fn advance_passes<A: Madd, const M: usize, const PAIRS: bool>(
    lanes: &Lanes,
    x: &mut [Group],
    (from, to): (usize, usize),
    span: (usize, usize),
    f: &[Forcing],
) {
    let mut g = from;
    while to - g >= PASS {
        if to - g == PASS + 1 {
            advance_groups::<A, M, { PASS + 1 }, PAIRS>(lanes, x, g, span, f);
            return;
        }
        advance_groups::<A, M, PASS, PAIRS>(lanes, x, g, span, f);
        g += PASS;
    }
    match to - g {
        3 => advance_groups::<A, M, 3, PAIRS>(lanes, x, g, span, f),
        2 => advance_groups::<A, M, 2, PAIRS>(lanes, x, g, span, f),
        1 => advance_groups::<A, M, 1, PAIRS>(lanes, x, g, span, f),
        _ => {}
    }
}

/// [`advance`] of the `G` groups from `first` (`PAIRS`: with the lane swap of the
/// complex pairs).
#[inline(always)]
fn advance_groups<A: Madd, const M: usize, const G: usize, const PAIRS: bool>(
    lanes: &Lanes,
    x: &mut [Group],
    first: usize,
    (from, to): (usize, usize),
    f: &[Forcing],
) {
    let c = &lanes.coef[first..first + G];
    // The G groups' chunk rows as fixed-length arrays, and `to` at most CHUNK: the
    // stores below then need no bounds checks.
    let rows = &mut x.as_chunks_mut::<{ CHUNK + 1 }>().0[first..first + G];
    let (to, f) = (to.min(CHUNK), &f[..to.min(CHUNK)]);
    let mut v: [Group; G] = std::array::from_fn(|k| rows[k][from]);
    for (t, ft) in f.iter().enumerate().take(to).skip(from) {
        // The step's forcing values read once for all G groups (in the loop below LLVM
        // reloads them per group: it cannot tell the stores to `rows` do not touch `f`).
        let ft: [[f64; 2]; M] = std::array::from_fn(|m| ft[m]);
        for k in 0..G {
            let ([pa, pb], xv) = (&c[k].p, &v[k]);
            let mut fo = [0.0; LANES];
            for (a, &[f0, fh]) in c[k].a[..M].iter().zip(&ft) {
                for l in 0..LANES {
                    fo[l] = A::madd(a[0][l], f0, A::madd(a[1][l], fh, fo[l]));
                }
            }
            let mut nv = [0.0; LANES];
            if PAIRS {
                // Re' = Re P Re - Im P Im + f, Im' = Re P Im + Im P Re + f.
                let sw = [xv[1], xv[0], xv[3], xv[2]];
                for l in 0..LANES {
                    nv[l] = A::madd(pb[l], sw[l], A::madd(pa[l], xv[l], fo[l]));
                }
            } else {
                for l in 0..LANES {
                    nv[l] = A::madd(pa[l], xv[l], fo[l]);
                }
            }
            v[k] = nv;
            rows[k][t + 1] = nv;
        }
    }
}

#[inline(always)]
fn run_body<A: Madd, O: Observer>(d: &[f64], l: Layout, scratch: &mut Scratch, obs: &mut O) {
    let (s, o) = (l.slots, l.outputs);
    let dt = d[h::DT];
    let steps = d[h::STEPS] as u64;
    let first = (d[h::FIRST_STEP] as u64).min(steps);
    let exc = Excitation::from_header(d);
    scratch.amp.clear();
    scratch.amp.resize(o, C64::new(0.0, 0.0));
    scratch.dy.clear();
    scratch.dy.resize(o, 0.0);
    scratch.lanes.pack(d, l);
    let x_len = scratch.lanes.groups() * (CHUNK + 1);
    scratch.x.clear();
    scratch.x.resize(x_len.div_ceil(2), Line::default());
    scratch.y.clear();
    scratch.y.resize(CHUNK * scratch.lanes.ystride, 0.0);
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
    let lanes = &scratch.lanes;
    let zre = &mut scratch.zre[..s];
    let zim = &mut scratch.zim[..s];
    let x: &mut [Group] = &mut bytemuck::cast_slice_mut(&mut scratch.x[..])[..x_len];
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
    lanes.put(x, 0, zre, zim, &u_carry);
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
            advance::<A>(lanes, x, (0, CHUNK), fc);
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
            advance::<A>(lanes, x, (done, n + 1), fc);
            chunk.flush::<A, O>(n, step - 1, x, uc, yc, obs);
            carry(x, n + 1, 1);
            // The state after the step, with the input continued across the jump (what
            // the recursion's shift used), corrected by the jump, then shifted by the
            // input after it.
            lanes.get(x, 1, zre, zim, &uc[n]);
            (n, done) = (0, 1);
            take_jumps(d, l, &exc, &mut jumps, (step, t1, dt), zre, zim, dy, obs);
            uc[0] = signals(t1, ph_1, &jumps);
            lanes.put(x, 1, zre, zim, &uc[0]);
        }
        n += 1;
        if n == CHUNK {
            advance::<A>(lanes, x, (done, n), fc);
            chunk.flush::<A, O>(n, step, x, uc, yc, obs);
            carry(x, CHUNK, 0);
            u_carry = uc[CHUNK - 1];
            (n, done) = (0, 0);
        }
    }
    advance::<A>(lanes, x, (done, n), fc);
    chunk.flush::<A, O>(n, steps, x, uc, yc, obs);
    let u_end = if n == 0 { u_carry } else { uc[n - 1] };
    lanes.get(x, n, zre, zim, &u_end);
}
