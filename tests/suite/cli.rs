//! The real executable: outputs, exports and the exit code 2 + message for bad input.

use crate::common::{elevib, err_with, ok, stderr, write};

/// Exit code 2, no panic, and every `needle` in the message.
fn rejects(args: &[&str], needles: &[&str]) {
    let o = elevib(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: expected {n:?} in {err:?}");
    }
}

#[test]
fn modes_json_has_the_documented_keys() {
    let o = elevib(&["modes", "--json", "--count", "4"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["dofs"], 26);
    assert_eq!(v["rigid_modes"], 1);
    let f = v["frequencies_hz"].as_array().unwrap();
    assert_eq!(f.len(), 4);
    assert!(f.windows(2).all(|w| w[0].as_f64() < w[1].as_f64()));
}

#[test]
fn convergence_json_gives_three_frequencies_per_segment_count() {
    let o = elevib(&["modes", "--convergence", "3,5,10", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["segments"], serde_json::json!([3, 5, 10]));
    let f = v["frequencies_hz"].as_array().unwrap();
    assert_eq!(f.len(), 3);
    assert!(f.iter().all(|row| row.as_array().unwrap().len() == 3));
}

#[test]
fn export_writes_matrix_market_and_dof_names() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let o = elevib(&["modes", "--export", d, "--set", "hoistway.segments=2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let dofs = std::fs::read_to_string(dir.path().join("dofs.csv")).unwrap();
    assert!(dofs.starts_with(
        "index,name\n0,machine\n1,sheave.car\n2,sheave.cwt\n3,hoist_car.1\n4,car.cabin"
    ));
    assert_eq!(dofs.lines().count(), 1 + 14);
    for m in ["M.mtx", "K.mtx", "C.mtx"] {
        let t = std::fs::read_to_string(dir.path().join(m)).unwrap();
        let a = elevib::io::mtx::from_matrix_market(&t).unwrap();
        assert_eq!(a.nrows(), 14);
    }
}

#[test]
fn simulate_json_and_history_csv() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("h.csv");
    let o = elevib(&[
        "simulate",
        "--scenario",
        "braking",
        "--json",
        "--set",
        "sim.duration=4",
        "--set",
        "sim.settle=1",
        "--set",
        "sim.output_every=10",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for k in elevib::metrics::Metrics::names() {
        assert!(v.get(k).is_some(), "missing {k}");
    }
    let text = std::fs::read_to_string(&csv).unwrap();
    let header = text.lines().next().unwrap();
    assert!(header.starts_with("t,cabin_acc,frame_acc,stress_hoist_car_mpa"));
    let steps = v["steps"].as_u64().unwrap();
    assert_eq!(text.lines().count() as u64 - 1, steps / 10);
}

#[test]
fn config_then_set_in_that_order() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("c.toml");
    std::fs::write(&cfg, "[hoistway]\nsegments = 3\n[car]\nload = 0.7\n").unwrap();
    let o = elevib(&[
        "modes",
        "--json",
        "--config",
        cfg.to_str().unwrap(),
        "--set",
        "hoistway.segments=4",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["dofs"], 22); // n = 4 from --set wins over the file's 3
}

#[test]
fn bad_parameters_are_refused_with_exit_2() {
    rejects(
        &["modes", "--set", "car.lod=0.5"],
        &["car.lod", "did you mean `car.load`"],
    );
    rejects(&["modes", "--set", "car.load=abc"], &["car.load", "abc"]);
    rejects(&["modes", "--set", "car.load"], &["key=value"]);
    rejects(
        &["modes", "--set", "machine.mass=-1"],
        &["machine.mass", "-1", "> 0"],
    );
    rejects(
        &["modes", "--set", "car.hitch_k=0"],
        &["car.hitch_k", "> 0"],
    );
    rejects(
        &["modes", "--set", "hoistway.travel=0"],
        &["hoistway.travel"],
    );
    rejects(
        &["modes", "--set", "hoist_rope.count=0"],
        &["hoist_rope.count", "integer from 1"],
    );
    rejects(
        &["modes", "--set", "hoistway.segments=0"],
        &["hoistway.segments"],
    );
    rejects(
        &["modes", "--set", "hoistway.segments=2.5"],
        &["hoistway.segments"],
    );
    rejects(
        &["modes", "--set", "sheave.radius=nan"],
        &["sheave.radius", "NaN"],
    );
    rejects(&["modes", "--set", "sheave.radius=inf"], &["sheave.radius"]);
    rejects(
        &["modes", "--set", "hoistway.position=101"],
        &["hoistway.position", "101", "travel"],
    );
    rejects(
        &["modes", "--set", "hoistway.position=-1"],
        &["hoistway.position"],
    );
    rejects(
        &["modes", "--set", "run.direction=sideways"],
        &["run.direction", "up, down"],
    );
    // A zero-length rope: offset 0 with the car at the top.
    rejects(
        &[
            "modes",
            "--set",
            "hoistway.hoist_car_offset=0",
            "--set",
            "hoistway.position=100",
        ],
        &["hoist_car", "longer than 0"],
    );
}

#[test]
fn a_step_above_the_wk_limit_is_refused_with_exit_2() {
    // Stable (f_cut 5 Hz) but too coarse for the Wk weighting: never silently unweighted.
    rejects(
        &["simulate", "--set", "sim.f_cut=5", "--set", "sim.dt=0.012"],
        &["sim.dt", "0.012", "dt <= 0.01"],
    );
    rejects(
        &["simulate", "--set", "sim.initial=warm"],
        &["sim.initial", "steady, rest"],
    );
}

#[test]
fn malformed_toml_reports_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("bad.toml");
    std::fs::write(&cfg, "[car]\nload = 0.5\nframe_mass = = 3\n").unwrap();
    rejects(
        &["modes", "--config", cfg.to_str().unwrap()],
        &["bad.toml", "line 3", "column"],
    );
    // Key and value errors name the file they are in.
    std::fs::write(&cfg, "[car]\nlaod = 0.5\n").unwrap();
    rejects(
        &["modes", "--config", cfg.to_str().unwrap()],
        &["bad.toml: unknown key `car.laod`", "car.load"],
    );
    std::fs::write(&cfg, "[car]\nload = \"heavy\"\n").unwrap();
    rejects(
        &["modes", "--config", cfg.to_str().unwrap()],
        &["bad.toml: invalid value \"heavy\" for `car.load`"],
    );
    rejects(
        &["modes", "--config", "/nonexistent/x.toml"],
        &["/nonexistent/x.toml"],
    );
}

#[test]
fn bad_simulation_requests_are_refused_with_exit_2() {
    rejects(
        &["simulate", "--set", "sim.dt=0.01"],
        &["sim.dt", "largest stable step"],
    );
    rejects(
        &[
            "simulate",
            "--set",
            "sim.duration=2",
            "--set",
            "sim.settle=2",
        ],
        &["sim.settle", "sim.duration"],
    );
    rejects(
        &["simulate", "--set", "excitation.eccentric.enabled=false"],
        &["no excitation"],
    );
    rejects(
        &[
            "simulate",
            "--set",
            "excitation.eccentric.eccentricity=-0.001",
        ],
        &["eccentricity", ">= 0"],
    );
    rejects(
        &["simulate", "--set", "excitation.rail.step=-1"],
        &["excitation.rail.step"],
    );
    rejects(
        &["simulate", "--scenario", "quake"],
        &["quake", "eccentric, braking"],
    );
    rejects(
        &[
            "simulate",
            "--set",
            "excitation.braking.hold_end=5",
            "--set",
            "excitation.braking.end=4",
        ],
        &["hold_end"],
    );
}

#[test]
fn bad_fatigue_and_code_keys_are_refused_with_exit_2() {
    // (--set value, what the message must name)
    let cases: [(&str, &[&str]); 8] = [
        (
            "fatigue.sn_exponent=-3",
            &["fatigue.sn_exponent", "-3", "> 0"],
        ),
        (
            "fatigue.reference_cycles=0",
            &["fatigue.reference_cycles", "0", "> 0"],
        ),
        (
            "fatigue.reference_range=-1e6",
            &["fatigue.reference_range", "> 0"],
        ),
        (
            "fatigue.endurance_limit=0",
            &["fatigue.endurance_limit", "\"none\" or a finite number > 0"],
        ),
        (
            "fatigue.mean_correction=gerber",
            &["fatigue.mean_correction", "none, goodman"],
        ),
        ("fatigue.residue=full", &["fatigue.residue", "half, repeat"]),
        ("hoist_rope.diameter=0", &["hoist_rope.diameter", "> 0"]),
        (
            "hoist_rope.equivalent_pulleys=0.5",
            &["hoist_rope.equivalent_pulleys", ">= 1"],
        ),
    ];
    for (kv, needles) in cases {
        rejects(&["simulate", "--set", kv], needles);
    }
    rejects(
        &["simulate", "--scenario", "travel", "--cycles", "c.csv"],
        &["--cycles", "travel"],
    );
}

#[test]
fn simulate_says_the_paper_preset_fails_the_rope_code_and_writes_cycles() {
    let dir = tempfile::tempdir().unwrap();
    let cycles = dir.path().join("cycles.csv");
    let o = elevib(&[
        "simulate",
        "--scenario",
        "braking",
        "--set",
        "sim.duration=5",
        "--set",
        "sim.settle=1",
        "--cycles",
        cycles.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    let line = text
        .lines()
        .find(|l| l.starts_with("rope code check"))
        .expect("a rope code line");
    assert!(
        line.contains("FAILS") && line.contains("12.00 required"),
        "{line}"
    );
    assert!(line.contains("Table 2"), "{line}");
    // The cycles file: its damages add up to the worst segment's damage.
    let csv = std::fs::read_to_string(&cycles).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("section,segment,range_mpa,mean_mpa,count,damage")
    );
    let mut per_segment = std::collections::BTreeMap::<(String, usize), f64>::new();
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        let count: f64 = f[4].parse().unwrap();
        assert!(count == 1.0 || count == 0.5, "{l}");
        assert!(f[2].parse::<f64>().unwrap() >= 0.0);
        *per_segment
            .entry((f[0].to_string(), f[1].parse().unwrap()))
            .or_default() += f[5].parse::<f64>().unwrap();
    }
    assert_eq!(per_segment.len(), 20, "every segment of the four sections");
    let worst = per_segment.values().fold(0.0_f64, |a, &b| a.max(b));
    let o = elevib(&[
        "simulate",
        "--scenario",
        "braking",
        "--set",
        "sim.duration=5",
        "--set",
        "sim.settle=1",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let damage = v["fatigue_damage"].as_f64().unwrap();
    assert!((worst / damage - 1.0).abs() < 1e-9, "{worst} vs {damage}");
    assert_eq!(v["rope_code_ok"], serde_json::Value::Bool(false));
    assert_eq!(v["safety_factor_required"].as_f64(), Some(12.0));
}

#[test]
fn simulate_travel_prints_the_ride_report_and_writes_plot_and_documented_csv() {
    let d = tempfile::tempdir().unwrap();
    let (csv, svg) = (d.path().join("trip.csv"), d.path().join("trip.svg"));
    let trip = [
        "simulate",
        "--scenario",
        "travel",
        "--set",
        "run.end_height=20",
        "--set",
        "run.speed=2",
        "--set",
        "sim.output_every=20",
    ];
    let o = elevib(&[&trip[..], &["--json"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in [
        "acc_max",
        "dec_max",
        "jerk_max",
        "cruise_start_s",
        "cruise_end_s",
        "cruise_wk_max_pp",
        "cruise_wk_a95_pp",
        "trip_wk_max_pp",
        "trip_wk_a95_pp",
    ] {
        assert!(j["ride"][key].as_f64().is_some(), "ride.{key} in {j}");
    }
    let o = elevib(
        &[
            &trip[..],
            &[
                "--out",
                csv.to_str().unwrap(),
                "--plot",
                svg.to_str().unwrap(),
            ],
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("ride report") && text.contains("constant-speed region"));
    assert!(
        !text.contains("ride_acc_max"),
        "ride columns print as the report: {text}"
    );
    let plot = std::fs::read_to_string(&svg).unwrap();
    assert!(plot.contains("<svg") && plot.contains("constant-speed region"));
    // The CSV header is the library's, and the README documents it as written.
    let header = elevib::travel::travel_history_header().join(",");
    let written = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(written.lines().next(), Some(header.as_str()));
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md"));
    assert!(readme.unwrap().contains(&header), "README lacks `{header}`");
    // A fixed-position run's plot is its time history (acceleration with its Wk
    // weighting, stress per section, inputs), no longer refused.
    let o = elevib(&[
        "simulate",
        "--scenario",
        "eccentric",
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let plot = std::fs::read_to_string(&svg).unwrap();
    assert!(plot.contains("Wk-weighted") && plot.contains("hoist_car"));
}

/// `elevib bench` names the CPU (so figures from different machines are not compared
/// silently) and splits the batch into prepare / integrate / metrics / write.
#[test]
fn bench_names_the_cpu_and_reports_phases() {
    let small = ["--variants", "4", "--duration", "0.05", "--repeats", "1"];
    let o = elevib(&[&["bench", "--json"][..], &small].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let cpu = &v["cpu"];
    let model = cpu["cpu_model"].as_str().unwrap();
    assert!(
        model.contains("logical cores") && model.len() > 15,
        "{model}"
    );
    for phase in ["prepare_s", "integrate_s", "metrics_s", "write_s"] {
        let s = cpu["phases"][phase].as_f64().unwrap();
        assert!(s.is_finite() && s >= 0.0, "{phase}: {s}");
    }
    assert!(cpu["phases"]["integrate_s"].as_f64().unwrap() > 0.0);
    // The floor: the paper model at n = 5 under the eccentric input has 25 complex slots
    // (50 state rows) and 21 outputs the metrics read: 50 x 21 for the product, 2 x 50
    // for the recursion and 2 x 50 for the one input's forcing.
    let floor = &cpu["floor"];
    assert_eq!(floor["multiply_adds_per_step"].as_f64(), Some(1250.0));
    for key in ["fma_per_s", "floor_s", "fraction_of_peak"] {
        let x = floor[key].as_f64().unwrap();
        assert!(x.is_finite() && x > 0.0, "{key}: {x}");
    }
    let o = elevib(&[&["bench"][..], &small].concat());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.starts_with(&format!("cpu: {model}\n")), "{text}");
    for phase in ["prepare", "integrate", "metrics", "write"] {
        assert!(text.contains(&format!(" {phase} ")), "{phase} in {text}");
    }
    assert!(
        text.contains("cpu  floor: 1250 multiply-adds per variant-step"),
        "{text}"
    );
}

/// Whether `text` holds a NaN or infinity as a word.
fn has_non_finite(text: &str) -> bool {
    text.split(|c: char| c.is_whitespace() || ",;:()[]{}=\"'".contains(c))
        .map(|w| w.trim_matches(|c: char| c == '.' || c == '-' || c == '+'))
        .any(|w| matches!(w.to_ascii_lowercase().as_str(), "nan" | "inf" | "infinity"))
}

#[test]
fn no_nan_or_inf_is_printed_with_exit_0_and_the_error_names_the_key() {
    for (set, key) in [
        ("hoist_rope.diameter=4.9e-324", "hoist_rope.diameter"),
        ("sheave.radius=1.797e308", "sheave.radius"),
    ] {
        for json in [false, true] {
            let mut args = vec!["simulate", "--set", set];
            if json {
                args.push("--json");
            }
            let o = elevib(&args);
            let out = String::from_utf8_lossy(&o.stdout).into_owned();
            if o.status.success() {
                assert!(!has_non_finite(&out), "{set}: exit 0 with {out}");
            } else {
                rejects(&args, &[key]);
            }
        }
    }
    // The step count that the stiff rubber asks for (every mode stepped) names the rubber.
    rejects(
        &[
            "simulate",
            "--set",
            "sim.f_cut=none",
            "--set",
            "machine.rubber_upper_c=1e10",
        ],
        &["steps", "machine.rubber_upper_c"],
    );
}

#[test]
fn echoed_values_are_cut_short() {
    let digits = "9".repeat(300);
    let long = "x".repeat(120_000);
    for args in [
        vec!["simulate", "--scenario", digits.as_str()],
        vec!["simulate", "--scenario", long.as_str()],
        vec!["simulate", "--set", long.as_str()],
        vec!["simulate", "--set", &format!("car.load={digits}")],
        vec!["calibrate", "--unknown", long.as_str()],
    ] {
        let o = elevib(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.len() < 400, "{} bytes: {}", err.len(), &err[..200]);
        assert!(err.contains("characters)"), "{err}");
    }
    // Extreme numbers are echoed in exponent form, not as 300 digits.
    let tiny = elevib(&["simulate", "--set", "hoist_rope.diameter=4.9e-324"]);
    let huge_bound = format!("car.load={digits}:1");
    let bound = elevib(&["calibrate", "--unknown", &huge_bound]);
    for o in [tiny, bound] {
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.len() < 400 && !err.contains("0000000000"), "{err}");
    }
}

#[test]
fn a_morris_design_too_large_names_its_trajectories() {
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("m.toml");
    std::fs::write(
        &f,
        "name = \"m\"\nscenario = \"eccentric\"\n[design]\nmethod = \"morris\"\ntrajectories = 1000000000\nlevels = 4\n[[axis]]\nkey = \"car.load\"\nmin = 0.0\nmax = 1.0\n[[axis]]\nkey = \"run.speed\"\nmin = 1.0\nmax = 2.0\n",
    )
    .unwrap();
    let o = elevib(&["sweep", f.to_str().unwrap(), "--dry-run"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("trajectories = 1000000000"), "{err}");
    assert!(!err.contains("count"), "{err}");
}

#[test]
fn help_that_cannot_be_written_is_an_error() {
    for args in [
        &["--help"][..],
        &["sweep", "--help"][..],
        &["--version"][..],
    ] {
        let full = std::fs::File::create("/dev/full").unwrap();
        let o = crate::common::cmd(args).stdout(full).output().unwrap();
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
    }
    assert!(elevib(&["--help"]).status.success());
}

/// `--out` warns before it writes a time history of more than 100 MB, on a fixed car
/// position and on a trip, naming the key that shrinks it; the size it announces is the
/// size written (within 15 %), and a file under 100 MB gets no warning.
#[test]
fn simulate_out_warns_before_a_large_file_with_the_size_it_writes() {
    let d = tempfile::tempdir().unwrap();
    let announced = |e: &str| -> f64 {
        let s = e.split("will be about ").nth(1).expect(e);
        s.split(" MB").next().unwrap().parse().unwrap()
    };
    for (scenario, dt) in [("eccentric", "1.2e-5"), ("travel", "3.5e-5")] {
        let path = d.path().join(format!("{scenario}.csv"));
        let mut args = vec!["simulate", "--scenario", scenario, "--set"];
        let set = format!("sim.dt={dt}");
        args.push(&set);
        if scenario != "travel" {
            args.extend(["--set", "sim.duration=10"]);
        }
        args.extend(["--out", path.to_str().unwrap()]);
        let o = elevib(&args);
        ok(&o);
        let e = stderr(&o);
        assert!(
            e.contains("warning: --out") && e.contains("sim.output_every="),
            "{e}"
        );
        let written = std::fs::metadata(&path).unwrap().len() as f64 / 1e6;
        let said = announced(&e);
        assert!(written > 100.0, "{scenario}: {written} MB");
        assert!(
            (said / written - 1.0).abs() < 0.15,
            "{scenario}: said {said} MB, wrote {written} MB"
        );
        std::fs::remove_file(&path).unwrap();
        // Every 20th step: no warning.
        let o = elevib(&[&args[..], &["--set", "sim.output_every=20"]].concat());
        ok(&o);
        assert!(!stderr(&o).contains("warning: --out"), "{}", stderr(&o));
    }
}

/// A sweep file given to `--config` is named as one (not a parameter `axis` misspelt), and
/// `simulate` echoes the overrides it ran with.
#[test]
fn a_sweep_file_as_config_is_named_and_overrides_are_echoed() {
    let sweep = concat!(env!("CARGO_MANIFEST_DIR"), "/sweeps/design-space.toml");
    rejects(
        &["simulate", "--config", sweep],
        &["is a sweep file", "`axis`", "elevib sweep"],
    );
    let o = elevib(&["simulate", "--set", "car.load=0.5", "--scenario", "rail"]);
    ok(&o);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.starts_with(
            "overrides of the paper preset:\n  --set car.load=0.5\n  --scenario rail\n"
        ),
        "{text}"
    );
    let o = elevib(&["simulate", "--scenario", "rail", "--json"]);
    ok(&o);
    assert!(
        stderr(&o).contains("overrides of the paper preset:"),
        "{}",
        stderr(&o)
    );
}

/// Extreme values of single keys, on `simulate --set` and in a sweep file: each is
/// refused with exit 2 (never a panic, never a NaN with exit 0) by a message that names
/// the key behind it.
#[test]
fn extreme_values_are_refused_naming_their_key() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = write(
        dir.path(),
        "wide.toml",
        "name = \"wide\"\nscenario = \"eccentric\"\n[design]\nmethod = \"lhs\"\ncount = 4\n\
         [[axis]]\nkey = \"car.load\"\ndist = \"lognormal\"\nmedian = 0.5\nsigma = 1e300\n",
    );
    let cases: &[(&[&str], &str)] = &[
        (
            &["simulate", "--set", "hoist_rope.diameter=4.9e-324"],
            "hoist_rope.diameter",
        ),
        (
            &["simulate", "--set", "sheave.radius=1.797e308"],
            "sheave.radius",
        ),
        (
            &["simulate", "--set", "hoistway.segments=0"],
            "hoistway.segments",
        ),
        (&["simulate", "--set", "sim.dt=1e-12"], "sim.dt"),
        (&["simulate", "--set", "sim.duration=1e9"], "sim.duration"),
        (
            &["simulate", "--set", "car.cabin_mass=-5"],
            "car.cabin_mass",
        ),
        (
            &["simulate", "--set", "counterweight.mass=-1"],
            "counterweight.mass",
        ),
        (&["simulate", "--set", "machine.mass=1e308"], "machine.mass"),
        // A trip's band step out of range: refused at once, not squared for ever.
        (
            &[
                "simulate",
                "--scenario",
                "travel",
                "--set",
                "machine.mass=5e-324",
            ],
            "machine.mass",
        ),
        (
            &["simulate", "--set", "hoist_rope.density=1e-300"],
            "hoist_rope.density",
        ),
        (
            &[
                "simulate",
                "--scenario",
                "travel",
                "--set",
                "car.hitch_k=1e-12",
            ],
            "car.hitch_k",
        ),
        (
            &[
                "simulate",
                "--scenario",
                "travel",
                "--set",
                "counterweight.mass=1e308",
            ],
            "counterweight.mass",
        ),
        (
            &[
                "simulate",
                "--scenario",
                "travel",
                "--set",
                "car.floor_c=1e308",
            ],
            "car.floor_c",
        ),
        (
            &[
                "simulate",
                "--scenario",
                "travel",
                "--set",
                "sheave.radius=1e-12",
            ],
            "sheave.radius",
        ),
        (&["sweep", &sweep, "--dry-run"], "car.load"),
    ];
    for (args, key) in cases {
        let o = elevib(args);
        assert_ne!(
            o.status.code(),
            Some(101),
            "{args:?} panicked: {}",
            stderr(&o)
        );
        err_with(&o, &[key]);
    }
}
