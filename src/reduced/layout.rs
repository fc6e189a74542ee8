//! The packed per-variant reduced model: ONE flat array layout shared by the CPU
//! integrator (f64) and the WGSL shaders (f32). Everything a run needs is inside: the
//! discrete RK4 propagator per complex mode, the output rows, the feedthrough, the static
//! stresses and the excitation constants. The header is declared once (`header!`, and
//! the excitation's fields in it once, `excitation_header!`): the packer, the CPU reader
//! and the WGSL side's constants, `struct Exc` and `load_exc` (`wgsl_constants`,
//! `wgsl_excitation`) are generated from it, so there is no second definition to drift.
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

use crate::excitation::{Excitation, INPUTS};

/// Bump when the meaning or order of any field changes.
pub const LAYOUT_VERSION: u32 = 3;

/// Outputs are accumulated in blocks of this many (the cz stride is a multiple of it).
pub const OUTPUT_BLOCK: usize = 8;

/// Declares the header fields once: each becomes a constant of [`h`] (its index) and an
/// entry of `h::FIELDS`, from which the shader's `H_*` constants are generated.
macro_rules! header {
    ($(#[$len_doc:meta])* LEN = $len:literal; $($(#[$doc:meta])* $name:ident = $at:literal;)*) => {
        /// Header field indices.
        pub mod h {
            $($(#[$doc])* pub const $name: usize = $at;)*
            $(#[$len_doc])*
            pub const LEN: usize = $len;
            /// Every field by name, in index order (the shader gets each as `H_<name>`).
            pub const FIELDS: &[(&str, usize)] = &[$((stringify!($name), $name)),*];
        }
    };
}

header! {
    /// Number of header fields (44..48 reserved).
    LEN = 48;
    VERSION = 0;
    SLOTS = 1;
    OUTPUTS = 2;
    /// n, segments per rope section.
    SEGMENTS = 3;
    DT = 4;
    STEPS = 5;
    /// First step index (1-based: the state after step k is at t = k dt) inside the window.
    WINDOW_START = 6;
    /// Hoist rope breaking strength, Pa.
    BREAKING = 7;
    ECC_ON = 8;
    ECC_K = 9;
    ECC_C = 10;
    OMEGA = 11;
    PHASE = 12;
    BRK_ON = 13;
    TORQUE = 14;
    BRK_START = 15;
    RISE = 16;
    HOLD = 17;
    END = 18;
    DECAY = 19;
    RAIL_ON = 20;
    /// Rail joint step height, m.
    RAIL_STEP = 21;
    RAIL_START = 22;
    PERIOD = 23;
    PULSE = 24;
    RECT = 25;
    K3 = 26;
    C3 = 27;
    K4 = 28;
    C4 = 29;
    /// Offsets of the arrays below, so readers (the shader) need no layout arithmetic.
    OFF_P_RE = 30;
    OFF_P_IM = 31;
    OFF_A = 32;
    OFF_CZ_RE = 33;
    OFF_CZ_IM = 34;
    OFF_D = 35;
    OFF_ST_TOP = 36;
    OFF_ST_BOT = 37;
    /// Row stride of cz: outputs rounded up to a multiple of OUTPUT_BLOCK.
    CZ_STRIDE = 38;
    /// Time at which the eccentric phase is PHASE (the window opening), s.
    ECC_T0 = 39;
    /// 1: the run starts from the periodic steady state of the eccentric input at
    /// FIRST_STEP (see `integrate::steady_state`); 0: from rest (z = 0) at FIRST_STEP = 0.
    STEADY = 40;
    /// Steps 1..=FIRST_STEP are not integrated: the state at t = FIRST_STEP dt is the
    /// initial state (exact: no transient input acts before the window opens).
    FIRST_STEP = 41;
    OFF_LAM_RE = 42;
    OFF_LAM_IM = 43;
}

// Every field inside the header, each index once.
const _: () = {
    let f = h::FIELDS;
    let mut i = 0;
    while i < f.len() {
        assert!(f[i].1 < h::LEN);
        let mut j = 0;
        while j < i {
            assert!(f[i].1 != f[j].1);
            j += 1;
        }
        i += 1;
    }
};

/// How an excitation field is stored in the header: `value` as is, `flag` as 1.0 / 0.0.
macro_rules! stored {
    (read value, $x:expr) => {
        $x
    };
    (read flag, $x:expr) => {
        $x != 0.0
    };
    (write value, $x:expr) => {
        $x
    };
    (write flag, $x:expr) => {
        if $x {
            1.0
        } else {
            0.0
        }
    };
    (is_flag value) => {
        false
    };
    (is_flag flag) => {
        true
    };
}

/// Declares the excitation's header fields once, each as `header field => field of
/// Excitation: how it is stored`: the packer ([`Excitation::write_header`]), the reader
/// ([`Excitation::from_header`], which must name every field of the struct) and the
/// shader's `Exc` struct with its loader ([`Layout::wgsl_excitation`]) are generated from
/// the one list.
macro_rules! excitation_header {
    ($($at:ident => $field:ident: $kind:ident,)*) => {
        impl Excitation {
            /// Reads the excitation constants back from a packed header.
            pub fn from_header(d: &[f64]) -> Excitation {
                Excitation {
                    $($field: stored!(read $kind, d[h::$at]),)*
                }
            }

            /// Writes the excitation constants into a packed header.
            pub fn write_header(&self, d: &mut [f64]) {
                $(d[h::$at] = stored!(write $kind, self.$field);)*
            }
        }

        /// The shader's view of each excitation field: (member of `Exc`, header field,
        /// stored as a flag).
        const EXCITATION_FIELDS: &[(&str, &str, bool)] =
            &[$((stringify!($field), stringify!($at), stored!(is_flag $kind)),)*];
    };
}

excitation_header! {
    ECC_ON => eccentric: flag,
    ECC_K => ecc_k: value,
    ECC_C => ecc_c: value,
    OMEGA => omega: value,
    PHASE => phase: value,
    ECC_T0 => phase_t0: value,
    BRK_ON => braking: flag,
    TORQUE => torque_max: value,
    BRK_START => brake_start: value,
    RISE => rise: value,
    HOLD => hold_end: value,
    END => end: value,
    DECAY => decay: value,
    RAIL_ON => rail: flag,
    RAIL_STEP => rail_step: value,
    RAIL_START => rail_start: value,
    PERIOD => period: value,
    PULSE => pulse: value,
    RECT => rectangular: flag,
    K3 => k3: value,
    C3 => c3: value,
    K4 => k4: value,
    C4 => c4: value,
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
        for &(name, v) in h::FIELDS {
            s.push_str(&format!("const H_{name}: u32 = {v}u;\n"));
        }
        for (name, v) in [
            ("OUT_CABIN", OUT_CABIN),
            ("OUT_FRAME", OUT_FRAME),
            ("OUT_STRESS", OUT_STRESS),
        ] {
            s.push_str(&format!("const {name}: u32 = {v}u;\n"));
        }
        s
    }

    /// The shader's view of the excitation header: `struct Exc` (one member per field of
    /// [`Excitation`], f32 or bool) and `fn load_exc(b: u32) -> Exc`, which reads the
    /// header that starts at word `b` of the shader's `inp` binding.
    pub fn wgsl_excitation() -> String {
        let mut s = String::from(
            "// Generated from src/reduced/layout.rs (excitation_header!): do not edit by hand.\n",
        );
        s.push_str("struct Exc {\n");
        for &(member, _, flag) in EXCITATION_FIELDS {
            let ty = if flag { "bool" } else { "f32" };
            s.push_str(&format!("    {member}: {ty},\n"));
        }
        s.push_str("}\n\nfn load_exc(b: u32) -> Exc {\n    var e: Exc;\n");
        for &(member, at, flag) in EXCITATION_FIELDS {
            let test = if flag { " != 0.0" } else { "" };
            s.push_str(&format!("    e.{member} = inp[b + H_{at}]{test};\n"));
        }
        s.push_str("    return e;\n}\n");
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{Params, PulseShape};

    #[test]
    fn the_excitation_header_reads_back_what_was_written() {
        let mut p = Params::paper();
        let x = &mut p.excitation;
        (x.eccentric.enabled, x.braking.enabled, x.rail.enabled) = (true, false, true);
        x.rail.shape = PulseShape::Rectangular;
        let e = Excitation::new(&p);
        let mut d = vec![f64::NAN; h::LEN];
        e.write_header(&mut d);
        assert_eq!(Excitation::from_header(&d), e);
        // Every header word the excitation writes is one the shader reads, by its name.
        let wgsl = Layout::wgsl_excitation();
        let constants = Layout::wgsl_constants();
        for (i, v) in d.iter().enumerate() {
            let Some(&(name, _)) = h::FIELDS.iter().find(|f| f.1 == i) else {
                assert!(v.is_nan(), "word {i} written but not a field");
                continue;
            };
            let read = format!("inp[b + H_{name}]");
            assert_eq!(!v.is_nan(), wgsl.contains(&read), "{name}");
            assert!(constants.contains(&format!("const H_{name}: u32 = {i}u;")));
        }
    }
}
