//! The sweeper end to end through the executable: results files, determinism across
//! thread counts, resume, shards + merge, per-variant errors and bad sweep files.

use std::path::Path;

use crate::common::fake::Fake;
use crate::common::{elevib, err_with, ok, positions_sweep, read, write, SMALL};

#[test]
fn results_files_have_the_documented_shape() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), "s.toml", SMALL);
    let out = d.path().join("r");
    ok(&elevib(&[
        "sweep",
        &f,
        "--out",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
    ]));
    let csv = read(&out.join("variants.csv"));
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(
        header.starts_with("id,car.load,run.speed,scenario,acc_peak,acc_pp,acc_rms,acc_wk_max_pp")
    );
    assert!(header.ends_with(
        "safety_factor_min,safety_factor_code,safety_factor_required,rope_code_ok,fatigue_damage,\
         fatigue_life_events,fatigue_damage_rate,fatigue_life_hours,dt,steps,error,check"
    ));
    // No trip in the sweep: no ride_* columns (they would be empty in every row), and
    // columns.json lists exactly the header's columns.
    assert!(!header.contains("ride_"), "{header}");
    let cols: serde_json::Value = serde_json::from_str(&read(&out.join("columns.json"))).unwrap();
    let names: Vec<&str> = cols["columns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert_eq!(names.join(","), header);
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 12);
    for (i, r) in rows.iter().enumerate() {
        assert!(r.starts_with(&format!("{i},")), "ids in order: {r}");
        let (rest, check) = r.rsplit_once(',').unwrap();
        assert!(rest.ends_with(','), "no error: {r}");
        assert_eq!(check.len(), 16, "{r}");
        assert!(check.bytes().all(|b| b.is_ascii_hexdigit()), "{r}");
    }
    // Grid order: scenario fastest, then the last axis.
    assert!(rows[0].starts_with("0,0,2,eccentric,") && rows[1].starts_with("1,0,2,braking,"));
    assert!(rows[2].starts_with("2,0,6,eccentric,"));
    let s: serde_json::Value = serde_json::from_str(&read(&out.join("summary.json"))).unwrap();
    assert_eq!(s["variants"], 12);
    assert_eq!(s["failed"], 0);
    assert!(s["run"]["variants_per_s"].as_f64().unwrap() > 0.0);
    let env = &s["metrics"]["stress_max_mpa"];
    assert!(env["max"].as_f64() >= env["min"].as_f64());
    let along = s["axes"]["car.load"]["eccentric"].as_array().unwrap();
    assert_eq!(along.len(), 3);
    // Full load adds ~87 MPa of static stress at the top of the car-side hoist rope.
    let maxes: Vec<f64> = along
        .iter()
        .map(|p| p["metrics"]["stress_max_mpa"]["max"].as_f64().unwrap())
        .collect();
    assert!(maxes[2] > maxes[0] + 30.0, "{maxes:?}");
    for i in 0..2 {
        let slope = along[i]["slope_of_max"]["stress_max_mpa"].as_f64().unwrap();
        assert!((slope - (maxes[i + 1] - maxes[i]) / 0.5).abs() < 1e-9 * slope.abs().max(1.0));
    }
    let m: serde_json::Value = serde_json::from_str(&read(&out.join("manifest.json"))).unwrap();
    assert_eq!(m["complete"], true);
    assert_eq!(m["sweep_sha256"].as_str().unwrap().len(), 64);
    assert_eq!(m["dt"], "0.001");
    // `elevib plot` draws each scenario's envelopes from the real variants.csv.
    ok(&elevib(&["plot", out.to_str().unwrap()]));
    for sc in ["eccentric", "braking"] {
        let svg = out
            .join("plots")
            .join(format!("stress_max_mpa_vs_car_load_{sc}.svg"));
        assert!(read(&svg).contains("<svg"), "{}", svg.display());
    }
    // An existing folder is not overwritten without --force.
    err_with(
        &elevib(&["sweep", &f, "--out", out.to_str().unwrap()]),
        &["already exists", "--force"],
    );
    ok(&elevib(&[
        "sweep",
        &f,
        "--out",
        out.to_str().unwrap(),
        "--force",
        "--quiet",
    ]));
}

#[test]
fn same_file_same_bytes_with_one_or_two_threads() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), "s.toml", SMALL);
    let (a, b) = (d.path().join("a"), d.path().join("b"));
    ok(&elevib(&[
        "sweep",
        &f,
        "--out",
        a.to_str().unwrap(),
        "--threads",
        "1",
        "--backend",
        "cpu",
    ]));
    ok(&elevib(&[
        "sweep",
        &f,
        "--out",
        b.to_str().unwrap(),
        "--threads",
        "2",
        "--backend",
        "cpu",
    ]));
    assert_eq!(read(&a.join("variants.csv")), read(&b.join("variants.csv")));
}

/// Stops a library run after `after` batches, as an interrupt would.
struct StopAfter {
    after: usize,
    seen: usize,
}

impl elevib::sweep::Reporter for StopAfter {
    fn progress(&mut self, _p: &elevib::sweep::Progress) -> std::ops::ControlFlow<()> {
        self.seen += 1;
        if self.seen >= self.after {
            std::ops::ControlFlow::Break(())
        } else {
            std::ops::ControlFlow::Continue(())
        }
    }
}

#[test]
fn resume_continues_an_interrupted_sweep() {
    use elevib::sweep::{run_with, Engine};
    let d = tempfile::tempdir().unwrap();
    // 300 variants: several batches whatever the thread count.
    let text = SMALL
        .replace("steps = 3", "steps = 75")
        .replace("\"sim.duration\" = 1.5", "\"sim.duration\" = 0.3")
        .replace("\"sim.settle\" = 0.5", "\"sim.settle\" = 0.1");
    let f = write(d.path(), "s.toml", &text);
    let full = d.path().join("full");
    ok(&elevib(&[
        "sweep",
        &f,
        "--out",
        full.to_str().unwrap(),
        "--quiet",
    ]));
    let csv = read(&full.join("variants.csv"));
    let spec = elevib::sweep::spec::SweepSpec::load(Path::new(&f)).unwrap();
    let part = d.path().join("part");
    let mut stop = StopAfter { after: 1, seen: 0 };
    let e = run_with(
        &spec,
        &quiet_opts(&part),
        Some((Engine::Cpu, "cpu".into())),
        &mut stop,
    )
    .unwrap_err();
    assert!(e.to_string().contains("--resume"), "{e}");
    assert!(part.join("variants.partial").exists());
    assert!(!part.join("variants.csv").exists());
    let o = elevib(&["sweep", &f, "--out", part.to_str().unwrap(), "--resume"]);
    ok(&o);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("already done"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(read(&part.join("variants.csv")), csv);
    assert!(!part.join("variants.partial").exists());
    // Resuming a complete folder verifies it and changes nothing.
    let o = elevib(&["sweep", &f, "--out", part.to_str().unwrap(), "--resume"]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("already complete"));
    assert_eq!(read(&part.join("variants.csv")), csv);
}

#[test]
fn shards_merge_into_the_full_sweep() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), "s.toml", SMALL);
    let full = d.path().join("full");
    ok(&elevib(&["sweep", &f, "--out", full.to_str().unwrap()]));
    let mut shards = Vec::new();
    for k in 1..=3 {
        let o = d.path().join(format!("s{k}"));
        ok(&elevib(&[
            "sweep",
            &f,
            "--out",
            o.to_str().unwrap(),
            "--shard",
            &format!("{k}/3"),
        ]));
        let n = read(&o.join("variants.csv")).lines().count() - 1;
        assert_eq!(n, 4);
        shards.push(o.to_str().unwrap().to_string());
    }
    let merged = d.path().join("merged");
    let mut args = vec!["merge"];
    args.extend(shards.iter().map(String::as_str));
    args.extend(["--out", merged.to_str().unwrap()]);
    let o = elevib(&args);
    ok(&o);
    assert_eq!(
        read(&merged.join("variants.csv")),
        read(&full.join("variants.csv"))
    );
    // The merged summary judges the rows as the whole sweep's does, and says so.
    let decisions = |dir: &std::path::Path| {
        let s: serde_json::Value = serde_json::from_str(&read(&dir.join("summary.json"))).unwrap();
        s["decisions"].clone()
    };
    assert!(
        decisions(&merged)["limits"].is_array(),
        "{}",
        decisions(&merged)
    );
    assert_eq!(decisions(&merged), decisions(&full));
    assert!(String::from_utf8_lossy(&o.stdout).contains("pass"));
    // --limit on merge adds a limit as on sweep.
    let limited = d.path().join("limited");
    let mut args = vec!["merge"];
    args.extend(shards.iter().map(String::as_str));
    args.extend([
        "--out",
        limited.to_str().unwrap(),
        "--limit",
        "acc_peak<=0.1",
    ]);
    ok(&elevib(&args));
    let limits = decisions(&limited)["limits"].to_string();
    assert!(limits.contains("acc_peak"), "{limits}");

    // A gap: two of three shards.
    let gap = d.path().join("gap");
    err_with(
        &elevib(&[
            "merge",
            &shards[0],
            &shards[1],
            "--out",
            gap.to_str().unwrap(),
        ]),
        &["cover 8 of 12", "missing"],
    );
    // A duplicate.
    err_with(
        &elevib(&[
            "merge",
            &shards[0],
            &shards[0],
            &shards[1],
            &shards[2],
            "--out",
            gap.to_str().unwrap(),
        ]),
        &["more than one shard"],
    );
    // Another sweep file.
    let g = write(
        d.path(),
        "other.toml",
        &SMALL.replace("steps = 3", "steps = 2"),
    );
    let other = d.path().join("other");
    ok(&elevib(&[
        "sweep",
        &g,
        "--out",
        other.to_str().unwrap(),
        "--shard",
        "1/3",
    ]));
    err_with(
        &elevib(&[
            "merge",
            other.to_str().unwrap(),
            &shards[1],
            &shards[2],
            "--out",
            gap.to_str().unwrap(),
        ]),
        &["another sweep file"],
    );
}

#[test]
fn an_invalid_variant_is_reported_and_the_sweep_goes_on() {
    let d = tempfile::tempdir().unwrap();
    let f = write(
        d.path(),
        "s.toml",
        &positions_sweep("bad-variants", "30.0, 80.0"),
    );
    let out = d.path().join("r");
    ok(&elevib(&["sweep", &f, "--out", out.to_str().unwrap()]));
    let csv = read(&out.join("variants.csv"));
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    // The error column is the one before the check.
    let error = |r: &str| {
        r.rsplit_once(',')
            .unwrap()
            .0
            .rsplit_once(',')
            .unwrap()
            .1
            .to_string()
    };
    assert_eq!(error(rows[0]), "");
    let e = csv.lines().nth(2).unwrap();
    assert!(
        e.contains("hoistway.position") && e.contains("travel"),
        "{e}"
    );
    let s: serde_json::Value = serde_json::from_str(&read(&out.join("summary.json"))).unwrap();
    assert_eq!(s["failed"], 1);
}

#[test]
fn lhs_and_sobol_designs_and_dry_run() {
    let d = tempfile::tempdir().unwrap();
    let f = write(
        d.path(),
        "l.toml",
        r#"
name = "lhs"
scenario = "eccentric"
[design]
method = "lhs"
count = 50
seed = 7
[[axis]]
key = "car.load"
min = 0.0
max = 1.0
[[axis]]
key = "hoistway.position"
min = 10.0
max = 90.0
"#,
    );
    let o = elevib(&["sweep", &f, "--dry-run"]);
    ok(&o);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("50 variants"), "{text}");
    assert!(!text.contains("shard"), "no shard, no shard count: {text}");
    assert!(
        text.contains("dedupe: 50 computed, 0 rows copied"),
        "{text}"
    );
    assert_eq!(
        text.lines()
            .filter(|l| l.trim_start().starts_with(|c: char| c.is_ascii_digit()))
            .count(),
        10
    );
    let s = write(
        d.path(),
        "s.toml",
        &std::fs::read_to_string(&f).unwrap().replace("lhs", "sobol"),
    );
    ok(&elevib(&["sweep", &s, "--dry-run"]));
}

#[test]
fn bad_sweep_files_are_refused_with_exit_2() {
    let d = tempfile::tempdir().unwrap();
    let bad = |name: &str, text: &str, needles: &[&str]| {
        let f = write(d.path(), name, text);
        err_with(&elevib(&["sweep", &f, "--dry-run"]), needles);
    };
    let axis = "[[axis]]\nkey = \"car.load\"\nmin = 0.0\nmax = 1.0\nsteps = 3\n";
    bad(
        "toml.toml",
        "name = \"x\"\nscenario = \n",
        &["toml.toml", "line 2", "column"],
    );
    bad(
        "key.toml",
        &format!("scenario = \"eccentric\"\n[set]\n\"car.lod\" = 1\n{axis}"),
        &["car.lod", "car.load"],
    );
    bad(
        "axiskey.toml",
        "scenario = \"eccentric\"\n[[axis]]\nkey = \"car.lod\"\nvalues = [0]\n",
        &["car.lod", "car.load"],
    );
    bad(
        "top.toml",
        &format!("scenario = \"eccentric\"\nsenarios = []\n{axis}"),
        &["senarios", "scenarios"],
    );
    bad(
        "inv.toml",
        "scenario = \"eccentric\"\n[[axis]]\nkey = \"car.load\"\nmin = 1.0\nmax = 0.0\nsteps = 3\n",
        &["car.load", "inverted"],
    );
    bad(
        "empty.toml",
        "scenario = \"eccentric\"\n[[axis]]\nkey = \"car.load\"\nvalues = []\n",
        &["car.load", "empty"],
    );
    bad(
        "count.toml",
        &format!("scenario = \"eccentric\"\n[design]\nmethod = \"lhs\"\n{axis}"),
        &["lhs", "count"],
    );
    bad(
        "scen.toml",
        &format!("scenario = \"quake\"\n{axis}"),
        &["quake", "eccentric"],
    );
    bad("noscen.toml", axis, &["no scenario"]);
    let huge = "scenario = \"eccentric\"\n[[axis]]\nkey = \"car.load\"\nmin = 0.0\nmax = 1.0\nsteps = 20000\n[[axis]]\nkey = \"run.speed\"\nmin = 1.0\nmax = 7.0\nsteps = 20000\n";
    let f = write(d.path(), "huge.toml", huge);
    err_with(
        &elevib(&["sweep", &f, "--out", d.path().join("h").to_str().unwrap()]),
        &["400000000", "--yes"],
    );
    let s = write(d.path(), "ok.toml", SMALL);
    err_with(
        &elevib(&["sweep", &s, "--shard", "3/2", "--dry-run"]),
        &["3/2", "1 <= K <= N"],
    );
    err_with(
        &elevib(&["sweep", &s, "--shard", "x", "--dry-run"]),
        &["--shard"],
    );
    err_with(
        &elevib(&["sweep", &s, "--backend", "tpu", "--dry-run"]),
        &["tpu", "auto, gpu or cpu"],
    );
}

/// Library-level sweep options: CPU, no progress, a fresh folder.
fn quiet_opts(out: &Path) -> elevib::sweep::SweepOptions {
    elevib::sweep::SweepOptions::new(out)
}

#[test]
fn a_gpu_failing_mid_sweep_keeps_finished_variants_and_finishes_on_the_cpu() {
    use elevib::sweep::{run_on, Engine, Silent};
    let d = tempfile::tempdir().unwrap();
    // 300 short variants: several batches whatever the thread count.
    let text = SMALL
        .replace("steps = 3", "steps = 75")
        .replace("\"sim.duration\" = 1.5", "\"sim.duration\" = 0.3")
        .replace("\"sim.settle\" = 0.5", "\"sim.settle\" = 0.1");
    let spec = elevib::sweep::spec::SweepSpec::parse(&text, Path::new("fallback.toml"), "h".into())
        .unwrap();
    assert_eq!(spec.len(), 300);
    let (a, b) = (d.path().join("cpu"), d.path().join("gpu"));
    run_on(
        &spec,
        &quiet_opts(&a),
        Engine::Cpu,
        "cpu".into(),
        &mut Silent,
    )
    .unwrap();
    // Succeeds on its first batch, then fails like a lost device.
    let fake = Box::new(Fake {
        fail_from_call: Some(2),
        ..Fake::default()
    });
    let s = run_on(
        &spec,
        &quiet_opts(&b),
        Engine::Accelerated(fake),
        "gpu".into(),
        &mut Silent,
    )
    .unwrap();
    assert!(s.run.backend.contains("fallback"), "{}", s.run.backend);
    assert_eq!(s.variants, 300);
    assert_eq!(s.failed, 0);
    assert_eq!(read(&a.join("variants.csv")), read(&b.join("variants.csv")));
}

#[test]
fn variants_an_accelerator_refuses_run_on_the_cpu_in_place() {
    use elevib::sweep::{run_on, Engine, Silent};
    let d = tempfile::tempdir().unwrap();
    let spec =
        elevib::sweep::spec::SweepSpec::parse(SMALL, Path::new("picky.toml"), "h".into()).unwrap();
    let (a, b) = (d.path().join("cpu"), d.path().join("mixed"));
    run_on(
        &spec,
        &quiet_opts(&a),
        Engine::Cpu,
        "cpu".into(),
        &mut Silent,
    )
    .unwrap();
    // Takes only light-load variants, like a GPU with a mode limit.
    let picky = Fake {
        load_below: Some(0.6),
        ..Fake::default()
    };
    let taken = picky.taken.clone();
    let picky = Box::new(picky);
    let s = run_on(
        &spec,
        &quiet_opts(&b),
        Engine::Accelerated(picky),
        "gpu".into(),
        &mut Silent,
    )
    .unwrap();
    assert_eq!(
        s.run.backend, "gpu",
        "no fallback: refusals are not failures"
    );
    // Loads 0 and 0.5 (8 of the 12 variants) are the accelerator's, load 1 the CPU's;
    // braking does not read run.speed, so 2 of the 8 are copies, not integrations.
    assert_eq!(taken.get(), 6);
    assert_eq!(read(&a.join("variants.csv")), read(&b.join("variants.csv")));
}

#[test]
fn accelerator_results_with_a_non_finite_metric_are_computed_again_on_the_cpu() {
    use elevib::sweep::{run_on, Engine, Silent};
    let d = tempfile::tempdir().unwrap();
    let spec =
        elevib::sweep::spec::SweepSpec::parse(SMALL, Path::new("nan.toml"), "h".into()).unwrap();
    let (a, b) = (d.path().join("cpu"), d.path().join("nan"));
    run_on(
        &spec,
        &quiet_opts(&a),
        Engine::Cpu,
        "cpu".into(),
        &mut Silent,
    )
    .unwrap();
    let s = run_on(
        &spec,
        &quiet_opts(&b),
        // The CPU's metrics but an unknown A95 for every braking variant, as the GPU
        // returns when a run has more half-cycles than its top-k buffer holds.
        Engine::Accelerated(Box::new(Fake {
            nan_a95_on_braking: true,
            ..Fake::default()
        })),
        "gpu".into(),
        &mut Silent,
    )
    .unwrap();
    assert_eq!(s.failed, 0);
    assert_eq!(read(&a.join("variants.csv")), read(&b.join("variants.csv")));
}

/// Short trips (12 m at 2 m/s, with a constant-speed phase) and fixed-position eccentric
/// runs side by side: 3 loads x 2.
const TRIPS: &str = r#"
name = "trips"
scenarios = ["travel", "eccentric"]
[set]
"run.end_height" = 12.0
"run.speed" = 2.0
"sim.duration" = 1.0
"sim.settle" = 0.5
[[axis]]
key = "car.load"
values = [0.0, 0.5, 1.0]
"#;

#[test]
fn a_travel_sweep_runs_its_trips_on_the_cpu_and_fills_the_ride_columns() {
    use elevib::metrics::Metrics;
    use elevib::sweep::{run_on, Engine, Silent};
    let d = tempfile::tempdir().unwrap();
    let spec =
        elevib::sweep::spec::SweepSpec::parse(TRIPS, Path::new("trips.toml"), "h".into()).unwrap();
    assert_eq!(spec.len(), 6);
    let fake = Fake::default();
    let taken = fake.taken.clone();
    let engine = Engine::Accelerated(Box::new(fake));
    let out = d.path().join("r");
    let s = run_on(&spec, &quiet_opts(&out), engine, "gpu".into(), &mut Silent).unwrap();
    assert_eq!((s.variants, s.failed), (6, 0));
    // Only the three eccentric runs reached the (GPU stand-in) engine.
    assert_eq!(taken.get(), 3);
    // A trip in the sweep: the header carries the ride columns, the last metrics.
    let csv = std::fs::read_to_string(out.join("variants.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.ends_with("ride_trip_wk_max_pp,ride_trip_wk_a95_pp,error,check"),
        "{header}"
    );
    let rows = elevib::sweep::results::read_rows(&out).unwrap();
    let ride: Vec<usize> = Metrics::names()
        .enumerate()
        .filter(|(_, n)| Metrics::is_ride_column(n))
        .map(|(i, _)| i)
        .collect();
    assert_eq!(ride.len(), 9);
    for row in &rows {
        let (values, sc) = spec.point(row.id).unwrap();
        if sc == elevib::excitation::Scenario::Travel {
            // The row holds the trip's own metrics, ride report included.
            let p = spec.params(&values, sc).unwrap();
            let trip = elevib::travel::simulate_travel(&p).unwrap();
            assert_eq!(row.metrics, trip.metrics.values().to_vec(), "id {}", row.id);
            assert!(ride.iter().all(|&i| row.metrics[i].is_some()), "{row:?}");
            let r = trip.ride().unwrap();
            assert!(r.acc_max > 0.5 && r.jerk_max > 0.5 && r.cruise_start_s < r.cruise_end_s);
        } else {
            assert!(ride.iter().all(|&i| row.metrics[i].is_none()), "{row:?}");
        }
    }
    // The ride columns get envelopes like any other metric, over the trips only.
    assert_eq!(s.metrics["ride_jerk_max"].count, 3);
    assert!(s.axes["car.load"]["travel"][0]
        .metrics
        .contains_key("ride_acc_max"));
    assert!(!s.axes["car.load"]["eccentric"][0]
        .metrics
        .contains_key("ride_acc_max"));
}

/// SMALL with more variants (eccentric and braking, 5 loads x 6 speeds; braking does not
/// read run.speed, so most braking rows are copies, some from batches still in flight).
fn pipeline_spec() -> elevib::sweep::spec::SweepSpec {
    let text = SMALL
        .replace("steps = 3", "steps = 5")
        .replace(
            "values = [2.0, 6.0]",
            "values = [2.0, 3.0, 4.0, 5.0, 6.0, 7.0]",
        )
        .replace("\"sim.duration\" = 1.5", "\"sim.duration\" = 0.3")
        .replace("\"sim.settle\" = 0.5", "\"sim.settle\" = 0.1");
    let spec =
        elevib::sweep::spec::SweepSpec::parse(&text, Path::new("pipe.toml"), "h".into()).unwrap();
    assert_eq!(spec.len(), 60);
    spec
}

#[test]
fn pipelined_rows_do_not_depend_on_the_batch_size_or_the_depth() {
    use elevib::sweep::{run_on, Engine, Silent};
    let d = tempfile::tempdir().unwrap();
    let spec = pipeline_spec();
    let cpu = d.path().join("cpu");
    run_on(
        &spec,
        &quiet_opts(&cpu),
        Engine::Cpu,
        "cpu".into(),
        &mut Silent,
    )
    .unwrap();
    let want = read(&cpu.join("variants.csv"));
    for (batch, depth) in [(1, 1), (7, 1), (7, 3), (13, 4), (100, 2)] {
        let out = d.path().join(format!("b{batch}-d{depth}"));
        let fake = Fake::pipelined(batch, depth);
        let most = fake.most_in_flight.clone();
        let s = run_on(
            &spec,
            &quiet_opts(&out),
            Engine::Accelerated(Box::new(fake)),
            "gpu".into(),
            &mut Silent,
        )
        .unwrap();
        assert_eq!(s.failed, 0);
        assert_eq!(
            read(&out.join("variants.csv")),
            want,
            "batch {batch}, depth {depth}"
        );
        // The pipeline kept as many batches in flight as the engine asked for.
        let batches = 60usize.div_ceil(batch);
        assert_eq!(
            most.get(),
            depth.min(batches),
            "batch {batch}, depth {depth}"
        );
        // Every integrated variant is counted once: on the accelerator, or rerun on the
        // CPU after a reversal-stack overflow (the load-1 ones).
        let c = s.run.accelerator.expect("accelerator counts");
        assert!(c.cpu_fatigue_stack > 0 && c.accelerated > 0, "{c:?}");
        assert_eq!(c.on_cpu(), c.cpu_fatigue_stack, "{c:?}");
        assert_eq!(c.accelerated + c.on_cpu(), s.computed, "{c:?}");
        let json: serde_json::Value =
            serde_json::from_str(&read(&out.join("summary.json"))).unwrap();
        assert_eq!(
            json["run"]["accelerator"]["cpu_fatigue_stack"],
            c.cpu_fatigue_stack
        );
    }
}

#[test]
fn a_device_lost_mid_pipeline_loses_no_finished_variant_and_the_rest_runs_on_the_cpu() {
    use elevib::sweep::{run_on, Engine, Silent};
    let d = tempfile::tempdir().unwrap();
    let spec = pipeline_spec();
    let cpu = d.path().join("cpu");
    run_on(
        &spec,
        &quiet_opts(&cpu),
        Engine::Cpu,
        "cpu".into(),
        &mut Silent,
    )
    .unwrap();
    let out = d.path().join("lost");
    // Batches of 7, 3 in flight; the third collect fails with batches 4 and 5 submitted.
    let fake = Fake {
        fail_from_call: Some(3),
        ..Fake::pipelined(7, 3)
    };
    let s = run_on(
        &spec,
        &quiet_opts(&out),
        Engine::Accelerated(Box::new(fake)),
        "gpu".into(),
        &mut Silent,
    )
    .unwrap();
    assert!(s.run.backend.contains("fallback"), "{}", s.run.backend);
    assert_eq!((s.variants, s.failed), (60, 0));
    assert_eq!(
        read(&out.join("variants.csv")),
        read(&cpu.join("variants.csv"))
    );
    let c = s.run.accelerator.expect("accelerator counts");
    // The two batches collected before the loss count as the accelerator's; the lost one
    // and those in flight ran on the CPU.
    assert!(c.accelerated > 0 && c.cpu_after_failure > 0, "{c:?}");
    assert_eq!(c.accelerated + c.on_cpu(), s.computed, "{c:?}");
}
