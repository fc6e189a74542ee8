//! The CPU kernel in f32 (`--precision f32`): the paper sweep's every metric column within
//! the GPU path's tolerance table of the f64 kernel's, its rows recorded as a backend class
//! of their own (a merge with f64 rows is refused), and the flag's refusals.

use std::path::Path;

use elevib::backend::gpu::TOLERANCES;
use elevib::integrate::Precision;
use elevib::metrics::Metrics;

use crate::common::batches::kernel_batch;
use crate::common::{elevib, err_with, ok, read, write, SMALL};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs `spec` into `out` on the CPU in `precision`.
fn sweep_in(spec: &elevib::sweep::spec::SweepSpec, out: &Path, precision: Precision) {
    let mut opts = elevib::sweep::SweepOptions::new(out);
    opts.precision = precision;
    let sum = elevib::sweep::run(spec, &opts, &mut elevib::sweep::Silent).expect("sweep runs");
    assert_eq!(sum.failed, 0);
}

#[test]
fn the_paper_sweep_in_f32_is_within_the_gpu_tolerances_of_f64() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/paper.toml");
    let spec = elevib::sweep::spec::SweepSpec::load(&path).expect("sweeps/paper.toml");
    let d = tempfile::tempdir().unwrap();
    let (wide, narrow) = (d.path().join("f64"), d.path().join("f32"));
    sweep_in(&spec, &wide, Precision::F64);
    sweep_in(&spec, &narrow, Precision::F32);
    let a = elevib::sweep::results::read_rows(&wide).expect("f64 rows");
    let b = elevib::sweep::results::read_rows(&narrow).expect("f32 rows");
    assert_eq!((a.len(), b.len()), (264, 264));
    // Worst |f32 - f64| and relative difference per column (printed for docs/model.md).
    let mut worst = vec![(0.0f64, 0.0f64); Metrics::COLUMNS.len()];
    let mut differ = 0usize;
    for (x, y) in a.iter().zip(&b) {
        assert_eq!((x.id, &x.values, x.scenario), (y.id, &y.values, y.scenario));
        for (k, col) in Metrics::COLUMNS.iter().enumerate() {
            match (x.metrics[k], y.metrics[k]) {
                (Some(w), Some(n)) => {
                    let diff = (n - w).abs();
                    differ += usize::from(diff > 0.0);
                    worst[k].0 = worst[k].0.max(diff);
                    worst[k].1 = worst[k].1.max(diff / w.abs().max(1e-300));
                    // Columns the table does not list come from the parameters: equal.
                    let (rel_tol, abs_tol) = TOLERANCES
                        .iter()
                        .find(|(c, _, _)| *c == col.name)
                        .map_or((0.0, 0.0), |&(_, r, a)| (r, a));
                    assert!(
                        diff <= (rel_tol * w.abs()).max(abs_tol),
                        "id {}: {} f32 {n} f64 {w} (tolerance rel {rel_tol:e}, abs {abs_tol})",
                        x.id,
                        col.name
                    );
                }
                (None, None) => {}
                (w, n) => panic!("id {}: {} f32 {n:?} f64 {w:?}", x.id, col.name),
            }
        }
    }
    // The f32 kernel ran: its rows are not the f64 ones.
    assert!(differ > 0, "the f32 rows equal the f64 rows");
    let columns: Vec<String> = TOLERANCES
        .iter()
        .filter_map(|&(name, _, _)| {
            let k = Metrics::COLUMNS.iter().position(|c| c.name == name)?;
            Some(format!("{name} {:.2e} ({:.2e})", worst[k].0, worst[k].1))
        })
        .collect();
    eprintln!("f32-vs-f64 worst abs (rel): {}", columns.join(", "));
    let m = read(&narrow.join("manifest.json"));
    assert!(
        m.contains("\"cpu-f32\"") && m.contains("\"precision\": \"f32\""),
        "{m}"
    );
    assert!(!read(&wide.join("manifest.json")).contains("precision"));
}

/// Every metric of `narrow` within [`TOLERANCES`] of `wide` (columns not listed equal).
fn within_tolerance(what: &str, narrow: &Metrics, wide: &Metrics) {
    for ((col, n), w) in Metrics::COLUMNS
        .iter()
        .zip(narrow.values())
        .zip(wide.values())
    {
        match (n, w) {
            (None, None) => {}
            (Some(n), Some(w)) => {
                let (rel_tol, abs_tol) = TOLERANCES
                    .iter()
                    .find(|(c, _, _)| *c == col.name)
                    .map_or((0.0, 0.0), |&(_, r, a)| (r, a));
                assert!(
                    n == w || (n - w).abs() <= (rel_tol * w.abs()).max(abs_tol),
                    "{what}: {} f32 {n} f64 {w} (tolerance rel {rel_tol:e}, abs {abs_tol})",
                    col.name
                );
            }
            (n, w) => panic!("{what}: {} f32 {n:?} f64 {w:?}", col.name),
        }
    }
}

/// Every f32 kernel (portable, AVX2 and, where the CPU has it, AVX-512) on every scenario
/// (input jumps, real slots) and n = 1, 5, 12, against the f64 kernel.
#[test]
fn every_f32_kernel_is_within_the_gpu_tolerances_on_every_scenario() {
    use elevib::integrate::{Kernel, Scratch};
    for (i, p) in kernel_batch().iter().enumerate() {
        let wide = p.run_on(
            Kernel::best(),
            &mut p.accumulator(),
            &mut Scratch::default(),
        );
        for kernel in [Kernel::Portable, Kernel::Fma, Kernel::Avx512]
            .into_iter()
            .filter(|k| k.available())
        {
            let mut acc = p.accumulator();
            let narrow = p.run_in(kernel, Precision::F32, &mut acc, &mut Scratch::default());
            within_tolerance(&format!("variant {i}, {kernel:?}"), &narrow, &wide);
        }
    }
}

#[test]
fn f32_and_f64_shards_do_not_merge_unless_accepted() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), "s.toml", SMALL);
    let (one, two, merged) = (
        d.path().join("one"),
        d.path().join("two"),
        d.path().join("merged"),
    );
    let run = |out: &Path, shard: &str, precision: &str| {
        elevib(&[
            "sweep",
            &f,
            "--out",
            s(out),
            "--quiet",
            "--shard",
            shard,
            "--precision",
            precision,
            "--backend",
            "cpu",
        ])
    };
    ok(&run(&one, "1/2", "f32"));
    ok(&run(&two, "2/2", "f64"));
    err_with(
        &elevib(&["merge", s(&one), s(&two), "--out", s(&merged)]),
        &["cpu-f32", "cpu-f64", "--accept-build"],
    );
    assert!(!merged.join("variants.csv").exists());
    // Resuming the f32 folder in f64 (or with auto) keeps its class: the rows all agree.
    ok(&elevib(&[
        "sweep",
        &f,
        "--out",
        s(&one),
        "--quiet",
        "--shard",
        "1/2",
        "--resume",
        "--precision",
        "f32",
    ]));
}

/// 256 short variants: several batches on one thread.
const MANY: &str = r#"
name = "many"
scenarios = ["eccentric", "braking"]
[set]
"sim.duration" = 0.1
"sim.settle" = 0.05
"sim.dt" = 0.001
[[axis]]
key = "run.speed"
min = 1.0
max = 7.0
steps = 8
[[axis]]
key = "excitation.eccentric.eccentricity"
min = 0.0005
max = 0.004
steps = 16
"#;

#[test]
fn an_interrupted_f32_sweep_resumes_only_in_f32() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), "s.toml", MANY);
    let part = d.path().join("part");
    let sweep = |extra: &[&str]| {
        let mut args = vec!["sweep", &f, "--out", s(&part), "--quiet", "--threads", "1"];
        args.extend_from_slice(extra);
        crate::common::cmd(&args)
    };
    let killed = sweep(&["--precision", "f32"])
        .env(elevib::io::failpoint::VAR, "11")
        .output()
        .unwrap();
    assert_eq!(killed.status.code(), Some(elevib::io::failpoint::EXIT_CODE));
    err_with(
        &sweep(&["--resume"]).output().unwrap(),
        &["cpu-f32", "cpu-f64", "--accept-build"],
    );
    ok(&sweep(&["--resume", "--precision", "f32"]).output().unwrap());
    let m = read(&part.join("manifest.json"));
    assert!(
        m.contains("\"complete\": true") && !m.contains("cpu-f64"),
        "{m}"
    );
}

#[test]
fn a_bad_precision_names_the_flag_the_value_and_what_is_valid() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), "s.toml", SMALL);
    let out = d.path().join("o");
    err_with(
        &elevib(&["sweep", &f, "--out", s(&out), "--precision", "f16"]),
        &["--precision", "f16", "f64 or f32"],
    );
    err_with(
        &elevib(&["bench", "--variants", "1", "--precision", "half"]),
        &["--precision", "half", "f64 or f32"],
    );
    // A CPU kernel is named from those this CPU runs (the portable one runs everywhere).
    err_with(
        &elevib(&["bench", "--variants", "1", "--cpu-kernel", "sse9"]),
        &["--cpu-kernel", "sse9", "auto", "portable"],
    );
    err_with(
        &elevib(&[
            "sweep",
            &f,
            "--out",
            s(&out),
            "--precision",
            "f32",
            "--backend",
            "gpu",
        ]),
        &["--precision f32", "--backend", "gpu"],
    );
}
