//! The `Params` value and the typed sections it is made of, its built-in `paper` preset
//! and the checks that involve more than one key.

use super::keys;
use crate::error::{compact, ParamError};

/// Travel direction of the car (sets the sign of the braking force).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    Up,
    Down,
}

impl Direction {
    /// +1 for upward travel, -1 for downward.
    pub fn sign(self) -> f64 {
        match self {
            Direction::Up => 1.0,
            Direction::Down => -1.0,
        }
    }
}

/// The state a fixed-position run starts from (`sim.initial`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Initial {
    /// The exact periodic steady state of the (discrete) response to the eccentric input,
    /// the Wk filter in its steady state too: a run is steady from its first step, and the
    /// transient events (braking, rail joints) ride on it. Static equilibrium when the
    /// eccentricity is off.
    Steady,
    /// Static equilibrium at t = 0 with every input switched on at once (a start-up
    /// transient that decays with the least-damped mode).
    Rest,
}

/// Shape of one guide-rail joint pulse.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PulseShape {
    /// dh (1 - cos(2 pi tau / dt_j)) / 2: finite velocity, the default.
    Haversine,
    /// The paper's step minus delayed step.
    Rectangular,
}

/// Mean-stress correction of the S-N curve (fatigue.mean_correction).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MeanCorrection {
    /// The curve is used as it is (its data already hold the mean load).
    None,
    /// Goodman: equivalent range = range / (1 - mean / breaking strength).
    Goodman,
}

/// What the rainflow residue becomes (fatigue.residue; `None` in [`Fatigue::residue`]
/// chooses by the run, [`Fatigue::residue_for`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Residue {
    /// ASTM E1049-85 5.4.4: every unclosed range counts as a half cycle.
    Half,
    /// The window is taken to repeat: the residue is closed into full cycles (ASTM
    /// E1049-85 5.4.5, the history started at its largest peak or valley).
    Repeat,
}

/// The ride report's 10 Hz low-pass (ride.lowpass).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Lowpass {
    /// Run forwards and backwards: no delay, the pair -3 dB at 10 Hz (elevib's default).
    #[default]
    ZeroPhase,
    /// One forward pass, -3 dB at 10 Hz, as an instrument filters: delayed by about
    /// 22.5 ms at low frequency.
    Causal,
}

/// Which rank of the sorted half-cycle P-P values is the ride report's A95 (ride.a95_rank).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum A95Rank {
    /// Nearest rank: the ceil(0.95 n)-th smallest (elevib's default).
    #[default]
    Nearest,
    /// One rank higher (ceil(0.95 n) read as a 0-based index), at most the largest.
    Next,
}

/// Choices of the ISO 18738-1 ride report where an instrument may differ from elevib's
/// defaults (docs/model.md section 9).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Ride {
    pub lowpass: Lowpass,
    pub a95_rank: A95Rank,
}

/// Traction machine on its isolation rubbers [m1, k1, c1, k2, c2].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Machine {
    /// m1, kg (paper 2835).
    pub mass: f64,
    /// k1, N/m: lower rubber, 4 x 2.7e7 (paper).
    pub rubber_lower_k: f64,
    /// c1, N s/m: 5.0e4 (assumed).
    pub rubber_lower_c: f64,
    /// k2, N/m: upper rubber, 4 x 1.6e7 (paper).
    pub rubber_upper_k: f64,
    /// c2, N s/m: 3.0e4 (assumed).
    pub rubber_upper_c: f64,
}

/// Traction sheave [m2, I1, r1].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sheave {
    /// m2, kg: the mass on the upper rubber (paper's "racking girder", 198.45, read as the
    /// sheave; its "equivalent mass of traction device", 2835, as m1, which its text calls
    /// "the motor and the bedplate"). Read the other way round, f1-f4 agree to 3 decimals,
    /// f5 moves 0.07 % and the eccentric P-P 2.7 % (docs/model.md, section 6).
    pub mass: f64,
    /// I1, kg m^2 (paper 50).
    pub inertia: f64,
    /// r1, m (paper 0.3).
    pub radius: f64,
}

/// Car frame and cabin [m3, m4, Q, k3, c3, k4, c4].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Car {
    /// m3, kg (paper "car mass" 1805).
    pub frame_mass: f64,
    /// m4, kg (paper "carriage" 2282).
    pub cabin_mass: f64,
    /// Q, kg (inferred 1600).
    pub rated_load: f64,
    /// Load ratio, 0..1.25 (0 = empty, 1 = rated load).
    pub load: f64,
    /// k3, N/m: 15 x 2.72e5 (paper).
    pub hitch_k: f64,
    /// c3, N s/m: 1.0e4 (assumed).
    pub hitch_c: f64,
    /// k4, N/m: 6 x 9.8e5 (paper).
    pub floor_k: f64,
    /// c4, N s/m: 2.0e4 (assumed).
    pub floor_c: f64,
}

/// Counterweight [m5, k5, c5].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Counterweight {
    /// m5, kg (paper 4887.4).
    pub mass: f64,
    /// k5, N/m: 15 x 2.72e5 (paper).
    pub hitch_k: f64,
    /// c5, N s/m: 1.0e4 (assumed).
    pub hitch_c: f64,
}

/// Tension (compensation) sheave [m6, I3, r2, c8].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TensionSheave {
    /// m6, kg (paper "compensation system" 1260).
    pub mass: f64,
    /// I3, kg m^2 (paper 51.5).
    pub inertia: f64,
    /// r2, m (assumed 0.3).
    pub radius: f64,
    /// c8, N s/m on the sheave's vertical motion (assumed 1.0e3).
    pub damping: f64,
}

/// One group of parallel ropes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rope {
    /// N, number of parallel ropes.
    pub count: u32,
    /// rho, kg/m per rope.
    pub density: f64,
    /// A, m^2 per rope.
    pub area: f64,
    /// E, Pa.
    pub modulus: f64,
    /// Kelvin-Voigt damping: c_s = beta k_s, s.
    pub damping_beta: f64,
    /// Nominal breaking strength, Pa (safety factor; Goodman mean-stress correction).
    pub breaking_strength: f64,
    /// Certified minimum breaking force of one rope, N (EN 81 code check; hoist ropes
    /// only); `None`: the nominal strength times the metallic area.
    pub min_breaking_force: Option<f64>,
    /// Nominal rope diameter d_r, m (EN 81 code check; hoist ropes only).
    pub diameter: f64,
    /// EN 81-50 equivalent number of pulleys N_equiv of the rope's reeving (hoist ropes
    /// only): N_equiv(t) of the traction sheave grooves + K_p (N_ps + 4 N_pr).
    pub equivalent_pulleys: f64,
}

/// Basquin S-N curve and Palmgren-Miner settings for the rope fatigue metrics:
/// N(S) = reference_cycles (reference_range / S)^sn_exponent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fatigue {
    /// m, Basquin exponent (DNV-OS-E301 six / multi-strand rope: 4.0).
    pub sn_exponent: f64,
    /// S_ref, stress range of the anchor point, Pa (100 MPa).
    pub reference_range: f64,
    /// N_ref, cycles to failure at S_ref (DNV: a_D / 100^m = 3.4e14 / 1e8 = 3.4e6).
    pub reference_cycles: f64,
    /// Equivalent ranges at or below it do no damage, Pa; `None` = no endurance limit.
    pub endurance_limit: Option<f64>,
    pub mean_correction: MeanCorrection,
    /// `None` (auto): [`Residue::Repeat`] where the window holds whole periods of a steady
    /// run (the history it samples repeats exactly), else [`Residue::Half`].
    pub residue: Option<Residue>,
}

impl Fatigue {
    /// The residue rule a run uses: the one set, else repeat where the window `repeats`.
    pub fn residue_for(&self, repeats: bool) -> Residue {
        self.residue.unwrap_or(if repeats {
            Residue::Repeat
        } else {
            Residue::Half
        })
    }
}

/// Hoistway geometry (docs/model.md section 3) and rope discretisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hoistway {
    /// H, m (assumed 100).
    pub travel: f64,
    /// z, car floor height above the bottom landing, m (assumed 50).
    pub position: f64,
    /// l_hc, m: car-side hoist rope length with the car at the top.
    pub hoist_car_offset: f64,
    /// l_hw, m: cwt-side hoist rope length with the car at the bottom.
    pub hoist_cwt_offset: f64,
    /// l_cc, m: car-side compensation rope length with the car at the bottom.
    pub comp_car_offset: f64,
    /// l_cw, m: cwt-side compensation rope length with the car at the top.
    pub comp_cwt_offset: f64,
    /// n, lumped segments per rope section (paper 5).
    pub segments: u32,
}

/// Operating point and motion profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Run {
    /// v, rated speed, m/s (paper 6).
    pub speed: f64,
    /// Travel direction.
    pub direction: Direction,
    /// Rated acceleration of the travel profile, m/s^2.
    pub accel: f64,
    /// Jerk limit of the travel profile, m/s^3.
    pub jerk: f64,
    /// Car floor height where an upward/downward trip starts, m.
    pub start_height: f64,
    /// Car floor height where the trip ends, m.
    pub end_height: f64,
}

/// Sheave eccentricity u = e cos(v/r1 t + phi0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Eccentric {
    pub enabled: bool,
    /// e, m (paper 3 mm).
    pub eccentricity: f64,
    /// phi0, rad.
    pub phase: f64,
}

/// What the braking torque acts on top of (excitation.braking.reading).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BrakeReading {
    /// M_b is added to the motor's torque, which keeps holding the static out-of-balance
    /// torque: the model's equilibrium stays, M_b alone drives the event.
    Added,
    /// A machine brake: the motor's torque is taken off as the brake's builds up, so the
    /// gravity imbalance (W_car - W_cwt) g r1 acts beside M_b with the same time shape.
    MachineBrake,
}

/// Reverse braking torque: rise / hold / exponential decay.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Braking {
    pub enabled: bool,
    /// M_max, N m.
    pub torque_max: f64,
    /// What M_b acts on top of ([`BrakeReading`]; `added` by default).
    pub reading: BrakeReading,
    /// t1, s: end of the linear rise.
    pub rise: f64,
    /// t2, s: end of the hold.
    pub hold_end: f64,
    /// t3, s: end of the decay (torque zero after).
    pub end: f64,
    /// eps, s: decay time constant.
    pub decay: f64,
    /// Braking start, s after the start of the analysis window (`sim.settle`).
    pub start: f64,
}

/// Guide-rail joint pulses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rail {
    pub enabled: bool,
    /// dh, m: joint step height.
    pub step: f64,
    /// L_r, m: rail length between joints.
    pub rail_length: f64,
    /// l_j, m: contact length of a joint (pulse length l_j / v).
    pub joint_length: f64,
    /// Pulse shape.
    pub shape: PulseShape,
    /// First joint passage, s after the start of the analysis window (`sim.settle`).
    pub first_joint: f64,
}

/// The three excitations of the paper's section 3.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Excitation {
    pub eccentric: Eccentric,
    pub braking: Braking,
    pub rail: Rail,
}

/// The modal cut-off (docs/model.md 5a): which modes are time-stepped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ModalCut {
    /// Complex-mode slots faster than 2 pi `reduced::AUTO_CUT_HZ` (five times the top of
    /// the highest band any metric reads) keep their exact quasi-static contribution
    /// instead of being time-stepped; every elastic mode is kept.
    Auto,
    /// The untruncated model: every slot time-stepped.
    Off,
    /// Elastic modes above this frequency, Hz, keep only their static contribution (static
    /// correction); every slot of the retained modes is time-stepped.
    Hz(f64),
}

impl ModalCut {
    /// The explicit frequency, if any.
    pub fn hz(self) -> Option<f64> {
        match self {
            ModalCut::Hz(f) => Some(f),
            ModalCut::Auto | ModalCut::Off => None,
        }
    }
}

/// Time integration settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sim {
    /// Simulated time, s.
    pub duration: f64,
    /// Start of the analysis window, s: metrics use settle < t <= duration.
    pub settle: f64,
    /// Initial state (steady state of the eccentric vibration, or rest).
    pub initial: Initial,
    /// Fixed RK4 step, s; `None` = auto.
    pub dt: Option<f64>,
    /// Modal cut-off: what is kept quasi-statically instead of time-stepped.
    pub f_cut: ModalCut,
    /// Write every k-th step to a time-history file.
    pub output_every: u32,
}

/// Every parameter of one model variant. A plain `Copy` value: a sweep builds thousands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    pub machine: Machine,
    pub sheave: Sheave,
    pub car: Car,
    pub counterweight: Counterweight,
    pub tension_sheave: TensionSheave,
    pub hoist_rope: Rope,
    pub comp_rope: Rope,
    pub hoistway: Hoistway,
    pub run: Run,
    pub excitation: Excitation,
    pub sim: Sim,
    pub fatigue: Fatigue,
    pub ride: Ride,
}

/// Standard gravity, m/s^2.
pub const GRAVITY: f64 = 9.80665;

impl Params {
    /// The `paper` preset: Table 2 of Tian et al. (2026) plus the assumed values of docs/model.md.
    pub fn paper() -> Params {
        Params {
            machine: Machine {
                mass: 2835.0,
                rubber_lower_k: 4.0 * 2.7e7,
                rubber_lower_c: 5.0e4,
                rubber_upper_k: 4.0 * 1.6e7,
                rubber_upper_c: 3.0e4,
            },
            sheave: Sheave {
                mass: 198.45,
                inertia: 50.0,
                radius: 0.3,
            },
            car: Car {
                frame_mass: 1805.0,
                cabin_mass: 2282.0,
                rated_load: 1600.0,
                load: 0.0,
                hitch_k: 15.0 * 2.72e5,
                hitch_c: 1.0e4,
                floor_k: 6.0 * 9.8e5,
                floor_c: 2.0e4,
            },
            counterweight: Counterweight {
                mass: 4887.4,
                hitch_k: 15.0 * 2.72e5,
                hitch_c: 1.0e4,
            },
            tension_sheave: TensionSheave {
                mass: 1260.0,
                inertia: 51.5,
                radius: 0.3,
                damping: 1.0e3,
            },
            hoist_rope: Rope {
                count: 15,
                density: 0.494,
                area: 1.2e-5,
                modulus: 1.176e11,
                damping_beta: 0.004,
                breaking_strength: 1770e6,
                // The paper gives none: the code check falls back to R A.
                min_breaking_force: None,
                diameter: 0.012,
                equivalent_pulleys: 1.0,
            },
            comp_rope: Rope {
                count: 7,
                density: 0.878,
                area: 1.6e-5,
                modulus: 9.8e10,
                damping_beta: 0.004,
                breaking_strength: 1770e6,
                // Not used: the code check is for the suspension (hoist) ropes.
                min_breaking_force: None,
                diameter: 0.012,
                equivalent_pulleys: 1.0,
            },
            hoistway: Hoistway {
                travel: 100.0,
                position: 50.0,
                hoist_car_offset: 5.0,
                hoist_cwt_offset: 5.0,
                comp_car_offset: 3.0,
                comp_cwt_offset: 3.0,
                segments: 5,
            },
            run: Run {
                speed: 6.0,
                direction: Direction::Up,
                accel: 1.0,
                jerk: 1.5,
                start_height: 0.0,
                end_height: 100.0,
            },
            excitation: Excitation {
                eccentric: Eccentric {
                    enabled: true,
                    eccentricity: 0.003,
                    phase: 0.0,
                },
                braking: Braking {
                    enabled: false,
                    torque_max: 1600.0,
                    reading: BrakeReading::Added,
                    rise: 0.2,
                    hold_end: 2.0,
                    end: 4.0,
                    decay: 1.0,
                    start: 0.0,
                },
                rail: Rail {
                    enabled: false,
                    step: 3e-4,
                    rail_length: 5.0,
                    joint_length: 0.05,
                    shape: PulseShape::Haversine,
                    first_joint: 0.0,
                },
            },
            sim: Sim {
                duration: 10.0,
                settle: 2.0,
                initial: Initial::Steady,
                dt: None,
                f_cut: ModalCut::Auto,
                output_every: 1,
            },
            fatigue: Fatigue {
                sn_exponent: 4.0,
                reference_range: 100e6,
                reference_cycles: 3.4e6,
                endurance_limit: None,
                mean_correction: MeanCorrection::None,
                residue: None,
            },
            ride: Ride::default(),
        }
    }

    /// Names of the built-in presets.
    pub const PRESETS: &'static [&'static str] = &["paper"];

    /// A built-in preset by name.
    pub fn preset(name: &str) -> Result<Params, ParamError> {
        match name {
            "paper" => Ok(Params::paper()),
            other => Err(ParamError::UnknownPreset {
                name: other.to_string(),
                valid: Params::PRESETS.join(", "),
            }),
        }
    }

    /// Total cabin mass including payload, kg.
    pub fn cabin_total_mass(&self) -> f64 {
        self.car.cabin_mass + self.car.load * self.car.rated_load
    }

    /// Checks that involve more than one key (single keys are checked when set).
    pub fn validate(&self) -> Result<(), ParamError> {
        for spec in keys::registry() {
            spec.check_current(self)?;
        }
        let h = &self.hoistway;
        if h.position > h.travel {
            return Err(ParamError::Relation {
                key: "hoistway.position".into(),
                value: h.position.to_string(),
                valid: format!("0 <= position <= hoistway.travel = {}", compact(h.travel)),
            });
        }
        // Rope lengths > 0 at the position are a geometry rule: model::geometry::validate
        // checks them (Model::new calls it), so params does not depend on the model.
        let s = &self.sim;
        if s.settle >= s.duration {
            return Err(ParamError::Relation {
                key: "sim.settle".into(),
                value: s.settle.to_string(),
                valid: format!("0 <= settle < sim.duration = {}", compact(s.duration)),
            });
        }
        let b = &self.excitation.braking;
        if !(b.rise <= b.hold_end && b.hold_end <= b.end) {
            return Err(ParamError::Relation {
                key: "excitation.braking.hold_end".into(),
                value: b.hold_end.to_string(),
                valid: format!(
                    "rise ({}) <= hold_end <= end ({}), times from the braking start (excitation.braking.rise, excitation.braking.end)",
                    compact(b.rise),
                    compact(b.end)
                ),
            });
        }
        let r = &self.excitation.rail;
        if r.joint_length >= r.rail_length {
            return Err(ParamError::Relation {
                key: "excitation.rail.joint_length".into(),
                value: r.joint_length.to_string(),
                valid: format!(
                    "0 < joint_length < excitation.rail.rail_length = {}",
                    compact(r.rail_length)
                ),
            });
        }
        // run.start_height / run.end_height are checked by the travel scenario, the only
        // place that uses them (a shorter hoistway must not fail every other run).
        Ok(())
    }
}

impl Default for Params {
    fn default() -> Self {
        Params::paper()
    }
}
