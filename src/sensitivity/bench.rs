//! `elevib bench --sensitivity`: how long the analysis takes, on synthetic data of a
//! realistic study's size. (1) Estimators + 1000 bootstrap resamples on a Saltelli design of
//! 8 factors x 4096 base points (a Sobol G-function output, no model runs). (2) The whole
//! `elevib sensitivity DIR` path on a synthetic results folder of about 1.3e6 rows
//! (2^17 base points x 10 rows), written to a temporary folder and removed afterwards.
//! (3) Each given-data estimator (RBD-FAST, delta, PAWN, HDMR, regional sensitivity) on
//! 1e6 rows x 10 factors with 1000 bootstrap resamples (median of the repeats).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use super::analyse::analyse;
use super::dir::{analyse_dir, DirOptions};
use super::estimators::bench::EstimatorTime;
use super::samples::evaluate;
use crate::error::Error;
use crate::metrics::Metrics;
use crate::sweep::analysis::Settings;
use crate::sweep::design::{Axis, Design, Method, Spacing};

/// Figures of the estimator benchmark.
#[derive(Debug, Clone, Serialize)]
pub struct BootstrapBench {
    pub factors: usize,
    pub base_points: usize,
    pub resamples: usize,
    pub second_order: bool,
    pub threads: usize,
    /// Median of the repeats, seconds (one output).
    pub median_s: f64,
}

/// Figures of the folder benchmark.
#[derive(Debug, Clone, Serialize)]
pub struct FolderBench {
    pub rows: u64,
    pub file_mb: f64,
    pub metrics: usize,
    pub resamples: usize,
    /// Reading variants.csv (columnar, verified against the design).
    pub read_s: f64,
    /// Estimators and bootstrap for every metric.
    pub analyse_s: f64,
    /// The whole analysis including the report files.
    pub total_s: f64,
}

/// Figures of the given-data benchmark.
#[derive(Debug, Clone, Serialize)]
pub struct GivenDataBench {
    pub rows: usize,
    pub factors: usize,
    pub resamples: usize,
    pub threads: usize,
    /// Runs of each estimator; the seconds are their median.
    pub repeats: usize,
    /// Seconds per estimator, in the order RBD-FAST, delta, PAWN, HDMR, RSA.
    pub seconds: Vec<(String, f64)>,
    /// CPU seconds (all threads) per estimator, the same order; empty off Linux. What
    /// the estimator costs whatever else the machine runs.
    pub cpu_seconds: Vec<(String, f64)>,
}

/// The size of the given-data benchmark: rows, factors, bootstrap resamples.
pub const GIVEN_DATA_SIZE: (usize, usize, usize) = (1_000_000, 10, 1000);

/// Every benchmark.
#[derive(Debug, Clone, Serialize)]
pub struct Bench {
    pub bootstrap: Vec<BootstrapBench>,
    pub folder: Option<FolderBench>,
    pub given_data: Option<GivenDataBench>,
}

/// Sobol' G-function (Saltelli & Sobol 1995): prod (|4 x - 2| + a) / (1 + a).
pub fn g_function(a: &[f64], x: &[f64]) -> f64 {
    x.iter()
        .zip(a)
        .map(|(&xi, &ai)| ((4.0 * xi - 2.0).abs() + ai) / (1.0 + ai))
        .product()
}

const G_A: [f64; 8] = [0.0, 1.0, 4.5, 9.0, 99.0, 99.0, 99.0, 99.0];

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Estimators + bootstrap on 8 factors x `base` base points, `repeats` times.
pub fn bootstrap(
    base: usize,
    resamples: usize,
    second_order: bool,
    repeats: usize,
) -> Result<BootstrapBench, Error> {
    let axes: Vec<Axis> = (0..8)
        .map(|i| Axis::range(format!("x{i}"), 0.0, 1.0, 0, Spacing::Linear))
        .collect();
    let design = Design::new(
        axes,
        Method::Saltelli {
            count: base,
            seed: 1,
            second_order,
        },
    )
    .map_err(|e| Error::Input(Box::new(e)))?;
    let samples = evaluate(&design, &["g"], |x| Ok(vec![g_function(&G_A, x)]));
    let settings = Settings {
        bootstrap: resamples,
        ..Settings::default()
    };
    let mut times = Vec::new();
    for _ in 0..repeats.max(1) {
        let t = Instant::now();
        let r = analyse(&design, &samples, &settings)?;
        times.push(t.elapsed().as_secs_f64());
        std::hint::black_box(r);
    }
    Ok(BootstrapBench {
        factors: 8,
        base_points: base,
        resamples,
        second_order,
        threads: rayon::current_num_threads(),
        median_s: median(times),
    })
}

const FOLDER_SWEEP: &str = r#"# Synthetic: the sensitivity benchmark's results folder (no model is run).
name = "sensitivity-bench"
scenario = "combined"
[design]
method = "saltelli"
count = 131072
seed = 5
[[axis]]
key = "car.load"
min = 0.0
max = 0.2
[[axis]]
key = "run.speed"
min = 4.0
max = 7.0
[[axis]]
key = "excitation.eccentric.eccentricity"
min = 0.001
max = 0.004
[[axis]]
key = "hoist_rope.modulus"
min = 1.0e11
max = 1.3e11
[[axis]]
key = "hoist_rope.damping_beta"
min = 0.002
max = 0.008
[[axis]]
key = "car.hitch_k"
min = 3.0e6
max = 5.0e6
[[axis]]
key = "car.floor_k"
min = 4.0e6
max = 8.0e6
[[axis]]
key = "hoistway.position"
min = 10.0
max = 90.0
"#;

/// Writes the synthetic folder: sweep file, manifest and variants.csv with every metric
/// column (a G-function of the unit coordinates, one row in 100 003 failed).
fn write_folder(dir: &Path) -> Result<(PathBuf, u64), Error> {
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::io(format!("creating {}", dir.display()), e))?;
    let sweep = dir.join("sweep.toml");
    std::fs::write(&sweep, FOLDER_SWEEP)
        .map_err(|e| Error::io(format!("writing {}", sweep.display()), e))?;
    let spec = crate::sweep::spec::SweepSpec::load(&sweep)?;
    let keys = spec.keys();
    let manifest = serde_json::json!({
        "sweep": spec.name, "sweep_file": sweep.display().to_string(),
        "sweep_sha256": spec.hash, "keys": keys, "shard": null, "complete": true,
    });
    std::fs::write(dir.join("manifest.json"), manifest.to_string())
        .map_err(|e| Error::io("writing the bench manifest", e))?;
    let csv = dir.join("variants.csv");
    let f = std::fs::File::create(&csv)
        .map_err(|e| Error::io(format!("creating {}", csv.display()), e))?;
    let mut w = std::io::BufWriter::with_capacity(1 << 20, f);
    let mut header = vec!["id".to_string()];
    header.extend(keys.iter().cloned());
    header.push("scenario".into());
    header.extend(Metrics::names().map(str::to_string));
    header.push("error".into());
    let io = |e| Error::io(format!("writing {}", csv.display()), e);
    writeln!(w, "{}", header.join(",")).map_err(io)?;
    let mut cursor = spec.design.cursor();
    let mut x = vec![0.0; keys.len()];
    let axes = spec.design.axes().to_vec();
    let mut line = String::with_capacity(512);
    for id in 0..spec.design.len() {
        cursor.point_into(id, &mut x);
        line.clear();
        use std::fmt::Write as _;
        let _ = write!(line, "{id}");
        for v in &x {
            let _ = write!(line, ",{v}");
        }
        line.push_str(",combined");
        if id % 100_003 == 7 {
            for _ in 0..Metrics::COUNT {
                line.push(',');
            }
            line.push_str(",\"synthetic failure\"");
        } else {
            // Unit coordinates back from the values, then a G-function per metric.
            let u: Vec<f64> = x
                .iter()
                .zip(&axes)
                .map(|(v, a)| match a.values {
                    crate::sweep::design::AxisValues::Range { min, max, .. } => {
                        (v - min) / (max - min)
                    }
                    _ => 0.5,
                })
                .collect();
            let g = g_function(&G_A, &u);
            for j in 0..Metrics::COUNT {
                let _ = write!(line, ",{}", 300.0 + (j as f64 + 1.0) * g);
            }
            line.push(',');
        }
        line.push('\n');
        w.write_all(line.as_bytes()).map_err(io)?;
    }
    w.flush().map_err(io)?;
    Ok((csv, spec.design.len()))
}

/// The folder benchmark in `scratch` (created and removed).
pub fn folder(scratch: &Path, resamples: usize) -> Result<FolderBench, Error> {
    let (csv, rows) = write_folder(scratch)?;
    let file_mb = std::fs::metadata(&csv)
        .map(|m| m.len() as f64 / 1e6)
        .unwrap_or(0.0);
    let metrics: Vec<String> = [
        "stress_max_mpa",
        "stress_dyn_pp_mpa",
        "safety_factor_min",
        "acc_wk_max_pp",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let opts = DirOptions {
        metrics: metrics.clone(),
        bootstrap: Some(resamples),
        ..DirOptions::default()
    };
    let t = Instant::now();
    let result = analyse_dir(scratch, None, &opts);
    let total_s = t.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(scratch);
    let (report, _) = result?;
    Ok(FolderBench {
        rows,
        file_mb,
        metrics: metrics.len(),
        resamples,
        read_s: report.timing.read_s,
        analyse_s: report.timing.analyse_s,
        total_s,
    })
}

/// Each given-data estimator on `rows x factors` with `resamples` resamples, the median
/// of `repeats` runs.
pub fn given_data(rows: usize, factors: usize, resamples: usize, repeats: usize) -> GivenDataBench {
    let runs: Vec<Vec<EstimatorTime>> = (0..repeats.max(1))
        .map(|_| super::estimators::bench::bench_given_data_cpu(rows, factors, resamples))
        .collect();
    let of = |i: usize, f: fn(&EstimatorTime) -> Option<f64>| {
        let v: Vec<f64> = runs.iter().filter_map(|r| r.get(i).and_then(f)).collect();
        (!v.is_empty()).then(|| median(v))
    };
    let mut seconds = Vec::new();
    let mut cpu_seconds = Vec::new();
    for (i, t) in runs[0].iter().enumerate() {
        seconds.push((t.name.clone(), of(i, |t| Some(t.wall_s)).unwrap_or(0.0)));
        if let Some(c) = of(i, |t| t.cpu_s) {
            cpu_seconds.push((t.name.clone(), c));
        }
    }
    GivenDataBench {
        rows,
        factors,
        resamples,
        threads: rayon::current_num_threads(),
        repeats: repeats.max(1),
        seconds,
        cpu_seconds,
    }
}

/// Every benchmark (`folder_bench = false` skips the ~300 MB file and the 1e6-row
/// given-data runs).
pub fn run(repeats: usize, folder_bench: bool) -> Result<Bench, Error> {
    let bootstrap = vec![
        bootstrap(4096, 1000, false, repeats)?,
        bootstrap(4096, 1000, true, repeats)?,
    ];
    let folder = if folder_bench {
        let scratch =
            std::env::temp_dir().join(format!("elevib-sensitivity-bench-{}", std::process::id()));
        Some(folder(&scratch, 1000)?)
    } else {
        None
    };
    let (rows, factors, resamples) = GIVEN_DATA_SIZE;
    let given_data = folder_bench.then(|| given_data(rows, factors, resamples, repeats));
    Ok(Bench {
        bootstrap,
        folder,
        given_data,
    })
}
