//! The excitations of docs/model.md section 4 as scalar input signals u_i(t) on fixed spatial
//! force vectors: F(t) = sum_i u_i(t) f_i. The same formulas are mirrored in
//! `shaders/rk4.wgsl`; [`Excitation::signals`] is the reference implementation. Also owns
//! where those signals jump ([`Jumps`]: the edges of rectangular rail pulses and the cut of
//! the braking torque at its end), so an integrator can take the jumps exactly.

use nalgebra::DVector;

use crate::model::dofs::Dof;
use crate::model::Model;
use crate::params::{Params, PulseShape};

/// Number of scalar input channels (fixed, so the packed layout is fixed).
pub const INPUTS: usize = 4;

/// The input channels, in packed order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Input {
    /// k2 u_ecc + c2 u_ecc' on g = (1/2 on sheave.car, -1/2 on sheave.cwt, -1 on machine).
    Eccentric = 0,
    /// Braking torque M_b on -(dir / r1) (1/2 on sheave.car, 1/2 on sheave.cwt).
    Braking = 1,
    /// k3 u_r + c3 u_r' on car.cabin.
    RailCabin = 2,
    /// k4 u_r + c4 u_r' on car.frame.
    RailFrame = 3,
}

impl Input {
    pub const ALL: [Input; INPUTS] = [
        Input::Eccentric,
        Input::Braking,
        Input::RailCabin,
        Input::RailFrame,
    ];
}

/// The scenarios a run or a sweep can ask for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Scenario {
    Eccentric,
    Braking,
    Rail,
    Combined,
    /// An upward (or downward) trip with time-varying rope lengths, eccentricity on.
    Travel,
}

impl Scenario {
    pub const NAMES: &'static [&'static str] =
        &["eccentric", "braking", "rail", "combined", "travel"];

    pub fn parse(s: &str) -> Option<Scenario> {
        Some(match s {
            "eccentric" => Scenario::Eccentric,
            "braking" => Scenario::Braking,
            "rail" => Scenario::Rail,
            "combined" => Scenario::Combined,
            "travel" => Scenario::Travel,
            _ => return None,
        })
    }

    pub fn name(self) -> &'static str {
        match self {
            Scenario::Eccentric => "eccentric",
            Scenario::Braking => "braking",
            Scenario::Rail => "rail",
            Scenario::Combined => "combined",
            Scenario::Travel => "travel",
        }
    }

    /// Whether parameter `key` can change this scenario's metrics. A scenario switches its
    /// excitations on and off itself (so the `enabled` flags never matter) and reads
    /// nothing of the excitations it leaves off; run speed enters only through the
    /// eccentric frequency and the rail-joint timing; the motion profile only through
    /// travel. Sweeps use this to integrate variants that differ only in ignored keys
    /// once, and plots to skip a metric against a key the scenario ignores.
    /// Conservative: an unknown key counts as read.
    pub fn affects(self, key: &str) -> bool {
        let (ecc, brk, rail) = match self {
            Scenario::Eccentric | Scenario::Travel => (true, false, false),
            Scenario::Braking => (false, true, false),
            Scenario::Rail => (false, false, true),
            Scenario::Combined => (true, true, true),
        };
        let travel = self == Scenario::Travel;
        if key.ends_with(".enabled") && key.starts_with("excitation.") {
            return false;
        }
        if key.starts_with("excitation.eccentric.") {
            return ecc;
        }
        if key.starts_with("excitation.braking.") {
            return brk;
        }
        if key.starts_with("excitation.rail.") {
            return rail;
        }
        match key {
            "run.speed" => ecc || rail || travel,
            "run.direction" => brk || travel,
            "run.accel" | "run.jerk" | "run.start_height" | "run.end_height" => travel,
            // Travel moves the car itself and runs for the length of the trip.
            "hoistway.position" | "sim.duration" => !travel,
            // Time-history output only.
            "sim.output_every" => false,
            _ => true,
        }
    }

    /// Switches on exactly this scenario's excitations, whatever the `enabled` flags said.
    pub fn apply(self, p: &mut Params) {
        let e = &mut p.excitation;
        let (ecc, brk, rail) = match self {
            Scenario::Eccentric | Scenario::Travel => (true, false, false),
            Scenario::Braking => (false, true, false),
            Scenario::Rail => (false, false, true),
            Scenario::Combined => (true, true, true),
        };
        e.eccentric.enabled = ecc;
        e.braking.enabled = brk;
        e.rail.enabled = rail;
    }
}

/// Evaluated excitation constants of one variant (times absolute, from t = 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Excitation {
    pub eccentric: bool,
    /// k2 e, N.
    pub ecc_k: f64,
    /// c2 e Omega, N.
    pub ecc_c: f64,
    /// Omega = v / r1, rad/s.
    pub omega: f64,
    /// Eccentric phase phi0 at time `phase_t0`, rad: u_ecc = e cos(Omega (t - phase_t0) + phi0).
    pub phase: f64,
    /// Time at which the eccentric phase is `phase`: the window opening `sim.settle`, s.
    pub phase_t0: f64,
    pub braking: bool,
    pub torque_max: f64,
    /// Absolute braking start, s.
    pub brake_start: f64,
    pub rise: f64,
    pub hold_end: f64,
    pub end: f64,
    pub decay: f64,
    pub rail: bool,
    /// Rail joint step height, m.
    pub rail_step: f64,
    /// Absolute time of the first joint, s.
    pub rail_start: f64,
    /// L_r / v, s.
    pub period: f64,
    /// l_j / v, s.
    pub pulse: f64,
    pub rectangular: bool,
    pub k3: f64,
    pub c3: f64,
    pub k4: f64,
    pub c4: f64,
}

impl Excitation {
    pub fn new(p: &Params) -> Excitation {
        let x = &p.excitation;
        let v = p.run.speed;
        let omega = v / p.sheave.radius;
        Excitation {
            eccentric: x.eccentric.enabled,
            ecc_k: p.machine.rubber_upper_k * x.eccentric.eccentricity,
            ecc_c: p.machine.rubber_upper_c * x.eccentric.eccentricity * omega,
            omega,
            phase: x.eccentric.phase,
            phase_t0: p.sim.settle,
            braking: x.braking.enabled,
            torque_max: x.braking.torque_max,
            brake_start: p.sim.settle + x.braking.start,
            rise: x.braking.rise,
            hold_end: x.braking.hold_end,
            end: x.braking.end,
            decay: x.braking.decay,
            rail: x.rail.enabled,
            rail_step: x.rail.step,
            rail_start: p.sim.settle + x.rail.first_joint,
            period: x.rail.rail_length / v,
            pulse: x.rail.joint_length / v,
            rectangular: x.rail.shape == PulseShape::Rectangular,
            k3: p.car.hitch_k,
            c3: p.car.hitch_c,
            k4: p.car.floor_k,
            c4: p.car.floor_c,
        }
    }

    /// Which input channels can be non-zero.
    pub fn active(&self) -> [bool; INPUTS] {
        [self.eccentric, self.braking, self.rail, self.rail]
    }

    pub fn any(&self) -> bool {
        self.eccentric || self.braking || self.rail
    }

    /// Eccentric phase angle Omega (t - phase_t0) + phi0 at time t, rad.
    #[inline]
    pub fn eccentric_angle(&self, t: f64) -> f64 {
        self.omega * (t - self.phase_t0) + self.phase
    }

    /// Eccentric displacement u_ecc(t), m.
    pub fn eccentric_displacement(&self, t: f64, e: f64) -> f64 {
        e * self.eccentric_angle(t).cos()
    }

    /// Braking torque M_b(t), N m (rise / hold / decay / zero).
    pub fn torque(&self, t: f64) -> f64 {
        if t - self.brake_start < self.end {
            self.torque_uncut(t)
        } else {
            0.0
        }
    }

    /// The braking torque without its cut to zero at t3: rise / hold / decay continued.
    #[inline]
    fn torque_uncut(&self, t: f64) -> f64 {
        let tau = t - self.brake_start;
        if tau < 0.0 {
            0.0
        } else if tau < self.rise {
            self.torque_max * tau / self.rise
        } else if tau < self.hold_end {
            self.torque_max
        } else {
            self.torque_max * (-(tau - self.hold_end) / self.decay).exp()
        }
    }

    /// Rail displacement and velocity (u_r, u_r') at time t.
    pub fn rail_motion(&self, t: f64) -> (f64, f64) {
        let tau = t - self.rail_start;
        if tau < 0.0 {
            return (0.0, 0.0);
        }
        let phase = tau - (tau / self.period).floor() * self.period;
        if phase >= self.pulse {
            return (0.0, 0.0);
        }
        if self.rectangular {
            // The step pair's derivative is a pair of impulses; they are dropped (the paper's
            // c u' term is then zero), the k u term carries the pulse.
            (self.rail_step, 0.0)
        } else {
            let w = 2.0 * std::f64::consts::PI / self.pulse;
            (
                0.5 * self.rail_step * (1.0 - (w * phase).cos()),
                0.5 * self.rail_step * w * (w * phase).sin(),
            )
        }
    }

    /// The scalar input signals u_i(t) (see [`Input`]).
    #[inline]
    pub fn signals(&self, t: f64) -> [f64; INPUTS] {
        let mut u = self.signals_transient(t);
        if self.eccentric {
            let a = self.eccentric_angle(t);
            u[0] = self.ecc_k * a.cos() - self.ecc_c * a.sin();
        }
        u
    }

    /// The braking and rail channels of [`Excitation::signals`], eccentric left 0 (the
    /// integrator rotates the eccentric phasor itself instead of calling sin/cos).
    #[inline(always)]
    pub fn signals_transient(&self, t: f64) -> [f64; INPUTS] {
        let mut u = [0.0; INPUTS];
        if self.braking {
            u[1] = self.torque(t);
        }
        if self.rail {
            let (d, v) = self.rail_motion(t);
            u[2] = self.k3 * d + self.c3 * v;
            u[3] = self.k4 * d + self.c4 * v;
        }
        u
    }

    /// [`Excitation::signals_transient`] between jumps: the jumping parts (a rectangular
    /// rail pulse, the braking torque's cut at its end) come from the state `j` (all jumps
    /// up to the current step applied), never from comparing t with a jump time, so the
    /// level and the jump list cannot disagree by a rounding of t.
    #[inline(always)]
    pub fn signals_between_jumps(&self, t: f64, j: &Jumps) -> [f64; INPUTS] {
        // Built from scalars, not by writing into a zeroed array: the integrator copies
        // the result whole, and a 32-byte load of a fresh 32-byte store overwritten in
        // part cannot be forwarded (a stall of about 20 cycles per call).
        let torque = if self.braking && !j.brake_cut {
            self.torque_uncut(t)
        } else {
            0.0
        };
        let (k3, k4) = if self.rail {
            let (d, v) = if self.rectangular {
                (if j.rail_up { self.rail_step } else { 0.0 }, 0.0)
            } else {
                self.rail_motion(t)
            };
            (self.k3 * d + self.c3 * v, self.k4 * d + self.c4 * v)
        } else {
            (0.0, 0.0)
        };
        [0.0, torque, k3, k4]
    }

    /// Time from which the vibration duration is measured (see metrics): the braking
    /// start, or the end of the first rail pulse (the car then rings freely until the next
    /// joint).
    pub fn onset(&self) -> f64 {
        if self.braking {
            self.brake_start
        } else {
            self.rail_start + self.pulse
        }
    }
}

/// One jump of the inputs: at time `t` they step by `du` on top of their continuous part.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jump {
    pub t: f64,
    pub du: [f64; INPUTS],
}

/// The jumps of the transient inputs in time order, as a clock with O(1) state: the edges
/// of rectangular rail pulses (up by dh at each joint, down after l_j / v) and the braking
/// torque's cut from M_max e^{-(t3 - t2)/eps} to 0 at t3. (The haversine pulse and the
/// eccentric input are continuous.) A step that straddles a jump and samples it is
/// first-order wrong; an integrator that takes the jump exactly and the continuous rest
/// by RK4 is not (the braking cut is taken as a step of the torque's value at t3, the
/// torque's decay over the rest of that one step, O(dt^2), left to RK4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jumps {
    /// The rectangular pulse is up.
    pub rail_up: bool,
    /// The braking torque has been cut to zero (t >= t3).
    pub brake_cut: bool,
    /// Joint index m of the next rail edge (joint m passes at rail_start + m L_r / v; the
    /// next edge is its rise, or its fall when the pulse is up).
    pub rail_m: f64,
    /// Time of the next rail edge (infinity without rectangular pulses).
    pub rail_next: f64,
    /// Time of the braking cut (infinity once taken or without braking).
    pub brake_next: f64,
}

impl Jumps {
    /// The state at `t_start` with every jump at t <= t_start already applied.
    pub fn new(e: &Excitation, t_start: f64) -> Jumps {
        let mut j = Jumps {
            rail_up: false,
            brake_cut: false,
            rail_m: 0.0,
            rail_next: f64::INFINITY,
            brake_next: f64::INFINITY,
        };
        if e.braking {
            let cut = e.brake_start + e.end;
            if cut <= t_start {
                j.brake_cut = true;
            } else {
                j.brake_next = cut;
            }
        }
        if e.rail && e.rectangular && e.rail_step != 0.0 {
            let tau = t_start - e.rail_start;
            if tau < 0.0 {
                j.rail_next = e.rail_start;
            } else {
                let m = (tau / e.period).floor();
                let rise = e.rail_start + m * e.period;
                if t_start - rise < e.pulse {
                    j.rail_up = true;
                    j.rail_m = m;
                    j.rail_next = rise + e.pulse;
                } else {
                    j.rail_m = m + 1.0;
                    j.rail_next = e.rail_start + (m + 1.0) * e.period;
                }
            }
        }
        j
    }

    /// Time of the next jump (infinity when there is none).
    #[inline(always)]
    pub fn next_time(&self) -> f64 {
        self.rail_next.min(self.brake_next)
    }

    /// Jumps per step of length `dt` in the long run (rail edges: two per joint period);
    /// any n steps hold at most rate n + 3 jumps (a partly covered pulse's two edges and
    /// the braking cut).
    pub fn rate(e: &Excitation, dt: f64) -> f64 {
        if e.rail && e.rectangular {
            2.0 * dt / e.period
        } else {
            0.0
        }
    }

    /// Takes the next jump: returns it and moves the state past it.
    pub fn take(&mut self, e: &Excitation) -> Jump {
        let mut du = [0.0; INPUTS];
        if self.brake_next <= self.rail_next {
            let t = self.brake_next;
            du[1] = -e.torque_uncut(t);
            self.brake_cut = true;
            self.brake_next = f64::INFINITY;
            return Jump { t, du };
        }
        let t = self.rail_next;
        let sign = if self.rail_up { -1.0 } else { 1.0 };
        du[2] = sign * e.k3 * e.rail_step;
        du[3] = sign * e.k4 * e.rail_step;
        if self.rail_up {
            self.rail_m += 1.0;
            self.rail_next = e.rail_start + self.rail_m * e.period;
        } else {
            self.rail_next = e.rail_start + self.rail_m * e.period + e.pulse;
        }
        self.rail_up = !self.rail_up;
        Jump { t, du }
    }
}

/// The spatial force vector of each input channel on the model's DOFs.
pub fn input_vectors(model: &Model) -> [DVector<f64>; INPUTS] {
    let n = model.n();
    let p = &model.params;
    let mut f = [
        DVector::zeros(n),
        DVector::zeros(n),
        DVector::zeros(n),
        DVector::zeros(n),
    ];
    let (x2, x3, x1) = (
        model.index(Dof::SheaveCar),
        model.index(Dof::SheaveCwt),
        model.index(Dof::Machine),
    );
    f[0][x2] = 0.5;
    f[0][x3] = -0.5;
    f[0][x1] = -1.0;
    let b = -p.run.direction.sign() / p.sheave.radius;
    f[1][x2] = 0.5 * b;
    f[1][x3] = 0.5 * b;
    f[2][model.index(Dof::CarCabin)] = 1.0;
    f[3][model.index(Dof::CarFrame)] = 1.0;
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every registry key is classified, and a key a scenario ignores really leaves its
    /// metrics unchanged (checked by running the scenario with the key moved).
    #[test]
    fn ignored_keys_do_not_change_metrics() {
        let moved = [
            ("excitation.eccentric.eccentricity", 0.002),
            ("excitation.braking.torque_max", 2000.0),
            ("excitation.rail.step", 5e-4),
            ("run.speed", 4.0),
            ("run.direction", f64::NAN),
        ];
        for sc in [Scenario::Eccentric, Scenario::Braking, Scenario::Rail] {
            let mut base = Params::paper();
            base.sim.duration = 3.0;
            base.sim.settle = 0.5;
            sc.apply(&mut base);
            let m0 = crate::simulate::Prepared::new(&base).unwrap().run();
            for (key, v) in moved {
                if sc.affects(key) {
                    continue;
                }
                let mut p = base;
                if key == "run.direction" {
                    p.run.direction = crate::params::Direction::Down;
                } else {
                    p.set_f64(key, v).unwrap();
                }
                let m = crate::simulate::Prepared::new(&p).unwrap().run();
                assert_eq!(m, m0, "{key} changed the {} metrics", sc.name());
            }
        }
    }
}
