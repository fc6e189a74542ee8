//! The nominal motion of a trip: a jerk-limited (7-phase S-curve) point-to-point profile,
//! rest to rest, with its travelled distance, speed and acceleration at any time and its
//! constant-speed phase.

use crate::error::{Error, UsageError};

/// One constant-jerk piece of the profile.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Piece {
    t0: f64,
    duration: f64,
    jerk: f64,
    s0: f64,
    v0: f64,
    a0: f64,
}

/// A jerk-limited (7-phase S-curve) point-to-point motion, rest to rest.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    pieces: Vec<Piece>,
    /// Distance travelled, m.
    pub distance: f64,
    /// Highest speed reached (below `run.speed` when the trip is too short), m/s.
    pub peak_speed: f64,
    /// Highest acceleration reached, m/s^2.
    pub peak_accel: f64,
    /// Time from start to stop, s.
    pub duration: f64,
}

/// Distance needed to accelerate from rest to `v` (and the same to stop).
fn accel_distance(v: f64, a: f64, j: f64) -> f64 {
    let t_acc = if v * j < a * a {
        2.0 * (v / j).sqrt()
    } else {
        v / a + a / j
    };
    // The accelerating half is point-symmetric about v/2, so the mean speed is v/2.
    0.5 * v * t_acc
}

/// Index of the constant-speed piece in the 7-phase plan.
const CRUISE: usize = 3;

impl Profile {
    /// Rest-to-rest motion over `distance` with speed, acceleration and jerk limits.
    pub fn new(distance: f64, speed: f64, accel: f64, jerk: f64) -> Result<Profile, Error> {
        for (name, x) in [
            ("distance", distance),
            ("run.speed", speed),
            ("run.accel", accel),
            ("run.jerk", jerk),
        ] {
            if !(x.is_finite() && x > 0.0) {
                return Err(Error::from(UsageError::Argument {
                    what: "travel profile".into(),
                    problem: format!("{name} = {x} must be a finite number > 0"),
                }));
            }
        }
        let mut v = speed;
        if 2.0 * accel_distance(v, accel, jerk) > distance {
            // Too short to reach the rated speed: bisect the peak speed.
            let (mut lo, mut hi) = (0.0, speed);
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if 2.0 * accel_distance(mid, accel, jerk) > distance {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            v = lo;
        }
        let a_peak = accel.min((v * jerk).sqrt());
        let tj = a_peak / jerk;
        let ta = (v / a_peak - tj).max(0.0);
        let tc = ((distance - 2.0 * accel_distance(v, accel, jerk)) / v).max(0.0);
        let plan = [
            (tj, jerk),
            (ta, 0.0),
            (tj, -jerk),
            (tc, 0.0),
            (tj, -jerk),
            (ta, 0.0),
            (tj, jerk),
        ];
        let mut pieces = Vec::with_capacity(plan.len());
        let (mut t, mut s, mut vv, mut a) = (0.0, 0.0, 0.0, 0.0);
        for (duration, j) in plan {
            pieces.push(Piece {
                t0: t,
                duration,
                jerk: j,
                s0: s,
                v0: vv,
                a0: a,
            });
            let d = duration;
            s += vv * d + a * d * d / 2.0 + j * d * d * d / 6.0;
            vv += a * d + j * d * d / 2.0;
            a += j * d;
            t += d;
        }
        Ok(Profile {
            pieces,
            distance,
            peak_speed: v,
            peak_accel: a_peak,
            duration: t,
        })
    }

    /// Travelled distance, speed and acceleration at time t (clamped to rest outside).
    pub fn at(&self, t: f64) -> (f64, f64, f64) {
        if t <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        if t >= self.duration {
            return (self.distance, 0.0, 0.0);
        }
        let p = self
            .pieces
            .iter()
            .rev()
            .find(|p| t >= p.t0)
            .unwrap_or(&self.pieces[0]);
        let d = t - p.t0;
        let s = p.s0 + p.v0 * d + p.a0 * d * d / 2.0 + p.jerk * d * d * d / 6.0;
        let v = p.v0 + p.a0 * d + p.jerk * d * d / 2.0;
        let a = p.a0 + p.jerk * d;
        (s.clamp(0.0, self.distance), v.max(0.0), a)
    }

    /// The constant-speed phase `(start, end)`, s; `None` when the trip is too short to
    /// reach a constant speed.
    pub fn cruise(&self) -> Option<(f64, f64)> {
        let c = self.pieces.get(CRUISE)?;
        // A too-short trip's bisected peak speed leaves a rounding-sized cruise: none.
        (c.duration > 1e-9).then_some((c.t0, c.t0 + c.duration))
    }

    /// The jerk limit the profile was built with, m/s^3 (the magnitude of every
    /// non-zero-jerk piece).
    pub fn jerk(&self) -> f64 {
        self.pieces.first().map_or(0.0, |p| p.jerk)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profile_reaches_distance_and_limits() {
        let pr = Profile::new(100.0, 6.0, 1.0, 1.5).unwrap();
        let (s, v, a) = pr.at(pr.duration);
        assert!((s - 100.0).abs() < 1e-9 && v == 0.0 && a == 0.0);
        let mut vmax: f64 = 0.0;
        let mut amax: f64 = 0.0;
        let mut t = 0.0;
        while t < pr.duration {
            let (_, v, a) = pr.at(t);
            vmax = vmax.max(v);
            amax = amax.max(a.abs());
            t += 0.01;
        }
        assert!((vmax - 6.0).abs() < 1e-6 && (amax - 1.0).abs() < 1e-6);
        // The cruise starts at v/a + a/j and lasts (D - v (v/a + a/j)) / v.
        let (c0, c1) = pr.cruise().unwrap();
        let t1 = 6.0 / 1.0 + 1.0 / 1.5;
        assert!((c0 - t1).abs() < 1e-12 && (c1 - c0 - (100.0 - 6.0 * t1) / 6.0).abs() < 1e-9);
        // End state of the piece list is rest at the distance.
        let short = Profile::new(2.0, 6.0, 1.0, 1.5).unwrap();
        assert!(short.peak_speed < 6.0);
        let (s, v, _) = short.at(short.duration - 1e-12);
        assert!((s - 2.0).abs() < 1e-6 && v.abs() < 1e-6);
    }
}
