//! Where the two kernels differ: a * b + c fused (one rounding, AVX2 + FMA) or not
//! ([`Madd`], [`Fused`], [`Plain`]), in either lane scalar.

use super::lanes::Lane;

/// a * b + c, fused or not: where the two kernels differ.
pub(super) trait Madd {
    fn madd<T: Lane>(a: T, b: T, c: T) -> T;
}

/// One rounding (`mul_add` becomes one vfmadd inside `run_fma`; outside a function
/// compiled with FMA it would be a slow library call, so only `run_fma` uses it).
pub(super) struct Fused;

impl Madd for Fused {
    #[inline(always)]
    fn madd<T: Lane>(a: T, b: T, c: T) -> T {
        a.fused(b, c)
    }
}

pub(super) struct Plain;

impl Madd for Plain {
    #[inline(always)]
    fn madd<T: Lane>(a: T, b: T, c: T) -> T {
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
