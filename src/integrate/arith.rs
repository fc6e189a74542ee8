//! Where the two kernels differ: a * b + c fused (one rounding, AVX2 + FMA) or not
//! ([`Madd`], [`Fused`], [`Plain`]).

use super::lanes::Group;

/// a * b + c, fused or not: where the two kernels differ.
pub(super) trait Madd {
    fn madd(a: f64, b: f64, c: f64) -> f64;
}

/// One rounding (`mul_add` becomes one vfmadd inside `run_fma`; outside a function
/// compiled with FMA it would be a slow library call, so only `run_fma` uses it).
pub(super) struct Fused;

impl Madd for Fused {
    #[inline(always)]
    fn madd(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
}

pub(super) struct Plain;

impl Madd for Plain {
    #[inline(always)]
    fn madd(a: f64, b: f64, c: f64) -> f64 {
        a * b + c
    }
}

/// a * b + c lane by lane.
#[inline(always)]
pub(super) fn madd4<A: Madd>(a: &Group, b: &Group, c: &Group) -> Group {
    [
        A::madd(a[0], b[0], c[0]),
        A::madd(a[1], b[1], c[1]),
        A::madd(a[2], b[2], c[2]),
        A::madd(a[3], b[3], c[3]),
    ]
}
