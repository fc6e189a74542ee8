//! Owns the choices made by measurement rather than by a guess: the batch size (the
//! smallest batch past which a doubling no longer raises the device's throughput by 10 %,
//! at least [`MIN_RESIDENT`] variants on a hardware GPU, within the memory budget), the
//! kernel for `--kernel auto` (both timed on the first batch of the run itself, whose
//! sharing of models decides which is faster), and for `--backend auto` whether the GPU
//! beats the CPU on the run's own variants.
//!
//! Every device timing is the difference of two runs of the same batch (steps s and 3 s,
//! nothing read back), so uploads and setup cancel; the figures are device-only
//! variant-steps per second.

use std::time::Instant;

use rayon::prelude::*;

use super::context::{Kernel, KernelChoice};
use super::dispatch::Engine;
use super::GpuContext;
use crate::error::Error;
use crate::excitation::Scenario;
use crate::integrate::Scratch;
use crate::metrics::Accumulator;
use crate::params::Params;
use crate::reduced::layout::h;
use crate::simulate::{with_scenario, Prepared};

/// Steps of the shorter probe run (the longer runs three times as many).
pub const PROBE_STEPS: u32 = 32;
/// Variants a batch keeps resident at least on a hardware GPU, where memory allows.
pub const MIN_RESIDENT: usize = 32_768;
/// Largest batch the size probe tries (hardware; a software adapter stops at 2048).
pub const PROBE_MAX: usize = 262_144;
/// Variants of the first batch the kernel probe times (hardware; 256 on software).
pub const KERNEL_PROBE_VARIANTS: usize = 4096;
/// Steps per variant of the CPU side of the backend probe.
pub const CPU_PROBE_STEPS: u64 = 2000;

/// Device-only variant-steps per second of `kernel` on `variants`.
pub fn rate(ctx: &GpuContext, variants: &[&Prepared], kernel: Kernel) -> Result<f64, Error> {
    let hosts = Engine::host(variants)?;
    let mut e = ctx.engine()?;
    let mut timed = |steps: u32| -> Result<(f64, u32), Error> {
        let t = Instant::now();
        let job = e.submit(variants, &hosts, kernel, ctx.options.depth, Some(steps))?;
        let ran = job.chunk();
        e.wait(job)?;
        Ok((t.elapsed().as_secs_f64(), ran))
    };
    // A first run compiles and warms up the pipeline.
    timed(PROBE_STEPS)?;
    let (t1, s1) = timed(PROBE_STEPS)?;
    let (t3, s3) = timed(3 * PROBE_STEPS)?;
    let per_variant = variants
        .iter()
        .map(|p| p.grid.integrated().min(s3 as u64) - p.grid.integrated().min(s1 as u64))
        .sum::<u64>() as f64;
    Ok(per_variant / (t3 - t1).max(1e-6))
}

/// The faster kernel on the first variants of a run, and a note saying so.
pub fn choose_kernel(ctx: &GpuContext, variants: &[&Prepared]) -> Result<(Kernel, String), Error> {
    let cap = if ctx.adapter.software {
        256
    } else {
        KERNEL_PROBE_VARIANTS
    };
    let sub = &variants[..variants.len().min(cap)];
    if sub.is_empty() {
        return Ok((Kernel::Lanes, "kernel lanes (nothing to probe)".into()));
    }
    let lanes = rate(ctx, sub, Kernel::Lanes)?;
    let group = rate(ctx, sub, Kernel::Group)?;
    let k = if lanes >= group {
        Kernel::Lanes
    } else {
        Kernel::Group
    };
    Ok((
        k,
        format!(
            "kernel {} (probe on the first {} variants: lanes {lanes:.3e}, group {group:.3e} variant-steps/s)",
            k.name(),
            sub.len()
        ),
    ))
}

/// The paper model under its eccentric excitation (n = 5, no load, 2 m/s, 1 mm
/// eccentricity, dt = 1 ms, 2 s with 1 s settling): the first variant of `elevib bench`'s
/// batch, for probes that have no variant of their own.
pub fn synthetic_sample() -> Result<Prepared, Error> {
    let mut p = with_scenario(&Params::paper(), Some(Scenario::Eccentric));
    p.car.load = 0.0;
    p.run.speed = 2.0;
    p.excitation.eccentric.eccentricity = 1e-3;
    p.hoistway.segments = 5;
    p.sim.dt = Some(1e-3);
    p.sim.duration = 2.0;
    p.sim.settle = 1.0;
    p.validate().map_err(|e| Error::Gpu(e.to_string()))?;
    Prepared::new(&p)
}

/// Bytes a batch holds on the device per variant like `sample` (inputs, read-write
/// words and their staging copy, its blocks when none is shared).
pub fn bytes_per_variant(sample: &Prepared) -> Result<u64, Error> {
    let h = Engine::host(&[sample])?;
    let (b, arena) = super::dispatch::variant_bytes(&h[0]);
    Ok(b.iter().sum::<u64>() + b[3] + arena)
}

/// The batch size for variants like `sample` (the synthetic one when `None`) and a note:
/// doubling from 1024 (64 on a software adapter) while the device throughput grows by
/// more than 10 %, then at least [`MIN_RESIDENT`] on a hardware GPU, all within
/// [`GpuContext::batch_memory`].
pub fn batch_size(ctx: &GpuContext, sample: Option<&Prepared>) -> Result<(usize, String), Error> {
    let own;
    let sample = match sample {
        Some(s) => s,
        None => {
            own = synthetic_sample()?;
            &own
        }
    };
    let per = bytes_per_variant(sample)?;
    let cap = ((ctx.batch_memory() / per.max(1)) as usize).max(1);
    let (start, max) = if ctx.adapter.software {
        (64, 2048)
    } else {
        (1024, PROBE_MAX)
    };
    let kernels: Vec<Kernel> = match ctx.options.kernel {
        KernelChoice::Fixed(k) => vec![k],
        KernelChoice::Auto => Kernel::ALL.to_vec(),
    };
    let mut n = start.min(cap);
    let mut best = (n, 0.0f64);
    loop {
        let batch: Vec<&Prepared> = vec![sample; n];
        let mut r = 0.0f64;
        for &k in &kernels {
            r = r.max(rate(ctx, &batch, k)?);
        }
        let grew = r > 1.1 * best.1;
        if r > best.1 {
            best = (n, r);
        }
        if !grew || 2 * n > cap.min(max) {
            break;
        }
        n *= 2;
    }
    let floor = if ctx.adapter.software {
        1
    } else {
        MIN_RESIDENT
    };
    let chosen = best.0.max(floor).min(cap);
    Ok((
        chosen,
        format!(
            "batch {chosen} variants (probe: {:.3e} variant-steps/s from {} variants on; {} KiB per variant, {} MiB per batch allowed)",
            best.1,
            best.0,
            per / 1024,
            ctx.batch_memory() >> 20
        ),
    ))
}

/// `sample` cut to its first `steps` integrated steps (for timing only).
fn truncated(sample: &Prepared, steps: u64) -> Prepared {
    let mut p = sample.clone();
    let end = (p.grid.first_step + steps).min(p.grid.steps);
    p.grid.steps = end;
    p.packed[h::STEPS] = end as f64;
    p
}

/// Variant-steps per second of the CPU backend (all threads) on copies of `sample`.
pub fn cpu_rate(sample: &Prepared) -> f64 {
    let p = truncated(sample, CPU_PROBE_STEPS);
    let n = 4 * rayon::current_num_threads();
    let copies: Vec<&Prepared> = vec![&p; n];
    let t = Instant::now();
    let steps: u64 = copies
        .par_iter()
        .map_init(
            || (Accumulator::new(), Scratch::default()),
            |(acc, scratch), p| p.run_with(acc, scratch).steps,
        )
        .sum();
    steps as f64 / t.elapsed().as_secs_f64().max(1e-9)
}

/// The device rate at the chosen batch size against the CPU's, on variants like
/// `sample`: (gpu, cpu) variant-steps per second.
pub fn gpu_vs_cpu(ctx: &GpuContext, sample: &Prepared) -> Result<(f64, f64), Error> {
    let n = ctx.batch_variants(Some(sample)).unwrap_or(MIN_RESIDENT);
    let n = n.min(if ctx.adapter.software {
        256
    } else {
        MIN_RESIDENT
    });
    let batch: Vec<&Prepared> = vec![sample; n];
    let mut g = 0.0f64;
    let kernels = match ctx.options.kernel {
        KernelChoice::Fixed(k) => vec![k],
        KernelChoice::Auto => Kernel::ALL.to_vec(),
    };
    for k in kernels {
        g = g.max(rate(ctx, &batch, k)?);
    }
    Ok((g, cpu_rate(sample)))
}
