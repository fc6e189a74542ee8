//! The registry of public parameter keys (`section.key`, docs/model.md section 6): one entry per
//! key with its unit, doc, valid range and accessors. Configs, `--set`, sweep axes and CSV
//! columns all go through this table, so a key is spelled in exactly one place.

use super::{
    A95Rank, BrakeReading, Direction, Initial, Lowpass, MeanCorrection, ModalCut, Params,
    PulseShape, Residue,
};
use crate::error::ParamError;

/// A bound of a numeric range.
#[derive(Debug, Clone, Copy)]
pub enum Bound {
    None,
    /// value >= x
    Incl(f64),
    /// value > x
    Excl(f64),
}

/// How a key's value is typed, read and written.
#[derive(Clone, Copy)]
pub enum Access {
    Real {
        min: Bound,
        max: Bound,
        get: fn(&Params) -> f64,
        set: fn(&mut Params, f64),
    },
    Int {
        min: u64,
        max: u64,
        get: fn(&Params) -> u64,
        set: fn(&mut Params, u64),
    },
    Bool {
        get: fn(&Params) -> bool,
        set: fn(&mut Params, bool),
    },
    Choice {
        options: &'static [&'static str],
        get: fn(&Params) -> usize,
        set: fn(&mut Params, usize),
    },
    /// A positive real or a word meaning "none" (`auto` for dt).
    OptReal {
        word: &'static str,
        get: fn(&Params) -> Option<f64>,
        set: fn(&mut Params, Option<f64>),
    },
    /// The modal cut-off: `auto`, `none` or a positive real.
    Cut {
        get: fn(&Params) -> ModalCut,
        set: fn(&mut Params, ModalCut),
    },
}

/// The value of a choice key: its values and the words a config or `--set` spells them
/// with, in one order, so a key's entry in the registry is one line.
pub trait Choice: Copy + PartialEq + 'static {
    /// Every value, in the order of [`Choice::NAMES`].
    const ALL: &'static [Self];
    /// The word of each value.
    const NAMES: &'static [&'static str];

    /// The position of `self` in [`Choice::ALL`].
    fn index(self) -> usize {
        Self::ALL.iter().position(|&v| v == self).unwrap_or(0)
    }

    /// The value at `i` (the last one beyond the end: `apply` only passes an index of
    /// [`Choice::NAMES`]).
    fn from_index(i: usize) -> Self {
        Self::ALL[i.min(Self::ALL.len() - 1)]
    }
}

impl Choice for Direction {
    const ALL: &'static [Self] = &[Direction::Up, Direction::Down];
    const NAMES: &'static [&'static str] = &["up", "down"];
}

impl Choice for BrakeReading {
    const ALL: &'static [Self] = &[BrakeReading::Added, BrakeReading::MachineBrake];
    const NAMES: &'static [&'static str] = &["added", "machine_brake"];
}

impl Choice for PulseShape {
    const ALL: &'static [Self] = &[PulseShape::Haversine, PulseShape::Rectangular];
    const NAMES: &'static [&'static str] = &["haversine", "rectangular"];
}

impl Choice for Initial {
    const ALL: &'static [Self] = &[Initial::Steady, Initial::Rest];
    const NAMES: &'static [&'static str] = &["steady", "rest"];
}

impl Choice for MeanCorrection {
    const ALL: &'static [Self] = &[MeanCorrection::None, MeanCorrection::Goodman];
    const NAMES: &'static [&'static str] = &["none", "goodman"];
}

impl Choice for Option<Residue> {
    const ALL: &'static [Self] = &[None, Some(Residue::Half), Some(Residue::Repeat)];
    const NAMES: &'static [&'static str] = &["auto", "half", "repeat"];
}

impl Choice for Lowpass {
    const ALL: &'static [Self] = &[Lowpass::ZeroPhase, Lowpass::Causal];
    const NAMES: &'static [&'static str] = &["zero_phase", "causal"];
}

impl Choice for A95Rank {
    const ALL: &'static [Self] = &[A95Rank::Nearest, A95Rank::Next];
    const NAMES: &'static [&'static str] = &["nearest", "next"];
}

/// One public parameter.
#[derive(Clone, Copy)]
pub struct ParamSpec {
    pub key: &'static str,
    pub unit: &'static str,
    pub doc: &'static str,
    pub access: Access,
}

/// A parsed value before it is applied to a key.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Real(f64),
    Int(i64),
    Bool(bool),
    Text(String),
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Real(x) => write!(f, "{x}"),
            Value::Int(x) => write!(f, "{x}"),
            Value::Bool(x) => write!(f, "{x}"),
            Value::Text(s) => write!(f, "{s:?}"),
        }
    }
}

impl Value {
    /// Reads a `--set` right-hand side: numbers, booleans, otherwise text.
    pub fn parse_cli(s: &str) -> Value {
        let t = s.trim();
        if let Ok(i) = t.parse::<i64>() {
            return Value::Int(i);
        }
        if let Ok(x) = t.parse::<f64>() {
            return Value::Real(x);
        }
        match t {
            "true" => Value::Bool(true),
            "false" => Value::Bool(false),
            _ => Value::Text(t.trim_matches('"').to_string()),
        }
    }
}

fn range_text(min: Bound, max: Bound) -> String {
    let lo = match min {
        Bound::None => String::new(),
        Bound::Incl(x) => format!(">= {x}"),
        Bound::Excl(x) => format!("> {x}"),
    };
    let hi = match max {
        Bound::None => String::new(),
        Bound::Incl(x) => format!("<= {x}"),
        Bound::Excl(x) => format!("< {x}"),
    };
    match (lo.is_empty(), hi.is_empty()) {
        (true, true) => "a finite number".into(),
        (false, true) => format!("a finite number {lo}"),
        (true, false) => format!("a finite number {hi}"),
        (false, false) => format!("a finite number {lo} and {hi}"),
    }
}

fn in_range(x: f64, min: Bound, max: Bound) -> bool {
    let lo = match min {
        Bound::None => true,
        Bound::Incl(m) => x >= m,
        Bound::Excl(m) => x > m,
    };
    let hi = match max {
        Bound::None => true,
        Bound::Incl(m) => x <= m,
        Bound::Excl(m) => x < m,
    };
    x.is_finite() && lo && hi
}

impl ParamSpec {
    /// What a valid value looks like, for error messages and `elevib params`.
    pub fn valid_text(&self) -> String {
        match self.access {
            Access::Real { min, max, .. } => range_text(min, max),
            Access::Int { min, max, .. } => format!("an integer from {min} to {max}"),
            Access::Bool { .. } => "true or false".into(),
            Access::Choice { options, .. } => format!("one of {}", options.join(", ")),
            Access::OptReal { word, .. } => format!("\"{word}\" or a finite number > 0"),
            Access::Cut { .. } => "\"auto\", \"none\" or a finite number > 0".into(),
        }
    }

    /// A short human name for plot axes and tables, taken from the doc: without its
    /// closing source note ("(paper: 6)", "(assumed: 5)") and anything after a colon,
    /// e.g. "v, rated speed" for `run.speed`, "load ratio" for `car.load`.
    pub fn label(&self) -> String {
        let mut s = self.doc.trim();
        if s.ends_with(')') {
            // Cut the last balanced "( ... )" group.
            let mut depth = 0;
            for (i, c) in s.char_indices().rev() {
                match c {
                    ')' => depth += 1,
                    '(' => {
                        depth -= 1;
                        if depth == 0 {
                            s = s[..i].trim_end();
                            break;
                        }
                    }
                    _ => {}
                }
            }
        }
        if let Some((head, _)) = s.split_once(": ") {
            s = head;
        }
        if s.is_empty() {
            self.key.to_string()
        } else {
            s.to_string()
        }
    }

    /// The current value as text (CSV cells, `elevib params`).
    pub fn display(&self, p: &Params) -> String {
        match self.access {
            Access::Real { get, .. } => format!("{}", get(p)),
            Access::Int { get, .. } => format!("{}", get(p)),
            Access::Bool { get, .. } => format!("{}", get(p)),
            Access::Choice { options, get, .. } => options.get(get(p)).unwrap_or(&"?").to_string(),
            Access::OptReal { word, get, .. } => match get(p) {
                Some(x) => format!("{x}"),
                None => word.to_string(),
            },
            Access::Cut { get, .. } => match get(p) {
                ModalCut::Auto => "auto".into(),
                ModalCut::Off => "none".into(),
                ModalCut::Hz(x) => format!("{x}"),
            },
        }
    }

    /// The current value as a number, where the key is numeric (sweep axes).
    pub fn numeric(&self, p: &Params) -> Option<f64> {
        match self.access {
            Access::Real { get, .. } => Some(get(p)),
            Access::Int { get, .. } => Some(get(p) as f64),
            Access::OptReal { get, .. } => get(p),
            Access::Cut { get, .. } => get(p).hz(),
            _ => None,
        }
    }

    /// Whether a sweep axis may vary this key.
    pub fn is_numeric(&self) -> bool {
        matches!(
            self.access,
            Access::Real { .. } | Access::Int { .. } | Access::OptReal { .. } | Access::Cut { .. }
        )
    }

    fn bad(&self, value: &Value) -> ParamError {
        ParamError::Invalid {
            key: self.key.to_string(),
            value: match value {
                Value::Text(t) => format!("{:?}", shown_key(t)),
                other => other.to_string(),
            },
            valid: self.valid_text(),
        }
    }

    /// Sets the key from a parsed value, checking its type and range (never clamps).
    pub fn apply(&self, p: &mut Params, value: &Value) -> Result<(), ParamError> {
        match self.access {
            Access::Real { min, max, set, .. } => {
                let x = match value {
                    Value::Real(x) => *x,
                    Value::Int(i) => *i as f64,
                    _ => return Err(self.bad(value)),
                };
                if !in_range(x, min, max) {
                    return Err(self.bad(value));
                }
                set(p, x);
            }
            Access::Int { min, max, set, .. } => {
                let i = match value {
                    Value::Int(i) => *i,
                    // Sweep axes carry f64; accept exact integers only.
                    Value::Real(x) if x.fract() == 0.0 && x.is_finite() => *x as i64,
                    _ => return Err(self.bad(value)),
                };
                if i < 0 || (i as u64) < min || (i as u64) > max {
                    return Err(self.bad(value));
                }
                set(p, i as u64);
            }
            Access::Bool { set, .. } => match value {
                Value::Bool(b) => set(p, *b),
                _ => return Err(self.bad(value)),
            },
            Access::Choice { options, set, .. } => match value {
                Value::Text(s) => match options.iter().position(|o| o == s) {
                    Some(i) => set(p, i),
                    None => return Err(self.bad(value)),
                },
                _ => return Err(self.bad(value)),
            },
            Access::OptReal { word, set, .. } => match value {
                Value::Text(s) if s == word => set(p, None),
                Value::Real(_) | Value::Int(_) => {
                    let x = match value {
                        Value::Real(x) => *x,
                        Value::Int(i) => *i as f64,
                        _ => f64::NAN,
                    };
                    if !(x.is_finite() && x > 0.0) {
                        return Err(self.bad(value));
                    }
                    set(p, Some(x));
                }
                _ => return Err(self.bad(value)),
            },
            Access::Cut { set, .. } => match value {
                Value::Text(s) if s == "auto" => set(p, ModalCut::Auto),
                Value::Text(s) if s == "none" => set(p, ModalCut::Off),
                Value::Real(_) | Value::Int(_) => {
                    let x = match value {
                        Value::Real(x) => *x,
                        Value::Int(i) => *i as f64,
                        _ => f64::NAN,
                    };
                    if !(x.is_finite() && x > 0.0) {
                        return Err(self.bad(value));
                    }
                    set(p, ModalCut::Hz(x));
                }
                _ => return Err(self.bad(value)),
            },
        }
        Ok(())
    }

    /// Re-checks the key's current value (a `Params` built in code bypasses `apply`).
    pub fn check_current(&self, p: &Params) -> Result<(), ParamError> {
        match self.access {
            Access::Real { min, max, get, .. } => {
                let x = get(p);
                if !in_range(x, min, max) {
                    return Err(self.bad(&Value::Real(x)));
                }
            }
            Access::Int { min, max, get, .. } => {
                let i = get(p);
                if i < min || i > max {
                    return Err(self.bad(&Value::Int(i as i64)));
                }
            }
            Access::OptReal { get, .. } => {
                if let Some(x) = get(p) {
                    if !(x.is_finite() && x > 0.0) {
                        return Err(self.bad(&Value::Real(x)));
                    }
                }
            }
            Access::Cut { get, .. } => {
                if let Some(x) = get(p).hz() {
                    if !(x.is_finite() && x > 0.0) {
                        return Err(self.bad(&Value::Real(x)));
                    }
                }
            }
            Access::Bool { .. } | Access::Choice { .. } => {}
        }
        Ok(())
    }
}

const POS: Bound = Bound::Excl(0.0);
const NONNEG: Bound = Bound::Incl(0.0);
const NOMAX: Bound = Bound::None;

macro_rules! real {
    ($key:literal, $unit:literal, $min:expr, $max:expr, $doc:literal, $($f:ident).+) => {
        ParamSpec {
            key: $key,
            unit: $unit,
            doc: $doc,
            access: Access::Real {
                min: $min,
                max: $max,
                get: |p: &Params| p.$($f).+,
                set: |p: &mut Params, v: f64| p.$($f).+ = v,
            },
        }
    };
}

macro_rules! int {
    ($key:literal, $unit:literal, $min:expr, $max:expr, $doc:literal, $($f:ident).+) => {
        ParamSpec {
            key: $key,
            unit: $unit,
            doc: $doc,
            access: Access::Int {
                min: $min,
                max: $max,
                get: |p: &Params| p.$($f).+ as u64,
                // The range check in `apply` keeps the value inside u32.
                set: |p: &mut Params, v: u64| p.$($f).+ = v as u32,
            },
        }
    };
}

macro_rules! flag {
    ($key:literal, $doc:literal, $($f:ident).+) => {
        ParamSpec {
            key: $key,
            unit: "",
            doc: $doc,
            access: Access::Bool {
                get: |p: &Params| p.$($f).+,
                set: |p: &mut Params, v: bool| p.$($f).+ = v,
            },
        }
    };
}

macro_rules! choice {
    ($key:literal, $ty:ty, $doc:literal, $($f:ident).+) => {
        ParamSpec {
            key: $key,
            unit: "",
            doc: $doc,
            access: Access::Choice {
                options: <$ty as Choice>::NAMES,
                get: |p: &Params| Choice::index(p.$($f).+),
                set: |p: &mut Params, i: usize| p.$($f).+ = <$ty as Choice>::from_index(i),
            },
        }
    };
}

/// Largest segment count accepted: 10 + 4(n-1) DOFs; beyond this the dense eigen
/// solution per variant stops being cheap.
pub const MAX_SEGMENTS: u64 = 100;

static REGISTRY: &[ParamSpec] = &[
    real!(
        "machine.mass",
        "kg",
        POS,
        NOMAX,
        "m1, traction machine + bedplate (paper: 2835)",
        machine.mass
    ),
    real!(
        "machine.rubber_lower_k",
        "N/m",
        POS,
        NOMAX,
        "k1, lower isolation rubber (paper: 4 x 2.7e7)",
        machine.rubber_lower_k
    ),
    real!(
        "machine.rubber_lower_c",
        "N s/m",
        NONNEG,
        NOMAX,
        "c1, lower rubber damping (assumed: 5.0e4)",
        machine.rubber_lower_c
    ),
    real!(
        "machine.rubber_upper_k",
        "N/m",
        POS,
        NOMAX,
        "k2, upper isolation rubber (paper: 4 x 1.6e7)",
        machine.rubber_upper_k
    ),
    real!(
        "machine.rubber_upper_c",
        "N s/m",
        NONNEG,
        NOMAX,
        "c2, upper rubber damping (assumed: 3.0e4)",
        machine.rubber_upper_c
    ),
    real!(
        "sheave.mass",
        "kg",
        POS,
        NOMAX,
        "m2, traction sheave, the mass on the upper rubber (paper's \"racking girder\": 198.45, read as the sheave; swapped with machine.mass, f1-f4 agree to 3 decimals and f5 moves 0.07 %)",
        sheave.mass
    ),
    real!(
        "sheave.inertia",
        "kg m^2",
        POS,
        NOMAX,
        "I1, traction sheave inertia (paper: 50)",
        sheave.inertia
    ),
    real!(
        "sheave.radius",
        "m",
        POS,
        NOMAX,
        "r1, traction sheave radius (paper: 0.3)",
        sheave.radius
    ),
    real!(
        "car.frame_mass",
        "kg",
        POS,
        NOMAX,
        "m3, car frame / sling (paper's car mass: 1805)",
        car.frame_mass
    ),
    real!(
        "car.cabin_mass",
        "kg",
        POS,
        NOMAX,
        "m4, empty cabin (paper's carriage: 2282)",
        car.cabin_mass
    ),
    real!(
        "car.rated_load",
        "kg",
        NONNEG,
        NOMAX,
        "Q, rated load (inferred from m5 = m3 + m4 + Q/2: 1600)",
        car.rated_load
    ),
    real!(
        "car.load",
        "",
        NONNEG,
        Bound::Incl(1.25),
        "load ratio: payload = load x Q (0 empty, 1 rated, up to the 1.25 overload test)",
        car.load
    ),
    real!(
        "car.hitch_k",
        "N/m",
        POS,
        NOMAX,
        "k3, car-side rope hitch springs (paper: 15 x 2.72e5)",
        car.hitch_k
    ),
    real!(
        "car.hitch_c",
        "N s/m",
        NONNEG,
        NOMAX,
        "c3, car hitch damping (assumed: 1.0e4)",
        car.hitch_c
    ),
    real!(
        "car.floor_k",
        "N/m",
        POS,
        NOMAX,
        "k4, cabin floor rubber (paper: 6 x 9.8e5)",
        car.floor_k
    ),
    real!(
        "car.floor_c",
        "N s/m",
        NONNEG,
        NOMAX,
        "c4, floor rubber damping (assumed: 2.0e4)",
        car.floor_c
    ),
    real!(
        "counterweight.mass",
        "kg",
        POS,
        NOMAX,
        "m5, counterweight (paper: 4887.4)",
        counterweight.mass
    ),
    real!(
        "counterweight.hitch_k",
        "N/m",
        POS,
        NOMAX,
        "k5, cwt-side rope hitch springs (paper: 15 x 2.72e5)",
        counterweight.hitch_k
    ),
    real!(
        "counterweight.hitch_c",
        "N s/m",
        NONNEG,
        NOMAX,
        "c5, cwt hitch damping (assumed: 1.0e4)",
        counterweight.hitch_c
    ),
    real!(
        "tension_sheave.mass",
        "kg",
        POS,
        NOMAX,
        "m6, tension sheave + frame (paper's compensation system: 1260)",
        tension_sheave.mass
    ),
    real!(
        "tension_sheave.inertia",
        "kg m^2",
        POS,
        NOMAX,
        "I3, tension sheave inertia (paper: 51.5)",
        tension_sheave.inertia
    ),
    real!(
        "tension_sheave.radius",
        "m",
        POS,
        NOMAX,
        "r2, tension sheave radius (assumed: 0.3)",
        tension_sheave.radius
    ),
    real!(
        "tension_sheave.damping",
        "N s/m",
        NONNEG,
        NOMAX,
        "c8, damper on the tension sheave's vertical motion (assumed: 1.0e3)",
        tension_sheave.damping
    ),
    int!(
        "hoist_rope.count",
        "",
        1,
        1000,
        "N, parallel hoist ropes (paper: 15)",
        hoist_rope.count
    ),
    real!(
        "hoist_rope.density",
        "kg/m",
        POS,
        NOMAX,
        "rho, mass per metre of one hoist rope (paper: 0.494)",
        hoist_rope.density
    ),
    real!(
        "hoist_rope.area",
        "m^2",
        POS,
        NOMAX,
        "A, metallic area of one hoist rope (paper: 1.2e-5)",
        hoist_rope.area
    ),
    real!(
        "hoist_rope.modulus",
        "Pa",
        POS,
        NOMAX,
        "E, hoist rope modulus (paper: 1.176e11, on the metallic area; high for a fibre-core lift rope, and with the paper's area EA = 1.4e6 N per rope is about half a real 12 mm rope's)",
        hoist_rope.modulus
    ),
    real!(
        "hoist_rope.breaking_strength",
        "Pa",
        POS,
        NOMAX,
        "nominal strength of the hoist rope wire (paper: grade 1770, 1770e6)",
        hoist_rope.breaking_strength
    ),
    ParamSpec {
        key: "hoist_rope.min_breaking_force",
        unit: "N",
        doc: "F_min, certified minimum breaking force of one hoist rope, the breaking force of EN 81-20's safety factor; used when set (none: the nominal wire strength x metallic area, an upper bound without the spinning loss; the paper gives none; a catalogue 12 mm eight-strand fibre-core lift rope: about 84e3)",
        access: Access::OptReal {
            word: "none",
            get: |p: &Params| p.hoist_rope.min_breaking_force,
            set: |p: &mut Params, v: Option<f64>| p.hoist_rope.min_breaking_force = v,
        },
    },
    real!(
        "hoist_rope.damping_beta",
        "s",
        NONNEG,
        NOMAX,
        "beta, Kelvin-Voigt rope damping c_s = beta k_s (assumed: 0.004)",
        hoist_rope.damping_beta
    ),
    real!(
        "hoist_rope.diameter",
        "m",
        POS,
        NOMAX,
        "d_r, nominal hoist rope diameter for the EN 81 code check, D/d = 2 sheave.radius / d_r (assumed: 0.012, a lift rope of the paper's 0.494 kg/m)",
        hoist_rope.diameter
    ),
    real!(
        "hoist_rope.equivalent_pulleys",
        "",
        Bound::Incl(1.0),
        NOMAX,
        "N_equiv of EN 81-50: N_equiv(t) of the traction sheave grooves (1 for U-grooves without undercut) + K_p (N_ps + 4 N_pr), K_p = (D_t / D_p)^4 (assumed: 1, the model has no deflector pulley)",
        hoist_rope.equivalent_pulleys
    ),
    int!(
        "comp_rope.count",
        "",
        1,
        1000,
        "parallel compensation ropes (paper: 7)",
        comp_rope.count
    ),
    real!(
        "comp_rope.density",
        "kg/m",
        POS,
        NOMAX,
        "mass per metre of one compensation rope (paper: 0.878)",
        comp_rope.density
    ),
    real!(
        "comp_rope.area",
        "m^2",
        POS,
        NOMAX,
        "area of one compensation rope (paper: 1.6e-5)",
        comp_rope.area
    ),
    real!(
        "comp_rope.modulus",
        "Pa",
        POS,
        NOMAX,
        "compensation rope modulus (paper: 9.8e10)",
        comp_rope.modulus
    ),
    real!(
        "comp_rope.damping_beta",
        "s",
        NONNEG,
        NOMAX,
        "compensation rope damping beta (assumed: 0.004)",
        comp_rope.damping_beta
    ),
    real!(
        "comp_rope.breaking_strength",
        "Pa",
        POS,
        NOMAX,
        "nominal wire strength of the compensation rope, for the Goodman correction (assumed: 1770e6)",
        comp_rope.breaking_strength
    ),
    real!(
        "hoistway.travel",
        "m",
        POS,
        NOMAX,
        "H, travel height (assumed: 100)",
        hoistway.travel
    ),
    real!(
        "hoistway.position",
        "m",
        NONNEG,
        NOMAX,
        "z, car floor height above the bottom landing, 0..travel (assumed: 50)",
        hoistway.position
    ),
    real!(
        "hoistway.hoist_car_offset",
        "m",
        NONNEG,
        NOMAX,
        "l_hc, car-side hoist rope length with the car at the top (assumed: 5)",
        hoistway.hoist_car_offset
    ),
    real!(
        "hoistway.hoist_cwt_offset",
        "m",
        NONNEG,
        NOMAX,
        "l_hw, cwt-side hoist rope length with the car at the bottom (assumed: 5)",
        hoistway.hoist_cwt_offset
    ),
    real!(
        "hoistway.comp_car_offset",
        "m",
        NONNEG,
        NOMAX,
        "l_cc, car-side compensation rope length with the car at the bottom (assumed: 3)",
        hoistway.comp_car_offset
    ),
    real!(
        "hoistway.comp_cwt_offset",
        "m",
        NONNEG,
        NOMAX,
        "l_cw, cwt-side compensation rope length with the car at the top (assumed: 3)",
        hoistway.comp_cwt_offset
    ),
    int!(
        "hoistway.segments",
        "",
        1,
        MAX_SEGMENTS,
        "n, lumped segments per rope section (paper: 5)",
        hoistway.segments
    ),
    real!(
        "run.speed",
        "m/s",
        POS,
        NOMAX,
        "v, rated speed (paper: 6)",
        run.speed
    ),
    choice!(
        "run.direction",
        Direction,
        "travel direction: up or down (sign of the braking force; paper: up)",
        run.direction
    ),
    real!(
        "run.accel",
        "m/s^2",
        POS,
        NOMAX,
        "rated acceleration of the travel profile (assumed: 1.0)",
        run.accel
    ),
    real!(
        "run.jerk",
        "m/s^3",
        POS,
        NOMAX,
        "jerk limit of the travel profile (assumed: 1.5)",
        run.jerk
    ),
    real!(
        "run.start_height",
        "m",
        NONNEG,
        NOMAX,
        "car floor height where the travel scenario starts (assumed: 0)",
        run.start_height
    ),
    real!(
        "run.end_height",
        "m",
        NONNEG,
        NOMAX,
        "car floor height where the travel scenario ends (assumed: 100)",
        run.end_height
    ),
    flag!(
        "excitation.eccentric.enabled",
        "sheave eccentricity on (simulate without --scenario)",
        excitation.eccentric.enabled
    ),
    real!(
        "excitation.eccentric.eccentricity",
        "m",
        NONNEG,
        NOMAX,
        "e, sheave eccentricity (paper: 0.003)",
        excitation.eccentric.eccentricity
    ),
    real!(
        "excitation.eccentric.phase",
        "rad",
        Bound::None,
        NOMAX,
        "phi0, eccentric phase at the window opening: u = e cos(v/r1 (t - sim.settle) + phi0) (0)",
        excitation.eccentric.phase
    ),
    flag!(
        "excitation.braking.enabled",
        "reverse braking torque on (simulate without --scenario)",
        excitation.braking.enabled
    ),
    real!(
        "excitation.braking.torque_max",
        "N m",
        NONNEG,
        NOMAX,
        "M_max, peak braking torque (assumed: 1600)",
        excitation.braking.torque_max
    ),
    choice!(
        "excitation.braking.reading",
        BrakeReading,
        "what M_b acts on top of: added (default: the motor keeps holding the static out-of-balance torque, M_b alone drives the event) or machine_brake (the motor's torque is taken off as the brake's builds: the gravity imbalance (W_car - W_cwt) g r1, +-(Q/2) g r1 = 2354 N m empty or full in the paper preset, acts beside M_b with its time shape)",
        excitation.braking.reading
    ),
    real!(
        "excitation.braking.rise",
        "s",
        POS,
        NOMAX,
        "t1, end of the linear rise (assumed: 0.2)",
        excitation.braking.rise
    ),
    real!(
        "excitation.braking.hold_end",
        "s",
        POS,
        NOMAX,
        "t2, end of the hold at M_max (assumed: 2.0)",
        excitation.braking.hold_end
    ),
    real!(
        "excitation.braking.end",
        "s",
        POS,
        NOMAX,
        "t3, end of the exponential decay, torque 0 after (assumed: 4.0)",
        excitation.braking.end
    ),
    real!(
        "excitation.braking.decay",
        "s",
        POS,
        NOMAX,
        "eps, decay time constant (assumed: 1.0)",
        excitation.braking.decay
    ),
    real!(
        "excitation.braking.start",
        "s",
        NONNEG,
        NOMAX,
        "braking start, s after the analysis window opens at sim.settle (0)",
        excitation.braking.start
    ),
    flag!(
        "excitation.rail.enabled",
        "guide-rail joint pulses on (simulate without --scenario)",
        excitation.rail.enabled
    ),
    real!(
        "excitation.rail.step",
        "m",
        NONNEG,
        NOMAX,
        "dh, joint step height (assumed: 3e-4)",
        excitation.rail.step
    ),
    real!(
        "excitation.rail.rail_length",
        "m",
        POS,
        NOMAX,
        "L_r, rail length between joints (assumed: 5.0)",
        excitation.rail.rail_length
    ),
    real!(
        "excitation.rail.joint_length",
        "m",
        POS,
        NOMAX,
        "l_j, joint contact length; pulse lasts l_j / v (assumed: 0.05)",
        excitation.rail.joint_length
    ),
    choice!(
        "excitation.rail.shape",
        PulseShape,
        "joint pulse shape: haversine (default) or rectangular (the paper's step pair)",
        excitation.rail.shape
    ),
    real!(
        "excitation.rail.first_joint",
        "s",
        NONNEG,
        NOMAX,
        "first joint passage, s after the analysis window opens (0)",
        excitation.rail.first_joint
    ),
    real!(
        "sim.duration",
        "s",
        POS,
        NOMAX,
        "simulated time (10)",
        sim.duration
    ),
    real!(
        "sim.settle",
        "s",
        NONNEG,
        NOMAX,
        "start of the analysis window; metrics use settle < t <= duration (2)",
        sim.settle
    ),
    choice!(
        "sim.initial",
        Initial,
        "start state: steady (the exact periodic steady state of the eccentric vibration, \
              events ride on it; default) or rest (static equilibrium at t = 0, every input \
              switched on at once); elevib's choice, docs/model.md section 7",
        sim.initial
    ),
    ParamSpec {
        key: "sim.dt",
        unit: "s",
        doc: "RK4 step: auto (from the fastest retained eigenvalue and the excitation) or a number",
        access: Access::OptReal {
            word: "auto",
            get: |p: &Params| p.sim.dt,
            set: |p: &mut Params, v: Option<f64>| p.sim.dt = v,
        },
    },
    ParamSpec {
        key: "sim.f_cut",
        unit: "Hz",
        doc: "modal cut-off: auto (complex modes faster than 5x the Wk band kept quasi-statically), none (the untruncated model), or Hz (modes above it kept statically)",
        access: Access::Cut {
            get: |p: &Params| p.sim.f_cut,
            set: |p: &mut Params, v: ModalCut| p.sim.f_cut = v,
        },
    },
    int!(
        "sim.output_every",
        "",
        1,
        1_000_000,
        "write every k-th step to a time-history file (1)",
        sim.output_every
    ),
    real!(
        "fatigue.sn_exponent",
        "",
        POS,
        NOMAX,
        "m, Basquin exponent of N(S) = N_ref (S_ref / S)^m (DNV-OS-E301 six / multi-strand wire rope: 4.0; a tension-tension curve of mooring ropes: bending over the sheave, what usually ends a lift rope's life, is not in this metric, EN 81-50's required factor covers it prescriptively)",
        fatigue.sn_exponent
    ),
    real!(
        "fatigue.reference_range",
        "Pa",
        POS,
        NOMAX,
        "S_ref, stress range of the S-N anchor point (100e6; with N_ref it is DNV's a_D = 3.4e14, S in MPa)",
        fatigue.reference_range
    ),
    real!(
        "fatigue.reference_cycles",
        "",
        POS,
        NOMAX,
        "N_ref, cycles to failure at S_ref (DNV-OS-E301 six / multi-strand wire rope, a mooring-rope tension-tension curve: 3.4e6 at 100 MPa)",
        fatigue.reference_cycles
    ),
    ParamSpec {
        key: "fatigue.endurance_limit",
        unit: "Pa",
        doc: "equivalent stress range at or below which a cycle does no damage (none: DNV's rope curve has no endurance limit)",
        access: Access::OptReal {
            word: "none",
            get: |p: &Params| p.fatigue.endurance_limit,
            set: |p: &mut Params, v: Option<f64>| p.fatigue.endurance_limit = v,
        },
    },
    choice!(
        "fatigue.mean_correction",
        MeanCorrection,
        "mean-stress correction: none (the S-N data as they are; default) or goodman (range / (1 - mean / breaking strength))",
        fatigue.mean_correction
    ),
    choice!(
        "fatigue.residue",
        Option<Residue>,
        "rainflow residue: auto (default: repeat for a steady run, the eccentricity alone, whose window spans whole eccentric periods, so its history repeats exactly; half otherwise), half (ASTM E1049-85 half cycles) or repeat (the window repeats: closed into full cycles)",
        fatigue.residue
    ),
    choice!(
        "ride.lowpass",
        Lowpass,
        "the ride report's 10 Hz low-pass: zero_phase (default: 2nd-order Butterworth forwards and backwards, no delay) or causal (one forward pass, -3 dB at 10 Hz, as an instrument filters: about 22.5 ms late)",
        ride.lowpass
    ),
    choice!(
        "ride.a95_rank",
        A95Rank,
        "the ride report's A95: nearest (default: the ceil(0.95 n)-th smallest half-cycle P-P) or next (one rank higher, the other common convention; reads the same or higher)",
        ride.a95_rank
    ),
];

/// Every public key, in documentation order.
pub fn registry() -> &'static [ParamSpec] {
    REGISTRY
}

/// The spec of one key, or an error suggesting the nearest valid key.
pub fn lookup(key: &str) -> Result<&'static ParamSpec, ParamError> {
    REGISTRY
        .iter()
        .find(|s| s.key == key)
        .ok_or_else(|| ParamError::UnknownKey {
            key: shown_key(key),
            suggestion: nearest_key(key).to_string(),
        })
}

/// Unknown keys are echoed, and compared for a suggestion, up to this many characters
/// (the longest registered key is under 40), so a megabyte key costs microseconds.
pub const MAX_SHOWN_KEY: usize = 64;

/// `key` as echoed in messages: cut to [`MAX_SHOWN_KEY`] characters, saying how long
/// it was.
pub fn shown_key(key: &str) -> String {
    let n = key.chars().count();
    if n <= MAX_SHOWN_KEY {
        return key.to_string();
    }
    let head: String = key.chars().take(MAX_SHOWN_KEY).collect();
    format!("{head}... ({n} characters)")
}

/// The registered key closest to `key` (edit distance, ties to the first; only the
/// first [`MAX_SHOWN_KEY`] characters of `key` count).
pub fn nearest_key(key: &str) -> &'static str {
    let key: String = key.chars().take(MAX_SHOWN_KEY).collect();
    let key = key.as_str();
    REGISTRY
        .iter()
        .map(|s| {
            // Compare the whole key and the part after the section, so `car.lod` and `lod`
            // both find `car.load`.
            let whole = strsim::levenshtein(key, s.key);
            let tail = s.key.rsplit('.').next().unwrap_or(s.key);
            let part = strsim::levenshtein(key.rsplit('.').next().unwrap_or(key), tail) + 1;
            (whole.min(part + usize::from(key.contains('.')) * 2), s.key)
        })
        .min_by_key(|(d, _)| *d)
        .map(|(_, k)| k)
        .unwrap_or("car.load")
}

impl Params {
    /// Sets one key from a parsed value (type and range checked; cross-key checks are in
    /// [`Params::validate`]).
    pub fn set(&mut self, key: &str, value: &Value) -> Result<(), ParamError> {
        lookup(key)?.apply(self, value)
    }

    /// Sets a numeric key from a sweep axis value.
    pub fn set_f64(&mut self, key: &str, value: f64) -> Result<(), ParamError> {
        self.set(key, &Value::Real(value))
    }
}
