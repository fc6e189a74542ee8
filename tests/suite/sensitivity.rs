//! Sensitivity designs end to end through the executable: a saltelli / morris sweep runs
//! its analysis at the end, is byte-identical on 1 and 2 threads, resumes and shards like
//! any sweep; `elevib sensitivity` and `elevib plot` on its folder; bad input exits 2.

use std::path::Path;
use std::process::{Command, Output};

use crate::common::{elevib, err_with, ok, read, write};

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
    let md = read(&c.join("sensitivity.md"));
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
    assert!(page.contains("href=\"sensitivity.md\""));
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
            read(&merged.join("sensitivity.md")),
            read(&full.join("sensitivity.md")),
            "{name}: merged analysis"
        );
    }
}

#[test]
fn a_failed_variant_excludes_its_base_point_and_is_reported() {
    let d = tempfile::tempdir().unwrap();
    // hoistway.position beyond the travel makes a rope length negative: those variants fail.
    let text = SALTELLI
        .replace("scenarios = [\"eccentric\", \"braking\"]", "scenario = \"eccentric\"")
        .replace(
            "[[axis]]\nkey = \"car.load\"",
            "[[axis]]\nkey = \"hoistway.position\"\nmin = 50.0\nmax = 104.0\n[[axis]]\nkey = \"car.load\"",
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
