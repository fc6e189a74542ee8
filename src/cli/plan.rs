//! Flags shared by several commands, validated into what the library takes: the worker
//! thread count, the sweep's backend and the GPU options. Usage errors name the flag, the value and what is
//! valid.

use anyhow::{Context, Result};

/// The GPU options of `--kernel`, `--gpu-batch` and `--gpu-depth` (usage errors name the
/// flag, the value and what is valid).
pub fn gpu_options(
    kernel: &str,
    batch: Option<usize>,
    depth: Option<usize>,
) -> Result<elevib::backend::gpu::GpuOptions, elevib::Error> {
    use elevib::backend::gpu::{GpuOptions, KernelChoice, MAX_DEPTH};
    let choice = KernelChoice::parse(kernel).ok_or_else(|| {
        elevib::Error::from(elevib::error::UsageError::Flag {
            flag: "--kernel".into(),
            value: kernel.to_string(),
            valid: format!("use {}", KernelChoice::NAMES),
        })
    })?;
    if batch == Some(0) {
        return Err(elevib::Error::from(elevib::error::UsageError::FlagRange {
            flag: "--gpu-batch".into(),
            value: "0".into(),
            valid: "use at least 1 variant per batch".into(),
        }));
    }
    if let Some(d) = depth.filter(|&d| d == 0 || d > MAX_DEPTH) {
        return Err(elevib::Error::from(elevib::error::UsageError::FlagRange {
            flag: "--gpu-depth".into(),
            value: d.to_string(),
            valid: format!("use 1 to {MAX_DEPTH} batches in flight"),
        }));
    }
    let default = GpuOptions::default();
    Ok(GpuOptions {
        kernel: choice,
        batch,
        depth: depth.unwrap_or(default.depth),
        ..default
    })
}

/// More worker threads than this many per core only add overhead (and, far beyond,
/// exhaust the process's thread limit).
const THREADS_PER_CORE: usize = 4;

pub fn set_threads(threads: Option<usize>) -> Result<()> {
    if let Some(n) = threads {
        if n == 0 {
            return Err(elevib::Error::from(elevib::error::UsageError::Needs {
                flag: "--threads".into(),
                needs: "must be at least 1".into(),
            })
            .into());
        }
        let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
        let max = THREADS_PER_CORE * cores;
        if n > max {
            return Err(elevib::Error::from(elevib::error::UsageError::FlagOver {
                flag: "--threads".into(),
                value: n.to_string(),
                why: format!("{THREADS_PER_CORE} per core of the {cores} this process may use"),
                max: max.to_string(),
            })
            .into());
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .context("setting the thread count")?;
    }
    Ok(())
}

/// `--precision f64|f32` of a sweep or the bench.
pub fn precision(s: &str) -> Result<elevib::integrate::Precision, elevib::Error> {
    elevib::integrate::Precision::parse(s).ok_or_else(|| {
        elevib::Error::from(elevib::error::UsageError::Flag {
            flag: "--precision".into(),
            value: s.to_string(),
            valid: format!("use {}", elevib::integrate::Precision::NAMES),
        })
    })
}

/// `--cpu-kernel auto|avx512|avx2|portable` of the bench: a named kernel must be one
/// this CPU runs.
pub fn cpu_kernel(s: &str) -> Result<elevib::integrate::Kernel, elevib::Error> {
    use elevib::integrate::Kernel;
    let valid = || {
        let here: Vec<&str> = Kernel::ALL
            .iter()
            .filter(|k| k.available())
            .map(|k| k.name())
            .collect();
        format!("use auto or a kernel this CPU runs: {}", here.join(", "))
    };
    let kernel = match s {
        "auto" => return Ok(Kernel::best()),
        _ => Kernel::ALL.into_iter().find(|k| k.name() == s),
    };
    match kernel {
        Some(k) if k.available() => Ok(k),
        _ => Err(elevib::Error::from(elevib::error::UsageError::Flag {
            flag: "--cpu-kernel".into(),
            value: s.to_string(),
            valid: valid(),
        })),
    }
}

/// `--backend auto|gpu|cpu` of a sweep.
pub fn backend_choice(s: &str) -> Result<elevib::backend::BackendChoice, elevib::Error> {
    elevib::backend::BackendChoice::parse(s).ok_or_else(|| {
        elevib::Error::from(elevib::error::UsageError::Flag {
            flag: "--backend".into(),
            value: s.to_string(),
            valid: "use auto, gpu or cpu".into(),
        })
    })
}

/// `--limit` (repeatable) and `--objective` as the library takes them (usage errors name
/// the text and what is valid).
pub fn limits_and_objective(
    limits: &[String],
    objective: Option<&str>,
) -> Result<
    (
        Vec<elevib::limits::Limit>,
        Option<elevib::decisions::Objective>,
    ),
    elevib::Error,
> {
    let limits = limits
        .iter()
        .map(|t| elevib::limits::Limit::parse(t))
        .collect::<Result<Vec<_>, _>>()?;
    let objective = objective
        .map(elevib::decisions::Objective::parse)
        .transpose()?;
    Ok((limits, objective))
}
