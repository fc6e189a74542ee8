//! Owns what crosses the host / shader boundary: the `#[repr(C)]` + `Pod` mirrors of the
//! WGSL structs in `shaders/rk4.wgsl`, the per-variant host work before a batch (bound
//! checks, f64 -> f32, the split of the packed layout into the per-variant header and the
//! shared dynamics and model blocks, the initial state, the host-computed constants), and
//! the conversion of a variant's read-back words into [`Metrics`] (the parts the CPU's
//! `metrics::Accumulator::finish` does at the end: the open P-P pair, A95, the stress
//! folds, the spectrum of the decimated record, the duration, the rainflow residue; then
//! the one constructor, `Metrics::from_window`).

use bytemuck::{Pod, Zeroable};

use super::regions::{self, c, f, F_LEN, TOPK};
use super::shader::{MAX_OUTPUTS, MAX_SLOTS};
use super::wk::WkModal;
use crate::error::Error;
use crate::excitation::Jumps;
use crate::metrics::fatigue::{ChannelState, Counter};
use crate::metrics::signal::{Decimator, Spectrum};
use crate::metrics::{Metrics, StressFold, WindowFigures, WindowSpec};
use crate::params::{MeanCorrection, Residue};
use crate::reduced::complex_modes::C64;
use crate::reduced::layout::{h, Layout, OUT_CABIN, OUT_STRESS};
use crate::simulate::Prepared;

/// Largest integer every f32 holds exactly (header integers must stay below it).
const F32_EXACT_INT: f64 = 16_777_216.0;

/// WGSL `Params` (uniform).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq, Eq)]
pub struct Params {
    pub count: u32,
    pub tiles: u32,
    pub groups: u32,
    pub chunk: u32,
}

/// WGSL `VarRec`: where a variant's data lies and its host-computed constants.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct VarRec {
    pub inp: u32,
    pub dynb: u32,
    pub modb: u32,
    pub cold: u32,
    pub rec: u32,
    pub rec_cap: u32,
    pub hot: u32,
    pub hs: u32,
    pub slots: u32,
    pub outputs: u32,
    pub cs: u32,
    pub steps: u32,
    pub ws: u32,
    pub fw: u32,
    pub first: u32,
    pub dec_k: u32,
    pub vd_first: u32,
    pub vd_end: u32,
    pub flags: u32,
    pub jflags0: u32,
    pub railm0: u32,
    pub dt: f32,
    pub ecc_inc_hi: f32,
    pub ecc_inc_lo: f32,
    pub ph0_hi: f32,
    pub ph0_lo: f32,
    pub fat_m: f32,
    pub fat_inv_sref: f32,
    pub fat_inv_nref: f32,
    pub fat_endurance: f32,
    pub strength: [f32; 4],
    pub wk_p_re: [f32; 4],
    pub wk_p_im: [f32; 4],
    pub wk_r_re: [f32; 4],
    pub wk_r_im: [f32; 4],
    pub wk_c: [f32; 4],
    pub wk_s0: [f32; 8],
}

const _: () = assert!(std::mem::size_of::<Params>() == 16);
const _: () = assert!(std::mem::size_of::<VarRec>() == 4 * 62);

/// `VarRec::flags` bits (the shader's FLAG_*).
pub const FLAG_WK: u32 = 1;
pub const FLAG_REPEAT: u32 = 2;
pub const FLAG_GOODMAN: u32 = 4;
pub const FLAG_ENDURANCE: u32 = 8;

/// Splits `x` into f32 `hi + lo` (a float-float pair).
fn split(x: f64) -> (f32, f32) {
    let hi = x as f32;
    (hi, (x - hi as f64) as f32)
}

/// Checks one variant against the shader's bounds and f32; returns its layout.
pub fn check(index: usize, p: &Prepared) -> Result<Layout, Error> {
    let d = &p.packed;
    let l = Layout::from_header(d).ok_or_else(|| {
        Error::Gpu(format!(
            "variant {index}: malformed packed layout (header missing, wrong version or short)"
        ))
    })?;
    if l.slots > MAX_SLOTS {
        return Err(Error::Gpu(format!(
            "variant {index}: {} complex modes exceed the GPU path's MAX_SLOTS = {MAX_SLOTS} \
             (lower hoistway.segments or set sim.f_cut, or use the CPU backend)",
            l.slots
        )));
    }
    if l.outputs > MAX_OUTPUTS {
        return Err(Error::Gpu(format!(
            "variant {index}: {} outputs exceed the GPU path's MAX_OUTPUTS = {MAX_OUTPUTS} \
             (hoistway.segments <= {}; or use the CPU backend)",
            l.outputs,
            (MAX_OUTPUTS - OUT_STRESS) / 4
        )));
    }
    for (name, field) in [
        ("steps", h::STEPS),
        ("window start", h::WINDOW_START),
        ("first step", h::FIRST_STEP),
    ] {
        if d[field] >= F32_EXACT_INT {
            return Err(Error::Gpu(format!(
                "variant {index}: {name} = {} is not exact in f32 (limit 2^24)",
                d[field]
            )));
        }
    }
    if d.len() as f64 >= F32_EXACT_INT {
        return Err(Error::Gpu(format!(
            "variant {index}: packed length {} is not exact in f32",
            d.len()
        )));
    }
    if let Some(k) = d[..l.len()]
        .iter()
        .position(|&x| !x.is_finite() || !(x as f32).is_finite())
    {
        return Err(Error::Gpu(format!(
            "variant {index}: packed value {} at index {k} is not finite in f32",
            d[k]
        )));
    }
    Ok(l)
}

/// The initial modal state of one variant at t = first_step dt (re then im, slots each)
/// and the Wk modal states, computed on the host in f64 exactly as the CPU path starts
/// (`integrate::steady_state`, `WkModal::steady_state`): rest, or the periodic steady
/// state of the eccentric input at the window opening with the steps before it skipped.
pub fn initial_state(p: &Prepared) -> (Vec<f32>, [f32; 8]) {
    let g = &p.grid;
    let e = &p.reduced.excitation;
    let (n, o) = (p.reduced.slots(), p.reduced.outputs());
    let mut z = vec![0.0f32; 2 * n];
    let mut wk_s = [0.0f32; 8];
    if g.steady && e.eccentric {
        let (mut zre, mut zim) = (vec![0.0; n], vec![0.0; n]);
        let mut amp = vec![C64::new(0.0, 0.0); o];
        // The steady state of the recursion the shader runs: its coefficients rounded to
        // f32 (near a resonance the f64 one would be off by dP / |e^{i Omega dt} - P|,
        // 4e-4 at 2 m/s, and decay only with the least-damped mode); the time and phase
        // stay exact, as the shader's float-float phase is.
        let mut rounded: Vec<f64> = p.packed.iter().map(|&x| x as f32 as f64).collect();
        for fld in [h::DT, h::OMEGA, h::PHASE, h::ECC_T0] {
            rounded[fld] = p.packed[fld];
        }
        // `Prepared::new` has checked that the steady state exists.
        if let Some(rot) =
            crate::integrate::steady_state(&rounded, g.first_step, &mut zre, &mut zim, &mut amp)
        {
            for j in 0..n {
                z[j] = zre[j] as f32;
                z[n + j] = zim[j] as f32;
            }
            if let Some(wk) = WkModal::new(g.dt).map(WkModal::rounded_to_f32) {
                let a = amp[OUT_CABIN];
                let states = wk.steady_state([a.re, a.im], rot.arg());
                for (d, v) in wk_s.iter_mut().zip(states) {
                    *d = v as f32;
                }
            }
        }
    }
    (z, wk_s)
}

/// Steps [first, end) whose cabin acceleration enters the vibration duration, and the
/// onset index and lag of `Accumulator::finish` (none for a periodic run).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DurationSpan {
    pub first: u64,
    pub end: u64,
    /// Sample index of `first` in the window.
    pub onset_index: u64,
    /// Time from the onset to that sample, s.
    pub lag: f64,
}

/// The span of `Accumulator::finish`'s duration (same arithmetic), for a window of
/// `samples` samples from step `window_start`.
pub fn duration_span(w: &WindowSpec, samples: u64) -> Option<DurationSpan> {
    if w.periodic {
        return None;
    }
    let window_t0 = w.window_start as f64 * w.dt;
    let from = ((w.onset - window_t0) / w.dt - 1e-9).ceil().max(0.0);
    let onset_index = from as u64;
    let end = match w.rail_period {
        Some(span) => {
            let last_t = w.onset + span;
            let n = ((last_t - window_t0) / w.dt + 1e-9).floor().max(0.0) as u64 + 1;
            n.min(samples)
        }
        None => samples,
    };
    Some(DurationSpan {
        first: w.window_start + onset_index,
        end: w.window_start + end.max(onset_index),
        onset_index,
        lag: window_t0 + from * w.dt - w.onset,
    })
}

/// Window samples of a run: steps window_start..=steps that are integrated.
pub fn window_samples(p: &Prepared) -> u64 {
    let g = &p.grid;
    let first_window = g.window_start.max(g.first_step + 1);
    (g.steps + 1).saturating_sub(first_window)
}

/// Block means the decimated record of a run holds.
pub fn record_len(p: &Prepared) -> usize {
    (window_samples(p) / Decimator::factor(p.grid.dt).max(1) as u64) as usize
}

/// Everything one variant sends to the device, computed on the host (in parallel).
#[derive(Debug, Clone)]
pub struct HostVariant {
    /// Offsets left zero, filled in by the batch layout.
    pub rec: VarRec,
    /// The layout header then the initial z (re, im).
    pub inp: Vec<f32>,
    /// The layout's dynamics and model blocks in f32, with a hash of their bits (shared,
    /// so copies of one variant cost nothing).
    pub dynamics: std::sync::Arc<[f32]>,
    pub dynamics_hash: u64,
    pub model: std::sync::Arc<[f32]>,
    pub model_hash: u64,
    pub slots: usize,
    pub stresses: usize,
}

/// A hash of the bits of a block (the arena compares the contents on a match).
pub fn block_hash(b: &[f32]) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut s = std::collections::hash_map::DefaultHasher::new();
    b.len().hash(&mut s);
    bytemuck::cast_slice::<f32, u32>(b).hash(&mut s);
    s.finish()
}

/// The host part of one (checked) variant.
pub fn host_variant(p: &Prepared, l: Layout) -> HostVariant {
    let d = &p.packed;
    let g = &p.grid;
    let e = &p.reduced.excitation;
    let w = p.window();
    let f32s = |r: std::ops::Range<usize>| d[r].iter().map(|&x| x as f32).collect::<Vec<f32>>();
    let (z0, wk_s0) = initial_state(p);
    let mut inp = f32s(l.header());
    inp.extend_from_slice(&z0);
    let dynamics = f32s(l.dynamics_block());
    let model = f32s(l.model_block());
    let mut r = VarRec::zeroed();
    r.slots = l.slots as u32;
    r.outputs = l.outputs as u32;
    r.cs = l.cz_stride() as u32;
    r.steps = g.steps as u32;
    r.ws = g.window_start as u32;
    r.first = g.first_step as u32;
    r.fw = g.window_start.max(g.first_step + 1) as u32;
    r.dec_k = Decimator::factor(g.dt);
    r.rec_cap = record_len(p) as u32;
    if let Some(span) = duration_span(&w, window_samples(p)) {
        r.vd_first = span.first as u32;
        r.vd_end = span.end as u32;
    }
    r.dt = g.dt as f32;
    let (hi, lo) = split(e.omega * g.dt / (4.0 * std::f64::consts::PI));
    r.ecc_inc_hi = hi;
    r.ecc_inc_lo = lo;
    let t_start = g.first_step as f64 * g.dt;
    let turns = e.eccentric_angle(t_start) / (2.0 * std::f64::consts::PI);
    let (hi, lo) = split(turns - turns.floor());
    r.ph0_hi = hi;
    r.ph0_lo = lo;
    let j = Jumps::new(e, t_start);
    r.jflags0 = u32::from(j.rail_up) | (u32::from(j.brake_cut) << 1);
    r.railm0 = j.rail_m as u32;
    let fs = w.fatigue;
    r.fat_m = fs.curve.exponent as f32;
    r.fat_inv_sref = (1.0 / fs.curve.reference_range) as f32;
    r.fat_inv_nref = (1.0 / fs.curve.reference_cycles) as f32;
    if let Some(limit) = fs.curve.endurance_limit {
        r.flags |= FLAG_ENDURANCE;
        r.fat_endurance = limit as f32;
    }
    if fs.curve.mean_correction == MeanCorrection::Goodman {
        r.flags |= FLAG_GOODMAN;
    }
    if fs.residue == Residue::Repeat {
        r.flags |= FLAG_REPEAT;
    }
    r.strength = fs.strength.map(|s| s as f32);
    if let Some(wk) = WkModal::new(g.dt) {
        r.flags |= FLAG_WK;
        for (q, s) in wk.sections.iter().enumerate() {
            r.wk_p_re[q] = s.p[0] as f32;
            r.wk_p_im[q] = s.p[1] as f32;
            r.wk_r_re[q] = s.r[0] as f32;
            r.wk_r_im[q] = s.r[1] as f32;
            r.wk_c[q] = s.c as f32;
        }
    }
    r.wk_s0 = wk_s0;
    HostVariant {
        rec: r,
        inp,
        dynamics_hash: block_hash(&dynamics),
        dynamics: dynamics.into(),
        model_hash: block_hash(&model),
        model: model.into(),
        slots: l.slots,
        stresses: l.stresses(),
    }
}

/// Why a variant the GPU ran must be run again on the CPU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rerun {
    /// A segment's reversal stack (`regions::FATIGUE_STACK`) overflowed.
    FatigueStack,
    /// More P-P values than the top-k buffer resolves the A95 from.
    A95,
}

/// The P-P values' count, max and largest values (descending) with the still open last
/// pair of half-cycles added, as `HalfCyclePp::finish` counts it.
fn pp_final(
    count: usize,
    max: f32,
    sign: i32,
    prev: f32,
    cur: f32,
    topk: &[f32],
) -> (usize, f64, Vec<f32>) {
    let mut top: Vec<f32> = topk[..count.min(TOPK)].to_vec();
    let mut max = if count == 0 { 0.0 } else { max };
    let mut count = count;
    if sign != 0 {
        let v = prev + cur;
        count += 1;
        max = max.max(v);
        let at = top.iter().position(|&x| x < v).unwrap_or(top.len());
        top.insert(at, v);
        top.truncate(TOPK);
    }
    (count, max as f64, top)
}

/// The 95th percentile by nearest rank from the TOPK largest values (descending), as
/// `HalfCyclePp::finish`; `None` when it is not among them (more than ~20 TOPK values).
fn a95(count: usize, top: &[f32]) -> Option<f64> {
    if count == 0 {
        return Some(0.0);
    }
    let rank = (95 * count).div_ceil(100).clamp(1, count);
    top.get(count - rank).map(|&v| v as f64)
}

/// A variant's read-back words: its cold + fatigue region, record and hot region.
pub struct Words<'a> {
    pub cold: &'a [u32],
    pub record: &'a [u32],
    /// Hot word k is `hot[k * hot_stride]`.
    pub hot: &'a [u32],
    pub hot_stride: usize,
}

fn fw(w: u32) -> f32 {
    f32::from_bits(w)
}

/// The metrics of one variant from its words, finished on the host in f64 as
/// `metrics::Accumulator::finish` does; `Err` when it must rerun on the CPU.
pub fn metrics(p: &Prepared, w: &Words<'_>, spectrum: &mut Spectrum) -> Result<Metrics, Rerun> {
    let cw = |i: usize| w.cold[i];
    if cw(c::STATUS) & c::STATUS_FATIGUE_OVERFLOW != 0 {
        return Err(Rerun::FatigueStack);
    }
    let spec = p.window();
    let (s, stresses) = (p.reduced.slots(), 4 * p.reduced.segments);
    let hot = |k: usize| fw(w.hot[k * w.hot_stride]);
    let seg = |k: usize| 2 * s + 4 * k;
    let stress = StressFold::new(
        p.reduced.segments,
        &p.reduced.static_top,
        &p.reduced.static_bottom,
        |k| (hot(seg(k)) as f64, hot(seg(k) + 1) as f64),
        p.reduced.breaking_strength,
    );
    let (amax, amin) = (fw(cw(c::ACC_MAX)) as f64, fw(cw(c::ACC_MIN)) as f64);
    let count = cw(c::COUNT) as u64;
    let topk: Vec<f32> = w.cold[c::TOP_PP..c::TOP_PP + TOPK]
        .iter()
        .map(|&x| fw(x))
        .collect();
    let (pp_count, pp_max, top) = pp_final(
        cw(c::PP_COUNT) as usize,
        fw(cw(c::PP_MAX)),
        cw(c::PP_SIGN) as i32,
        fw(cw(c::PP_PREV)),
        fw(cw(c::PP_CUR)),
        &topk,
    );
    // As on the CPU: never an unweighted value under a weighted name.
    let weighted = WkModal::new(p.grid.dt).is_some();
    let wk_pp = if weighted {
        Some((pp_max, a95(pp_count, &top).ok_or(Rerun::A95)?))
    } else {
        None
    };
    // The spectrum of the decimated record, as the CPU takes it.
    let n_rec = (cw(c::REC_N) as usize).min(w.record.len());
    let record: Vec<f64> = w.record[..n_rec].iter().map(|&x| fw(x) as f64).collect();
    let rate = 1.0 / (Decimator::factor(spec.dt) as f64 * spec.dt);
    let dominant_freq_hz = spectrum.dominant_frequency(&record, rate);
    let vib_duration_s = duration(&spec, window_samples(p), w.cold);
    // Rainflow: the GPU's stacks (dynamic stress) plus the constant static stress are the
    // CPU counter's state; the residue and the folds are the CPU's own code.
    let mut counter = Counter::new();
    counter.reset(p.reduced.segments, spec.fatigue);
    let mut depth = 0usize;
    let channels: Vec<ChannelState> = (0..stresses)
        .map(|k| {
            let fb = regions::COLD_LEN + k * F_LEN;
            let n = (w.cold[fb + f::DEPTH] as usize).min(regions::FATIGUE_STACK);
            depth = depth.max(w.cold[fb + f::MAX_DEPTH] as usize);
            let st = p.reduced.static_top[k];
            ChannelState {
                stack: w.cold[fb + f::STACK..fb + f::STACK + n]
                    .iter()
                    .map(|&x| st + fw(x) as f64)
                    .collect(),
                damage: fw(w.cold[fb + f::DAMAGE]) as f64,
                cycles: fw(w.cold[fb + f::CYCLES]) as f64,
                max_range: fw(w.cold[fb + f::MAX_RANGE]) as f64,
                undefined: w.cold[fb + f::FLAGS] & f::UNDEFINED != 0,
                last: st + hot(seg(k) + 2) as f64,
                dir: hot(seg(k) + 3) as f64,
            }
        })
        .collect();
    counter.restore(count > 0, depth, &channels);
    let fatigue = counter.finish(count as f64 * spec.dt);
    Ok(Metrics::from_window(WindowFigures {
        acc_max: amax,
        acc_min: amin,
        acc_sq: fw(cw(c::ACC_SQ)) as f64,
        count,
        wk_pp,
        dominant_freq_hz,
        vib_duration_s,
        stress,
        fatigue,
        rope_code: spec.rope_code,
        dt: p.grid.dt,
        steps: p.grid.integrated(),
    }))
}

/// `vibration_duration` from the GPU's streamed tracker: the same peak, last exceedance
/// of 10 % of it and interpolation to the next sample as the CPU's pass over the stored
/// history.
fn duration(spec: &WindowSpec, samples: u64, cold: &[u32]) -> Option<f64> {
    let span = duration_span(spec, samples)?;
    let flags = cold[c::VD_FLAGS];
    if span.end <= span.first || flags & c::VD_ANY == 0 || flags & c::VD_NONFINITE != 0 {
        return None;
    }
    let peak = fw(cold[c::VD_PEAK]) as f64;
    if !(peak > 0.0 && peak.is_finite()) {
        return None;
    }
    let threshold = 0.1 * peak;
    let last = cold[c::VD_LAST] as u64;
    let a = fw(cold[c::VD_DLAST]) as f64;
    let frac = if flags & c::VD_NEXT != 0 && last + 1 < span.end {
        let b = fw(cold[c::VD_DNEXT]) as f64;
        if a > b {
            ((a - threshold) / (a - b)).clamp(0.0, 1.0)
        } else {
            0.0
        }
    } else {
        0.0
    };
    Some(((last - span.first) as f64 + frac) * spec.dt + span.lag)
}
