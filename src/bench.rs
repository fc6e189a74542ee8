//! `elevib bench`: a fixed batch of the paper model (n = 5 segments unless asked, eccentric
//! scenario, fixed dt = 1 ms at n = 5, the auto step otherwise) timed on the CPU backend
//! (and the GPU when asked), reported as variant-steps per second, with the preparation
//! of one model timed phase by phase on one core, and the batch's time split into
//! prepare / integrate / metrics / write. The CPU model is part of the report so figures
//! from different machines are never compared silently. A benchmark prints figures;
//! nothing here asserts a speed.

use std::time::Instant;

use rayon::prelude::*;

use crate::backend::cpu;
use crate::error::{Error, UsageError, VariantError};
use crate::excitation::Scenario;
use crate::excitation::INPUTS;
use crate::integrate::{self, Kernel, Observer, Precision, Scratch};
use crate::metrics::Accumulator;
use crate::modal::{self, Solver};
use crate::model::Model;
use crate::params::Params;
use crate::reduced::complex_modes::complex_modes;
use crate::reduced::{ModalDamping, Reduced};
use crate::simulate::{model_key, with_scenario, Prepared};

/// The benchmark batch.
#[derive(Debug, Clone, Copy)]
pub struct BenchSpec {
    pub variants: usize,
    /// Simulated seconds per variant.
    pub duration: f64,
    /// Fixed step, s, or `None` for the auto step (what a model with more segments needs:
    /// 1 ms is beyond the RK4 stability limit from about n = 8).
    pub dt: Option<f64>,
    pub repeats: usize,
    /// n, segments per rope section.
    pub segments: u32,
    /// The CPU kernel's lane scalar.
    pub precision: Precision,
    /// The CPU kernel ([`Kernel::best`] unless named).
    pub kernel: Kernel,
}

impl Default for BenchSpec {
    fn default() -> Self {
        BenchSpec {
            variants: 2000,
            duration: 10.0,
            dt: Some(1e-3),
            repeats: 3,
            segments: 5,
            precision: Precision::F64,
            kernel: Kernel::best(),
        }
    }
}

/// Memory one variant of the batch holds (its parameters, prepared model and results:
/// 86 kB measured at n = 5, from the peak RSS at 2 000 and 20 000 variants), per segment.
const BYTES_PER_VARIANT_SEGMENT: u64 = 20_000;

impl BenchSpec {
    /// Checks the segment count against the parameter registry (typed error naming
    /// `hoistway.segments` and its range), and the batch's memory against the budget
    /// before any of it is allocated.
    pub fn check(&self) -> Result<(), Error> {
        let mut p = Params::paper();
        p.set(
            "hoistway.segments",
            &crate::params::keys::Value::Int(self.segments as i64),
        )?;
        crate::budget::check_memory(
            &format!("bench --variants {}", self.variants),
            self.variants as u64,
            BYTES_PER_VARIANT_SEGMENT * u64::from(self.segments.max(5)),
            "use fewer --variants",
        )
    }
}

/// The batch's parameters: loads on 20 levels (so 20 distinct modal models), speeds and
/// eccentricities spread over the paper's ranges.
pub fn batch(spec: &BenchSpec) -> Vec<Result<Params, VariantError>> {
    (0..spec.variants)
        .map(|i| {
            let mut p = with_scenario(&Params::paper(), Some(Scenario::Eccentric));
            p.car.load = (i % 20) as f64 / 19.0;
            p.run.speed = 2.0 + 4.0 * ((i / 20) % 5) as f64 / 4.0;
            p.excitation.eccentric.eccentricity = 1e-3 * (1.0 + ((i / 100) % 4) as f64);
            p.hoistway.segments = spec.segments;
            p.sim.dt = spec.dt;
            p.sim.duration = spec.duration;
            p.sim.settle = spec.duration.min(2.0) * 0.5;
            p.validate().map(|_| p).map_err(VariantError::parameters)
        })
        .collect()
}

/// Median wall time and throughput of one phase.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Timing {
    pub median_s: f64,
    pub variant_steps_per_s: f64,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchReport {
    /// The CPU the figures were measured on (see [`cpu_model`]).
    pub cpu_model: String,
    pub variants: usize,
    pub segments: u32,
    /// Mean steps integrated per variant (the steady start skips the steps before the
    /// window), and the median step, s.
    pub steps_per_variant: u64,
    pub dt_s: f64,
    pub threads: usize,
    /// The CPU kernel's lane scalar (`f64`, `f32`).
    pub precision: &'static str,
    /// The CPU kernel ([`Kernel::name`]).
    pub kernel: &'static str,
    /// Build + integrate (what a sweep pays).
    pub end_to_end: Timing,
    /// Integration with all metrics, variants already prepared.
    pub integrate_only: Timing,
    /// Model -> modes -> reduced model -> packing, per variant, s (median run / variants;
    /// the batch has at most 20 distinct models, each decomposed once).
    pub prepare_s_per_variant: f64,
    /// One model prepared from scratch on one core, phase by phase.
    pub prepare: PreparePhases,
    /// The batch's wall time split by phase (all threads).
    pub phases: BatchPhases,
    /// The integrate phase against the multiply-add peak of the batch's threads.
    pub floor: Floor,
}

/// The integrate phase ([`BatchPhases::integrate_s`]) against the time of its useful
/// arithmetic at the threads' peak (see `integrate::peak`): a ratio of two figures of one
/// run, so a loaded machine moves it far less than either time.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Floor {
    /// Multiply-adds per integrated variant-step (mean over the batch's variants):
    /// `integrate::multiply_adds_per_step`.
    pub multiply_adds_per_step: f64,
    /// Multiply-adds per second of the batch's threads together in the kernel's vector
    /// format (`integrate::fma_peak` on every thread at once, summed; fused except in the
    /// portable kernel), median over the repeats.
    pub fma_per_s: f64,
    /// The integrate phase's multiply-adds at that peak, s.
    pub floor_s: f64,
    /// `floor_s / integrate_s`: the share of the peak the integrate phase reaches.
    pub fraction_of_peak: f64,
}

/// Iterations of one peak probe: about 8e8 scalar fused multiply-adds, some 15 ms in
/// AVX-512 and 100 ms in the portable kernel's plain arithmetic.
const PEAK_ITERATIONS: u64 = 1 << 23;

/// What a sweep of the batch pays per phase, s, medians over the repeats, all threads:
/// `prepare` (models, modes, packing: `cpu::prepare_all`), `integrate` (the RK4 recursion
/// and the outputs, observed by a sink that only keeps them alive), `metrics` (the
/// integration with the metrics accumulator and its finish, less `integrate`), `write`
/// (the CSV rows of the batch with their checks, formatted and written to a temp file).
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct BatchPhases {
    pub prepare_s: f64,
    pub integrate_s: f64,
    pub metrics_s: f64,
    pub write_s: f64,
}

/// The CPU's model name: Linux's /proc/cpuinfo `model name` (x86) or `Model` / `Hardware`
/// (Arm boards), else the architecture and "unknown CPU"; on x86 its family and model
/// numbers (a virtual machine's name is often only "AMD EPYC", which spans Zen 1 to 5).
/// Plus the logical core count.
pub fn cpu_model() -> String {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let field = |key: &str| {
        info.lines().find_map(|l| {
            let (k, v) = l.split_once(':')?;
            (k.trim() == key && !v.trim().is_empty()).then(|| v.trim().to_string())
        })
    };
    let name = ["model name", "Model", "Hardware"]
        .iter()
        .find_map(|key| field(key))
        .unwrap_or_else(|| format!("unknown {} CPU", std::env::consts::ARCH));
    match (field("cpu family"), field("model")) {
        (Some(f), Some(m)) => format!("{name} (family {f}, model {m}), {cores} logical cores"),
        _ => format!("{name}, {cores} logical cores"),
    }
}

/// An observer that only keeps the outputs alive (so the compiler cannot drop their sums):
/// the integration without the metrics, of the outputs the metrics read.
struct Sink;

impl Observer for Sink {
    fn needs_frame(&self) -> bool {
        false
    }

    #[inline(always)]
    fn observe(&mut self, _step: u64, _t: f64, y: &[f64], _u: &[f64; INPUTS]) {
        std::hint::black_box(y);
    }
}

/// Preparation of one model from scratch on the calling thread, per phase, s: medians over
/// the timed models (the batch's first distinct ones) and repeats.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct PreparePhases {
    pub models_timed: usize,
    /// Complex-mode slots of the first timed model, and how many are real eigenvalues.
    pub slots: usize,
    pub real_slots: usize,
    /// Validation and assembly of M, C, K (`Model::new`).
    pub model_s: f64,
    /// Undamped symmetric modes.
    pub modes_s: f64,
    /// Damping projection and complex modes.
    pub complex_modes_s: f64,
    /// The rest of the reduced model: input and output projections, completeness check,
    /// feedthrough, static stresses, stability limit.
    pub reduced_s: f64,
    /// Time grid and packing of one variant (what each variant of a shared model pays).
    pub pack_s: f64,
    /// The sum of the phases (one variant from scratch).
    pub total_s: f64,
}

/// Most distinct models [`prepare_phases`] times.
pub const PREPARE_MODELS: usize = 5;

/// Times the preparation of the batch's first distinct models, phase by phase.
pub fn prepare_phases(
    params: &[Result<Params, VariantError>],
    repeats: usize,
) -> Result<PreparePhases, Error> {
    let mut seen = std::collections::HashSet::new();
    let models: Vec<&Params> = params
        .iter()
        .filter_map(|p| p.as_ref().ok())
        .filter(|p| seen.insert(format!("{:?}", model_key(p))))
        .take(PREPARE_MODELS)
        .collect();
    let mut phases: [Vec<f64>; 5] = Default::default();
    let (mut slots, mut real_slots) = (0, 0);
    for (k, p) in models.iter().enumerate() {
        for _ in 0..repeats.max(1) {
            let t0 = Instant::now();
            let model = Model::new(p)?;
            let t1 = Instant::now();
            let modes = modal::solve(&model, Solver::Nalgebra)?;
            let t2 = Instant::now();
            let damping = ModalDamping::new(&model, &modes);
            let cm = complex_modes(&damping.omega2, &damping.cr)?;
            let t3 = Instant::now();
            if k == 0 {
                slots = cm.len();
                real_slots = cm.iter().filter(|m| m.lambda.im == 0.0).count();
            }
            let reduced = Reduced::assemble(&model, &modes, damping, cm)?;
            let t4 = Instant::now();
            let prepared = Prepared::from_reduced(p, reduced.clone())?;
            let t5 = Instant::now();
            for (v, t) in phases
                .iter_mut()
                .zip([t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4])
            {
                v.push(t.as_secs_f64());
            }
            std::hint::black_box(prepared);
        }
    }
    if models.is_empty() {
        return Err(Error::from(UsageError::Argument {
            what: "bench".into(),
            problem: "no valid variant to prepare".into(),
        }));
    }
    let [model_s, modes_s, complex_modes_s, reduced_s, pack_s] = phases.map(median);
    Ok(PreparePhases {
        models_timed: models.len(),
        slots,
        real_slots,
        model_s,
        modes_s,
        complex_modes_s,
        reduced_s,
        pack_s,
        total_s: model_s + modes_s + complex_modes_s + reduced_s + pack_s,
    })
}

/// The median of timings: the middle value in `f64::total_cmp` order (the upper one of
/// the two middle values for an even count; NaN for none).
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// Runs the CPU benchmark.
pub fn cpu(spec: &BenchSpec) -> Result<BenchReport, Error> {
    spec.check()?;
    let params = batch(spec);
    let reps = spec.repeats.max(1);
    let phases = prepare_phases(&params, reps)?;
    let mut e2e = Vec::new();
    for _ in 0..reps {
        let t = Instant::now();
        let out = cpu::run_prepared_on(&cpu::prepare_all(&params), spec.kernel, spec.precision);
        e2e.push(t.elapsed().as_secs_f64());
        if let Some(Err(e)) = out.iter().find(|r| r.is_err()) {
            return Err(Error::from(UsageError::Argument {
                what: "bench variant failed".into(),
                problem: e.to_string(),
            }));
        }
    }
    let mut prep_t = Vec::new();
    let mut prepared = Vec::new();
    for _ in 0..reps {
        let t = Instant::now();
        prepared = cpu::prepare_all(&params);
        prep_t.push(t.elapsed().as_secs_f64());
    }
    let prepared: Vec<Prepared> = prepared
        .into_iter()
        .collect::<Result<_, _>>()
        .map_err(|e| Error::Input(Box::new(e)))?;
    // Steps actually integrated (a steady start skips those before the window).
    let total_steps: f64 = prepared.iter().map(|p| p.grid.integrated() as f64).sum();
    let dt_s = median(prepared.iter().map(|p| p.grid.dt).collect());
    let mut integ = Vec::new();
    for _ in 0..reps {
        let t = Instant::now();
        let n: u64 = prepared
            .par_iter()
            .map_init(
                || (Accumulator::new(), Scratch::default()),
                |(acc, scratch), p| p.run_in(spec.kernel, spec.precision, acc, scratch).steps,
            )
            .sum();
        integ.push(t.elapsed().as_secs_f64());
        debug_assert_eq!(n as f64, total_steps);
    }
    let mut bare = Vec::new();
    for _ in 0..reps {
        let t = Instant::now();
        prepared
            .par_iter()
            .for_each_init(Scratch::default, |scratch, p| {
                let _ = integrate::run_precision(
                    spec.kernel,
                    spec.precision,
                    &p.packed,
                    scratch,
                    &mut Sink,
                );
            });
        bare.push(t.elapsed().as_secs_f64());
    }
    let results: Vec<Result<crate::metrics::Metrics, VariantError>> = cpu::run_prepared_in(
        &prepared.iter().cloned().map(Ok).collect::<Vec<_>>(),
        spec.precision,
    );
    let mut write = Vec::new();
    for _ in 0..reps {
        let t = Instant::now();
        write_rows(&params, &results)?;
        write.push(t.elapsed().as_secs_f64());
    }
    let (e, i) = (median(e2e), median(integ));
    let integrate_s = median(bare);
    let prepare_s = median(prep_t);
    let multiply_adds: f64 = prepared
        .iter()
        .map(|p| {
            let per_step = integrate::multiply_adds_per_step(&p.packed).unwrap_or(0);
            per_step as f64 * p.grid.integrated() as f64
        })
        .sum();
    // Every thread of the pool probes at once and the rates add up: threads that share a
    // core's units (SMT siblings, a VM's vCPUs on one core) share its peak too.
    let fma_per_s = median(
        (0..reps)
            .map(|_| {
                rayon::broadcast(|_| {
                    integrate::fma_peak(spec.kernel, spec.precision, PEAK_ITERATIONS)
                })
                .iter()
                .sum()
            })
            .collect(),
    );
    let threads = rayon::current_num_threads();
    let floor_s = multiply_adds / fma_per_s;
    Ok(BenchReport {
        cpu_model: cpu_model(),
        variants: spec.variants,
        segments: spec.segments,
        steps_per_variant: (total_steps / spec.variants as f64).round() as u64,
        dt_s,
        threads,
        precision: spec.precision.name(),
        kernel: spec.kernel.name(),
        end_to_end: Timing {
            median_s: e,
            variant_steps_per_s: total_steps / e,
        },
        integrate_only: Timing {
            median_s: i,
            variant_steps_per_s: total_steps / i,
        },
        prepare_s_per_variant: prepare_s / spec.variants as f64,
        prepare: phases,
        phases: BatchPhases {
            prepare_s,
            integrate_s,
            metrics_s: (i - integrate_s).max(0.0),
            write_s: median(write),
        },
        floor: Floor {
            multiply_adds_per_step: multiply_adds / total_steps,
            fma_per_s,
            floor_s,
            fraction_of_peak: floor_s / integrate_s,
        },
    })
}

/// Most distinct variants the GPU bench prepares; a larger batch reuses them in turn (the
/// GPU uploads each variant's header, window and state whatever it shares, and each
/// distinct model once, so the device work is that of a batch of distinct variants with
/// the same models, without 1e6 preparations on the host).
pub const GPU_DISTINCT: usize = 2000;

/// The sweep's CSV rows of the batch (the swept keys the batch varies, its checks), written
/// to a temp file as a sweep writes `variants.csv`; the file is removed after.
fn write_rows(
    params: &[Result<Params, VariantError>],
    results: &[Result<crate::metrics::Metrics, VariantError>],
) -> Result<(), Error> {
    use crate::sweep::results::rows::{header_line, push_result, MetricSet};
    use std::io::Write;
    let keys = ["car.load", "run.speed", "excitation.eccentric.eccentricity"].map(String::from);
    let mut text = header_line(&keys, MetricSet::NoRide);
    for (id, (p, r)) in params.iter().zip(results).enumerate() {
        let values = match p {
            Ok(p) => [p.car.load, p.run.speed, p.excitation.eccentric.eccentricity],
            Err(_) => [f64::NAN; 3],
        };
        push_result(
            &mut text,
            "bench",
            MetricSet::NoRide,
            id as u64,
            &values,
            Scenario::Eccentric,
            r.as_ref().map_err(|e| e as &dyn std::fmt::Display),
        );
    }
    let path = std::env::temp_dir().join(format!("elevib-bench-{}.csv", std::process::id()));
    let io = |e: std::io::Error| Error::io(format!("bench: writing {}", path.display()), e);
    let mut f = std::fs::File::create(&path).map_err(io)?;
    f.write_all(text.as_bytes()).map_err(io)?;
    f.sync_data().map_err(io)?;
    drop(f);
    let _ = std::fs::remove_file(&path);
    Ok(())
}

/// GPU figure for the same batch.
#[derive(Debug, Clone, serde::Serialize)]
pub struct GpuTiming {
    pub adapter: String,
    /// A software renderer (Mesa lavapipe): no hardware-GPU figure.
    pub software: bool,
    /// The kernel that ran (`--kernel`, or the probe's choice) and why.
    pub kernel: String,
    /// Variants per batch and batches in flight.
    pub batch: usize,
    pub depth: usize,
    pub variants: usize,
    /// Distinct prepared variants behind them ([`GPU_DISTINCT`] at most).
    pub distinct: usize,
    pub variant_steps: u64,
    pub median_s: f64,
    pub variant_steps_per_s: f64,
    /// Variants the GPU could not finish exactly (a sweep reruns them on the CPU).
    pub reruns: usize,
    /// Distinct dynamics / model blocks uploaded (each once).
    pub blocks_uploaded: usize,
    /// The context's decisions (kernel and batch probes).
    pub notes: Vec<String>,
    /// What the user must know (a software adapter).
    pub warnings: Vec<String>,
}

/// Times the GPU backend on the bench batch through the sweep's pipeline (batches of the
/// probed size, `options.depth` in flight; host work, transfers, dispatches, readback and
/// the host's finishing of the metrics), after one warm-up batch that also runs the
/// kernel probe.
pub fn gpu(spec: &BenchSpec, options: crate::backend::gpu::GpuOptions) -> Result<GpuTiming, Error> {
    use crate::backend::Accelerator;
    spec.check()?;
    let chosen =
        crate::backend::gpu_engine(crate::backend::BackendChoice::Gpu, options, None, false)?;
    let (name, warnings) = (chosen.name, chosen.warnings);
    let ctx = chosen
        .gpu
        .ok_or_else(|| Error::Gpu("no GPU adapter found".into()))?;
    let distinct = spec.variants.clamp(1, GPU_DISTINCT);
    let sub = BenchSpec {
        variants: distinct,
        ..*spec
    };
    let prepared: Vec<Prepared> = cpu::prepare_all(&batch(&sub))
        .into_iter()
        .collect::<Result<_, _>>()
        .map_err(|e| Error::Input(Box::new(e)))?;
    let refs: Vec<&Prepared> = (0..spec.variants)
        .map(|i| &prepared[i % distinct])
        .collect();
    let steps: u64 = refs.iter().map(|p| p.grid.integrated()).sum();
    let per = ctx
        .batch_variants(refs.first().copied())
        .unwrap_or(refs.len())
        .max(1);
    let depth = ctx.depth();
    let chunks: Vec<&[&Prepared]> = refs.chunks(per).collect();
    let run_all = || -> Result<usize, Error> {
        let mut queue = std::collections::VecDeque::new();
        let (mut next, mut reruns) = (0, 0);
        while next < chunks.len() || !queue.is_empty() {
            while next < chunks.len() && queue.len() < depth {
                queue.push_back((ctx.submit(chunks[next])?, next));
                next += 1;
            }
            if let Some((p, i)) = queue.pop_front() {
                reruns += ctx
                    .collect(p, chunks[i])?
                    .iter()
                    .filter(|r| r.is_err())
                    .count();
            }
        }
        Ok(reruns)
    };
    // Warm-up: compiles the pipelines and runs the kernel probe outside the timing.
    if let Some(first) = chunks.first() {
        let p = ctx.submit(first)?;
        ctx.collect(p, first)?;
    }
    let mut t = Vec::new();
    let mut reruns = 0;
    for _ in 0..spec.repeats.max(1) {
        let s = Instant::now();
        reruns = run_all()?;
        t.push(s.elapsed().as_secs_f64());
    }
    let m = median(t);
    let d = ctx.decisions();
    let kernel = match (ctx.options().kernel, d.kernel) {
        (crate::backend::gpu::KernelChoice::Fixed(k), _) => format!("{} (--kernel)", k.name()),
        (_, Some(k)) => format!("{} (auto)", k.name()),
        (_, None) => "auto".into(),
    };
    Ok(GpuTiming {
        adapter: name,
        software: ctx.adapter().software,
        kernel,
        batch: per,
        depth,
        variants: spec.variants,
        distinct,
        variant_steps: steps,
        median_s: m,
        variant_steps_per_s: steps as f64 / m.max(1e-12),
        reruns,
        blocks_uploaded: ctx.blocks_uploaded(),
        notes: Accelerator::notes(&ctx),
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_is_the_middle_timing() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0, 3.0, 2.0]), 3.0);
        assert!(median(Vec::new()).is_nan());
    }

    #[test]
    fn the_gpu_probe_sample_is_the_first_bench_variant_of_two_seconds() {
        let spec = BenchSpec {
            variants: 1,
            duration: 2.0,
            ..Default::default()
        };
        let first = batch(&spec).remove(0).unwrap();
        let bench = Prepared::new(&first).unwrap();
        let probe = crate::backend::gpu::probe::synthetic_sample().unwrap();
        assert_eq!(format!("{:?}", bench.packed), format!("{:?}", probe.packed));
    }
}
