//! The state recursion of a chunk of steps: every slot's RK4 step, lane group by lane
//! group, [`PASS`] groups at a time with their state in registers ([`advance`]).

use super::arith::Madd;
use super::lanes::{Lane, Lanes, Scalar, CHUNK};
use crate::excitation::INPUTS;

/// Lane groups the state recursion advances together (see [`advance_passes`]).
const PASS: usize = 4;
// `advance_passes` spells out the remainders 1..PASS.
const _: () = assert!(PASS == 4);

/// Per active input (in input order) its values at t and t + dt/2 of one step (the
/// shifted state needs no value at t + dt; see [`Lanes`]), in f64 (rounded to the lane
/// scalar once per step).
pub(super) type Forcing = [[f64; 2]; INPUTS];

/// RK4 steps `from..to` of every slot: the (shifted, see [`Lanes`]) state at step t + 1
/// of the chunk buffer from the state at t and the forcing `f[t]`. Group after group
/// ([`PASS`] at a time) with the state in registers across the steps.
#[inline(always)]
pub(super) fn advance<A: Madd, T: Lane>(
    lanes: &Lanes<T>,
    x: &mut [T::Group],
    (from, to): (usize, usize),
    f: &[Forcing],
) {
    if from >= to {
        return;
    }
    match lanes.inputs.len() {
        0 => advance_m::<A, T, 0>(lanes, x, (from, to), f),
        1 => advance_m::<A, T, 1>(lanes, x, (from, to), f),
        2 => advance_m::<A, T, 2>(lanes, x, (from, to), f),
        3 => advance_m::<A, T, 3>(lanes, x, (from, to), f),
        _ => advance_m::<A, T, INPUTS>(lanes, x, (from, to), f),
    }
}

/// [`advance`] with `M` active inputs.
#[inline(always)]
fn advance_m<A: Madd, T: Lane, const M: usize>(
    lanes: &Lanes<T>,
    x: &mut [T::Group],
    span: (usize, usize),
    f: &[Forcing],
) {
    // The groups with complex pairs first (rows are ordered so), then the real ones.
    let (p, n) = (lanes.pair_groups, lanes.groups);
    advance_passes::<A, T, M, true>(lanes, x, (0, p), span, f);
    advance_passes::<A, T, M, false>(lanes, x, (p, n), span, f);
}

/// [`advance_m`] of the groups `from..to`, [`PASS`] at a time: a step of one group waits
/// on its previous step (two fused multiply-adds, about eight cycles), and four groups'
/// independent work fills that wait. A remainder of one joins the last
/// pass (five groups) rather than running alone at the full latency.
#[inline(always)]
fn advance_passes<A: Madd, T: Lane, const M: usize, const PAIRS: bool>(
    lanes: &Lanes<T>,
    x: &mut [T::Group],
    (from, to): (usize, usize),
    span: (usize, usize),
    f: &[Forcing],
) {
    let mut g = from;
    while to - g >= PASS {
        if to - g == PASS + 1 {
            advance_groups::<A, T, M, { PASS + 1 }, PAIRS>(lanes, x, g, span, f);
            return;
        }
        advance_groups::<A, T, M, PASS, PAIRS>(lanes, x, g, span, f);
        g += PASS;
    }
    match to - g {
        3 => advance_groups::<A, T, M, 3, PAIRS>(lanes, x, g, span, f),
        2 => advance_groups::<A, T, M, 2, PAIRS>(lanes, x, g, span, f),
        1 => advance_groups::<A, T, M, 1, PAIRS>(lanes, x, g, span, f),
        _ => {}
    }
}

/// [`advance`] of the `G` groups from `first` (`PAIRS`: with the lane swap of the
/// complex pairs).
#[inline(always)]
fn advance_groups<A: Madd, T: Lane, const M: usize, const G: usize, const PAIRS: bool>(
    lanes: &Lanes<T>,
    x: &mut [T::Group],
    first: usize,
    (from, to): (usize, usize),
    f: &[Forcing],
) {
    let c = &lanes.coef[first..first + G];
    // The G groups' chunk rows as fixed-length arrays, and `to` at most CHUNK: the
    // stores below then need no bounds checks.
    let rows = &mut x.as_chunks_mut::<{ CHUNK + 1 }>().0[first..first + G];
    let (to, f) = (to.min(CHUNK), &f[..to.min(CHUNK)]);
    let mut v: [T::Group; G] = std::array::from_fn(|k| rows[k][from]);
    for (t, ft) in f.iter().enumerate().take(to).skip(from) {
        // The step's forcing values read (and rounded) once for all G groups (in the
        // loop below LLVM reloads them per group: it cannot tell the stores to `rows` do
        // not touch `f`).
        let mut fs = [[T::S::default(); 2]; M];
        for (f, &[f0, fh]) in fs.iter_mut().zip(ft.iter()) {
            *f = [T::S::from_f64(f0), T::S::from_f64(fh)];
        }
        let ft = fs;
        for k in 0..G {
            let ([pa, pb], xv) = (&c[k].p, &v[k]);
            let mut fo = T::Group::default();
            for (a, &[f0, fh]) in c[k].a[..M].iter().zip(&ft) {
                for l in 0..T::LANES {
                    fo[l] = A::madd(a[0][l], f0, A::madd(a[1][l], fh, fo[l]));
                }
            }
            let mut nv = T::Group::default();
            if PAIRS {
                // Re' = Re P Re - Im P Im + f, Im' = Re P Im + Im P Re + f.
                let sw = T::swap_pairs(xv);
                for l in 0..T::LANES {
                    nv[l] = A::madd(pb[l], sw[l], A::madd(pa[l], xv[l], fo[l]));
                }
            } else {
                for l in 0..T::LANES {
                    nv[l] = A::madd(pa[l], xv[l], fo[l]);
                }
            }
            v[k] = nv;
            rows[k][t + 1] = nv;
        }
    }
}
