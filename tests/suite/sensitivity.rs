//! Sensitivity designs end to end through the executable: a saltelli / morris sweep runs
//! its analysis at the end, is byte-identical on 1 and 2 threads, resumes and shards like
//! any sweep; `elevib sensitivity` and `elevib plot` on its folder; bad input exits 2.

use std::path::Path;
use std::process::{Command, Output};

use crate::common::{elevib, err_with, ok, read, stderr, write};

/// 4 base points x (2 + 2) rows x 2 scenarios = 32 short variants.
const SALTELLI: &str = r#"
name = "salt"
scenarios = ["eccentric", "braking"]
[set]
"sim.duration" = 1.2
"sim.settle" = 0.4
"sim.dt" = 0.001
[design]
method = "saltelli"
count = 4
seed = 3
[sensitivity]
metrics = ["stress_max_mpa", "acc_pp"]
bootstrap = 100
[[axis]]
key = "car.load"
min = 0.0
max = 1.0
[[axis]]
key = "run.speed"
dist = "triangular"
min = 2.0
mode = 5.0
max = 6.0
"#;

/// 3 trajectories x 3 points = 9 variants.
const MORRIS: &str = r#"
name = "mor"
scenario = "eccentric"
[set]
"sim.duration" = 1.2
"sim.settle" = 0.4
"sim.dt" = 0.001
[design]
method = "morris"
trajectories = 3
levels = 4
optimise = 8
seed = 1
[sensitivity]
metrics = ["acc_pp"]
[[axis]]
key = "car.load"
min = 0.0
max = 1.0
[[axis]]
key = "excitation.eccentric.eccentricity"
min = 0.001
max = 0.004
"#;

fn sweep(file: &str, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "sweep",
        file,
        "--out",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
        "--quiet",
    ];
    args.extend_from_slice(extra);
    elevib(&args)
}

#[test]
fn saltelli_sweep_analyses_itself_and_is_the_same_on_one_or_two_threads() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), "s.toml", SALTELLI);
    let (a, b) = (d.path().join("a"), d.path().join("b"));
    let oa = sweep(&f, &a, &["--threads", "1"]);
    ok(&oa);
    ok(&sweep(&f, &b, &["--threads", "2"]));
    assert_eq!(read(&a.join("variants.csv")), read(&b.join("variants.csv")));
    // The analysis ran at the end, deterministically (seeded bootstrap).
    assert_eq!(
        read(&a.join("sensitivity.md")),
        read(&b.join("sensitivity.md"))
    );
    let out = String::from_utf8_lossy(&oa.stdout);
    assert!(out.contains("sum of S1"), "{out}");
    let csv = read(&a.join("variants.csv"));
    assert_eq!(csv.lines().count(), 1 + 32);
    // SALib's row order: per base point A, AB_1, AB_2, B (scenario fastest): AB_1 shares
    // A's speed, AB_2 shares A's load, B shares AB_1's load and AB_2's speed.
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let (a0, ab1, ab2, b0) = (&rows[0], &rows[2], &rows[4], &rows[6]);
    assert_eq!(a0[2], ab1[2]);
    assert_eq!(a0[1], ab2[1]);
    assert_eq!(b0[1], ab1[1]);
    assert_eq!(b0[2], ab2[2]);
    assert_ne!(a0[1], b0[1]);
    let json: serde_json::Value = serde_json::from_str(&read(&a.join("sensitivity.json"))).unwrap();
    assert_eq!(json["design"]["method"], "saltelli");
    assert_eq!(json["results"].as_array().unwrap().len(), 4);
    assert!(a
        .join("plots/sensitivity_stress_max_mpa_braking.svg")
        .exists());
    // The sweep's own page shows its analysis.
    let page = read(&a.join("index.html"));
    assert!(
        page.contains("<h2 id=\"sensitivity\">"),
        "no sensitivity section"
    );
    assert!(page.contains("plots/sensitivity_stress_max_mpa_braking.svg"));
    // `elevib sensitivity` on the folder writes into DIR/sensitivity/ and leaves the
    // report the sweep wrote (a committed one, say) byte for byte as it was.
    let own: Vec<(std::path::PathBuf, Vec<u8>)> = [
        "sensitivity.md",
        "sensitivity.json",
        "plots/sensitivity_stress_max_mpa_braking.svg",
    ]
    .iter()
    .map(|f| (a.join(f), std::fs::read(a.join(f)).unwrap()))
    .collect();
    ok(&elevib(&[
        "sensitivity",
        a.to_str().unwrap(),
        "--bootstrap",
        "20",
    ]));
    for (path, bytes) in &own {
        assert_eq!(&std::fs::read(path).unwrap(), bytes, "{}", path.display());
    }
    assert!(a.join("sensitivity/sensitivity.md").exists());
    // --no-analysis skips it.
    let c = d.path().join("c");
    ok(&sweep(&f, &c, &["--no-analysis"]));
    assert!(!c.join("sensitivity.json").exists());
    // elevib sensitivity on the folder, with flags over the file's settings.
    let o = elevib(&[
        "sensitivity",
        c.to_str().unwrap(),
        "--metric",
        "safety_factor_min",
        "--scenario",
        "braking",
        "--bootstrap",
        "50",
    ]);
    ok(&o);
    let md = read(&c.join("sensitivity/sensitivity.md"));
    assert!(
        md.contains("`safety_factor_min`") && md.contains("braking"),
        "{md}"
    );
    assert!(!md.contains("eccentric scenario"), "{md}");
    // The page of the folder, written before any analysis, now shows this one.
    let page = read(&c.join("index.html"));
    assert!(
        page.contains("<h2 id=\"sensitivity\">"),
        "no sensitivity section"
    );
    assert!(page.contains("plots/sensitivity_safety_factor_min.svg"));
    assert!(page.contains("href=\"sensitivity/sensitivity.md\""));
    // elevib plot draws the tornado too.
    std::fs::remove_dir_all(c.join("plots")).unwrap();
    let o = elevib(&["plot", c.to_str().unwrap()]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("sensitivity_safety_factor_min.svg"));
}

#[test]
fn morris_sweep_resumes_and_shards_like_any_sweep() {
    let d = tempfile::tempdir().unwrap();
    for (name, text) in [("m.toml", MORRIS), ("s.toml", SALTELLI)] {
        let f = write(d.path(), name, text);
        let full = d.path().join(format!("full-{name}"));
        ok(&sweep(&f, &full, &[]));
        let csv = read(&full.join("variants.csv"));
        // Resume: the first run is killed (an injected crash at its 3rd durability point,
        // after some rows reached the journal); --resume finishes it.
        let part = d.path().join(format!("part-{name}"));
        let killed = Command::new(env!("CARGO_BIN_EXE_elevib"))
            .args(["sweep", &f, "--out", part.to_str().unwrap(), "--quiet"])
            .args(["--threads", "1"])
            .env(elevib::io::failpoint::VAR, "3")
            .output()
            .expect("run elevib");
        assert_eq!(
            killed.status.code(),
            Some(elevib::io::failpoint::EXIT_CODE),
            "{name}: the injected crash"
        );
        assert!(!part.join("variants.csv").exists(), "{name}: killed early");
        ok(&sweep(&f, &part, &["--resume"]));
        assert_eq!(read(&part.join("variants.csv")), csv, "{name}: resume");
        assert_eq!(
            read(&part.join("sensitivity.md")),
            read(&full.join("sensitivity.md")),
            "{name}: analysis after resume"
        );
        // Shards: each refuses to be analysed alone; merged, the same analysis.
        let mut shards = Vec::new();
        for k in 1..=2 {
            let o = d.path().join(format!("{name}-shard{k}"));
            let r = sweep(&f, &o, &["--shard", &format!("{k}/2")]);
            ok(&r);
            assert!(String::from_utf8_lossy(&r.stderr).contains("merge the shards"));
            assert!(!o.join("sensitivity.json").exists());
            shards.push(o);
        }
        err_with(
            &elevib(&["sensitivity", shards[0].to_str().unwrap()]),
            &["shard", "merge"],
        );
        let merged = d.path().join(format!("{name}-merged"));
        let mut args = vec!["merge"];
        args.extend(shards.iter().map(|s| s.to_str().unwrap()));
        args.extend(["--out", merged.to_str().unwrap()]);
        ok(&elevib(&args));
        assert_eq!(read(&merged.join("variants.csv")), csv);
        ok(&elevib(&["sensitivity", merged.to_str().unwrap()]));
        assert_eq!(
            read(&merged.join("sensitivity/sensitivity.md")),
            read(&full.join("sensitivity.md")),
            "{name}: merged analysis"
        );
    }
}

#[test]
fn a_failed_variant_excludes_its_base_point_and_is_reported() {
    let d = tempfile::tempdir().unwrap();
    // hoistway.position beyond the travel (100 m) is refused by the model: those variants
    // fail (positions 50..150: about half the design).
    let text = SALTELLI
        .replace("scenarios = [\"eccentric\", \"braking\"]", "scenario = \"eccentric\"")
        .replace(
            "[[axis]]\nkey = \"car.load\"",
            "[[axis]]\nkey = \"hoistway.position\"\nmin = 50.0\nmax = 150.0\n[[axis]]\nkey = \"car.load\"",
        );
    let f = write(d.path(), "f.toml", &text);
    let out = d.path().join("r");
    let o = sweep(&f, &out, &[]);
    ok(&o);
    let csv = read(&out.join("variants.csv"));
    let mut rdr = csv::Reader::from_reader(csv.as_bytes());
    let error = rdr
        .headers()
        .unwrap()
        .iter()
        .position(|h| h == "error")
        .unwrap();
    let failed = rdr
        .records()
        .filter(|r| !r.as_ref().unwrap()[error].is_empty())
        .count();
    assert!(
        failed > 0,
        "the design should hit positions > travel: {csv}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&read(&out.join("sensitivity.json"))).unwrap();
    assert_eq!(json["failed_rows"], failed);
    let ex = &json["results"][0]["exclusions"];
    assert!(ex["failed"].as_u64().unwrap() > 0, "{ex}");
    assert_eq!(ex["units"], 4);
    let md = read(&out.join("sensitivity.md"));
    assert!(
        md.contains("excluded whole") && md.contains("with a failed variant"),
        "{md}"
    );
}

#[test]
fn bad_sensitivity_input_is_refused_with_exit_2() {
    let d = tempfile::tempdir().unwrap();
    let dry =
        |name: &str, text: &str| elevib(&["sweep", &write(d.path(), name, text), "--dry-run"]);
    // Not a power of two: a warning, not an error.
    let o = dry("pow.toml", &SALTELLI.replace("count = 4", "count = 5"));
    ok(&o);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("power of two") && e.contains("4 or 8"), "{e}");
    let one_axis = "name = \"one\"\nscenario = \"eccentric\"\n[design]\nmethod = \"saltelli\"\ncount = 4\n[[axis]]\nkey = \"car.load\"\nmin = 0.0\nmax = 1.0\n";
    err_with(&dry("one.toml", one_axis), &["saltelli", "at least 2"]);
    err_with(
        &dry(
            "one-m.toml",
            &one_axis.replace(
                "method = \"saltelli\"\ncount = 4",
                "method = \"morris\"\ntrajectories = 4\nlevels = 4",
            ),
        ),
        &["morris", "at least 2"],
    );
    err_with(
        &dry("lev.toml", &MORRIS.replace("levels = 4", "levels = 1")),
        &["levels = 1", "levels >= 2"],
    );
    err_with(
        &dry("cand.toml", &MORRIS.replace("optimise = 8", "optimise = 2")),
        &["optimise = 2", "trajectories = 3"],
    );
    err_with(
        &dry(
            "key.toml",
            &MORRIS.replace("levels = 4", "levels = 4\nsecond_order = true"),
        ),
        &["second_order", "saltelli"],
    );
    err_with(
        &dry(
            "metric.toml",
            &MORRIS.replace("[\"acc_pp\"]", "[\"acc_ppp\"]"),
        ),
        &["acc_ppp", "`acc_pp`"],
    );
    err_with(
        &dry(
            "unb.toml",
            &MORRIS.replace(
                "min = 0.001\nmax = 0.004",
                "dist = \"normal\"\nmean = 0.002\nsd = 0.0005",
            ),
        ),
        &["eccentricity", "bounded", "min` and `max"],
    );
    err_with(
        &dry(
            "dist.toml",
            &MORRIS.replace(
                "min = 0.001\nmax = 0.004",
                "dist = \"normal\"\nmean = 0.002\nsigma = 0.1",
            ),
        ),
        &["sigma", "normal", "mean, sd"],
    );
    // A metric that does not exist, on the command line: the nearest is suggested.
    let f = write(d.path(), "m.toml", MORRIS);
    let out = d.path().join("m");
    ok(&sweep(&f, &out, &["--no-analysis"]));
    err_with(
        &elevib(&[
            "sensitivity",
            out.to_str().unwrap(),
            "--metric",
            "stres_max_mpa",
        ]),
        &["stres_max_mpa", "`stress_max_mpa`"],
    );
    err_with(
        &elevib(&["sensitivity", out.to_str().unwrap(), "--confidence", "1.5"]),
        &["confidence", "(0, 1)"],
    );
    err_with(
        &elevib(&["sensitivity", out.to_str().unwrap(), "--scenario", "rail"]),
        &["rail", "eccentric"],
    );
    // A folder that is not a saltelli / morris sweep, and one that is no sweep at all.
    let grid = write(
        d.path(),
        "g.toml",
        "name = \"g\"\nscenario = \"eccentric\"\n[set]\n\"sim.duration\" = 1.0\n\"sim.settle\" = 0.4\n\"sim.dt\" = 0.001\n[[axis]]\nkey = \"car.load\"\nvalues = [0.0, 1.0]\n",
    );
    let gout = d.path().join("g");
    ok(&sweep(&grid, &gout, &[]));
    assert!(!gout.join("sensitivity.json").exists());
    err_with(
        &elevib(&["sensitivity", gout.to_str().unwrap()]),
        &["grid sweep", "saltelli or morris"],
    );
    err_with(
        &elevib(&["sensitivity", d.path().to_str().unwrap()]),
        &["manifest.json", "not a sweep results folder"],
    );
    // The sweep file edited after the run: the rows no longer match the design.
    let edited = d.path().join("edited.toml");
    std::fs::write(&edited, MORRIS.replace("seed = 1", "seed = 2")).unwrap();
    err_with(
        &elevib(&[
            "sensitivity",
            out.to_str().unwrap(),
            "--sweep",
            edited.to_str().unwrap(),
        ]),
        &["changed after the run"],
    );
}

#[test]
fn axis_messages_name_what_is_wrong() {
    let d = tempfile::tempdir().unwrap();
    let bad = |name: &str, text: &str, needles: &[&str]| {
        err_with(
            &elevib(&["sweep", &write(d.path(), name, text), "--dry-run"]),
            needles,
        )
    };
    // issue 15: a grid range without steps, steps on a sampled axis.
    bad(
        "nosteps.toml",
        "scenario = \"eccentric\"\n[[axis]]\nkey = \"car.load\"\nmin = 0.0\nmax = 1.0\n",
        &["car.load", "needs `steps`", "values"],
    );
    let lhs = "scenario = \"eccentric\"\n[design]\nmethod = \"lhs\"\ncount = 4\n[[axis]]\nkey = \"car.load\"\nmin = 0.0\nmax = 1.0\nsteps = 5\n";
    bad(
        "lhssteps.toml",
        lhs,
        &["car.load", "`steps` applies to grid", "lhs"],
    );
    bad(
        "griddist.toml",
        "scenario = \"eccentric\"\n[[axis]]\nkey = \"car.load\"\ndist = \"triangular\"\nmin = 0.0\nmode = 0.1\nmax = 1.0\n",
        &["car.load", "sampled designs"],
    );
    bad(
        "baddist.toml",
        &lhs.replace("steps = 5", "dist = \"weibull\""),
        &["weibull", "lognormal"],
    );
}

/// 320 LHS variants of the eccentric scenario over the load, the speed and the braking
/// torque, which the eccentric scenario does not read (a factor with no effect at all).
const LHS: &str = r#"
name = "given"
scenario = "eccentric"
[set]
"sim.duration" = 1.0
"sim.settle" = 0.3
[design]
method = "lhs"
count = 320
seed = 2
[[axis]]
key = "car.load"
min = 0.0
max = 1.0
[[axis]]
key = "run.speed"
min = 2.0
max = 6.0
[[axis]]
key = "excitation.braking.torque_max"
min = 1000.0
max = 2000.0
"#;

#[test]
fn an_lhs_sweep_is_analysed_by_the_given_data_methods_into_its_own_folder() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), "l.toml", LHS);
    let out = d.path().join("l");
    let o = sweep(&f, &out, &[]);
    ok(&o);
    // A sample is not analysed at the end of its sweep (only a sensitivity design is).
    assert!(!out.join("sensitivity.json").exists());
    let dir = out.to_str().unwrap();
    let o = elevib(&["sensitivity", dir, "--metric", "stress_max_mpa"]);
    ok(&o);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("[rbd-fast]") && text.contains("[hdmr]"),
        "{text}"
    );
    assert!(
        !out.join("sensitivity.md").exists(),
        "the sweep folder's own report is not written"
    );
    let own = out.join("sensitivity");
    let md = read(&own.join("sensitivity.md"));
    for part in [
        "### RBD-FAST",
        "### delta",
        "### PAWN",
        "### HDMR",
        "## Across the methods",
    ] {
        assert!(md.contains(part), "{part} in {md}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&read(&own.join("sensitivity.json"))).unwrap();
    let ranking = &json["summary"]["outputs"][0]["ranking"];
    // The payload drives the static stress; the torque is not read at all.
    assert_eq!(ranking[0]["factor"], "car.load", "{ranking}");
    assert_eq!(
        ranking[2]["factor"], "excitation.braking.torque_max",
        "{ranking}"
    );
    assert!(own
        .join("plots/sensitivity_stress_max_mpa_delta.svg")
        .exists());
    // Regional sensitivity against a limit, into another folder.
    let rsa = d.path().join("rsa");
    let o = elevib(&[
        "sensitivity",
        dir,
        "--method",
        "delta",
        "--limit",
        "stress_max_mpa<=400",
        "--out",
        rsa.to_str().unwrap(),
    ]);
    ok(&o);
    let json: serde_json::Value =
        serde_json::from_str(&read(&rsa.join("sensitivity.json"))).unwrap();
    let results = json["results"].as_array().unwrap();
    let r = results
        .iter()
        .find(|r| r["method"] == "rsa")
        .expect("an rsa result");
    assert_eq!(r["indices"]["split"]["text"], "stress_max_mpa <= 400 MPa");
    let terms = r["indices"]["terms"].as_array().unwrap();
    let ks = |name: &str| {
        terms.iter().find(|t| t["name"] == name).unwrap()["values"][0]["value"]
            .as_f64()
            .unwrap()
    };
    // Above 400 MPa is the fast runs' stress: the speed separates them, the torque not.
    assert!(ks("run.speed") > ks("excitation.braking.torque_max") + 0.3);
    // Bad input exits 2 saying what to do instead.
    err_with(
        &elevib(&["sensitivity", dir, "--method", "fast"]),
        &["needs the rows of a fast design", "lhs design", "rbd-fast"],
    );
    err_with(
        &elevib(&["sensitivity", dir, "--method", "rsa"]),
        &["--limit", "METRIC<=VALUE"],
    );
    err_with(
        &elevib(&["sensitivity", dir, "--limit", "stress_max<=400"]),
        &["stress_max<=400", "did you mean `stress_max_mpa`"],
    );
    err_with(
        &elevib(&["sensitivity", dir, "--limit", "stress_max_mpa<=1e9"]),
        &["move the limit"],
    );
    err_with(
        &elevib(&["sensitivity", dir, "--method", "sobel"]),
        &["sobel", "valid: sobol"],
    );
    err_with(
        &elevib(&[
            "sensitivity",
            dir,
            "--metric",
            "safety_factor_code",
            "--method",
            "delta",
        ]),
        &["safety_factor_code", "constant"],
    );
}

/// A design of `method_lines` over the load and the speed, eccentric, short runs.
fn design_sweep(name: &str, method_lines: &str) -> String {
    format!(
        "name = \"{name}\"\nscenario = \"eccentric\"\n[set]\n\"sim.duration\" = 1.0\n\"sim.settle\" = 0.3\n[design]\n{method_lines}\n[sensitivity]\nmetrics = [\"stress_max_mpa\"]\nbootstrap = 100\n[[axis]]\nkey = \"car.load\"\nmin = 0.0\nmax = 1.0\n[[axis]]\nkey = \"run.speed\"\nmin = 2.0\nmax = 6.0\n"
    )
}

#[test]
fn fast_finite_diff_and_ff_sweeps_analyse_themselves() {
    let d = tempfile::tempdir().unwrap();
    for (name, lines, method, rows) in [
        (
            "fa",
            "method = \"fast\"\nn = 65\nresamples = 2\nseed = 1",
            "fast",
            260,
        ),
        (
            "fd",
            "method = \"finite_diff\"\ncount = 16\nstep = 0.05",
            "dgsm",
            48,
        ),
        ("ff", "method = \"ff\"", "ff", 4),
    ] {
        let f = write(
            d.path(),
            &format!("{name}.toml"),
            &design_sweep(name, lines),
        );
        let out = d.path().join(name);
        let o = sweep(&f, &out, &[]);
        ok(&o);
        let csv = read(&out.join("variants.csv"));
        assert_eq!(csv.lines().count(), 1 + rows, "{name}");
        let json: serde_json::Value =
            serde_json::from_str(&read(&out.join("sensitivity.json"))).unwrap();
        assert_eq!(json["results"][0]["method"], method, "{name}: {json}");
        assert!(json["results"][0]["indices"]["terms"].is_array(), "{name}");
    }
    // The fractional factorial's rows are the axes' ends, in the documented order:
    // row r < K has level +1 where popcount(r & c) is even, then the negation.
    let csv = read(&d.path().join("ff/variants.csv"));
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!((rows[0][1], rows[0][2]), ("1", "6"));
    assert_eq!((rows[1][1], rows[1][2]), ("1", "2"));
    assert_eq!((rows[2][1], rows[2][2]), ("0", "2"));
    assert_eq!((rows[3][1], rows[3][2]), ("0", "6"));
    // The wrong method on a design, and the design keys' checks.
    err_with(
        &elevib(&[
            "sensitivity",
            d.path().join("ff").to_str().unwrap(),
            "--method",
            "sobol",
        ]),
        &["needs the rows of a saltelli design", "ff design"],
    );
    let dry = |name: &str, lines: &str| {
        elevib(&[
            "sweep",
            &write(d.path(), name, &design_sweep("x", lines)),
            "--dry-run",
        ])
    };
    err_with(&dry("n.toml", "method = \"fast\""), &["needs `n`", "4 m^2"]);
    err_with(
        &dry("small.toml", "method = \"fast\"\nn = 40"),
        &["n = 40", "more than 4 m^2 = 64"],
    );
    err_with(
        &dry(
            "step.toml",
            "method = \"finite_diff\"\ncount = 8\nstep = 0.7",
        ),
        &["step = 0.7", "(0, 0.5]"],
    );
    err_with(
        &dry("m.toml", "method = \"saltelli\"\ncount = 4\nm = 4"),
        &["`m` applies to method = \"fast\" only"],
    );
    err_with(
        &dry(
            "budget.toml",
            "method = \"saltelli\"\ncount = 4\nuntil_budget = 100",
        ),
        &["until_budget", "add until_ci"],
    );
    err_with(
        &dry("grid.toml", "method = \"lhs\"\ncount = 4\nuntil_ci = 0.1"),
        &["until_ci", "\"saltelli\" / \"fast\" / \"finite_diff\""],
    );
    err_with(
        &dry("meth.toml", "method = \"efast\""),
        &["efast", "\"fast\""],
    );
}

#[test]
fn groups_of_factors_in_a_sweep_file() {
    let d = tempfile::tempdir().unwrap();
    let text = format!(
        "{}[[axis]]\nkey = \"hoistway.position\"\nmin = 20.0\nmax = 80.0\ngroup = \"where\"\n[[axis]]\nkey = \"excitation.eccentric.eccentricity\"\nmin = 0.001\nmax = 0.004\ngroup = \"where\"\n",
        design_sweep("grp", "method = \"saltelli\"\ncount = 8\nseed = 1")
    );
    let f = write(d.path(), "g.toml", &text);
    let out = d.path().join("g");
    ok(&sweep(&f, &out, &[]));
    // 8 base points x (3 groups + 2) rows.
    assert_eq!(read(&out.join("variants.csv")).lines().count(), 1 + 40);
    let json: serde_json::Value =
        serde_json::from_str(&read(&out.join("sensitivity.json"))).unwrap();
    let names: Vec<&str> = json["results"][0]["indices"]["factors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["factor"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["car.load", "run.speed", "where"]);
    assert_eq!(
        json["design"]["groups"][2]["factors"][1],
        "excitation.eccentric.eccentricity"
    );
    let lhs = text.replace(
        "method = \"saltelli\"\ncount = 8",
        "method = \"lhs\"\ncount = 8",
    );
    err_with(
        &elevib(&["sweep", &write(d.path(), "gl.toml", &lhs), "--dry-run"]),
        &[
            "axis `hoistway.position`",
            "`group` applies to method = \"saltelli\"",
        ],
    );
}

#[test]
fn until_ci_doubles_a_saltelli_sweep_keeping_its_rows_and_plots_the_convergence() {
    let d = tempfile::tempdir().unwrap();
    let f = write(
        d.path(),
        "u.toml",
        &design_sweep("until", "method = \"saltelli\"\ncount = 4\nseed = 5"),
    );
    let (plain, grown) = (d.path().join("plain"), d.path().join("grown"));
    let g = grown.to_str().unwrap();
    ok(&sweep(&f, &plain, &[]));
    let o = sweep(&f, &grown, &["--until-ci", "0.001", "--until-budget", "64"]);
    ok(&o);
    let e = stderr(&o);
    assert!(e.contains("budget of 64 variants stops it at 64"), "{e}");
    // 4 -> 8 -> 16 base points of 4 rows; the first 16 rows are the plain sweep's.
    let (a, b) = (
        read(&plain.join("variants.csv")),
        read(&grown.join("variants.csv")),
    );
    assert_eq!(b.lines().count(), 1 + 64);
    let first: Vec<&str> = b.lines().take(17).collect();
    assert_eq!(a.lines().collect::<Vec<_>>(), first);
    let md = read(&grown.join("sensitivity.md"));
    assert!(
        md.contains("## Convergence") && md.contains("| 16 | 64 |"),
        "{md}"
    );
    assert!(grown
        .join("plots/sensitivity_convergence_stress_max_mpa.svg")
        .exists());
    let json: serde_json::Value =
        serde_json::from_str(&read(&grown.join("sensitivity.json"))).unwrap();
    assert_eq!(json["convergence"]["steps"].as_array().unwrap().len(), 3);
    assert_eq!(json["design"]["units"], 16);
    // The grown folder reads back as what it is: resume verifies it, sensitivity takes it.
    let o = elevib(&["sweep", &f, "--out", g, "--backend", "cpu", "--resume"]);
    ok(&o);
    assert!(
        stderr(&o).contains("already complete: 64 rows verified"),
        "{}",
        stderr(&o)
    );
    ok(&elevib(&["sensitivity", g]));
    // A target the intervals reach stops there, saying so.
    let wide = d.path().join("wide");
    ok(&sweep(
        &f,
        &wide,
        &["--until-ci", "1.5", "--until-budget", "1024"],
    ));
    let json: serde_json::Value =
        serde_json::from_str(&read(&wide.join("sensitivity.json"))).unwrap();
    let c = &json["convergence"];
    assert_eq!(c["reached"], true, "{c}");
    let last = c["steps"].as_array().unwrap().last().unwrap();
    assert!(last["widest"].as_f64().unwrap() < 1.5, "{c}");
    err_with(
        &sweep(&f, &d.path().join("x"), &["--until-budget", "10"]),
        &["--until-ci W"],
    );
    err_with(
        &sweep(
            &f,
            &d.path().join("y"),
            &["--until-ci", "0.1", "--until-budget", "8"],
        ),
        &["--until-budget 8", "already has 16 variants"],
    );
}

#[test]
fn too_few_rows_for_the_given_data_methods_exit_2_saying_what_to_run() {
    let d = tempfile::tempdir().unwrap();
    let small = LHS.replace("count = 320", "count = 16");
    let f = write(d.path(), "s.toml", &small);
    let out = d.path().join("s");
    ok(&sweep(&f, &out, &[]));
    let dir = out.to_str().unwrap();
    let metric = ["--metric", "stress_max_mpa"];
    // Named: the method's own minimum.
    err_with(
        &elevib(&[&["sensitivity", dir, "--method", "hdmr"][..], &metric[..]].concat()),
        &[
            "hdmr needs at least 300 rows, got 16",
            "sweep more rows",
            "count = 1000",
        ],
    );
    err_with(
        &elevib(&[&["sensitivity", dir, "--method", "delta"][..], &metric[..]].concat()),
        &["delta needs at least 50 rows, got 16", "sweep more rows"],
    );
    // The default given-data methods: none can analyse 16 rows.
    err_with(
        &elevib(&[&["sensitivity", dir][..], &metric[..]].concat()),
        &["lhs sweep of 16 points", "count = 1000"],
    );
    assert!(!out.join("sensitivity").join("sensitivity.md").exists());
}

#[test]
fn until_ci_doubles_a_fast_sweep_by_whole_replicates() {
    let d = tempfile::tempdir().unwrap();
    let f = write(
        d.path(),
        "f.toml",
        &design_sweep("fu", "method = \"fast\"\nn = 65\nresamples = 2\nseed = 1"),
    );
    let (plain, grown) = (d.path().join("plain"), d.path().join("grown"));
    ok(&sweep(&f, &plain, &[]));
    let o = sweep(
        &f,
        &grown,
        &["--until-ci", "0.0001", "--until-budget", "520"],
    );
    ok(&o);
    assert!(stderr(&o).contains("stops it at 520"), "{}", stderr(&o));
    // 2 -> 4 replicates of 2 curves x 65 points; the first 2 replicates are the plain rows.
    let (a, b) = (
        read(&plain.join("variants.csv")),
        read(&grown.join("variants.csv")),
    );
    assert_eq!(b.lines().count(), 1 + 520);
    let first: Vec<&str> = b.lines().take(1 + 260).collect();
    assert_eq!(a.lines().collect::<Vec<_>>(), first);
    let json: serde_json::Value =
        serde_json::from_str(&read(&grown.join("sensitivity.json"))).unwrap();
    assert_eq!(json["results"][0]["method"], "fast");
    let steps = json["convergence"]["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 2, "{steps:?}");
    assert!(read(&grown.join("sensitivity.md")).contains("## Convergence"));
    assert!(grown
        .join("plots/sensitivity_convergence_stress_max_mpa.svg")
        .exists());
}
