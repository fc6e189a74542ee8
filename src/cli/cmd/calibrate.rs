//! `elevib calibrate`: unknown parameters fitted within bounds to target natural
//! frequencies.

use anyhow::{Context, Result};

use crate::cli::args::CalibrateArgs;

pub fn run(a: CalibrateArgs) -> Result<()> {
    let CalibrateArgs {
        params,
        unknowns,
        target,
        target_file,
        json,
    } = a;
    let base = params.resolve()?;
    let unknowns = unknowns
        .iter()
        .map(|u| elevib::calibrate::Unknown::parse(u))
        .collect::<Result<Vec<_>, _>>()?;
    let targets = match (target, target_file) {
        (Some(t), _) => t,
        (None, Some(f)) => read_targets(&f)?,
        (None, None) => elevib::report::paper::ADAMS.to_vec(),
    };
    let c = elevib::calibrate::calibrate(&base, &unknowns, &targets)?;
    if json {
        outln!(
            "{}",
            serde_json::to_string(&c).context("serialising the calibration")?
        );
    } else {
        outln!(
            "fitted ({} starts, cost {:.3e}, max |relative error| {:.2} %):",
            c.starts,
            c.cost,
            c.max_rel_error * 100.0
        );
        for ((u, v), b) in c.unknowns.iter().zip(&c.values).zip(&c.at_bound) {
            outln!(
                "  {:<32} {:>12.6} in [{}, {}]{}",
                u.key,
                v,
                u.min,
                u.max,
                if *b { "  (at a bound)" } else { "" }
            );
        }
        outln!(
            "{:>5} {:>12} {:>12} {:>10}",
            "mode",
            "target Hz",
            "model Hz",
            "residual"
        );
        for (i, ((t, m), r)) in c
            .targets_hz
            .iter()
            .zip(&c.model_hz)
            .zip(&c.residuals)
            .enumerate()
        {
            outln!("{:>5} {:>12.4} {:>12.4} {:>9.2} %", i + 1, t, m, r * 100.0);
        }
        outln!(
            "Jacobian rank {} of {}, condition {:.3e}: the fit is {}",
            c.rank,
            c.unknowns.len(),
            c.condition,
            if c.unique {
                "unique (no other start reached a different optimum of similar cost)"
            } else {
                "NOT unique"
            }
        );
        for a in &c.alternatives {
            outln!("  alternative optimum {:?} (cost {:.3e})", a.values, a.cost);
        }
    }
    Ok(())
}

fn read_targets(path: &std::path::Path) -> Result<Vec<f64>> {
    // A missing or unreadable input file is bad input (exit 2).
    let text = elevib::params::config::read_text(path).map_err(elevib::Error::from)?;
    text.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<f64>().map_err(|_| {
                elevib::Error::damaged(
                    path,
                    format!("`{}` is not a frequency in Hz", elevib::error::shown(s)),
                )
                .into()
            })
        })
        .collect()
}
