//! The floor a kernel's time is judged against: the multiply-adds one variant-step of a
//! packed model needs ([`multiply_adds_per_step`]), and the fused multiply-adds per
//! second one thread of this CPU reaches in a kernel's vector format ([`fma_peak`]).
//! Their quotient is the time of a kernel that did nothing but useful arithmetic at the
//! core's peak; `elevib bench` prints the measured integrate phase against it, so a
//! figure says how far from the hardware's limit a kernel is, whatever the machine.

use super::arith::{madd_lanes, Plain};
use super::kernel::Kernel;
use super::lanes::{F32x16, F32x8, F64x4, F64x8, Lane, Precision, Scalar};
use super::product::Simd;
use crate::excitation::Excitation;
use crate::reduced::layout::{Layout, OUT_FRAME};

/// Independent accumulators of the probe: more than the FMA latency (four cycles) times
/// the FMA ports (two) on any x86 core of the last decade, so the probe is bound by
/// throughput, not latency, and all of them fit in the sixteen AVX2 registers.
const CHAINS: usize = 12;

/// The multiply-adds one step of the packed variant `d` needs with the outputs a sweep's
/// metrics read (all but the frame acceleration): the output product, one per state row
/// (a complex slot gives two rows, a real one one) and output; the recursion, two per
/// complex row (its own and its pair's part) and one per real row; the forcing, two per
/// row and active input (the shifted state's start and mid-step values). Padding and
/// reductions are not counted: they are what a kernel loses against this floor. `None`
/// for a malformed packing.
pub fn multiply_adds_per_step(d: &[f64]) -> Option<u64> {
    let l = Layout::from_header(d)?;
    let complex = (0..l.slots)
        .filter(|j| d[l.lam_im() + j] != 0.0 || d[l.p_im() + j] != 0.0)
        .count() as u64;
    let real = l.slots as u64 - complex;
    let rows = 2 * complex + real;
    let inputs = Excitation::from_header(d)
        .active()
        .iter()
        .filter(|&&a| a)
        .count() as u64;
    let outputs = (l.outputs as u64).saturating_sub((l.outputs > OUT_FRAME) as u64);
    Some(rows * outputs + 4 * complex + real + 2 * inputs * rows)
}

/// Fused multiply-adds per second (scalar count: a vector FMA of eight lanes is eight)
/// one thread reaches in the vector format of `kernel` and `precision`: [`CHAINS`]
/// independent chains of `iterations` steps each, timed once. The portable kernel's is
/// that of its plain multiply and add (no FMA), in its four- or eight-lane groups.
pub fn fma_peak(kernel: Kernel, precision: Precision, iterations: u64) -> f64 {
    let start = std::time::Instant::now();
    let lanes = probe_in(kernel, precision, iterations);
    let s = start.elapsed().as_secs_f64();
    (CHAINS as u64 * iterations * lanes as u64) as f64 / s.max(1e-12)
}

/// Runs the probe and returns the lanes of the format it ran in.
fn probe_in(kernel: Kernel, precision: Precision, iterations: u64) -> usize {
    #[cfg(target_arch = "x86_64")]
    if kernel.available() && kernel != Kernel::Portable {
        // SAFETY: `available` checked the features each entry is compiled for.
        return unsafe {
            match (kernel, precision) {
                (Kernel::Avx512, Precision::F64) => probe_avx512::<F64x8>(iterations),
                (Kernel::Avx512, Precision::F32) => probe_avx512::<F32x16>(iterations),
                (_, Precision::F64) => probe_fma::<F64x4>(iterations),
                (_, Precision::F32) => probe_fma::<F32x8>(iterations),
            }
        };
    }
    let _ = kernel;
    match precision {
        Precision::F64 => probe_plain::<F64x4>(iterations),
        Precision::F32 => probe_plain::<F32x8>(iterations),
    }
}

/// `x -> x * b + c` with b just below one: the chains converge to c / (1 - b), far from
/// overflow and from subnormals, so every step costs what a kernel's FMA costs.
const B: f64 = 0.999_999;
const C: f64 = 1e-9;

/// A group with `v` in every lane.
fn splat<T: Lane>(v: f64) -> T::Group {
    let mut g = T::Group::default();
    for l in 0..T::LANES {
        g[l] = <T::S as Scalar>::from_f64(v);
    }
    g
}

#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn probe_vec<T: Simd>(iterations: u64) -> usize {
    let (b, c) = (splat::<T>(B), splat::<T>(C));
    let (b, c) = (T::load(&b[0]), T::load(&c[0]));
    let mut acc = [T::zero(); CHAINS];
    for _ in 0..iterations {
        for a in acc.iter_mut() {
            *a = T::fmadd(*a, b, c);
        }
    }
    std::hint::black_box(acc);
    T::LANES
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn probe_fma<T: Simd>(iterations: u64) -> usize {
    probe_vec::<T>(iterations)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,avx512f")]
unsafe fn probe_avx512<T: Simd>(iterations: u64) -> usize {
    probe_vec::<T>(iterations)
}

fn probe_plain<T: Lane>(iterations: u64) -> usize {
    let (b, c) = (splat::<T>(B), splat::<T>(C));
    let mut acc = [T::Group::default(); CHAINS];
    for _ in 0..iterations {
        for a in acc.iter_mut() {
            *a = madd_lanes::<Plain, T>(a, &b, &c);
        }
    }
    std::hint::black_box(acc);
    T::LANES
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;
    use crate::simulate::Prepared;

    #[test]
    fn the_paper_model_needs_its_rows_times_outputs_plus_the_recursion() {
        // The paper model at n = 5: 25 complex slots (50 rows), 22 outputs of which the
        // metrics read 21 (cabin and 20 stresses), the eccentric input alone.
        let mut p = Params::paper();
        p.excitation.eccentric.enabled = true;
        p.excitation.braking.enabled = false;
        p.excitation.rail.enabled = false;
        let v = Prepared::new(&p).expect("the paper model prepares");
        let l = Layout::from_header(&v.packed).expect("a packing");
        assert_eq!(l.outputs, 22);
        let slots = v.reduced.modes.len();
        assert_eq!(l.slots, slots);
        let complex = v
            .reduced
            .modes
            .iter()
            .filter(|m| m.lambda.im != 0.0)
            .count();
        let rows = 2 * complex + (slots - complex);
        let want = rows * 21 + 4 * complex + (slots - complex) + 2 * rows;
        assert_eq!(
            multiply_adds_per_step(&v.packed),
            Some(want as u64),
            "{slots} slots, {complex} complex"
        );
        // A malformed packing has no count.
        assert_eq!(multiply_adds_per_step(&v.packed[..10]), None);
    }

    #[test]
    fn every_kernel_probe_counts_a_positive_finite_rate() {
        for k in Kernel::ALL.into_iter().filter(|k| k.available()) {
            for p in [Precision::F64, Precision::F32] {
                let r = fma_peak(k, p, 1 << 12);
                assert!(r.is_finite() && r > 0.0, "{} {}: {r}", k.name(), p.name());
            }
        }
    }
}
