//! GPU backend tests (one binary). The shader-validation and host-design tests run on
//! every machine; the device tests run on any adapter, Mesa lavapipe included, and are
//! skipped only when no adapter exists at all (the reason goes to stderr).

use std::time::Instant;

use elevib::backend::gpu::dispatch::{variant_bytes, Engine};
use elevib::backend::gpu::pack::{self, Params as GpuParams, VarRec};
use elevib::backend::gpu::shader::{self, MAX_OUTPUTS};
use elevib::backend::gpu::wk::WkModal;
use elevib::backend::gpu::{bench, GpuContext, Kernel, TOLERANCES};
use elevib::excitation::Scenario;
use elevib::metrics::signal::WkFilter;
use elevib::metrics::Metrics;
use elevib::params::{Initial, PulseShape};
use elevib::simulate::{with_scenario, Prepared};
use elevib::Params;

/// Relative tolerance on the acceleration metrics (acc_pp, acc_peak, acc_rms, Wk P-P).
const ACC_REL_TOL: f64 = 5e-3;
/// Absolute tolerance on stresses, MPa.
const STRESS_TOL_MPA: f64 = 0.1;

fn shader_files() -> Vec<(String, String)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let mut out = Vec::new();
    for entry in std::fs::read_dir(&dir).expect("shaders/ exists") {
        let path = entry.expect("readable entry").path();
        if path.extension().is_some_and(|e| e == "wgsl") {
            let body = std::fs::read_to_string(&path).expect("readable shader");
            out.push((path.display().to_string(), shader::with_prelude(&body)));
        }
    }
    out.sort();
    out
}

fn parse_and_validate(name: &str, src: &str) -> naga::Module {
    let module = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{name} does not parse:\n{}", e.emit_to_string(src)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{name} does not validate:\n{}", e.emit_to_string(src)));
    module
}

#[test]
fn every_shader_parses_and_validates_with_the_prelude() {
    let files = shader_files();
    assert!(!files.is_empty(), "no shaders found");
    for (name, src) in &files {
        parse_and_validate(name, src);
    }
    // The embedded copy is the file on disk.
    parse_and_validate("rk4 (embedded)", &shader::rk4_source());
}

#[test]
fn host_structs_match_wgsl_struct_sizes() {
    let module = parse_and_validate("rk4", &shader::rk4_source());
    let size_of = |name: &str| {
        module
            .types
            .iter()
            .find_map(|(_, t)| match (&t.name, &t.inner) {
                (Some(n), naga::TypeInner::Struct { span, .. }) if n == name => Some(*span),
                _ => None,
            })
            .unwrap_or_else(|| panic!("struct {name} not in rk4.wgsl"))
    };
    assert_eq!(size_of("Params") as usize, std::mem::size_of::<GpuParams>());
    assert_eq!(size_of("VarRec") as usize, std::mem::size_of::<VarRec>());
}

#[test]
fn modal_wk_matches_the_reference_filter() {
    for dt in [1e-3, 4.1666e-4, 1e-4, 5e-3] {
        let mut a = WkFilter::new(dt).expect("designable");
        let mut b = WkModal::new(dt).expect("designable");
        let mut worst = 0.0_f64;
        let mut scale = 0.0_f64;
        for k in 0..20_000 {
            let t = k as f64 * dt;
            let x = (2.0 * std::f64::consts::PI * 3.2 * t).sin()
                + 0.3 * (2.0 * std::f64::consts::PI * 17.0 * t).cos()
                + if t > 1.0 { 0.5 } else { 0.0 };
            let (ya, yb) = (a.step(x), b.step(x));
            worst = worst.max((ya - yb).abs());
            scale = scale.max(ya.abs());
        }
        assert!(
            worst <= 1e-9 * scale,
            "dt {dt}: modal Wk off by {worst:e} (scale {scale})"
        );
    }
    assert!(WkModal::new(0.02).is_none() && WkFilter::new(0.02).is_none());
}

#[test]
fn modal_wk_steady_state_matches_the_reference_filter() {
    // Both filters started in the steady state of the same sinusoid: the GPU's modal
    // states (from the host) and WkFilter::set_steady must give the same output.
    for dt in [1e-3, 3.9e-4] {
        let w = 2.0 * std::f64::consts::PI * 3.18 * dt;
        let x0 = [0.3, -0.7];
        let mut a = WkFilter::new(dt).expect("designable");
        a.set_steady(elevib::reduced::complex_modes::C64::new(x0[0], x0[1]), w);
        let mut b = WkModal::new(dt).expect("designable");
        b.set_state(b.steady_state(x0, w));
        let mut worst = 0.0_f64;
        for n in 0..5000 {
            let x = (elevib::reduced::complex_modes::C64::new(x0[0], x0[1])
                * elevib::reduced::complex_modes::C64::from_polar(1.0, w * n as f64))
            .re;
            worst = worst.max((a.step(x) - b.step(x)).abs());
        }
        assert!(worst < 1e-10, "dt {dt}: steady starts differ by {worst:e}");
    }
}

fn params(load: f64, speed: f64, ecc_mm: f64, scenario: Scenario) -> Params {
    let mut p = Params::paper();
    p.car.load = load;
    p.run.speed = speed;
    p.excitation.eccentric.eccentricity = ecc_mm * 1e-3;
    p.sim.duration = 3.0;
    p.sim.settle = 1.0;
    with_scenario(&p, Some(scenario))
}

/// 4 loads x 4 speeds x 4 eccentricities x 4 scenarios = 256 variants.
fn batch() -> Vec<Prepared> {
    let mut out = Vec::new();
    for sc in [
        Scenario::Eccentric,
        Scenario::Braking,
        Scenario::Rail,
        Scenario::Combined,
    ] {
        for li in 0..4 {
            for si in 0..4 {
                for ei in 0..4 {
                    let p = params(
                        li as f64 / 3.0,
                        2.0 + 4.0 * si as f64 / 3.0,
                        1.0 + ei as f64,
                        sc,
                    );
                    out.push(Prepared::new(&p).expect("valid variant"));
                }
            }
        }
    }
    out
}

/// A context on any adapter (lavapipe included); `None` only when none exists.
fn context() -> Option<GpuContext> {
    match GpuContext::new(true) {
        Ok(Some(c)) => {
            let a = c.adapter();
            eprintln!(
                "gpu tests on: {} ({}, software {})",
                a.name, a.backend, a.software
            );
            Some(c)
        }
        Ok(None) => {
            eprintln!(
                "SKIPPED: no GPU adapter at all (no Vulkan / GL driver; install \
                 mesa-vulkan-drivers for lavapipe)"
            );
            None
        }
        Err(e) => panic!("an adapter exists but the device could not be opened: {e}"),
    }
}

#[derive(Default, Debug)]
struct Worst {
    acc_rel: f64,
    wk_rel: f64,
    a95_rel: f64,
    a95_nan: usize,
    stress_mpa: f64,
    sf_rel: f64,
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-12)
}

fn compare(i: usize, gpu: &Metrics, cpu: &Metrics, w: &mut Worst) {
    let acc = rel(gpu.acc_pp, cpu.acc_pp)
        .max(rel(gpu.acc_peak, cpu.acc_peak))
        .max(rel(gpu.acc_rms, cpu.acc_rms));
    w.acc_rel = w.acc_rel.max(acc);
    // The P-P hysteresis band keeps rounding noise from deciding where a half-cycle
    // ends, so the f32 and f64 paths count the same half-cycles.
    let wk = rel(gpu.acc_wk_max_pp, cpu.acc_wk_max_pp);
    let a95 = if gpu.acc_wk_a95_pp.is_finite() {
        rel(gpu.acc_wk_a95_pp, cpu.acc_wk_a95_pp)
    } else {
        w.a95_nan += 1;
        0.0
    };
    w.wk_rel = w.wk_rel.max(wk);
    w.a95_rel = w.a95_rel.max(a95);
    let mut st = (gpu.stress_max_mpa - cpu.stress_max_mpa)
        .abs()
        .max((gpu.stress_min_mpa - cpu.stress_min_mpa).abs())
        .max((gpu.stress_dyn_pp_mpa - cpu.stress_dyn_pp_mpa).abs());
    for (g, c) in gpu.sections.iter().zip(&cpu.sections) {
        assert_eq!(g.section, c.section);
        st = st
            .max((g.stress_max_mpa - c.stress_max_mpa).abs())
            .max((g.stress_min_mpa - c.stress_min_mpa).abs())
            .max((g.stress_dyn_pp_mpa - c.stress_dyn_pp_mpa).abs());
    }
    w.stress_mpa = w.stress_mpa.max(st);
    w.sf_rel = w
        .sf_rel
        .max(rel(gpu.safety_factor_min, cpu.safety_factor_min));
    assert!(
        acc <= ACC_REL_TOL && wk <= ACC_REL_TOL && a95 <= ACC_REL_TOL && st <= STRESS_TOL_MPA,
        "variant {i}: gpu {gpu:?}\ncpu {cpu:?}\n(acc rel {acc:e}, wk rel {wk:e}, a95 rel {a95:e}, \
         stress {st} MPa)"
    );
    assert_eq!((gpu.dt, gpu.steps), (cpu.dt, cpu.steps));
    assert_eq!(gpu.sections.len(), cpu.sections.len());
    every_column_within_tolerance(i, gpu, cpu);
}

/// Every scalar column: filled on the GPU exactly where the CPU fills it, within the
/// documented tolerance ([`TOLERANCES`]); columns not listed there must be equal.
fn every_column_within_tolerance(i: usize, gpu: &Metrics, cpu: &Metrics) {
    for ((col, g), c) in Metrics::COLUMNS.iter().zip(gpu.values()).zip(cpu.values()) {
        match (g, c) {
            (None, None) => {}
            (Some(g), Some(c)) => {
                let (rel_tol, abs_tol) = TOLERANCES
                    .iter()
                    .find(|(n, _, _)| *n == col.name)
                    .map_or((0.0, 0.0), |&(_, r, a)| (r, a));
                let ok = g == c || (g - c).abs() <= (rel_tol * c.abs()).max(abs_tol);
                assert!(
                    ok,
                    "variant {i}: {} gpu {g} cpu {c} (tolerance rel {rel_tol:e}, abs {abs_tol})",
                    col.name
                );
            }
            (g, c) => panic!("variant {i}: {} gpu {g:?} cpu {c:?}", col.name),
        }
    }
}

#[test]
fn batch_of_256_matches_the_cpu_path() {
    let Some(mut ctx) = context() else { return };
    let t = Instant::now();
    let prepared = batch();
    let refs: Vec<&Prepared> = prepared.iter().collect();
    let t_prep = t.elapsed();
    let cpu: Vec<Metrics> = prepared.iter().map(|p| p.run()).collect();
    let t_cpu = t.elapsed() - t_prep;
    let steps: u64 = prepared.iter().map(|p| p.grid.integrated()).sum();
    // The faster kernel on all 256 variants, the other on every 4th (CI time).
    for (kernel, every) in [(Kernel::Lanes, 1), (Kernel::Group, 4)] {
        ctx.set_kernel(kernel);
        let sub: Vec<&Prepared> = refs.iter().copied().step_by(every).collect();
        let t = Instant::now();
        let gpu = ctx.run(&sub).expect("gpu run");
        let wall = t.elapsed().as_secs_f64();
        assert_eq!(gpu.len(), sub.len());
        let mut w = Worst::default();
        for (k, g) in gpu.iter().enumerate() {
            let i = k * every;
            compare(i, g, &cpu[i], &mut w);
        }
        let vs: u64 = sub.iter().map(|p| p.grid.integrated()).sum();
        eprintln!(
            "{kernel:?}: {} variants, {vs} variant-steps in {wall:.3} s = {:.3e} variant-steps/s \
             on {}; worst: {w:?}",
            sub.len(),
            vs as f64 / wall,
            ctx.adapter().name
        );
    }
    eprintln!(
        "cpu reference: prepare {:.3} s, run {:.3} s = {:.3e} variant-steps/s (1 thread)",
        t_prep.as_secs_f64(),
        t_cpu.as_secs_f64(),
        steps as f64 / t_cpu.as_secs_f64()
    );
}

#[test]
fn bench_reports_throughput() {
    let Some(ctx) = context() else { return };
    let prepared: Vec<Prepared> = [Scenario::Eccentric, Scenario::Rail]
        .into_iter()
        .map(|sc| Prepared::new(&params(0.5, 4.0, 2.0, sc)).expect("valid"))
        .collect();
    let refs: Vec<&Prepared> = prepared.iter().collect();
    let b = bench(&ctx, &refs).expect("bench");
    let steps: u64 = prepared.iter().map(|p| p.grid.integrated()).sum();
    assert_eq!((b.variants, b.variant_steps), (2, steps));
    assert!(b.wall_s > 0.0 && b.variant_steps_per_s > 0.0, "{b:?}");
    assert!(b.adapter.contains(&ctx.adapter().name));
}

#[test]
fn split_batches_are_reassembled_in_order() {
    let Some(mut ctx) = context() else { return };
    // 24 variants of mixed scenarios and lengths, in an order unlike their sizes.
    let mut prepared = Vec::new();
    for (k, sc) in [
        Scenario::Rail,
        Scenario::Eccentric,
        Scenario::Combined,
        Scenario::Braking,
    ]
    .into_iter()
    .cycle()
    .take(24)
    .enumerate()
    {
        let mut p = params(
            (k % 5) as f64 / 4.0,
            2.0 + (k % 3) as f64,
            1.0 + (k % 4) as f64,
            sc,
        );
        p.sim.duration = 1.5 + 0.1 * (k % 7) as f64;
        p.sim.settle = 0.5;
        prepared.push(Prepared::new(&p).expect("valid variant"));
    }
    let refs: Vec<&Prepared> = prepared.iter().collect();
    // The largest per-variant binding: allow about 5 variants per binding.
    let hosts = Engine::host(&refs).expect("packable");
    let per_variant = hosts
        .iter()
        .map(|h| {
            let (b, a) = variant_bytes(h);
            b.into_iter().chain([a]).max().unwrap_or(0)
        })
        .max()
        .expect("variants");
    for kernel in [Kernel::Lanes, Kernel::Group] {
        ctx.set_max_binding_for_tests(u64::MAX);
        ctx.set_kernel(kernel);
        let whole = ctx.run(&refs).expect("unsplit run");
        ctx.set_max_binding_for_tests(5 * per_variant);
        ctx.set_steps_per_dispatch(100);
        let split = ctx.run(&refs).expect("split run");
        assert_eq!(split.len(), whole.len());
        for (i, (s, w)) in split.iter().zip(&whole).enumerate() {
            // Same bits: the slicing and the dispatch length change no arithmetic.
            assert!(
                s.values() == w.values() && s.sections == w.sections,
                "{kernel:?} variant {i}: split {s:?} vs whole {w:?}"
            );
        }
        ctx.set_steps_per_dispatch(elevib::backend::gpu::DEFAULT_STEPS_PER_DISPATCH);
    }
    // Too small for even one variant: a clear error.
    ctx.set_max_binding_for_tests(64);
    let e = ctx
        .run(&refs)
        .expect_err("one variant cannot fit")
        .to_string();
    assert!(e.contains("storage binding"), "{e}");
}

#[test]
fn variants_beyond_the_shader_bounds_are_refused() {
    let mut p = params(0.5, 4.0, 2.0, Scenario::Eccentric);
    p.hoistway.segments = ((MAX_OUTPUTS - 2) / 4 + 1) as u32;
    let big = Prepared::new(&p).expect("valid variant");
    let e = pack::check(7, &big)
        .expect_err("above MAX_OUTPUTS")
        .to_string();
    assert!(e.contains("MAX_OUTPUTS") || e.contains("MAX_SLOTS"), "{e}");
    assert!(e.contains("variant 7"), "{e}");
    let Some(ctx) = context() else { return };
    let small = Prepared::new(&params(0.5, 4.0, 2.0, Scenario::Braking)).expect("valid");
    let e = ctx.run(&[&small, &big]).expect_err("refused").to_string();
    assert!(e.contains("variant 1"), "{e}");
}

/// Mesa's drivers make libwayland print "error: XDG_RUNTIME_DIR is invalid or not set"
/// for every context when the variable is unset: the test processes get one from
/// `.cargo/config.toml`, the binary sets its own.
#[test]
fn mesa_gets_a_runtime_dir_in_tests_and_in_the_binary() {
    let dir = std::env::var_os("XDG_RUNTIME_DIR")
        .expect("XDG_RUNTIME_DIR is set for test processes (.cargo/config.toml [env])");
    assert!(std::path::Path::new(&dir).is_absolute(), "{dir:?}");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_elevib"))
        .args([
            "bench",
            "--backend",
            "gpu",
            "--variants",
            "4",
            "--duration",
            "0.05",
        ])
        .args(["--repeats", "1"])
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .expect("run elevib");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("XDG_RUNTIME_DIR"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    // Issue 15 item 6: the adapter label once, a ratio that is never "0.0x".
    let out = String::from_utf8_lossy(&o.stdout);
    if let Some(line) = out.lines().find(|l| l.starts_with("gpu")) {
        assert!(
            !line.contains("gpu (gpu") && !line.contains("gpu  (gpu"),
            "{line}"
        );
        assert!(!line.contains(" 0.0x") && !line.contains(" 0x"), "{line}");
        assert!(line.contains("x the CPU"), "{line}");
    }
}

/// Runs `variants` on both kernels and compares each with the CPU path.
fn matches_cpu(ctx: &mut GpuContext, what: &str, variants: &[Prepared]) {
    let refs: Vec<&Prepared> = variants.iter().collect();
    let cpu: Vec<Metrics> = variants.iter().map(|p| p.run()).collect();
    for kernel in [Kernel::Lanes, Kernel::Group] {
        ctx.set_kernel(kernel);
        let gpu = ctx.run(&refs).expect("gpu run");
        let mut w = Worst::default();
        for (i, (g, c)) in gpu.iter().zip(&cpu).enumerate() {
            compare(i, g, c, &mut w);
        }
        eprintln!("{what}, {kernel:?}: worst {w:?}");
    }
    ctx.set_kernel(Kernel::Lanes);
}

#[test]
fn steady_and_rest_starts_match_the_cpu_path() {
    let Some(mut ctx) = context() else { return };
    let mut variants = Vec::new();
    for (sc, settle, initial, phi0) in [
        (Scenario::Eccentric, 0.0, Initial::Steady, 0.0),
        (Scenario::Eccentric, 150.0, Initial::Steady, 1.3),
        (Scenario::Eccentric, 1.0, Initial::Rest, 2.0),
        (Scenario::Combined, 150.0, Initial::Steady, 3.0),
        (Scenario::Combined, 1.0, Initial::Rest, 0.5),
    ] {
        let mut p = params(0.5, 5.0, 2.0, sc);
        p.sim.settle = settle;
        p.sim.duration = settle + 2.0;
        p.sim.initial = initial;
        p.excitation.eccentric.phase = phi0;
        variants.push(Prepared::new(&p).expect("valid"));
    }
    // The steady runs skip the steps before the window, on the GPU too.
    assert!(variants[1].grid.integrated() < variants[1].grid.steps / 50);
    matches_cpu(&mut ctx, "steady / rest", &variants);
}

#[test]
fn braking_first_swing_matches_the_cpu_path() {
    let Some(mut ctx) = context() else { return };
    let mut variants = vec![Prepared::new(&params(0.0, 6.0, 3.0, Scenario::Braking)).unwrap()];
    for k in 0..4 {
        let mut p = params(0.0, 6.0, 1e-3, Scenario::Combined);
        p.excitation.rail.step = 0.0;
        p.excitation.eccentric.phase = 1.5 * k as f64;
        variants.push(Prepared::new(&p).expect("valid"));
    }
    matches_cpu(&mut ctx, "braking", &variants);
}

#[test]
fn rectangular_pulses_match_the_cpu_path() {
    let Some(mut ctx) = context() else { return };
    let mut variants = Vec::new();
    for (sc, dt, f_cut) in [
        (Scenario::Rail, None, None),
        (Scenario::Combined, None, None),
        // Coarser than a pulse: steps that hold both of its edges.
        (Scenario::Rail, Some(0.01), Some(5.0)),
    ] {
        let mut p = params(0.5, 6.0, 2.0, sc);
        p.excitation.rail.shape = PulseShape::Rectangular;
        p.sim.dt = dt;
        p.sim.f_cut = f_cut;
        variants.push(Prepared::new(&p).expect("valid"));
    }
    assert!(variants[2].reduced.excitation.pulse < variants[2].grid.dt);
    matches_cpu(&mut ctx, "rectangular", &variants);
}

/// Four scenarios x 3 loads x 2 speeds, short runs: every metric column, fatigue included.
const SWEEP: &str = r#"
name = "gpu-parity"
scenarios = ["eccentric", "rail", "braking", "combined"]
[set]
"sim.duration" = 1.5
"sim.settle" = 0.5
[[axis]]
key = "car.load"
values = [0.0, 0.5, 1.0]
[[axis]]
key = "run.speed"
values = [2.0, 6.0]
"#;

fn gpu_adapter_name() -> String {
    context().map_or(String::new(), |c| c.adapter().name.clone())
}

fn sweep_on(
    dir: &std::path::Path,
    name: &str,
    backend: elevib::backend::BackendChoice,
    gpu: elevib::backend::gpu::GpuOptions,
) -> (std::path::PathBuf, elevib::sweep::results::Summary) {
    let spec = elevib::sweep::spec::SweepSpec::parse(
        SWEEP,
        std::path::Path::new("parity.toml"),
        "h".into(),
    )
    .expect("valid sweep");
    sweep_spec_on(&spec, dir, name, backend, gpu)
}

fn sweep_spec_on(
    spec: &elevib::sweep::spec::SweepSpec,
    dir: &std::path::Path,
    name: &str,
    backend: elevib::backend::BackendChoice,
    gpu: elevib::backend::gpu::GpuOptions,
) -> (std::path::PathBuf, elevib::sweep::results::Summary) {
    let out = dir.join(name);
    let mut opts = elevib::sweep::SweepOptions::new(&out);
    opts.backend = backend;
    opts.gpu = gpu;
    let s = elevib::sweep::run(spec, &opts, &mut elevib::sweep::Silent).expect("sweep runs");
    (out, s)
}

#[test]
fn a_gpu_sweep_fills_every_cell_the_cpu_fills_within_the_tolerances() {
    if context().is_none() {
        return;
    }
    let spec = elevib::sweep::spec::SweepSpec::parse(
        SWEEP,
        std::path::Path::new("parity.toml"),
        "h".into(),
    )
    .expect("valid sweep");
    let rows = sweep_parity(&spec, "tests/gpu.rs SWEEP");
    assert_eq!(rows, 24);
}

/// The main job (264 variants x 10 s at the auto dt; about 40 s on lavapipe on 2 cores):
/// `cargo test --release --test gpu -- --ignored` (scripts/gpu-check.sh runs it).
#[test]
#[ignore]
fn the_paper_sweep_on_the_gpu_is_within_the_tolerances() {
    if context().is_none() {
        return;
    }
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/paper.toml");
    let spec = elevib::sweep::spec::SweepSpec::load(&path).expect("sweeps/paper.toml");
    assert_eq!(sweep_parity(&spec, "sweeps/paper.toml"), 264);
}

/// Runs `spec` on the CPU and on the GPU and checks every cell of the GPU's rows against
/// the CPU's: filled exactly where the CPU's is, within [`TOLERANCES`] (other columns
/// equal); prints the worst deviation per column (`gpu-parity: {json}`, for
/// scripts/gpu-check.sh). Returns the row count.
fn sweep_parity(spec: &elevib::sweep::spec::SweepSpec, label: &str) -> usize {
    use elevib::backend::gpu::GpuOptions;
    use elevib::backend::BackendChoice;
    let d = tempfile::tempdir().expect("temp dir");
    let (cpu_dir, _) = sweep_spec_on(
        spec,
        d.path(),
        "cpu",
        BackendChoice::Cpu,
        GpuOptions::default(),
    );
    let (gpu_dir, s) = sweep_spec_on(
        spec,
        d.path(),
        "gpu",
        BackendChoice::Gpu,
        GpuOptions::default(),
    );
    assert!(s.run.backend.starts_with("gpu"), "{}", s.run.backend);
    assert_eq!(s.failed, 0);
    // Every integrated variant ran on the GPU (none beyond its bounds, no reruns).
    let c = s.run.accelerator.expect("accelerator counts");
    assert_eq!((c.accelerated, c.on_cpu()), (s.computed, 0), "{c:?}");
    let cpu = elevib::sweep::results::read_rows(&cpu_dir).expect("cpu rows");
    let gpu = elevib::sweep::results::read_rows(&gpu_dir).expect("gpu rows");
    assert_eq!(cpu.len(), gpu.len());
    let mut filled = vec![0usize; Metrics::COLUMNS.len()];
    // Worst |gpu - cpu| and relative difference per column (printed for gpu-check.sh).
    let mut worst = vec![(0.0f64, 0.0f64); Metrics::COLUMNS.len()];
    for (g, c) in gpu.iter().zip(&cpu) {
        assert_eq!((g.id, &g.values, g.scenario), (c.id, &c.values, c.scenario));
        for (k, col) in Metrics::COLUMNS.iter().enumerate() {
            match (g.metrics[k], c.metrics[k]) {
                (Some(gv), Some(cv)) => {
                    filled[k] += 1;
                    let diff = (gv - cv).abs();
                    worst[k].0 = worst[k].0.max(diff);
                    worst[k].1 = worst[k].1.max(diff / cv.abs().max(1e-300));
                    let (rel_tol, abs_tol) = TOLERANCES
                        .iter()
                        .find(|(n, _, _)| *n == col.name)
                        .map_or((0.0, 0.0), |&(_, r, a)| (r, a));
                    assert!(
                        (gv - cv).abs() <= (rel_tol * cv.abs()).max(abs_tol),
                        "id {}: {} gpu {gv} cpu {cv}",
                        c.id,
                        col.name
                    );
                }
                (None, None) => {}
                (gv, cv) => panic!("id {}: {} gpu {gv:?} cpu {cv:?}", c.id, col.name),
            }
        }
    }
    let columns: Vec<serde_json::Value> = TOLERANCES
        .iter()
        .map(|&(name, rel_tol, abs_tol)| {
            let k = Metrics::COLUMNS
                .iter()
                .position(|c| c.name == name)
                .expect("a tolerance names a column");
            serde_json::json!({
                "column": name, "rel_tol": rel_tol, "abs_tol": abs_tol,
                "worst_abs": worst[k].0, "worst_rel": worst[k].1, "rows": filled[k],
            })
        })
        .collect();
    eprintln!(
        "gpu-parity: {}",
        serde_json::json!({"adapter": gpu_adapter_name(), "sweep": label, "rows": cpu.len(), "columns": columns})
    );
    // The sweep exercises the columns the GPU used to leave empty.
    for name in ["dominant_freq_hz", "vib_duration_s", "fatigue_damage"] {
        let k = Metrics::COLUMNS
            .iter()
            .position(|c| c.name == name)
            .expect("column");
        assert!(filled[k] >= 6, "{name} filled in only {} rows", filled[k]);
    }
    cpu.len()
}

#[test]
fn gpu_sweep_rows_are_identical_whatever_the_batch_size_depth_or_kernel() {
    use elevib::backend::gpu::{GpuOptions, KernelChoice};
    use elevib::backend::BackendChoice;
    if context().is_none() {
        return;
    }
    let d = tempfile::tempdir().expect("temp dir");
    let mut first: Option<String> = None;
    for (name, kernel, batch, depth) in [
        ("auto", KernelChoice::Auto, None, 2),
        ("lanes-5-1", KernelChoice::Fixed(Kernel::Lanes), Some(5), 1),
        ("group-7-3", KernelChoice::Fixed(Kernel::Group), Some(7), 3),
        (
            "lanes-24-4",
            KernelChoice::Fixed(Kernel::Lanes),
            Some(24),
            4,
        ),
    ] {
        let opts = GpuOptions {
            kernel,
            batch,
            depth,
            ..GpuOptions::default()
        };
        let (dir, s) = sweep_on(d.path(), name, BackendChoice::Gpu, opts);
        assert_eq!(s.failed, 0, "{name}");
        let text = std::fs::read_to_string(dir.join("variants.csv")).expect("variants.csv");
        match &first {
            None => first = Some(text),
            Some(f) => assert!(*f == text, "{name}: rows differ from the first run"),
        }
    }
}

#[test]
fn backend_choice_is_honest_about_a_software_adapter() {
    use elevib::backend::gpu::GpuOptions;
    use elevib::backend::{gpu_engine, BackendChoice};
    let Some(ctx) = context() else { return };
    if !ctx.adapter().software {
        eprintln!("SKIPPED: a hardware adapter; the software-adapter messages are not shown");
        return;
    }
    drop(ctx);
    // --backend gpu takes it, with a warning that it is slower than the CPU.
    let c = gpu_engine(BackendChoice::Gpu, GpuOptions::default(), None, false).expect("gpu");
    assert!(c.gpu.is_some() && c.name.contains("software"), "{}", c.name);
    assert!(
        c.warnings
            .iter()
            .any(|w| w.contains("software") && w.contains("slower")),
        "{:?}",
        c.warnings
    );
    // auto does not even consider it, and says so.
    let c = gpu_engine(BackendChoice::Auto, GpuOptions::default(), None, false).expect("auto");
    assert!(c.gpu.is_none() && c.name == "cpu", "{}", c.name);
    assert!(c.why.contains("software"), "{}", c.why);
    // Allowed to probe it, auto measures it slower than the CPU and keeps the CPU.
    let c = gpu_engine(BackendChoice::Auto, GpuOptions::default(), None, true).expect("auto");
    assert!(c.gpu.is_none() && c.name == "cpu", "{} {}", c.name, c.why);
    assert!(
        c.why.contains("probe") && c.why.contains("CPU"),
        "{}",
        c.why
    );
}

#[test]
fn forty_segments_run_on_the_gpu_and_match_the_cpu() {
    let Some(mut ctx) = context() else { return };
    // Short (lavapipe steps 301 slots x 162 outputs slowly): a steady eccentric start.
    let mut p = params(0.5, 4.0, 2.0, Scenario::Eccentric);
    p.hoistway.segments = 40;
    p.sim.duration = 0.15;
    p.sim.settle = 0.05;
    let variants = vec![Prepared::new(&p).expect("valid")];
    let l = variants[0].reduced.layout();
    eprintln!("n = 40: {} slots, {} outputs", l.slots, l.outputs);
    assert!(
        variants.iter().all(|v| ctx.accepts(v)),
        "n = 40 is the GPU's"
    );
    matches_cpu(&mut ctx, "n = 40", &variants);
}

#[test]
fn a_variant_the_gpu_cannot_finish_exactly_is_returned_for_a_cpu_rerun() {
    use elevib::backend::gpu::Rerun;
    let Some(ctx) = context() else { return };
    // 6 m/s eccentric (3.2 Hz) for 150 s: about 960 Wk half-cycles, more than the 32
    // largest values resolve the A95 from (about 20 x 32), beside a short variant.
    let mut long = params(0.5, 6.0, 2.0, Scenario::Eccentric);
    long.sim.duration = 150.0;
    long.sim.settle = 1.0;
    // A coarse step keeps it short (modes above the Nyquist limit dropped by f_cut).
    long.sim.dt = Some(0.004);
    long.sim.f_cut = Some(40.0);
    let variants = [
        Prepared::new(&params(0.5, 6.0, 2.0, Scenario::Eccentric)).expect("valid"),
        Prepared::new(&long).expect("valid"),
    ];
    let refs: Vec<&Prepared> = variants.iter().collect();
    let pending = ctx.submit(&refs).expect("submit");
    let out = ctx.collect(pending, &refs).expect("collect");
    assert!(out[0].is_ok(), "{:?}", out[0]);
    assert_eq!(out[1].as_ref().err(), Some(&Rerun::A95));
    // `run` reruns it on the CPU: the CPU's own numbers.
    let m = ctx.run(&refs).expect("run");
    assert_eq!(m[1].values(), variants[1].run().values());
}

/// Reorders the slots (complex modes) of a packed variant: new slot j is old slot
/// `perm[j]`, in every slot-indexed array of `reduced::layout`.
fn permute_slots(p: &mut Prepared, perm: &[usize]) {
    use elevib::reduced::layout::Weight;
    let l = p.reduced.layout();
    let s = l.slots;
    assert_eq!(perm.len(), s);
    let old = p.packed.clone();
    let mut starts = vec![l.p_re(), l.p_im(), l.lam_re(), l.lam_im()];
    for w in [Weight::Start, Weight::Half, Weight::End] {
        for i in 0..elevib::excitation::INPUTS {
            for imag in [false, true] {
                starts.push(l.a(w, i, imag));
            }
        }
    }
    for b in starts {
        for (j, &from) in perm.iter().enumerate() {
            p.packed[b + j] = old[b + from];
        }
    }
    let stride = l.cz_stride();
    for b in [l.cz_re(), l.cz_im()] {
        for (j, &from) in perm.iter().enumerate() {
            p.packed[b + j * stride..b + (j + 1) * stride]
                .copy_from_slice(&old[b + from * stride..b + (from + 1) * stride]);
        }
    }
}

#[test]
fn the_gpu_results_do_not_depend_on_the_slot_order() {
    let Some(mut ctx) = context() else { return };
    let mut original = Vec::new();
    for sc in [Scenario::Eccentric, Scenario::Combined, Scenario::Braking] {
        original.push(Prepared::new(&params(0.5, 4.0, 2.0, sc)).expect("valid"));
    }
    let cpu: Vec<Metrics> = original.iter().map(|p| p.run()).collect();
    let mut permuted = original.clone();
    for p in &mut permuted {
        let s = p.reduced.layout().slots;
        // Reversed, then rotated: no slot keeps its place.
        let perm: Vec<usize> = (0..s).rev().cycle().skip(s / 3).take(s).collect();
        permute_slots(p, &perm);
    }
    assert_ne!(permuted[0].packed, original[0].packed);
    let refs: Vec<&Prepared> = permuted.iter().collect();
    for kernel in [Kernel::Lanes, Kernel::Group] {
        ctx.set_kernel(kernel);
        let gpu = ctx.run(&refs).expect("gpu run");
        for (i, (g, c)) in gpu.iter().zip(&cpu).enumerate() {
            every_column_within_tolerance(i, g, c);
        }
    }
}
