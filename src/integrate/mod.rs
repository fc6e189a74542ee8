//! The fixed-step RK4 integrator over one packed reduced model (layout in
//! `reduced::layout`). Each step is O(slots) for the state and O(slots x outputs) for the
//! outputs; nothing is allocated per step and the outputs go to an [`Observer`]
//! (the metrics accumulator, optionally a time-history recorder).

use crate::excitation::{Excitation, INPUTS};
use crate::reduced::layout::{h, Layout, Weight, OUTPUT_BLOCK};

/// Receives the outputs after every step.
pub trait Observer {
    /// `step` is 1-based: the state after it is at t = step * dt. `u` are the inputs at t.
    fn observe(&mut self, step: u64, t: f64, y: &[f64], u: &[f64; INPUTS]);
}

impl Observer for crate::metrics::Accumulator {
    #[inline(always)]
    fn observe(&mut self, step: u64, _t: f64, y: &[f64], _u: &[f64; INPUTS]) {
        crate::metrics::Accumulator::observe(self, step, y);
    }
}

/// Per-worker buffers, reused across variants.
#[derive(Debug, Default, Clone)]
pub struct Scratch {
    zre: Vec<f64>,
    zim: Vec<f64>,
    y: Vec<f64>,
    /// Start from the state already in `zre`/`zim` instead of rest (tests, free vibration).
    keep_state: bool,
}

impl Scratch {
    /// The complex modal state (re, im) after the last run.
    pub fn state(&self) -> (&[f64], &[f64]) {
        (&self.zre, &self.zim)
    }

    /// Sets an initial modal state for the next run (instead of rest).
    pub fn set_initial_state(&mut self, zre: &[f64], zim: &[f64]) {
        self.zre = zre.to_vec();
        self.zim = zim.to_vec();
        self.keep_state = true;
    }
}

impl Excitation {
    /// Reads the excitation constants back from a packed header.
    pub fn from_header(d: &[f64]) -> Excitation {
        Excitation {
            eccentric: d[h::ECC_ON] != 0.0,
            ecc_k: d[h::ECC_K],
            ecc_c: d[h::ECC_C],
            omega: d[h::OMEGA],
            phase: d[h::PHASE],
            braking: d[h::BRK_ON] != 0.0,
            torque_max: d[h::TORQUE],
            brake_start: d[h::BRK_START],
            rise: d[h::RISE],
            hold_end: d[h::HOLD],
            end: d[h::END],
            decay: d[h::DECAY],
            rail: d[h::RAIL_ON] != 0.0,
            step: d[h::STEP],
            rail_start: d[h::RAIL_START],
            period: d[h::PERIOD],
            pulse: d[h::PULSE],
            rectangular: d[h::RECT] != 0.0,
            k3: d[h::K3],
            c3: d[h::C3],
            k4: d[h::K4],
            c4: d[h::C4],
        }
    }
}

/// Why a packed buffer cannot be run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BadPacking;

/// Integrates one packed variant from rest (the static equilibrium), calling `obs` after
/// every step.
pub fn run<O: Observer>(
    packed: &[f64],
    scratch: &mut Scratch,
    obs: &mut O,
) -> Result<(), BadPacking> {
    let layout = Layout::from_header(packed).ok_or(BadPacking)?;
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU supports the features the function was compiled for.
            unsafe { run_avx2(packed, layout, scratch, obs) };
            return Ok(());
        }
    }
    run_body(packed, layout, scratch, obs);
    Ok(())
}

/// The same loop compiled with AVX2 + FMA so the slot and output loops use 4-wide lanes.
/// (An AVX-512 build measured 1.7x slower on the Zen 4 test machine, so none is offered.)
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_avx2<O: Observer>(
    packed: &[f64],
    layout: Layout,
    scratch: &mut Scratch,
    obs: &mut O,
) {
    run_body(packed, layout, scratch, obs)
}

/// Rotates (cos, sin) of the eccentric phase by fixed angles: two sin/cos per step would
/// cost more than the whole state update.
#[derive(Clone, Copy)]
struct Phasor {
    c: f64,
    s: f64,
}

impl Phasor {
    #[inline(always)]
    fn rotate(self, by: Phasor) -> Phasor {
        Phasor {
            c: self.c * by.c - self.s * by.s,
            s: self.s * by.c + self.c * by.s,
        }
    }
}

#[inline(always)]
fn run_body<O: Observer>(d: &[f64], l: Layout, scratch: &mut Scratch, obs: &mut O) {
    let (s, o) = (l.slots, l.outputs);
    let stride = l.cz_stride();
    let dt = d[h::DT];
    let steps = d[h::STEPS] as u64;
    let exc = Excitation::from_header(d);
    if !std::mem::take(&mut scratch.keep_state) {
        scratch.zre.clear();
        scratch.zim.clear();
    }
    scratch.zre.resize(s, 0.0);
    scratch.zim.resize(s, 0.0);
    scratch.y.clear();
    scratch.y.resize(stride, 0.0);
    let zre = &mut scratch.zre[..s];
    let zim = &mut scratch.zim[..s];
    let y = &mut scratch.y[..stride];
    let pre = &d[l.p_re()..l.p_re() + s];
    let pim = &d[l.p_im()..l.p_im() + s];
    let czre = &d[l.cz_re()..l.cz_re() + s * stride];
    let czim = &d[l.cz_im()..l.cz_im() + s * stride];
    let active = exc.active();
    let a = |w: Weight, i: usize, im: bool| &d[l.a(w, i, im)..l.a(w, i, im) + s];
    let dmat = |i: usize| &d[l.d() + i * o..l.d() + (i + 1) * o];

    // Eccentric phase at t, and its rotations by dt/2.
    let half = Phasor {
        c: (0.5 * exc.omega * dt).cos(),
        s: (0.5 * exc.omega * dt).sin(),
    };
    let mut ph = Phasor {
        c: exc.phase.cos(),
        s: exc.phase.sin(),
    };
    let ecc = |p: Phasor| exc.ecc_k * p.c - exc.ecc_c * p.s;
    let signals = |t: f64, p: Phasor| {
        let mut u = exc.signals_transient(t);
        if exc.eccentric {
            u[0] = ecc(p);
        }
        u
    };
    let mut u0 = signals(0.0, ph);
    for step in 1..=steps {
        let t0 = (step - 1) as f64 * dt;
        let ph_h = ph.rotate(half);
        let mut ph_1 = ph_h.rotate(half);
        // Re-anchor the rotated phasor now and then so round-off cannot drift its length.
        if step % 4096 == 0 {
            let ang = exc.omega * (step as f64 * dt) + exc.phase;
            ph_1 = Phasor {
                c: ang.cos(),
                s: ang.sin(),
            };
        }
        let uh = signals(t0 + 0.5 * dt, ph_h);
        let t1 = step as f64 * dt;
        let u1 = signals(t1, ph_1);
        for j in 0..s {
            let (r, i) = (zre[j], zim[j]);
            zre[j] = pre[j] * r - pim[j] * i;
            zim[j] = pre[j] * i + pim[j] * r;
        }
        for i in 0..INPUTS {
            if !active[i] {
                continue;
            }
            let (f0, fh, f1) = (u0[i], uh[i], u1[i]);
            let (a0r, a0i) = (a(Weight::Start, i, false), a(Weight::Start, i, true));
            let (ahr, ahi) = (a(Weight::Half, i, false), a(Weight::Half, i, true));
            let (a1r, a1i) = (a(Weight::End, i, false), a(Weight::End, i, true));
            for j in 0..s {
                zre[j] += a0r[j] * f0 + ahr[j] * fh + a1r[j] * f1;
                zim[j] += a0i[j] * f0 + ahi[j] * fh + a1i[j] * f1;
            }
        }
        // One block of outputs lives in registers while the slots stream past: loading
        // and storing y per slot would cost more than the arithmetic.
        for (b, yb) in y.chunks_exact_mut(OUTPUT_BLOCK).enumerate() {
            let k0 = b * OUTPUT_BLOCK;
            let mut acc = [0.0; OUTPUT_BLOCK];
            for j in 0..s {
                let (r, im) = (zre[j], zim[j]);
                let cr = &czre[j * stride + k0..j * stride + k0 + OUTPUT_BLOCK];
                let ci = &czim[j * stride + k0..j * stride + k0 + OUTPUT_BLOCK];
                for k in 0..OUTPUT_BLOCK {
                    acc[k] += cr[k] * r - ci[k] * im;
                }
            }
            yb.copy_from_slice(&acc);
        }
        for i in 0..INPUTS {
            if !active[i] {
                continue;
            }
            let (di, ui) = (dmat(i), u1[i]);
            for k in 0..o {
                y[k] += di[k] * ui;
            }
        }
        obs.observe(step, t1, &y[..o], &u1);
        u0 = u1;
        ph = ph_1;
    }
}
