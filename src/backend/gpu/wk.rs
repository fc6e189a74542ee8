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
//! The design itself is `WkFilter`'s (its `coefficients()`); `tests/suite/gpu.rs` checks
//! [`WkModal::step`] (f64) against `WkFilter::step` sample by sample.

use crate::metrics::signal::WkFilter;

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
    /// (the Wk metrics are then NaN, as on the CPU path) or where the
    /// poles are not a complex pair (cannot happen: the bilinear map keeps non-real
    /// analog poles non-real).
    pub fn new(dt: f64) -> Option<WkModal> {
        // The same design as the CPU filter (one definition); only its form changes.
        let design = WkFilter::new(dt)?;
        let mut sections = [ModalSection {
            p: [0.0; 2],
            r: [0.0; 2],
            c: 0.0,
        }; 4];
        for (out, &[b0, b1, b2, a1, a2]) in sections.iter_mut().zip(design.coefficients()) {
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

    /// The design with every coefficient rounded to f32, as the shader runs it (so a
    /// steady state computed from it is the shader's own).
    pub fn rounded_to_f32(mut self) -> WkModal {
        let r = |x: f64| x as f32 as f64;
        for sec in &mut self.sections {
            sec.p = [r(sec.p[0]), r(sec.p[1])];
            sec.r = [r(sec.r[0]), r(sec.r[1])];
            sec.c = r(sec.c);
        }
        self
    }

    /// Frequency response of section `q` at z = e^{i w}: c + r z / (z - p) + conj(r) z /
    /// (z - conj(p)) (the two conjugate poles of the real section).
    fn response(sec: &ModalSection, w: f64) -> [f64; 2] {
        let z = [w.cos(), w.sin()];
        let (p, pc) = (sec.p, [sec.p[0], -sec.p[1]]);
        let (r, rc) = (sec.r, [sec.r[0], -sec.r[1]]);
        let t1 = cdiv(cmul(r, z), [z[0] - p[0], z[1] - p[1]]);
        let t2 = cdiv(cmul(rc, z), [z[0] - pc[0], z[1] - pc[1]]);
        [sec.c + t1[0] + t2[0], t1[1] + t2[1]]
    }

    /// The modal states (re, im per section, the shader's `wk_s`) in the steady state of
    /// the input x_n = Re(x e^{i w (n - n0)}), n0 the next sample (as
    /// `WkFilter::set_steady`): s_{n-1} = X_n / (2 (z - p)) + conj(X_n) / (2 (conj(z) - p))
    /// for section input amplitude X_n, which is then multiplied by the section's
    /// response for the next section.
    pub fn steady_state(&self, x: [f64; 2], w: f64) -> [f64; 8] {
        let z = [w.cos(), w.sin()];
        let zc = [z[0], -z[1]];
        let mut amp = x;
        let mut out = [0.0; 8];
        for (q, sec) in self.sections.iter().enumerate() {
            let a = cdiv(amp, [2.0 * (z[0] - sec.p[0]), 2.0 * (z[1] - sec.p[1])]);
            let b = cdiv(
                [amp[0], -amp[1]],
                [2.0 * (zc[0] - sec.p[0]), 2.0 * (zc[1] - sec.p[1])],
            );
            out[2 * q] = a[0] + b[0];
            out[2 * q + 1] = a[1] + b[1];
            amp = cmul(amp, WkModal::response(sec, w));
        }
        out
    }

    /// Sets the f64 reference state (see [`WkModal::steady_state`]).
    pub fn set_state(&mut self, s: [f64; 8]) {
        for (q, st) in self.state.iter_mut().enumerate() {
            *st = [s[2 * q], s[2 * q + 1]];
        }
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
