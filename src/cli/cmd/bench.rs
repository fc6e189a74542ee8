//! `elevib bench`: the CPU (and GPU) benchmark of the fixed bench batch, or of the
//! sensitivity analysis, printed for people or as JSON.

use anyhow::{Context, Result};

use crate::cli::args::BenchArgs;
use crate::cli::plan::{self, gpu_options, set_threads};

/// The bench's GPU line (and its decisions), compared with the CPU figure when there is one.
fn gpu_line(g: &elevib::bench::GpuTiming, cpu_rate: Option<f64>) -> String {
    let vs = cpu_rate.map_or(String::new(), |c| {
        format!(
            ", {} the CPU integrate-only figure",
            ratio(g.variant_steps_per_s / c)
        )
    });
    let mut s = format!(
        "{}  {:.3e} variant-steps/s ({:.3} s for {} variants, {} distinct; kernel {}, batch {}, {} in flight, {} blocks uploaded, {} reruns){vs}",
        g.adapter, g.variant_steps_per_s, g.median_s, g.variants, g.distinct, g.kernel, g.batch, g.depth, g.blocks_uploaded, g.reruns
    );
    for n in &g.notes {
        s.push_str(&format!("\n  gpu: {n}"));
    }
    s
}

pub fn run(a: BenchArgs) -> Result<()> {
    let BenchArgs {
        backend,
        cpu_kernel,
        precision,
        variants,
        duration,
        repeats,
        threads,
        segments,
        json,
        sensitivity,
        kernel,
        gpu_only,
    } = a;
    set_threads(threads)?;
    let precision = plan::precision(&precision)?;
    let cpu_kernel = plan::cpu_kernel(&cpu_kernel)?;
    if sensitivity {
        return bench_sensitivity(repeats, json);
    }
    if variants == 0 || !(duration > 0.0 && duration.is_finite()) || repeats == 0 {
        return Err(elevib::Error::from(elevib::error::UsageError::Argument { what: "bench".into(), problem: format!("need --variants >= 1 (got {variants}), --duration > 0 (got {duration}), --repeats >= 1 (got {repeats})") })
        .into());
    }
    let spec = elevib::bench::BenchSpec {
        variants,
        duration,
        // The paper model's fixed 1 ms step; the auto step for other segment counts.
        dt: (segments == 5).then_some(1e-3),
        repeats,
        segments,
        precision,
        kernel: cpu_kernel,
    };
    let gpu_opts = gpu_options(&kernel, None, None)?;
    let gpu = match backend.as_str() {
        "cpu" if gpu_only => {
            return Err(elevib::Error::from(elevib::error::UsageError::Argument {
                what: "bench".into(),
                problem: "--gpu-only needs --backend gpu".into(),
            })
            .into())
        }
        "cpu" => None,
        "gpu" => Some(elevib::bench::gpu(&spec, gpu_opts)?),
        other => {
            return Err(elevib::Error::from(elevib::error::UsageError::Flag {
                flag: "--backend".into(),
                value: other.to_string(),
                valid: "bench takes cpu or gpu".into(),
            })
            .into())
        }
    };
    if let Some(g) = &gpu {
        for w in &g.warnings {
            errln!("warning: {w}");
        }
    }
    if let (true, Some(g)) = (gpu_only, &gpu) {
        if json {
            outln!("{}", serde_json::json!({"cpu": null, "gpu": g}));
        } else {
            outln!("{}", gpu_line(g, None));
        }
        return Ok(());
    }
    let cpu = elevib::bench::cpu(&spec)?;
    if json {
        outln!("{}", serde_json::json!({"cpu": cpu, "gpu": gpu}));
    } else {
        let step = match spec.dt {
            Some(dt) => format!("dt = {} ms", dt * 1e3),
            None => format!("auto dt, median {:.3e} s", cpu.dt_s),
        };
        outln!("cpu: {}", cpu.cpu_model);
        outln!(
            "bench: {} variants x {} steps (paper model, n = {}, eccentric, {step}), CPU kernel {} in {}, median of {repeats}",
            cpu.variants, cpu.steps_per_variant, cpu.segments, cpu.kernel, cpu.precision
        );
        outln!(
            "cpu  end-to-end      {:.3e} variant-steps/s ({:.3} s; {} threads, {:.3e} per core)",
            cpu.end_to_end.variant_steps_per_s,
            cpu.end_to_end.median_s,
            cpu.threads,
            cpu.end_to_end.variant_steps_per_s / cpu.threads as f64
        );
        outln!(
            "cpu  integrate only  {:.3e} variant-steps/s ({:.3} s; {:.3e} per core); prepare {:.3} ms per variant",
            cpu.integrate_only.variant_steps_per_s, cpu.integrate_only.median_s,
            cpu.integrate_only.variant_steps_per_s / cpu.threads as f64, cpu.prepare_s_per_variant * 1e3
        );
        let ph = &cpu.prepare;
        let ms = |s: f64| format!("{:.3}", s * 1e3);
        outln!(
            "cpu  prepare one model from scratch, one core: {} ms = model {} + modes {} + complex modes {} + reduced model {} + grid and packing {} ms ({} slots, {} real; median of {} models x {repeats})",
            ms(ph.total_s), ms(ph.model_s), ms(ph.modes_s), ms(ph.complex_modes_s), ms(ph.reduced_s), ms(ph.pack_s),
            ph.slots, ph.real_slots, ph.models_timed
        );
        let b = &cpu.phases;
        let total = b.prepare_s + b.integrate_s + b.metrics_s + b.write_s;
        let part = |s: f64| format!("{:.3} s ({:.0} %)", s, 100.0 * s / total);
        outln!(
            "cpu  phases of the batch, {} threads: prepare {}, integrate {}, metrics {}, write {}",
            cpu.threads,
            part(b.prepare_s),
            part(b.integrate_s),
            part(b.metrics_s),
            part(b.write_s)
        );
        let f = &cpu.floor;
        let probed = match cpu.threads {
            1 => "one thread".to_string(),
            n => format!("{n} threads at once"),
        };
        outln!(
            "cpu  floor: {:.0} multiply-adds per variant-step at the peak of {:.3e} multiply-adds/s ({} {}, {probed}): integrate {:.3} s at the peak against {:.3} s measured ({:.0} % of the peak)",
            f.multiply_adds_per_step, f.fma_per_s, cpu.kernel, cpu.precision, f.floor_s, b.integrate_s,
            100.0 * f.fraction_of_peak
        );
        if let Some(g) = &gpu {
            outln!(
                "{}",
                gpu_line(g, Some(cpu.integrate_only.variant_steps_per_s))
            );
        }
    }
    Ok(())
}

/// A speed ratio with two significant digits however small ("0.031x", not "0.0x").
fn ratio(r: f64) -> String {
    if !(r.is_finite() && r > 0.0) {
        return format!("{r}x");
    }
    let decimals = (1.0 - r.log10().floor()).clamp(1.0, 12.0) as usize;
    format!("{r:.decimals$}x")
}

fn bench_sensitivity(repeats: usize, json: bool) -> Result<()> {
    let b = elevib::sensitivity::bench::run(repeats, true)?;
    if json {
        outln!(
            "{}",
            serde_json::to_string(&b).context("serialising the bench")?
        );
        return Ok(());
    }
    for r in &b.bootstrap {
        outln!(
            "sensitivity estimators + {} bootstrap resamples, {} factors x {} base points{}: {:.3} s (median of {repeats}, {} threads)",
            r.resamples,
            r.factors,
            r.base_points,
            if r.second_order { " with second order" } else { "" },
            r.median_s,
            r.threads
        );
    }
    if let Some(f) = &b.folder {
        outln!(
            "elevib sensitivity on {} rows ({:.0} MB variants.csv), {} metrics x {} resamples: {:.2} s (read {:.2} s, estimators + bootstrap {:.2} s)",
            f.rows, f.file_mb, f.metrics, f.resamples, f.total_s, f.read_s, f.analyse_s
        );
    }
    if let Some(g) = &b.given_data {
        let each: Vec<String> = g
            .seconds
            .iter()
            .map(|(name, s)| format!("{name} {s:.1} s"))
            .collect();
        outln!(
            "given-data estimators on {:.0e} rows x {} factors x {} resamples (median of {}, {} threads): {}",
            g.rows as f64,
            g.factors,
            g.resamples,
            g.repeats,
            g.threads,
            each.join(", ")
        );
        if !g.cpu_seconds.is_empty() {
            let cpu: Vec<String> = g
                .cpu_seconds
                .iter()
                .map(|(name, s)| format!("{name} {s:.1} s"))
                .collect();
            outln!(
                "  CPU time of all threads (what each costs however busy the machine is): {}",
                cpu.join(", ")
            );
        }
    }
    Ok(())
}
