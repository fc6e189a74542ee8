// RK4 time stepping of many packed reduced models in parallel, with the excitations
// evaluated here and every metric accumulated here, so only compact per-variant state goes
// back to the host.
//
// The layout constants (H_*, OUT_*, INPUTS, HEADER_LEN, LAYOUT_VERSION), the excitation's
// `struct Exc` and its loader `load_exc`, the region word indices and sizes (C_*, F_*,
// FATIGUE_STACK, TOPK, ...) and the backend bounds (MAX_SLOTS, MAX_OUTPUTS, WG_*,
// PP_HYSTERESIS) are NOT defined here: the host prepends a prelude generated from
// src/reduced/layout.rs, src/backend/gpu/regions.rs and src/backend/gpu/shader.rs.
// Mirrors src/integrate/kernel.rs `run_body` (the reference), src/excitation/mod.rs
// `Excitation::signals_between_jumps` / `Jumps`, and src/metrics (`Accumulator`,
// `HalfCyclePp`, `Decimator`, `vibration_duration`, `fatigue::Counter`).
//
// Data (src/backend/gpu/pack.rs builds it):
//   vrec  one VarRec per variant: where its data lies, its grid, host-computed constants
//   inp   per variant: the layout header (HEADER_LEN) then the initial z (re S, im S)
//   blk   content-addressed blocks shared by variants: the layout's dynamics block
//         (P, lambda, RK4 weights: model + dt) and model block (cz, d, static stresses)
//   work  which variants each workgroup runs
//   rw    per variant: cold scalars, fatigue stacks, decimated record, hot words
//
// Entry points (same bindings):
//   init        one invocation per variant: sets its read-write regions to the start state
//   rk4_lanes   one variant per invocation, WG_LANES variants per workgroup (the host puts
//               variants of one model next to each other, so the lanes of a workgroup
//               read the same model words; their hot words are interleaved)
//   rk4_group   one variant per workgroup of WG_GROUP invocations: lanes share the slot
//               update and the output rows, z in workgroup memory
// Both stepping kernels evaluate every quantity with the same expressions in the same
// order (the helpers below), so they give the same bits. Each dispatch advances every
// variant by at most params.chunk steps.

struct Params {
    // Variants in the batch (init).
    count: u32,
    // Workgroups of rk4_lanes (tiles of WG_LANES variants) and of rk4_group.
    tiles: u32,
    groups: u32,
    // Most steps one dispatch advances a variant.
    chunk: u32,
}

// One variant (pack.rs `VarRec`).
struct VarRec {
    // Its header in `inp` (the initial z follows it).
    inp: u32,
    // Its dynamics and model blocks in `blk`.
    dynb: u32,
    modb: u32,
    // Its cold scalars (fatigue words follow) and record in `rw`, the record's length.
    cold: u32,
    rec: u32,
    rec_cap: u32,
    // Its hot words in `rw`: word k at hot + k * hs.
    hot: u32,
    hs: u32,
    slots: u32,
    outputs: u32,
    // Row stride of cz.
    cs: u32,
    steps: u32,
    // First step inside the window; first window step actually integrated; first step
    // integrated is first + 1.
    ws: u32,
    fw: u32,
    first: u32,
    // Decimation block length.
    dec_k: u32,
    // Steps [vd_first, vd_end) enter the vibration duration.
    vd_first: u32,
    vd_end: u32,
    // Bit 0 Wk on, bit 1 residue "repeat", bit 2 Goodman, bit 3 endurance limit.
    flags: u32,
    // excitation::Jumps at the start.
    jflags0: u32,
    railm0: u32,
    dt: f32,
    // Eccentric phase advance per half step and at the start, turns, float-float.
    ecc_inc_hi: f32,
    ecc_inc_lo: f32,
    ph0_hi: f32,
    ph0_lo: f32,
    // S-N curve: m, 1 / S_ref, 1 / N_ref, endurance limit (Pa).
    fat_m: f32,
    fat_inv_sref: f32,
    fat_inv_nref: f32,
    fat_endurance: f32,
    // Breaking strength per rope section, Pa.
    strength: array<f32, 4>,
    // The Wk cascade in modal form (src/backend/gpu/wk.rs) and its start state.
    wk_p_re: array<f32, 4>,
    wk_p_im: array<f32, 4>,
    wk_r_re: array<f32, 4>,
    wk_r_im: array<f32, 4>,
    wk_c: array<f32, 4>,
    wk_s0: array<f32, 8>,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> vrec: array<VarRec>;
@group(0) @binding(2) var<storage, read> inp: array<f32>;
@group(0) @binding(3) var<storage, read> blk: array<f32>;
@group(0) @binding(4) var<storage, read> work: array<u32>;
@group(0) @binding(5) var<storage, read_write> rw: array<u32>;

const TAU: f32 = 6.2831853071795864;
const NONE: u32 = 0xffffffffu;
const NEG_INF_BITS: u32 = 0xff800000u;
const POS_INF_BITS: u32 = 0x7f800000u;
const FLAG_WK: u32 = 1u;
const FLAG_REPEAT: u32 = 2u;
const FLAG_GOODMAN: u32 = 4u;
const FLAG_ENDURANCE: u32 = 8u;

fn rf(i: u32) -> f32 {
    return bitcast<f32>(rw[i]);
}

fn wf(i: u32, x: f32) {
    rw[i] = bitcast<u32>(x);
}

fn hdr_u(hb: u32, field: u32) -> u32 {
    // Integers are stored exactly (all below 2^24).
    return u32(inp[hb + field]);
}

// Where one variant's arrays lie in `blk`.
struct View {
    s: u32,
    o: u32,
    cs: u32,
    pre: u32,
    pim: u32,
    lr: u32,
    li: u32,
    a: u32,
    czr: u32,
    czi: u32,
    d: u32,
    st: u32,
}

fn view(vi: u32) -> View {
    let hb = vrec[vi].inp;
    let db = vrec[vi].dynb;
    let mb = vrec[vi].modb;
    // Header offsets count from the start of the whole variant; each block from its own.
    let p0 = hdr_u(hb, H_OFF_P_RE);
    let c0 = hdr_u(hb, H_OFF_CZ_RE);
    var f: View;
    f.s = vrec[vi].slots;
    f.o = vrec[vi].outputs;
    f.cs = vrec[vi].cs;
    f.pre = db + hdr_u(hb, H_OFF_P_RE) - p0;
    f.pim = db + hdr_u(hb, H_OFF_P_IM) - p0;
    f.lr = db + hdr_u(hb, H_OFF_LAM_RE) - p0;
    f.li = db + hdr_u(hb, H_OFF_LAM_IM) - p0;
    f.a = db + hdr_u(hb, H_OFF_A) - p0;
    f.czr = mb;
    f.czi = mb + hdr_u(hb, H_OFF_CZ_IM) - c0;
    f.d = mb + hdr_u(hb, H_OFF_D) - c0;
    f.st = mb + hdr_u(hb, H_OFF_ST_TOP) - c0;
    return f;
}

// Start of RK4 weight block w (0: t, 1: t + dt/2, 2: t + dt) of input i, re (0) / im (1).
fn a_off(f: View, w: u32, i: u32, im: u32) -> u32 {
    return f.a + ((w * INPUTS + i) * 2u + im) * f.s;
}

// ---------------------------------------------------------------------------------
// Excitations (excitation::Excitation, Jumps)
// ---------------------------------------------------------------------------------

// `struct Exc` and `load_exc` are generated (see the prelude).

// Bit i: input i can be non-zero (Excitation::active).
fn live_mask(e: Exc) -> u32 {
    return select(0u, 1u, e.eccentric) | select(0u, 2u, e.braking) | select(0u, 12u, e.rail);
}

// The braking torque without its cut to zero at t3 (the cut is a jump, see Jumps).
fn torque_uncut(e: Exc, t: f32) -> f32 {
    let tau = t - e.brake_start;
    if (tau < 0.0) {
        return 0.0;
    } else if (tau < e.rise) {
        return e.torque_max * tau / e.rise;
    } else if (tau < e.hold_end) {
        return e.torque_max;
    }
    return e.torque_max * exp(-(tau - e.hold_end) / e.decay);
}

// The haversine pulse train (the rectangular one is a jump level, see Jumps).
fn haversine(e: Exc, t: f32) -> vec2<f32> {
    let tau = t - e.rail_start;
    if (tau < 0.0) {
        return vec2<f32>(0.0, 0.0);
    }
    let phase = tau - floor(tau / e.period) * e.period;
    if (phase >= e.pulse) {
        return vec2<f32>(0.0, 0.0);
    }
    let w = TAU / e.pulse;
    return vec2<f32>(0.5 * e.rail_step * (1.0 - cos(w * phase)), 0.5 * e.rail_step * w * sin(w * phase));
}

struct Jumps {
    // Bit 0 rectangular rail pulse up, bit 1 braking torque cut.
    flags: u32,
    // Joint index of the next rail edge.
    rail_m: u32,
}

const NO_JUMP: f32 = 3.0e38;

fn rail_jumps(e: Exc) -> bool {
    return e.rail && e.rectangular && e.rail_step != 0.0;
}

fn next_rail_edge(e: Exc, j: Jumps) -> f32 {
    if (!rail_jumps(e)) {
        return NO_JUMP;
    }
    let rise = e.rail_start + f32(j.rail_m) * e.period;
    return select(rise, rise + e.pulse, (j.flags & 1u) != 0u);
}

fn next_brake_cut(e: Exc, j: Jumps) -> f32 {
    return select(NO_JUMP, e.brake_start + e.end, e.braking && (j.flags & 2u) == 0u);
}

fn next_jump(e: Exc, j: Jumps) -> f32 {
    return min(next_rail_edge(e, j), next_brake_cut(e, j));
}

struct Jump {
    t: f32,
    du: vec4<f32>,
}

// Jumps::take: the next jump, and the state moved past it.
fn take_jump(e: Exc, j: ptr<function, Jumps>) -> Jump {
    var out: Jump;
    out.du = vec4<f32>(0.0, 0.0, 0.0, 0.0);
    let rail_t = next_rail_edge(e, *j);
    let brk_t = next_brake_cut(e, *j);
    if (brk_t <= rail_t) {
        out.t = brk_t;
        out.du.y = -torque_uncut(e, brk_t);
        (*j).flags = (*j).flags | 2u;
        return out;
    }
    out.t = rail_t;
    let up = ((*j).flags & 1u) != 0u;
    let sgn = select(1.0, -1.0, up);
    out.du.z = sgn * e.k3 * e.rail_step;
    out.du.w = sgn * e.k4 * e.rail_step;
    if (up) {
        (*j).rail_m = (*j).rail_m + 1u;
        (*j).flags = (*j).flags & ~1u;
    } else {
        (*j).flags = (*j).flags | 1u;
    }
    return out;
}

// (e^{lambda tau} - 1) / lambda, the exact forced response of a unit step input tau
// before the end of a step (a series where the direct form would cancel).
fn jump_phi(lr: f32, li: f32, tau: f32) -> vec2<f32> {
    let xr = lr * tau;
    let xi = li * tau;
    if (abs(xr) + abs(xi) < 1e-2) {
        // tau (1 + x/2 + x^2/6 + x^3/24)
        let x2r = xr * xr - xi * xi;
        let x2i = 2.0 * xr * xi;
        let x3r = x2r * xr - x2i * xi;
        let x3i = x2r * xi + x2i * xr;
        return tau * vec2<f32>(1.0 + 0.5 * xr + x2r / 6.0 + x3r / 24.0, 0.5 * xi + x2i / 6.0 + x3i / 24.0);
    }
    let ex = exp(xr);
    let nr = ex * cos(xi) - 1.0;
    let ni = ex * sin(xi);
    let d = lr * lr + li * li;
    return vec2<f32>((nr * lr + ni * li) / d, (ni * lr - nr * li) / d);
}

// Excitation::signals_between_jumps: the inputs u_i at time t with the jumping parts
// from the jump state; `turns` is the eccentric angle in turns (any range).
fn signals(e: Exc, t: f32, turns: f32, j: Jumps) -> vec4<f32> {
    var u = vec4<f32>(0.0, 0.0, 0.0, 0.0);
    if (e.eccentric) {
        // Reduce to [-1/2, 1/2] turn first: the trigonometric builtins are only
        // accurate near zero on GPUs.
        let a = TAU * (turns - round(turns));
        u.x = e.ecc_k * cos(a) - e.ecc_c * sin(a);
    }
    if (e.braking && (j.flags & 2u) == 0u) {
        u.y = torque_uncut(e, t);
    }
    if (e.rail) {
        var m = vec2<f32>(0.0, 0.0);
        if (e.rectangular) {
            m.x = select(0.0, e.rail_step, (j.flags & 1u) != 0u);
        } else {
            m = haversine(e, t);
        }
        u.z = e.k3 * m.x + e.c3 * m.y;
        u.w = e.k4 * m.x + e.c4 * m.y;
    }
    return u;
}

// Float-float addition (Knuth TwoSum): the eccentric phase accumulates ~1e7 half steps
// without drift.
fn ff_add(a: vec2<f32>, b: vec2<f32>) -> vec2<f32> {
    let s = a.x + b.x;
    let v = s - a.x;
    var err = (a.x - (s - v)) + (b.x - v);
    err = err + a.y + b.y;
    let hi = s + err;
    return vec2<f32>(hi, err - (hi - s));
}

fn non_finite(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) == 0x7f800000u;
}

// The inputs of step k (state at (k-1) dt -> k dt): the eccentric phase advanced by two
// half steps (wrapped to [0, 1) turn) and the signals at the mid and end points. With a
// jump in the step, uh and u1 continue the input across it (the jump itself is added
// exactly afterwards, as integrate::take_jumps).
struct StepInputs {
    ph_h: vec2<f32>,
    ph_1: vec2<f32>,
    uh: vec4<f32>,
    u1: vec4<f32>,
}

fn step_inputs(e: Exc, ph: vec2<f32>, inc: vec2<f32>, k: u32, dt: f32, j: Jumps) -> StepInputs {
    var si: StepInputs;
    si.ph_h = ff_add(ph, inc);
    si.ph_1 = ff_add(si.ph_h, inc);
    if (si.ph_1.x >= 1.0) {
        si.ph_1.x = si.ph_1.x - 1.0;
    }
    let kf = f32(k);
    si.uh = signals(e, (kf - 0.5) * dt, si.ph_h.x + si.ph_h.y, j);
    si.u1 = signals(e, kf * dt, si.ph_1.x + si.ph_1.y, j);
    return si;
}

// ---------------------------------------------------------------------------------
// The step arithmetic, shared by both kernels (same expressions, same order)
// ---------------------------------------------------------------------------------

// z += A0 f0 + Ah fh + A1 f1 for input i.
fn add_input(f: View, j: u32, i: u32, z: vec2<f32>, f0: f32, fh: f32, f1: f32) -> vec2<f32> {
    let zr = z.x + blk[a_off(f, 0u, i, 0u) + j] * f0 + blk[a_off(f, 1u, i, 0u) + j] * fh
        + blk[a_off(f, 2u, i, 0u) + j] * f1;
    let zi = z.y + blk[a_off(f, 0u, i, 1u) + j] * f0 + blk[a_off(f, 1u, i, 1u) + j] * fh
        + blk[a_off(f, 2u, i, 1u) + j] * f1;
    return vec2<f32>(zr, zi);
}

// One RK4 step of slot j: z <- P z + sum_i (A0 u0 + Ah uh + A1 u1) over the live inputs.
fn slot_step(f: View, j: u32, z: vec2<f32>, live: u32, u0: vec4<f32>, uh: vec4<f32>, u1: vec4<f32>) -> vec2<f32> {
    let pr = blk[f.pre + j];
    let pi = blk[f.pim + j];
    var n = vec2<f32>(pr * z.x - pi * z.y, pr * z.y + pi * z.x);
    if ((live & 1u) != 0u) {
        n = add_input(f, j, 0u, n, u0.x, uh.x, u1.x);
    }
    if ((live & 2u) != 0u) {
        n = add_input(f, j, 1u, n, u0.y, uh.y, u1.y);
    }
    if ((live & 4u) != 0u) {
        n = add_input(f, j, 2u, n, u0.z, uh.z, u1.z);
    }
    if ((live & 8u) != 0u) {
        n = add_input(f, j, 3u, n, u0.w, uh.w, u1.w);
    }
    return n;
}

// The exact forced response of jump `jp` at the end t1 of a step, added to slot j
// (z += b du (e^{lambda tau} - 1) / lambda, b = 6 / dt times the End weight).
fn jump_dz(f: View, j: u32, jp: Jump, t1: f32, dt: f32) -> vec2<f32> {
    let tau = clamp(t1 - jp.t, 0.0, dt);
    let ph = jump_phi(blk[f.lr + j], blk[f.li + j], tau);
    var dz = vec2<f32>(0.0, 0.0);
    for (var i = 0u; i < INPUTS; i = i + 1u) {
        if (jp.du[i] == 0.0) {
            continue;
        }
        let br = blk[a_off(f, 2u, i, 0u) + j] * (6.0 / dt) * jp.du[i];
        let bi = blk[a_off(f, 2u, i, 1u) + j] * (6.0 / dt) * jp.du[i];
        dz = dz + vec2<f32>(br * ph.x - bi * ph.y, br * ph.y + bi * ph.x);
    }
    return dz;
}

// Feedthrough of the inputs to output q (rigid mode, direct force, static correction).
fn feed(f: View, q: u32, u: vec4<f32>) -> f32 {
    return ((blk[f.d + q] * u.x + blk[f.d + f.o + q] * u.y) + blk[f.d + 2u * f.o + q] * u.z)
        + blk[f.d + 3u * f.o + q] * u.w;
}

// One slot's contribution to output q: acc + Re(cz z).
fn out_add(acc: f32, cr: f32, ci: f32, z: vec2<f32>) -> f32 {
    return acc + cr * z.x - ci * z.y;
}

// metrics::StepJumps: the cabin acceleration's jumps inside one step, placed at their
// true times to first order in the Wk input (kick = K1) and the mean square.
struct StepJumps {
    kick: f32,
    k2: f32,
    sum: f32,
}

// Adds jump `jp` (the cabin jumps by D_cabin du at t1 - after dt).
fn step_jumps_add(sj: ptr<function, StepJumps>, f: View, jp: Jump, t1: f32, dt: f32) {
    let dy = feed(f, OUT_CABIN, jp.du);
    let w = clamp(t1 - jp.t, 0.0, dt) / dt - 0.5;
    (*sj).kick = (*sj).kick + w * dy;
    (*sj).k2 = (*sj).k2 + w * (2.0 * (*sj).sum * dy + dy * dy);
    (*sj).sum = (*sj).sum + dy;
}

// The corrected a^2 sample given the step's end value a1 (StepJumps::square).
fn step_jumps_square(sj: StepJumps, a1: f32) -> f32 {
    return a1 * a1 + 2.0 * sj.kick * (a1 - sj.sum) + sj.k2;
}

// ---------------------------------------------------------------------------------
// Cabin metrics (metrics::Accumulator::observe): Wk, P-P, mean square, decimated record,
// vibration duration
// ---------------------------------------------------------------------------------

struct Sc {
    wk0: vec2<f32>,
    wk1: vec2<f32>,
    wk2: vec2<f32>,
    wk3: vec2<f32>,
    acc_max: f32,
    acc_min: f32,
    acc_sq: f32,
    acc_sq_c: f32,
    count: u32,
    pp_sign: i32,
    pp_cur: f32,
    pp_prev: f32,
    pp_count: u32,
    pp_max: f32,
    dec_sum: f32,
    dec_fill: u32,
    rec_n: u32,
    vd_peak: f32,
    vd_last: u32,
    vd_dlast: f32,
    vd_dnext: f32,
    vd_flags: u32,
}

fn load_sc(cb: u32) -> Sc {
    var s: Sc;
    s.wk0 = vec2<f32>(rf(cb + C_WK), rf(cb + C_WK + 1u));
    s.wk1 = vec2<f32>(rf(cb + C_WK + 2u), rf(cb + C_WK + 3u));
    s.wk2 = vec2<f32>(rf(cb + C_WK + 4u), rf(cb + C_WK + 5u));
    s.wk3 = vec2<f32>(rf(cb + C_WK + 6u), rf(cb + C_WK + 7u));
    s.acc_max = rf(cb + C_ACC_MAX);
    s.acc_min = rf(cb + C_ACC_MIN);
    s.acc_sq = rf(cb + C_ACC_SQ);
    s.acc_sq_c = rf(cb + C_ACC_SQ_C);
    s.count = rw[cb + C_COUNT];
    s.pp_sign = bitcast<i32>(rw[cb + C_PP_SIGN]);
    s.pp_cur = rf(cb + C_PP_CUR);
    s.pp_prev = rf(cb + C_PP_PREV);
    s.pp_count = rw[cb + C_PP_COUNT];
    s.pp_max = rf(cb + C_PP_MAX);
    s.dec_sum = rf(cb + C_DEC_SUM);
    s.dec_fill = rw[cb + C_DEC_FILL];
    s.rec_n = rw[cb + C_REC_N];
    s.vd_peak = rf(cb + C_VD_PEAK);
    s.vd_last = rw[cb + C_VD_LAST];
    s.vd_dlast = rf(cb + C_VD_DLAST);
    s.vd_dnext = rf(cb + C_VD_DNEXT);
    s.vd_flags = rw[cb + C_VD_FLAGS];
    return s;
}

fn store_sc(cb: u32, s: Sc) {
    wf(cb + C_WK, s.wk0.x);
    wf(cb + C_WK + 1u, s.wk0.y);
    wf(cb + C_WK + 2u, s.wk1.x);
    wf(cb + C_WK + 3u, s.wk1.y);
    wf(cb + C_WK + 4u, s.wk2.x);
    wf(cb + C_WK + 5u, s.wk2.y);
    wf(cb + C_WK + 6u, s.wk3.x);
    wf(cb + C_WK + 7u, s.wk3.y);
    wf(cb + C_ACC_MAX, s.acc_max);
    wf(cb + C_ACC_MIN, s.acc_min);
    wf(cb + C_ACC_SQ, s.acc_sq);
    wf(cb + C_ACC_SQ_C, s.acc_sq_c);
    rw[cb + C_COUNT] = s.count;
    rw[cb + C_PP_SIGN] = bitcast<u32>(s.pp_sign);
    wf(cb + C_PP_CUR, s.pp_cur);
    wf(cb + C_PP_PREV, s.pp_prev);
    rw[cb + C_PP_COUNT] = s.pp_count;
    wf(cb + C_PP_MAX, s.pp_max);
    wf(cb + C_DEC_SUM, s.dec_sum);
    rw[cb + C_DEC_FILL] = s.dec_fill;
    rw[cb + C_REC_N] = s.rec_n;
    wf(cb + C_VD_PEAK, s.vd_peak);
    rw[cb + C_VD_LAST] = s.vd_last;
    wf(cb + C_VD_DLAST, s.vd_dlast);
    wf(cb + C_VD_DNEXT, s.vd_dnext);
    rw[cb + C_VD_FLAGS] = s.vd_flags;
}

// One Wk section in modal form: s <- p s + x, y = c x + 2 Re(r s) (src/backend/gpu/wk.rs).
struct WkOut {
    y: f32,
    s: vec2<f32>,
}

fn wk_section(pr: f32, pi: f32, rr: f32, ri: f32, c: f32, s: vec2<f32>, x: f32) -> WkOut {
    var o: WkOut;
    o.s = vec2<f32>(pr * s.x - pi * s.y + x, pr * s.y + pi * s.x);
    o.y = c * x + 2.0 * (rr * o.s.x - ri * o.s.y);
    return o;
}

fn wk_step(vi: u32, sc: ptr<function, Sc>, x: f32) -> f32 {
    let a = wk_section(vrec[vi].wk_p_re[0], vrec[vi].wk_p_im[0], vrec[vi].wk_r_re[0], vrec[vi].wk_r_im[0], vrec[vi].wk_c[0], (*sc).wk0, x);
    (*sc).wk0 = a.s;
    let b = wk_section(vrec[vi].wk_p_re[1], vrec[vi].wk_p_im[1], vrec[vi].wk_r_re[1], vrec[vi].wk_r_im[1], vrec[vi].wk_c[1], (*sc).wk1, a.y);
    (*sc).wk1 = b.s;
    let c = wk_section(vrec[vi].wk_p_re[2], vrec[vi].wk_p_im[2], vrec[vi].wk_r_re[2], vrec[vi].wk_r_im[2], vrec[vi].wk_c[2], (*sc).wk2, b.y);
    (*sc).wk2 = c.s;
    let d = wk_section(vrec[vi].wk_p_re[3], vrec[vi].wk_p_im[3], vrec[vi].wk_r_re[3], vrec[vi].wk_r_im[3], vrec[vi].wk_c[3], (*sc).wk3, c.y);
    (*sc).wk3 = d.s;
    return d.y;
}

// HalfCyclePp::push's value, kept as count, max and the TOPK largest (in `rw`).
fn pp_record(cb: u32, sc: ptr<function, Sc>, v: f32) {
    let n = min((*sc).pp_count, TOPK);
    (*sc).pp_count = (*sc).pp_count + 1u;
    (*sc).pp_max = max((*sc).pp_max, v);
    let t = cb + C_TOP_PP;
    if (n == TOPK && v <= rf(t + TOPK - 1u)) {
        return;
    }
    var i = min(n, TOPK - 1u);
    loop {
        if (i == 0u) {
            break;
        }
        let up = rf(t + i - 1u);
        if (up >= v) {
            break;
        }
        wf(t + i, up);
        i = i - 1u;
    }
    wf(t + i, v);
}

// HalfCyclePp::push with the band PP_HYSTERESIS: a half-cycle ends only where the
// signal goes beyond the band on the other side; the first starts beyond the band and
// follows a half-cycle of peak 0 (rest).
fn pp_push(cb: u32, sc: ptr<function, Sc>, x: f32) {
    if (non_finite(x)) {
        return;
    }
    let mag = abs(x);
    if ((*sc).pp_sign == 0) {
        if (mag > PP_HYSTERESIS) {
            (*sc).pp_sign = select(-1, 1, x > 0.0);
            (*sc).pp_cur = mag;
        }
        return;
    }
    let along = select(-x, x, (*sc).pp_sign > 0);
    if (along > 0.0) {
        (*sc).pp_cur = max((*sc).pp_cur, mag);
    } else if (-along > PP_HYSTERESIS) {
        // pp_prev starts at 0: the rest before the first half-cycle.
        pp_record(cb, sc, (*sc).pp_prev + (*sc).pp_cur);
        (*sc).pp_prev = (*sc).pp_cur;
        (*sc).pp_sign = -(*sc).pp_sign;
        (*sc).pp_cur = mag;
    }
}

// Everything the cabin acceleration a of step k feeds (Accumulator::observe).
fn cabin(vi: u32, sc: ptr<function, Sc>, a: f32, sj: StepJumps, k: u32, in_window: bool) {
    let flags = vrec[vi].flags;
    var w = a;
    if ((flags & FLAG_WK) != 0u) {
        w = wk_step(vi, sc, a + sj.kick);
    }
    if (!in_window) {
        return;
    }
    let cb = vrec[vi].cold;
    (*sc).acc_max = max((*sc).acc_max, a);
    (*sc).acc_min = min((*sc).acc_min, a);
    let y = step_jumps_square(sj, a) - (*sc).acc_sq_c;
    let t = (*sc).acc_sq + y;
    (*sc).acc_sq_c = (t - (*sc).acc_sq) - y;
    (*sc).acc_sq = t;
    (*sc).count = (*sc).count + 1u;
    pp_push(cb, sc, w);
    // Decimator::push: block means of a + kick; a partial last block is dropped.
    (*sc).dec_sum = (*sc).dec_sum + (a + sj.kick);
    (*sc).dec_fill = (*sc).dec_fill + 1u;
    if ((*sc).dec_fill >= vrec[vi].dec_k) {
        if ((*sc).rec_n < vrec[vi].rec_cap) {
            wf(vrec[vi].rec + (*sc).rec_n, (*sc).dec_sum / f32((*sc).dec_fill));
        }
        (*sc).rec_n = (*sc).rec_n + 1u;
        (*sc).dec_sum = 0.0;
        (*sc).dec_fill = 0u;
    }
    // vibration_duration, streamed: the last sample above 10 % of the peak is the last
    // one above 10 % of the running peak once the peak is reached (earlier ones are
    // overwritten by the peak itself), so no history is needed.
    if (k >= vrec[vi].vd_first && k < vrec[vi].vd_end) {
        let d = abs(a);
        if (non_finite(d)) {
            (*sc).vd_flags = (*sc).vd_flags | VD_NONFINITE;
        } else {
            (*sc).vd_flags = (*sc).vd_flags | VD_ANY;
            (*sc).vd_peak = max((*sc).vd_peak, d);
            if (d > 0.1 * (*sc).vd_peak) {
                (*sc).vd_last = k;
                (*sc).vd_dlast = d;
                (*sc).vd_flags = (*sc).vd_flags & ~VD_NEXT;
            } else if (k == (*sc).vd_last + 1u && ((*sc).vd_flags & VD_NEXT) == 0u) {
                (*sc).vd_dnext = d;
                (*sc).vd_flags = (*sc).vd_flags | VD_NEXT;
            }
        }
    }
}

// ---------------------------------------------------------------------------------
// Rope stress metrics: extremes and streaming rainflow (metrics::fatigue::Counter)
// ---------------------------------------------------------------------------------

// Hot per-segment state.
struct Seg {
    dmax: f32,
    dmin: f32,
    last: f32,
    dir: f32,
}

// Counts one cycle (count 1) or half cycle (0.5) between reversals a and b of segment
// `seg` (fatigue words at fb): Miner damage on the Basquin curve, Goodman optional.
fn fat_count(vi: u32, f: View, seg: u32, fb: u32, a: f32, b: f32, count: f32) {
    let range = abs(a - b);
    var s = range;
    let flags = vrec[vi].flags;
    if ((flags & FLAG_GOODMAN) != 0u) {
        // The mean of the total stress: the segment's static stress is constant.
        let mean = blk[f.st + seg] + 0.5 * (a + b);
        let sect = seg / max((f.o - OUT_STRESS) / 4u, 1u);
        let strength = vrec[vi].strength[min(sect, 3u)];
        let r = max(mean, 0.0) / strength;
        if (r >= 1.0) {
            rw[fb + F_FLAGS] = rw[fb + F_FLAGS] | F_UNDEFINED;
            s = -1.0;
        } else {
            s = range / (1.0 - r);
        }
    }
    if (s >= 0.0) {
        let limit = select(0.0, vrec[vi].fat_endurance, (flags & FLAG_ENDURANCE) != 0u);
        if (s > limit) {
            let dmg = count * pow(s * vrec[vi].fat_inv_sref, vrec[vi].fat_m) * vrec[vi].fat_inv_nref;
            wf(fb + F_DAMAGE, rf(fb + F_DAMAGE) + dmg);
        }
    }
    wf(fb + F_CYCLES, rf(fb + F_CYCLES) + count);
    wf(fb + F_MAX_RANGE, max(rf(fb + F_MAX_RANGE), range));
}

// Channel::push: a reversal onto the stack and what it closes (ASTM E1049-85 5.4.4; with
// "repeat" the four-point rule keeps the oldest range in the residue). A full stack
// marks the variant for a rerun on the CPU.
fn fat_push(vi: u32, f: View, seg: u32, x: f32) {
    let cb = vrec[vi].cold;
    let fb = cb + C_LEN + seg * F_LEN;
    let st = fb + F_STACK;
    var n = rw[fb + F_DEPTH];
    if (n >= FATIGUE_STACK) {
        rw[cb + C_STATUS] = rw[cb + C_STATUS] | STATUS_FATIGUE_OVERFLOW;
        return;
    }
    wf(st + n, x);
    n = n + 1u;
    rw[fb + F_MAX_DEPTH] = max(rw[fb + F_MAX_DEPTH], n);
    let repeat = (vrec[vi].flags & FLAG_REPEAT) != 0u;
    loop {
        if (n < 3u) {
            break;
        }
        let s1 = rf(st + n - 1u);
        let s2 = rf(st + n - 2u);
        let s3 = rf(st + n - 3u);
        let x_r = abs(s1 - s2);
        let y_r = abs(s2 - s3);
        if (x_r < y_r) {
            break;
        }
        if (n == 3u) {
            // Range Y holds the starting point.
            if (repeat) {
                break;
            }
            fat_count(vi, f, seg, fb, s3, s2, 0.5);
            wf(st, s2);
            wf(st + 1u, s1);
            n = 2u;
            continue;
        }
        if (repeat && abs(s3 - rf(st + n - 4u)) < y_r) {
            break;
        }
        fat_count(vi, f, seg, fb, s3, s2, 1.0);
        wf(st + n - 3u, s1);
        n = n - 2u;
    }
    rw[fb + F_DEPTH] = n;
}

// The dynamic stress y of segment seg at step k (inside the window): extremes, and the
// rainflow counter's sample (the first window sample is its starting point).
fn stress(vi: u32, f: View, seg: u32, y: f32, k: u32, g: Seg) -> Seg {
    var o = g;
    o.dmax = max(o.dmax, y);
    o.dmin = min(o.dmin, y);
    if (k == vrec[vi].fw) {
        fat_push(vi, f, seg, y);
        o.last = y;
        o.dir = 0.0;
        return o;
    }
    let d = y - o.last;
    if (d * o.dir < 0.0) {
        // The previous sample was a peak or valley.
        fat_push(vi, f, seg, o.last);
    }
    if (d > 0.0) {
        o.dir = 1.0;
    } else if (d < 0.0) {
        o.dir = -1.0;
    }
    o.last = y;
    return o;
}

// ---------------------------------------------------------------------------------
// init: the start state of every variant (rest, or the host's steady state)
// ---------------------------------------------------------------------------------

@compute @workgroup_size(WG_INIT)
fn init(@builtin(global_invocation_id) gid: vec3<u32>) {
    let vi = gid.x;
    if (vi >= params.count) {
        return;
    }
    let cb = vrec[vi].cold;
    for (var i = 0u; i < C_LEN; i = i + 1u) {
        rw[cb + i] = 0u;
    }
    rw[cb + C_DONE] = vrec[vi].first;
    rw[cb + C_JFLAGS] = vrec[vi].jflags0;
    rw[cb + C_RAIL_M] = vrec[vi].railm0;
    wf(cb + C_PH_HI, vrec[vi].ph0_hi);
    wf(cb + C_PH_LO, vrec[vi].ph0_lo);
    for (var i = 0u; i < 8u; i = i + 1u) {
        wf(cb + C_WK + i, vrec[vi].wk_s0[i]);
    }
    rw[cb + C_ACC_MAX] = NEG_INF_BITS;
    rw[cb + C_ACC_MIN] = POS_INF_BITS;
    let s = vrec[vi].slots;
    let nst = vrec[vi].outputs - OUT_STRESS;
    for (var k = 0u; k < nst; k = k + 1u) {
        let fb = cb + C_LEN + k * F_LEN;
        for (var i = 0u; i < F_STACK; i = i + 1u) {
            rw[fb + i] = 0u;
        }
    }
    let hb = vrec[vi].hot;
    let hs = vrec[vi].hs;
    let z0 = vrec[vi].inp + HEADER_LEN;
    for (var j = 0u; j < 2u * s; j = j + 1u) {
        wf(hb + j * hs, inp[z0 + j]);
    }
    for (var k = 0u; k < nst; k = k + 1u) {
        let w = 2u * s + 4u * k;
        rw[hb + w * hs] = NEG_INF_BITS;
        rw[hb + (w + 1u) * hs] = POS_INF_BITS;
        rw[hb + (w + 2u) * hs] = 0u;
        rw[hb + (w + 3u) * hs] = 0u;
    }
}

// ---------------------------------------------------------------------------------
// rk4_lanes: one variant per invocation
// ---------------------------------------------------------------------------------

@compute @workgroup_size(WG_LANES)
fn rk4_lanes(@builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    if (wid.x >= params.tiles) {
        return;
    }
    let vi = work[wid.x * WG_LANES + lid];
    if (vi == NONE) {
        return;
    }
    let f = view(vi);
    let cb = vrec[vi].cold;
    let steps = vrec[vi].steps;
    let done = rw[cb + C_DONE];
    if (done >= steps) {
        return;
    }
    let last = min(steps, done + params.chunk);
    let hb = vrec[vi].inp;
    let ws = vrec[vi].ws;
    let dt = vrec[vi].dt;
    let hot = vrec[vi].hot;
    let hs = vrec[vi].hs;
    let e = load_exc(hb);
    let live = live_mask(e);
    let inc = vec2<f32>(vrec[vi].ecc_inc_hi, vrec[vi].ecc_inc_lo);
    var sc = load_sc(cb);
    var ph = vec2<f32>(rf(cb + C_PH_HI), rf(cb + C_PH_LO));
    var jumps = Jumps(rw[cb + C_JFLAGS], rw[cb + C_RAIL_M]);
    var u0 = signals(e, f32(done) * dt, ph.x + ph.y, jumps);
    let zi_off = f.s * hs;
    for (var k = done + 1u; k <= last; k = k + 1u) {
        let si = step_inputs(e, ph, inc, k, dt, jumps);
        var u1 = si.u1;
        let t1 = f32(k) * dt;
        for (var j = 0u; j < f.s; j = j + 1u) {
            let at = hot + j * hs;
            let z = slot_step(f, j, vec2<f32>(rf(at), rf(at + zi_off)), live, u0, si.uh, u1);
            wf(at, z.x);
            wf(at + zi_off, z.y);
        }
        var sj = StepJumps(0.0, 0.0, 0.0);
        if (next_jump(e, jumps) <= t1) {
            loop {
                if (next_jump(e, jumps) > t1) {
                    break;
                }
                let jp = take_jump(e, &jumps);
                step_jumps_add(&sj, f, jp, t1, dt);
                for (var j = 0u; j < f.s; j = j + 1u) {
                    let at = hot + j * hs;
                    let dz = jump_dz(f, j, jp, t1, dt);
                    wf(at, rf(at) + dz.x);
                    wf(at + zi_off, rf(at + zi_off) + dz.y);
                }
            }
            u1 = signals(e, t1, si.ph_1.x + si.ph_1.y, jumps);
        }
        let in_window = k >= ws;
        // Outside the window only the cabin acceleration is needed (for the Wk state).
        let blocks = select(1u, (f.o + 7u) / 8u, in_window);
        for (var b = 0u; b < blocks; b = b + 1u) {
            let q0 = 8u * b;
            var lo = vec4<f32>(feed(f, q0, u1), feed(f, q0 + 1u, u1), feed(f, q0 + 2u, u1), feed(f, q0 + 3u, u1));
            var hi = vec4<f32>(feed(f, q0 + 4u, u1), feed(f, q0 + 5u, u1), feed(f, q0 + 6u, u1), feed(f, q0 + 7u, u1));
            for (var j = 0u; j < f.s; j = j + 1u) {
                let at = hot + j * hs;
                let z = vec2<f32>(rf(at), rf(at + zi_off));
                let cr = f.czr + j * f.cs + q0;
                let ci = f.czi + j * f.cs + q0;
                lo = vec4<f32>(out_add(lo.x, blk[cr], blk[ci], z), out_add(lo.y, blk[cr + 1u], blk[ci + 1u], z),
                    out_add(lo.z, blk[cr + 2u], blk[ci + 2u], z), out_add(lo.w, blk[cr + 3u], blk[ci + 3u], z));
                hi = vec4<f32>(out_add(hi.x, blk[cr + 4u], blk[ci + 4u], z), out_add(hi.y, blk[cr + 5u], blk[ci + 5u], z),
                    out_add(hi.z, blk[cr + 6u], blk[ci + 6u], z), out_add(hi.w, blk[cr + 7u], blk[ci + 7u], z));
            }
            if (b == 0u) {
                cabin(vi, &sc, lo.x, sj, k, in_window);
            }
            if (!in_window) {
                continue;
            }
            for (var i = 0u; i < 8u; i = i + 1u) {
                let q = q0 + i;
                if (q < OUT_STRESS || q >= f.o) {
                    continue;
                }
                let y = select(lo[i & 3u], hi[i & 3u], i >= 4u);
                let seg = q - OUT_STRESS;
                let w = hot + (2u * f.s + 4u * seg) * hs;
                let g = Seg(rf(w), rf(w + hs), rf(w + 2u * hs), rf(w + 3u * hs));
                let n = stress(vi, f, seg, y, k, g);
                wf(w, n.dmax);
                wf(w + hs, n.dmin);
                wf(w + 2u * hs, n.last);
                wf(w + 3u * hs, n.dir);
            }
        }
        u0 = u1;
        ph = si.ph_1;
    }
    rw[cb + C_DONE] = last;
    wf(cb + C_PH_HI, ph.x);
    wf(cb + C_PH_LO, ph.y);
    rw[cb + C_JFLAGS] = jumps.flags;
    rw[cb + C_RAIL_M] = jumps.rail_m;
    store_sc(cb, sc);
}

// ---------------------------------------------------------------------------------
// rk4_group: one variant per workgroup. Invocations share the slot update (slots
// lid, lid + WG_GROUP, ...) and the output rows (outputs likewise) with z in workgroup
// memory, double-buffered so that one barrier per step separates the update from the
// reads; invocation 0 runs the cabin metrics.
// ---------------------------------------------------------------------------------

// z (re, im) of both buffers: [buffer][re / im][slot].
var<workgroup> wz: array<f32, 4 * MAX_SLOTS>;
var<workgroup> w_dmax: array<f32, MAX_OUTPUTS>;
var<workgroup> w_dmin: array<f32, MAX_OUTPUTS>;
var<workgroup> w_last: array<f32, MAX_OUTPUTS>;
var<workgroup> w_dir: array<f32, MAX_OUTPUTS>;
var<workgroup> wg_vi: u32;
var<workgroup> wg_done: u32;

@compute @workgroup_size(WG_GROUP)
fn rk4_group(@builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    if (lid == 0u) {
        var v = NONE;
        if (wid.x < params.groups) {
            v = work[params.tiles * WG_LANES + wid.x];
        }
        wg_vi = v;
        if (v != NONE) {
            wg_done = rw[vrec[v].cold + C_DONE];
        }
    }
    let vi = workgroupUniformLoad(&wg_vi);
    if (vi == NONE) {
        return;
    }
    let done = workgroupUniformLoad(&wg_done);
    let steps = vrec[vi].steps;
    if (done >= steps) {
        return;
    }
    let f = view(vi);
    let last = min(steps, done + params.chunk);
    let cb = vrec[vi].cold;
    let hb = vrec[vi].inp;
    let ws = vrec[vi].ws;
    let dt = vrec[vi].dt;
    let hot = vrec[vi].hot;
    let hs = vrec[vi].hs;
    let nst = f.o - OUT_STRESS;
    for (var j = lid; j < f.s; j = j + WG_GROUP) {
        wz[j] = rf(hot + j * hs);
        wz[MAX_SLOTS + j] = rf(hot + (f.s + j) * hs);
    }
    for (var k = lid; k < nst; k = k + WG_GROUP) {
        let w = hot + (2u * f.s + 4u * k) * hs;
        w_dmax[k] = rf(w);
        w_dmin[k] = rf(w + hs);
        w_last[k] = rf(w + 2u * hs);
        w_dir[k] = rf(w + 3u * hs);
    }
    let e = load_exc(hb);
    let live = live_mask(e);
    let inc = vec2<f32>(vrec[vi].ecc_inc_hi, vrec[vi].ecc_inc_lo);
    var ph = vec2<f32>(rf(cb + C_PH_HI), rf(cb + C_PH_LO));
    // Every invocation keeps the same copy of the jump state.
    var jumps = Jumps(rw[cb + C_JFLAGS], rw[cb + C_RAIL_M]);
    var sc: Sc;
    if (lid == 0u) {
        sc = load_sc(cb);
    }
    var u0 = signals(e, f32(done) * dt, ph.x + ph.y, jumps);
    // The buffer holding the current z: 0 or 2 MAX_SLOTS.
    var cur = 0u;
    workgroupBarrier();
    for (var k = done + 1u; k <= last; k = k + 1u) {
        let si = step_inputs(e, ph, inc, k, dt, jumps);
        var u1 = si.u1;
        let t1 = f32(k) * dt;
        let nxt = 2u * MAX_SLOTS - cur;
        for (var j = lid; j < f.s; j = j + WG_GROUP) {
            let z = slot_step(f, j, vec2<f32>(wz[cur + j], wz[cur + MAX_SLOTS + j]), live, u0, si.uh, u1);
            wz[nxt + j] = z.x;
            wz[nxt + MAX_SLOTS + j] = z.y;
        }
        var sj = StepJumps(0.0, 0.0, 0.0);
        if (next_jump(e, jumps) <= t1) {
            // Each invocation adds the jumps to the slots it owns.
            loop {
                if (next_jump(e, jumps) > t1) {
                    break;
                }
                let jp = take_jump(e, &jumps);
                step_jumps_add(&sj, f, jp, t1, dt);
                for (var j = lid; j < f.s; j = j + WG_GROUP) {
                    let dz = jump_dz(f, j, jp, t1, dt);
                    wz[nxt + j] = wz[nxt + j] + dz.x;
                    wz[nxt + MAX_SLOTS + j] = wz[nxt + MAX_SLOTS + j] + dz.y;
                }
            }
            u1 = signals(e, t1, si.ph_1.x + si.ph_1.y, jumps);
        }
        // The only barrier of the step: the next step writes the other buffer.
        workgroupBarrier();
        cur = nxt;
        let in_window = k >= ws;
        let no = select(1u, f.o, in_window);
        for (var q = lid; q < no; q = q + WG_GROUP) {
            var acc = feed(f, q, u1);
            for (var j = 0u; j < f.s; j = j + 1u) {
                let z = vec2<f32>(wz[cur + j], wz[cur + MAX_SLOTS + j]);
                acc = out_add(acc, blk[f.czr + j * f.cs + q], blk[f.czi + j * f.cs + q], z);
            }
            if (q == OUT_CABIN) {
                cabin(vi, &sc, acc, sj, k, in_window);
            } else if (q >= OUT_STRESS) {
                let seg = q - OUT_STRESS;
                let n = stress(vi, f, seg, acc, k, Seg(w_dmax[seg], w_dmin[seg], w_last[seg], w_dir[seg]));
                w_dmax[seg] = n.dmax;
                w_dmin[seg] = n.dmin;
                w_last[seg] = n.last;
                w_dir[seg] = n.dir;
            }
        }
        u0 = u1;
        ph = si.ph_1;
    }
    workgroupBarrier();
    for (var j = lid; j < f.s; j = j + WG_GROUP) {
        wf(hot + j * hs, wz[cur + j]);
        wf(hot + (f.s + j) * hs, wz[cur + MAX_SLOTS + j]);
    }
    for (var k = lid; k < nst; k = k + WG_GROUP) {
        let w = hot + (2u * f.s + 4u * k) * hs;
        wf(w, w_dmax[k]);
        wf(w + hs, w_dmin[k]);
        wf(w + 2u * hs, w_last[k]);
        wf(w + 3u * hs, w_dir[k]);
    }
    if (lid == 0u) {
        rw[cb + C_DONE] = last;
        wf(cb + C_PH_HI, ph.x);
        wf(cb + C_PH_LO, ph.y);
        rw[cb + C_JFLAGS] = jumps.flags;
        rw[cb + C_RAIL_M] = jumps.rail_m;
        store_sc(cb, sc);
    }
}
