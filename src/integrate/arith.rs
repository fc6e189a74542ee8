//! Where the two kernels differ: a * b + c fused (one rounding, AVX2 + FMA) or not
//! ([`Madd`], [`Fused`], [`Plain`]), in any lane format.

use super::lanes::{Lane, Scalar};

/// a * b + c, fused or not: where the two kernels differ.
pub(super) trait Madd {
    fn madd<S: Scalar>(a: S, b: S, c: S) -> S;
}

/// One rounding (`mul_add` becomes one vfmadd inside `run_fma` and `run_avx512`;
/// outside a function compiled with FMA it would be a slow library call, so only they
/// use it).
pub(super) struct Fused;

impl Madd for Fused {
    #[inline(always)]
    fn madd<S: Scalar>(a: S, b: S, c: S) -> S {
        a.fused(b, c)
    }
}

pub(super) struct Plain;

impl Madd for Plain {
    #[inline(always)]
    fn madd<S: Scalar>(a: S, b: S, c: S) -> S {
        a * b + c
    }
}

/// a * b + c lane by lane.
#[inline(always)]
pub(super) fn madd_lanes<A: Madd, T: Lane>(a: &T::Group, b: &T::Group, c: &T::Group) -> T::Group {
    let mut out = T::Group::default();
    for l in 0..T::LANES {
        out[l] = A::madd(a[l], b[l], c[l]);
    }
    out
}
