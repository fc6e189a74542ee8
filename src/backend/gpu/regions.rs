//! Owns the word layout of the per-variant read-write regions the shader keeps between
//! dispatches and the host reads back (one definition: the WGSL side gets these indices
//! as generated constants, see [`wgsl_constants`]). Every word is a `u32`; floats are
//! stored by bit pattern.
//!
//! ```text
//! cold   [C_LEN]                    scalars: step counter, phases, Wk state, acceleration
//!                                   sums, P-P state, decimator, duration tracker, top-k
//! fatigue [stresses x F_LEN]        per segment: depth, damage, cycles, largest range,
//!                                   flags, deepest stack, the reversal stack
//! record [rec_cap]                  the decimated cabin acceleration (spectrum)
//! hot    [(2 S + 4 stresses) lanes]  per step: z (re, im) and per segment the dynamic
//!                                   stress max, min, latest sample, direction
//! ```
//!
//! The hot words of variant v are at `hot + k * hot_stride` (k the word index above): a
//! variant alone (`hot_stride` 1, the per-workgroup kernel) or the lanes of one
//! workgroup interleaved word by word (`hot_stride` = lanes, the per-lane kernel), so the
//! lanes of a workgroup read consecutive addresses each step.

/// Cold scalar word indices.
pub mod c {
    /// Steps done (the state is at t = DONE dt).
    pub const DONE: usize = 0;
    /// `excitation::Jumps` flags (bit 0 rail pulse up, bit 1 braking cut) and joint index.
    pub const JFLAGS: usize = 1;
    pub const RAIL_M: usize = 2;
    /// Eccentric phase at DONE, turns in [0, 1), float-float.
    pub const PH_HI: usize = 3;
    pub const PH_LO: usize = 4;
    /// Wk modal state, (re, im) per section: 8 words.
    pub const WK: usize = 5;
    pub const ACC_MAX: usize = 13;
    pub const ACC_MIN: usize = 14;
    /// Kahan sum of the squared cabin acceleration and its compensation.
    pub const ACC_SQ: usize = 15;
    pub const ACC_SQ_C: usize = 16;
    /// Window samples taken.
    pub const COUNT: usize = 17;
    /// Half-cycle P-P state (`metrics::signal::HalfCyclePp`).
    pub const PP_SIGN: usize = 18;
    pub const PP_CUR: usize = 19;
    pub const PP_PREV: usize = 20;
    pub const PP_COUNT: usize = 21;
    pub const PP_MAX: usize = 22;
    /// Decimator: running block sum, samples in it, block means written.
    pub const DEC_SUM: usize = 23;
    pub const DEC_FILL: usize = 24;
    pub const REC_N: usize = 25;
    /// Vibration duration: peak |a|, last step above 10 % of it, |a| there and at the
    /// next step, flags ([`VD_ANY`], [`VD_NEXT`], [`VD_NONFINITE`]).
    pub const VD_PEAK: usize = 26;
    pub const VD_LAST: usize = 27;
    pub const VD_DLAST: usize = 28;
    pub const VD_DNEXT: usize = 29;
    pub const VD_FLAGS: usize = 30;
    /// [`STATUS_FATIGUE_OVERFLOW`] and friends.
    pub const STATUS: usize = 31;
    /// The [`TOPK`](super::TOPK) largest P-P values, descending: the last cold words
    /// (see [`COLD_LEN`](super::COLD_LEN)).
    pub const TOP_PP: usize = 32;

    pub const VD_ANY: u32 = 1;
    pub const VD_NEXT: u32 = 2;
    pub const VD_NONFINITE: u32 = 4;
    /// A segment's reversal stack overflowed: the variant reruns on the CPU.
    pub const STATUS_FATIGUE_OVERFLOW: u32 = 1;
}

/// How many of the largest Wk P-P values each variant keeps for the A95 percentile (the
/// words from [`c::TOP_PP`] on).
pub const TOPK: usize = 32;

/// Words in the cold scalars.
pub const COLD_LEN: usize = c::TOP_PP + TOPK;

/// Per-segment fatigue word indices.
pub mod f {
    /// Entries on the reversal stack.
    pub const DEPTH: usize = 0;
    pub const DAMAGE: usize = 1;
    pub const CYCLES: usize = 2;
    pub const MAX_RANGE: usize = 3;
    /// Bit 0: some cycle's damage undefined (Goodman mean >= strength).
    pub const FLAGS: usize = 4;
    /// Deepest the stack has been.
    pub const MAX_DEPTH: usize = 5;
    /// The stack (dynamic stress, Pa; the static stress is constant per segment, so the
    /// ranges are those of the total stress).
    pub const STACK: usize = 6;
    pub const UNDEFINED: u32 = 1;
}

/// Reversals each segment's stack holds on the GPU. Measured need (`fatigue_stack_depth`
/// of the CPU path): 5 to 15 on the paper preset's scenarios at 10 s, at most 17 on
/// `sweeps/paper.toml`; a deeper history overflows and that variant reruns on the CPU.
pub const FATIGUE_STACK: usize = 32;

/// Words per segment in the fatigue region.
pub const F_LEN: usize = f::STACK + FATIGUE_STACK;

/// Hot words per variant with `slots` slots and `stresses` segments.
pub fn hot_words(slots: usize, stresses: usize) -> usize {
    2 * slots + 4 * stresses
}

/// Cold + fatigue words of a variant (the record follows).
pub fn cold_words(stresses: usize) -> usize {
    COLD_LEN + stresses * F_LEN
}

/// WGSL constants mirroring this module.
pub fn wgsl_constants() -> String {
    let mut s =
        String::from("// Generated from src/backend/gpu/regions.rs: do not edit by hand.\n");
    for (name, v) in [
        ("C_DONE", c::DONE),
        ("C_JFLAGS", c::JFLAGS),
        ("C_RAIL_M", c::RAIL_M),
        ("C_PH_HI", c::PH_HI),
        ("C_PH_LO", c::PH_LO),
        ("C_WK", c::WK),
        ("C_ACC_MAX", c::ACC_MAX),
        ("C_ACC_MIN", c::ACC_MIN),
        ("C_ACC_SQ", c::ACC_SQ),
        ("C_ACC_SQ_C", c::ACC_SQ_C),
        ("C_COUNT", c::COUNT),
        ("C_PP_SIGN", c::PP_SIGN),
        ("C_PP_CUR", c::PP_CUR),
        ("C_PP_PREV", c::PP_PREV),
        ("C_PP_COUNT", c::PP_COUNT),
        ("C_PP_MAX", c::PP_MAX),
        ("C_DEC_SUM", c::DEC_SUM),
        ("C_DEC_FILL", c::DEC_FILL),
        ("C_REC_N", c::REC_N),
        ("C_VD_PEAK", c::VD_PEAK),
        ("C_VD_LAST", c::VD_LAST),
        ("C_VD_DLAST", c::VD_DLAST),
        ("C_VD_DNEXT", c::VD_DNEXT),
        ("C_VD_FLAGS", c::VD_FLAGS),
        ("C_STATUS", c::STATUS),
        ("C_TOP_PP", c::TOP_PP),
        ("C_LEN", COLD_LEN),
        ("F_DEPTH", f::DEPTH),
        ("F_DAMAGE", f::DAMAGE),
        ("F_CYCLES", f::CYCLES),
        ("F_MAX_RANGE", f::MAX_RANGE),
        ("F_FLAGS", f::FLAGS),
        ("F_MAX_DEPTH", f::MAX_DEPTH),
        ("F_STACK", f::STACK),
        ("F_LEN", F_LEN),
        ("FATIGUE_STACK", FATIGUE_STACK),
        ("TOPK", TOPK),
    ] {
        s.push_str(&format!("const {name}: u32 = {v}u;\n"));
    }
    for (name, v) in [
        ("VD_ANY", c::VD_ANY),
        ("VD_NEXT", c::VD_NEXT),
        ("VD_NONFINITE", c::VD_NONFINITE),
        ("STATUS_FATIGUE_OVERFLOW", c::STATUS_FATIGUE_OVERFLOW),
        ("F_UNDEFINED", f::UNDEFINED),
    ] {
        s.push_str(&format!("const {name}: u32 = {v}u;\n"));
    }
    s
}
