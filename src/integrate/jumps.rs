//! Input jumps inside a step ([`take_jumps`]): the forced response of each jump is added
//! exactly; the step's RK4 update has used the input continued across it.

use super::observer::Observer;
use crate::excitation::{Excitation, Jumps};
use crate::reduced::complex_modes::C64;
use crate::reduced::layout::{Layout, Weight};
/// (e^{x} - 1) without cancellation for small |x|.
fn expm1(x: C64) -> C64 {
    let (sin, cos) = x.im.sin_cos();
    let half = (0.5 * x.im).sin();
    C64::new(x.re.exp_m1() * cos - 2.0 * half * half, x.re.exp() * sin)
}

/// Takes every input jump in (t1 - dt, t1] (see `excitation::Jumps`): the forced response
/// of a step du at time ta is exact, b du (e^{lambda (t1 - ta)} - 1) / lambda per slot, with
/// b = (6 / dt) A1 the slot's input coefficient. The step's RK4 update has already used the
/// input continued across the jump, so the two add up to the response to the actual input.
/// Tells `obs` where the outputs jump (see [`Observer::jump`]). Rare (two steps per joint,
/// one per braking event), so the exp per slot is affordable.
#[cold]
#[inline(never)]
#[allow(clippy::too_many_arguments)]
pub(super) fn take_jumps<O: Observer>(
    d: &[f64],
    l: Layout,
    exc: &Excitation,
    jumps: &mut Jumps,
    (step, t1, dt): (u64, f64, f64),
    zre: &mut [f64],
    zim: &mut [f64],
    dy: &mut [f64],
    obs: &mut O,
) {
    let (s, o) = (l.slots, l.outputs);
    while jumps.next_time() <= t1 {
        let jump = jumps.take(exc);
        let tau = (t1 - jump.t).clamp(0.0, dt);
        dy.fill(0.0);
        for (i, &du) in jump.du.iter().enumerate() {
            if du != 0.0 {
                let di = &d[l.d() + i * o..l.d() + (i + 1) * o];
                for (y, &dk) in dy.iter_mut().zip(di) {
                    *y += dk * du;
                }
            }
        }
        obs.jump(step, tau / dt, dy);
        for j in 0..s {
            let lam = C64::new(d[l.lam_re() + j], d[l.lam_im() + j]);
            let phi = if lam.norm() == 0.0 {
                C64::new(tau, 0.0)
            } else {
                expm1(lam * tau) / lam
            };
            for (i, &du) in jump.du.iter().enumerate() {
                if du == 0.0 {
                    continue;
                }
                let a1 = C64::new(
                    d[l.a(Weight::End, i, false) + j],
                    d[l.a(Weight::End, i, true) + j],
                );
                let dz = a1 * (6.0 / dt) * du * phi;
                zre[j] += dz.re;
                zim[j] += dz.im;
            }
        }
    }
}
