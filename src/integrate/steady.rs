//! The exact periodic steady state of the RK4 recursion under the eccentric input
//! ([`steady_state`]): a run started there has no start-up transient.

use crate::excitation::Excitation;
use crate::reduced::complex_modes::C64;
use crate::reduced::layout::{h, Layout, Weight};
/// The exact periodic steady state of the RK4 recursion z+ = P z + A0 u0 + Ah uh + A1 u1
/// of every slot under the eccentric input u = Re(W(t)), W = (k2 e + i c2 e Omega)
/// e^{i theta(t)}, at step `n` (t = n dt). With q = e^{i Omega dt / 2} the recursion maps
/// z = alpha W + beta conj(W) onto itself when
///
/// alpha = (A0 + Ah q + A1 q^2) / (2 (q^2 - P)),  beta = (A0 + Ah / q + A1 / q^2) / (2 (q^-2 - P)),
///
/// (both the e^{+i Omega t} and the e^{-i Omega t} part of the real input), so a run started
/// there is periodic from its first step: this is the discrete, not the continuous, steady
/// state. Writes z into `zre` / `zim` (slots long) and the outputs' complex amplitudes at
/// step n + 1 into `amp` (outputs long; see [`SteadyOutputs`]); returns e^{i Omega dt}.
/// All zero when the eccentricity is off. `None` for a malformed packing or when a mode
/// resonates exactly (q^2 = P), where no steady state exists.
pub fn steady_state(
    d: &[f64],
    n: u64,
    zre: &mut [f64],
    zim: &mut [f64],
    amp: &mut [C64],
) -> Option<C64> {
    let l = Layout::from_header(d)?;
    let (s, o) = (l.slots, l.outputs);
    if zre.len() < s || zim.len() < s || amp.len() < o {
        return None;
    }
    let exc = Excitation::from_header(d);
    let dt = d[h::DT];
    zre[..s].fill(0.0);
    zim[..s].fill(0.0);
    amp[..o].fill(C64::new(0.0, 0.0));
    if !exc.eccentric {
        return Some(C64::new(1.0, 0.0));
    }
    let q = C64::from_polar(1.0, 0.5 * exc.omega * dt);
    let (q2, qi, qi2) = (q * q, q.conj(), (q * q).conj());
    let w =
        C64::new(exc.ecc_k, exc.ecc_c) * C64::from_polar(1.0, exc.eccentric_angle(n as f64 * dt));
    let w_next = w * q2;
    let weight =
        |which: Weight, j: usize| C64::new(d[l.a(which, 0, false) + j], d[l.a(which, 0, true) + j]);
    let stride = l.cz_stride();
    for k in 0..o {
        amp[k] = C64::new(d[l.d() + k], 0.0);
    }
    for j in 0..s {
        let p = C64::new(d[l.p_re() + j], d[l.p_im() + j]);
        let (a0, ah, a1) = (
            weight(Weight::Start, j),
            weight(Weight::Half, j),
            weight(Weight::End, j),
        );
        let alpha = (a0 + ah * q + a1 * q2) / ((q2 - p) * 2.0);
        let beta = (a0 + ah * qi + a1 * qi2) / ((qi2 - p) * 2.0);
        // Only a resonance (q^2 = P) has no steady state; a non-finite input amplitude
        // gives a non-finite state, which the run carries into non-finite metrics that
        // `diagnose::check_finite` reports with the input behind them.
        if !(alpha.re.is_finite()
            && alpha.im.is_finite()
            && beta.re.is_finite()
            && beta.im.is_finite())
        {
            return None;
        }
        let z = alpha * w + beta * w.conj();
        zre[j] = z.re;
        zim[j] = z.im;
        // Re(cz (alpha W + beta conj W)) = Re((cz alpha + conj(cz beta)) W).
        for k in 0..o {
            let cz = C64::new(d[l.cz_re() + j * stride + k], d[l.cz_im() + j * stride + k]);
            amp[k] += cz * alpha + (cz * beta).conj();
        }
    }
    for a in &mut amp[..o] {
        *a *= w_next;
    }
    Some(q2)
}
