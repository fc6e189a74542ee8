//! GPU backend tests (one binary). The shader-validation and host-design tests run on
//! every machine; the device tests run on any adapter, Mesa lavapipe included, and are
//! skipped only when no adapter exists at all (the reason goes to stderr).

use std::time::Instant;

use elevib::backend::gpu::pack::{self, Aux, DynState, Params as GpuParams, Summary};
use elevib::backend::gpu::shader::{self, MAX_OUTPUTS};
use elevib::backend::gpu::wk::WkModal;
use elevib::backend::gpu::{bench, GpuContext, Kernel};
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
    assert_eq!(size_of("Aux") as usize, std::mem::size_of::<Aux>());
    assert_eq!(
        size_of("DynState") as usize,
        std::mem::size_of::<DynState>()
    );
    assert_eq!(size_of("Summary") as usize, std::mem::size_of::<Summary>());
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
    assert!(gpu.dominant_freq_hz.is_none() && gpu.vib_duration_s.is_none());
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
    for (kernel, every) in [(Kernel::Thread, 1), (Kernel::Group, 4)] {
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
    let whole = ctx.run(&refs).expect("unsplit run");
    let stride = pack::stride(&refs).expect("packable");
    assert!(ctx.variants_per_sub_batch(stride).expect("fits") >= refs.len());
    // The packed data binding is the largest per variant: allow 5 variants per binding.
    ctx.set_max_binding_for_tests((5 * stride * 4) as u64);
    let per = ctx.variants_per_sub_batch(stride).expect("fits");
    assert_eq!(per, 5, "forced sub-batch size");
    for kernel in [Kernel::Thread, Kernel::Group] {
        ctx.set_kernel(kernel);
        ctx.set_steps_per_dispatch(100);
        let split = ctx.run(&refs).expect("split run");
        assert_eq!(split.len(), whole.len());
        for (i, (s, w)) in split.iter().zip(&whole).enumerate() {
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-5 * b.abs().max(1e-9);
            assert!(
                close(s.acc_pp, w.acc_pp)
                    && close(s.stress_max_mpa, w.stress_max_mpa)
                    && close(s.acc_wk_max_pp, w.acc_wk_max_pp)
                    && s.steps == w.steps,
                "{kernel:?} variant {i}: split {s:?} vs whole {w:?}"
            );
        }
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
    for kernel in [Kernel::Thread, Kernel::Group] {
        ctx.set_kernel(kernel);
        let gpu = ctx.run(&refs).expect("gpu run");
        let mut w = Worst::default();
        for (i, (g, c)) in gpu.iter().zip(&cpu).enumerate() {
            compare(i, g, c, &mut w);
        }
        eprintln!("{what}, {kernel:?}: worst {w:?}");
    }
    ctx.set_kernel(Kernel::Thread);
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
