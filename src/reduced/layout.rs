//! The packed per-variant reduced model: ONE flat array layout shared by the CPU
//! integrator (f64) and the WGSL shaders (f32). Everything a run needs is inside: the
//! discrete RK4 propagator per complex mode, the output rows, the feedthrough, the static
//! stresses and the excitation constants. The WGSL side receives these offsets as
//! generated constants (`wgsl_constants`), so there is no second definition to drift.
//!
//! ```text
//! [0 .. HEADER)                       header (indices below; integers stored exactly)
//! [p_re .. +S), [p_im .. +S)          P_j = 1 + x + x^2/2 + x^3/6 + x^4/24, x = dt lambda_j
//! [lam_re .. +S), [lam_im .. +S)      lambda_j (for the exact forced term of an input jump)
//! a(w, i, part) for w in {0, h, 1}    RK4 input weights per slot (S each), input i, re / im
//! cz_re / cz_im  [S x Op]             output k of slot j at [j * Op + k]; y = Re(sum cz z)
//! d              [INPUTS x O]         feedthrough of input i to output k at [i * O + k]
//! static_top / static_bottom [O - 2]  static stress of each segment, Pa
//! ```
//! S = slots (complex modes), O = outputs (cabin acc, frame acc, 4n segment stresses),
//! Op = O rounded up to a multiple of [`OUTPUT_BLOCK`] (zero padding), so the integrator
//! can keep a block of outputs in registers while it runs over the slots.
//!
//! Three parts by what they depend on (the GPU uploads each shared part once):
//!
//! - the header [`Layout::header`] `[0, HEADER)`: per variant (excitation, window, grid);
//! - the dynamics block [`Layout::dynamics_block`] `[p_re, cz_re)`: P, lambda and the RK4
//!   weights, a function of the modal model and dt only (shared by the variants of one
//!   model that run at one step);
//! - the model block [`Layout::model_block`] `[cz_re, len)`: cz, d and the static
//!   stresses, a function of the modal model only (not of dt, speed or excitation), so
//!   every variant of one model (`simulate::model_key`) has the same bytes there.
//!
//! Offsets stored in the header (`h::OFF_*`) are from the start of the whole variant; a
//! reader holding a block alone subtracts the block's start (`h::OFF_P_RE` or
//! `h::OFF_CZ_RE`). Nothing depends on the order of the slots.

use crate::excitation::INPUTS;

/// Bump when the meaning or order of any field changes.
pub const LAYOUT_VERSION: u32 = 3;

/// Outputs are accumulated in blocks of this many (the cz stride is a multiple of it).
pub const OUTPUT_BLOCK: usize = 8;

/// Header field indices.
pub mod h {
    pub const VERSION: usize = 0;
    pub const SLOTS: usize = 1;
    pub const OUTPUTS: usize = 2;
    /// n, segments per rope section.
    pub const SEGMENTS: usize = 3;
    pub const DT: usize = 4;
    pub const STEPS: usize = 5;
    /// First step index (1-based: the state after step k is at t = k dt) inside the window.
    pub const WINDOW_START: usize = 6;
    /// Hoist rope breaking strength, Pa.
    pub const BREAKING: usize = 7;
    pub const ECC_ON: usize = 8;
    pub const ECC_K: usize = 9;
    pub const ECC_C: usize = 10;
    pub const OMEGA: usize = 11;
    pub const PHASE: usize = 12;
    pub const BRK_ON: usize = 13;
    pub const TORQUE: usize = 14;
    pub const BRK_START: usize = 15;
    pub const RISE: usize = 16;
    pub const HOLD: usize = 17;
    pub const END: usize = 18;
    pub const DECAY: usize = 19;
    pub const RAIL_ON: usize = 20;
    pub const STEP: usize = 21;
    pub const RAIL_START: usize = 22;
    pub const PERIOD: usize = 23;
    pub const PULSE: usize = 24;
    pub const RECT: usize = 25;
    pub const K3: usize = 26;
    pub const C3: usize = 27;
    pub const K4: usize = 28;
    pub const C4: usize = 29;
    /// Offsets of the arrays below, so readers (the shader) need no layout arithmetic.
    pub const OFF_P_RE: usize = 30;
    pub const OFF_P_IM: usize = 31;
    pub const OFF_A: usize = 32;
    pub const OFF_CZ_RE: usize = 33;
    pub const OFF_CZ_IM: usize = 34;
    pub const OFF_D: usize = 35;
    pub const OFF_ST_TOP: usize = 36;
    pub const OFF_ST_BOT: usize = 37;
    /// Row stride of cz: outputs rounded up to a multiple of OUTPUT_BLOCK.
    pub const CZ_STRIDE: usize = 38;
    /// Time at which the eccentric phase is PHASE (the window opening), s.
    pub const ECC_T0: usize = 39;
    /// 1: the run starts from the periodic steady state of the eccentric input at
    /// FIRST_STEP (see `integrate::steady_state`); 0: from rest (z = 0) at FIRST_STEP = 0.
    pub const STEADY: usize = 40;
    /// Steps 1..=FIRST_STEP are not integrated: the state at t = FIRST_STEP dt is the
    /// initial state (exact: no transient input acts before the window opens).
    pub const FIRST_STEP: usize = 41;
    pub const OFF_LAM_RE: usize = 42;
    pub const OFF_LAM_IM: usize = 43;
    /// Number of header fields (44..48 reserved).
    pub const LEN: usize = 48;
}

/// Output rows in packed order.
pub const OUT_CABIN: usize = 0;
pub const OUT_FRAME: usize = 1;
/// First stress output; stresses follow in loop order, section by section.
pub const OUT_STRESS: usize = 2;

/// Which RK4 weight block.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Weight {
    /// Forcing at t.
    Start = 0,
    /// Forcing at t + dt/2.
    Half = 1,
    /// Forcing at t + dt.
    End = 2,
}

/// Offsets of one variant's arrays, from its slot and output counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    pub slots: usize,
    pub outputs: usize,
}

impl Layout {
    pub fn new(slots: usize, outputs: usize) -> Layout {
        Layout { slots, outputs }
    }

    /// Outputs for n segments per section.
    pub fn outputs_for(segments: usize) -> usize {
        OUT_STRESS + 4 * segments
    }

    pub fn p_re(&self) -> usize {
        h::LEN
    }
    pub fn p_im(&self) -> usize {
        h::LEN + self.slots
    }
    pub fn lam_re(&self) -> usize {
        h::LEN + 2 * self.slots
    }
    pub fn lam_im(&self) -> usize {
        h::LEN + 3 * self.slots
    }
    /// Start of the (re, im) block of RK4 weight `w` for input `i`.
    pub fn a(&self, w: Weight, input: usize, imag: bool) -> usize {
        h::LEN + 4 * self.slots + ((w as usize * INPUTS + input) * 2 + imag as usize) * self.slots
    }
    pub fn cz_re(&self) -> usize {
        h::LEN + 4 * self.slots + 6 * INPUTS * self.slots
    }
    /// Row stride of the cz arrays.
    pub fn cz_stride(&self) -> usize {
        self.outputs.div_ceil(OUTPUT_BLOCK) * OUTPUT_BLOCK
    }
    pub fn cz_im(&self) -> usize {
        self.cz_re() + self.slots * self.cz_stride()
    }
    pub fn d(&self) -> usize {
        self.cz_im() + self.slots * self.cz_stride()
    }
    pub fn static_top(&self) -> usize {
        self.d() + INPUTS * self.outputs
    }
    pub fn static_bottom(&self) -> usize {
        self.static_top() + self.stresses()
    }
    pub fn stresses(&self) -> usize {
        self.outputs - OUT_STRESS
    }
    /// Total length of one packed variant.
    pub fn len(&self) -> usize {
        self.static_bottom() + self.stresses()
    }

    /// The per-variant header.
    pub fn header(&self) -> std::ops::Range<usize> {
        0..h::LEN
    }

    /// P, lambda and the RK4 weights: depends on the modal model and dt only.
    pub fn dynamics_block(&self) -> std::ops::Range<usize> {
        self.p_re()..self.cz_re()
    }

    /// cz, d and the static stresses: depends on the modal model only (see the module
    /// documentation), identical for every variant of one model.
    pub fn model_block(&self) -> std::ops::Range<usize> {
        self.cz_re()..self.len()
    }
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Reads the layout back from a packed header.
    pub fn from_header<T: Copy + Into<f64>>(data: &[T]) -> Option<Layout> {
        if data.len() < h::LEN {
            return None;
        }
        let version = data[h::VERSION].into();
        if version != LAYOUT_VERSION as f64 {
            return None;
        }
        let l = Layout::new(
            data[h::SLOTS].into() as usize,
            data[h::OUTPUTS].into() as usize,
        );
        (data.len() >= l.len()).then_some(l)
    }

    /// WGSL constants mirroring this module (prepended to every shader).
    pub fn wgsl_constants() -> String {
        let mut s = String::new();
        s.push_str("// Generated from src/reduced/layout.rs: do not edit by hand.\n");
        s.push_str(&format!(
            "const LAYOUT_VERSION: u32 = {}u;\n",
            LAYOUT_VERSION
        ));
        s.push_str(&format!("const INPUTS: u32 = {}u;\n", INPUTS));
        s.push_str(&format!("const HEADER_LEN: u32 = {}u;\n", h::LEN));
        for (name, v) in [
            ("H_VERSION", h::VERSION),
            ("H_SLOTS", h::SLOTS),
            ("H_OUTPUTS", h::OUTPUTS),
            ("H_SEGMENTS", h::SEGMENTS),
            ("H_DT", h::DT),
            ("H_STEPS", h::STEPS),
            ("H_WINDOW_START", h::WINDOW_START),
            ("H_BREAKING", h::BREAKING),
            ("H_ECC_ON", h::ECC_ON),
            ("H_ECC_K", h::ECC_K),
            ("H_ECC_C", h::ECC_C),
            ("H_OMEGA", h::OMEGA),
            ("H_PHASE", h::PHASE),
            ("H_BRK_ON", h::BRK_ON),
            ("H_TORQUE", h::TORQUE),
            ("H_BRK_START", h::BRK_START),
            ("H_RISE", h::RISE),
            ("H_HOLD", h::HOLD),
            ("H_END", h::END),
            ("H_DECAY", h::DECAY),
            ("H_RAIL_ON", h::RAIL_ON),
            ("H_STEP", h::STEP),
            ("H_RAIL_START", h::RAIL_START),
            ("H_PERIOD", h::PERIOD),
            ("H_PULSE", h::PULSE),
            ("H_RECT", h::RECT),
            ("H_K3", h::K3),
            ("H_C3", h::C3),
            ("H_K4", h::K4),
            ("H_C4", h::C4),
            ("H_OFF_P_RE", h::OFF_P_RE),
            ("H_OFF_P_IM", h::OFF_P_IM),
            ("H_OFF_A", h::OFF_A),
            ("H_OFF_CZ_RE", h::OFF_CZ_RE),
            ("H_OFF_CZ_IM", h::OFF_CZ_IM),
            ("H_OFF_D", h::OFF_D),
            ("H_OFF_ST_TOP", h::OFF_ST_TOP),
            ("H_OFF_ST_BOT", h::OFF_ST_BOT),
            ("H_CZ_STRIDE", h::CZ_STRIDE),
            ("H_ECC_T0", h::ECC_T0),
            ("H_STEADY", h::STEADY),
            ("H_FIRST_STEP", h::FIRST_STEP),
            ("H_OFF_LAM_RE", h::OFF_LAM_RE),
            ("H_OFF_LAM_IM", h::OFF_LAM_IM),
            ("OUT_CABIN", OUT_CABIN),
            ("OUT_FRAME", OUT_FRAME),
            ("OUT_STRESS", OUT_STRESS),
        ] {
            s.push_str(&format!("const {name}: u32 = {v}u;\n"));
        }
        s
    }
}
