//! The ISO 2631-1 Wk weighting in the modal (partial-fraction) form the shader runs in
//! f32. Owns the host-side design: the same four bilinear biquads as
//! `metrics::signal::WkFilter` (H_h, H_l, H_t, H_s with the same prewarping), each
//! rewritten as `y = c x + 2 Re(r s)`, `s <- p s + x` with one complex pole p.
//!
//! Why: the direct-form coefficients of the 0.4 Hz high-pass at 1 kHz or more satisfy
//! `1 + a1 + a2 ~ (w1 dt)^2 ~ 6e-6`, which f32 cannot hold (its epsilon is 6e-8), so a
//! direct-form biquad in f32 would put the pole in the wrong place. The pole and residue
//! of the modal form are well conditioned: the pole moves by f32 rounding only.
//!
//! `WkFilter` keeps its coefficients private, so the design constants are repeated here;
//! `tests/gpu.rs` checks [`WkModal::step`] (f64) against `WkFilter::step` sample by sample
//! so the two cannot drift apart silently.

use std::f64::consts::{PI, SQRT_2};

// ISO 2631-1:1997 Table A.2, Wk (as in metrics::signal).
const WK_F1: f64 = 0.4;
const WK_F2: f64 = 100.0;
const WK_F3: f64 = 12.5;
const WK_F4: f64 = 12.5;
const WK_Q4: f64 = 0.63;
const WK_F5: f64 = 2.37;
const WK_Q5: f64 = 0.91;
const WK_F6: f64 = 3.35;
const WK_Q6: f64 = 0.91;
const HT_PREWARP_HZ: f64 = 18.0;
const WK_MIN_SAMPLE_RATE: f64 = 100.0;

/// One section in modal form (all f64; the shader gets them rounded to f32).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModalSection {
    /// Pole (re, im), |p| < 1.
    pub p: [f64; 2],
    /// Residue (re, im).
    pub r: [f64; 2],
    /// Direct term.
    pub c: f64,
}

/// The Wk cascade in modal form plus an f64 state, for reference checks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WkModal {
    pub sections: [ModalSection; 4],
    state: [[f64; 2]; 4],
}

fn omega(f: f64) -> f64 {
    2.0 * PI * f
}

/// `(num, den)` of the analog sections, coefficients of s^2, s, 1.
fn analog() -> [([f64; 3], [f64; 3]); 4] {
    let (w1, w2, w3, w4, w5, w6) = (
        omega(WK_F1),
        omega(WK_F2),
        omega(WK_F3),
        omega(WK_F4),
        omega(WK_F5),
        omega(WK_F6),
    );
    [
        ([1.0, 0.0, 0.0], [1.0, SQRT_2 * w1, w1 * w1]),
        ([0.0, 0.0, w2 * w2], [1.0, SQRT_2 * w2, w2 * w2]),
        ([0.0, w4 * w4 / w3, w4 * w4], [1.0, w4 / WK_Q4, w4 * w4]),
        ([1.0, w5 / WK_Q5, w5 * w5], [1.0, w6 / WK_Q6, w6 * w6]),
    ]
}

/// `[b0, b1, b2, a1, a2]` exactly as `metrics::signal::bilinear`.
fn bilinear(num: &[f64; 3], den: &[f64; 3], k: f64) -> [f64; 5] {
    let map = |p: &[f64; 3]| {
        let (c0, c1, c2) = (p[0], p[1] / k, p[2] / (k * k));
        [c0 + c1 + c2, 2.0 * (c2 - c0), c0 - c1 + c2]
    };
    let b = map(num);
    let a = map(den);
    [
        b[0] / a[0],
        b[1] / a[0],
        b[2] / a[0],
        a[1] / a[0],
        a[2] / a[0],
    ]
}

fn cmul(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0]]
}

fn cdiv(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    let d = b[0] * b[0] + b[1] * b[1];
    [
        (a[0] * b[0] + a[1] * b[1]) / d,
        (a[1] * b[0] - a[0] * b[1]) / d,
    ]
}

impl WkModal {
    /// The design for step `dt`; `None` exactly where `WkFilter::new` gives `None`
    /// (the CPU path then passes the acceleration through unweighted) or where the
    /// poles are not a complex pair (cannot happen: the bilinear map keeps non-real
    /// analog poles non-real).
    pub fn new(dt: f64) -> Option<WkModal> {
        if !dt.is_finite() || dt <= 0.0 || 1.0 / dt < WK_MIN_SAMPLE_RATE {
            return None;
        }
        let fs = 1.0 / dt;
        let prewarp = |f_p: f64| omega(f_p) / (PI * f_p * dt).tan();
        let ks = [
            prewarp(WK_F1),
            if fs >= 4.0 * WK_F2 {
                prewarp(WK_F2)
            } else {
                2.0 / dt
            },
            prewarp(HT_PREWARP_HZ),
            prewarp((WK_F5 * WK_F6).sqrt()),
        ];
        let mut sections = [ModalSection {
            p: [0.0; 2],
            r: [0.0; 2],
            c: 0.0,
        }; 4];
        for ((out, (num, den)), k) in sections.iter_mut().zip(analog()).zip(ks) {
            let [b0, b1, b2, a1, a2] = bilinear(&num, &den, k);
            let stable = [b0, b1, b2, a1, a2].iter().all(|v| v.is_finite())
                && a2.abs() < 1.0
                && a1.abs() < 1.0 + a2;
            let disc = 4.0 * a2 - a1 * a1;
            if !stable || disc <= 0.0 {
                return None;
            }
            // 1 + a1 w + a2 w^2 = (1 - p w)(1 - conj(p) w), p a root of z^2 + a1 z + a2.
            let p = [-0.5 * a1, 0.5 * disc.sqrt()];
            // N(1/p) = b0 + b1 / p + b2 / p^2.
            let inv = cdiv([1.0, 0.0], p);
            let inv2 = cmul(inv, inv);
            let n = [b0 + b1 * inv[0] + b2 * inv2[0], b1 * inv[1] + b2 * inv2[1]];
            // 1 - conj(p) / p.
            let q = cdiv([p[0], -p[1]], p);
            let r = cdiv(n, [1.0 - q[0], -q[1]]);
            *out = ModalSection { p, r, c: b2 / a2 };
        }
        Some(WkModal {
            sections,
            state: [[0.0; 2]; 4],
        })
    }

    /// Filters one sample in f64 (the reference for the shader's f32 loop).
    pub fn step(&mut self, x: f64) -> f64 {
        let mut y = x;
        for (sec, s) in self.sections.iter().zip(self.state.iter_mut()) {
            let input = y;
            let ns = cmul(sec.p, *s);
            *s = [ns[0] + input, ns[1]];
            y = sec.c * input + 2.0 * (sec.r[0] * s[0] - sec.r[1] * s[1]);
        }
        y
    }
}
