//! From results to decisions, through the executable: limits counted against a direct
//! count of `variants.csv`, `query` against an independent filter of the CSV (the csv
//! crate reading the file here), and `simulate --from` reproducing rows of every scenario
//! bit for bit.

use std::collections::BTreeSet;
use std::path::Path;

use crate::common::{elevib, err_with, ok, write};

/// Every scenario, with a [set] the rerun must pick up and limits of both kinds.
const ALL_SCENARIOS: &str = r#"
name = "every-scenario"
scenarios = ["eccentric", "braking", "rail", "combined", "travel"]
objective = "min stress_max_mpa"
[set]
"run.end_height" = 12.0
"sim.duration" = 1.0
"sim.settle" = 0.5
"sim.f_cut" = 60.0
[limits]
acc_wk_max_pp = { max = 0.3 }
safety_factor_min = { min = 4.5 }
[[axis]]
key = "car.load"
values = [0.0, 1.0]
[[axis]]
key = "run.speed"
values = [2.0, 3.0]
"#;

/// Runs the sweep into `dir/r` and returns the folder.
fn swept(dir: &Path, text: &str, extra: &[&str]) -> std::path::PathBuf {
    let file = write(dir, "s.toml", text);
    let out = dir.join("r");
    let mut args = vec!["sweep", &file, "--backend", "cpu", "--quiet", "--out"];
    let out_s = out.to_str().unwrap().to_string();
    args.push(&out_s);
    args.extend(extra);
    let o = elevib(&args);
    ok(&o);
    out
}

/// The rows of `variants.csv` as header + records, read with the csv crate.
fn csv_rows(dir: &Path) -> (Vec<String>, Vec<csv::StringRecord>) {
    let mut r = csv::Reader::from_path(dir.join("variants.csv")).unwrap();
    let h = r.headers().unwrap().iter().map(str::to_string).collect();
    (h, r.records().map(Result::unwrap).collect())
}

fn col(h: &[String], name: &str) -> usize {
    h.iter().position(|c| c == name).unwrap()
}

fn num(r: &csv::StringRecord, c: usize) -> Option<f64> {
    r.get(c).and_then(|t| t.parse().ok())
}

/// Whether a value passes a limit, written out here.
type Pass = fn(f64) -> bool;

#[test]
fn limits_are_counted_like_a_direct_count_of_the_csv() {
    let d = tempfile::tempdir().unwrap();
    let out = swept(d.path(), ALL_SCENARIOS, &["--limit", "stress_max_mpa<=380"]);
    let summary: serde_json::Value =
        serde_json::from_str(&crate::common::read(&out.join("summary.json"))).unwrap();
    let dec = &summary["decisions"];
    let (h, rows) = csv_rows(&out);
    let checks: [(&str, Pass); 4] = [
        ("acc_wk_max_pp", |v| v <= 0.3),
        ("safety_factor_min", |v| v >= 4.5),
        ("stress_max_mpa", |v| v <= 380.0),
        ("rope_code_ok", |v| v >= 1.0),
    ];
    let limits = dec["limits"].as_array().unwrap();
    assert_eq!(limits.len(), 4);
    let mut all = vec![true; rows.len()];
    for ((metric, pass), l) in checks.iter().zip(limits) {
        assert_eq!(l["metric"], *metric);
        let c = col(&h, metric);
        let mut n = 0;
        for (i, r) in rows.iter().enumerate() {
            let p = num(r, c).is_some_and(pass);
            n += p as u64;
            all[i] &= p;
        }
        assert_eq!(l["pass"].as_u64(), Some(n), "{metric}");
        assert_eq!(
            l["pass"].as_u64().unwrap() + l["fail"].as_u64().unwrap(),
            rows.len() as u64
        );
    }
    assert_eq!(limits[2]["source"], "command_line");
    assert_eq!(limits[3]["source"], "built_in");
    let direct = all.iter().filter(|a| **a).count() as u64;
    assert_eq!(dec["pass_all"].as_u64(), Some(direct));
    // Five scenarios per design point.
    assert_eq!(dec["designs"].as_u64(), Some(4));
    // The extremes name the variant by scenario and values, ride metrics first.
    let ext = dec["extremes"].as_array().unwrap();
    assert_eq!(ext[0]["metric"], "acc_wk_max_pp");
    assert_eq!(ext[1]["metric"], "acc_wk_a95_pp");
    let sc = col(&h, "scenario");
    let c = col(&h, "stress_max_mpa");
    let worst = rows
        .iter()
        .max_by(|a, b| num(a, c).unwrap().total_cmp(&num(b, c).unwrap()))
        .unwrap();
    let e = ext
        .iter()
        .find(|e| e["metric"] == "stress_max_mpa")
        .unwrap();
    // (serde_json's default parser may round the last bit; the id is exact.)
    assert_eq!(e["worst"]["id"].as_u64(), worst[0].parse().ok());
    assert_eq!(e["worst"]["scenario"], worst.get(sc).unwrap());
    // The page says it too.
    let page = crate::common::read(&out.join("index.html"));
    for needle in [
        "Limits and verdicts",
        "Worst and best designs",
        "stress_max_mpa &lt;= 380 MPa",
    ] {
        assert!(page.contains(needle), "{needle}");
    }
}

#[test]
fn plot_with_a_limit_judges_the_folder_again() {
    let d = tempfile::tempdir().unwrap();
    let out = swept(d.path(), ALL_SCENARIOS, &[]);
    let o = elevib(&[
        "plot",
        out.to_str().unwrap(),
        "--limit",
        "stress_max_mpa<=380",
        "--objective",
        "max safety_factor_min",
    ]);
    ok(&o);
    let summary: serde_json::Value =
        serde_json::from_str(&crate::common::read(&out.join("summary.json"))).unwrap();
    let dec = &summary["decisions"];
    let limits = dec["limits"].as_array().unwrap();
    // The file's two, the command line's, the built-in.
    assert_eq!(limits.len(), 4, "{dec}");
    assert_eq!(limits[2]["metric"], "stress_max_mpa");
    let (h, rows) = csv_rows(&out);
    let c = col(&h, "stress_max_mpa");
    let direct = rows
        .iter()
        .filter(|r| num(r, c).is_some_and(|v| v <= 380.0))
        .count() as u64;
    assert_eq!(limits[2]["pass"].as_u64(), Some(direct));
    assert_eq!(dec["objective"]["metric"], "safety_factor_min");
    let page = crate::common::read(&out.join("index.html"));
    assert!(page.contains("stress_max_mpa &lt;= 380 MPa"));
    // The rows themselves are untouched and still verify.
    ok(&elevib(&["query", out.to_str().unwrap(), "--top", "1"]));
}

#[test]
fn bad_limits_name_the_key_the_value_and_what_is_valid() {
    let d = tempfile::tempdir().unwrap();
    let bad = ALL_SCENARIOS.replace("{ min = 4.5 }", "{ least = 4.5 }");
    let file = write(d.path(), "bad.toml", &bad);
    err_with(
        &elevib(&["sweep", &file, "--dry-run"]),
        &["[limits] safety_factor_min", "`least`", "min = VALUE"],
    );
    let file = write(d.path(), "ok.toml", ALL_SCENARIOS);
    err_with(
        &elevib(&["sweep", &file, "--dry-run", "--limit", "acc_wk<=0.2"]),
        &["`acc_wk`", "did you mean", "acc_wk_max_pp"],
    );
}

/// `query` output as CSV records.
fn query_csv(dir: &Path, args: &[&str]) -> Vec<csv::StringRecord> {
    let mut a = vec!["query", dir.to_str().unwrap(), "--format", "csv"];
    a.extend(args);
    let o = elevib(&a);
    ok(&o);
    csv::Reader::from_reader(o.stdout.as_slice())
        .records()
        .map(Result::unwrap)
        .collect()
}

fn ids(rows: &[csv::StringRecord]) -> Vec<u64> {
    rows.iter().map(|r| r[0].parse().unwrap()).collect()
}

#[test]
fn query_agrees_with_an_independent_filter_of_the_csv() {
    let d = tempfile::tempdir().unwrap();
    let out = swept(d.path(), crate::common::SMALL, &[]);
    let (h, rows) = csv_rows(&out);
    let (sf, st, wk) = (
        col(&h, "safety_factor_min"),
        col(&h, "stress_max_mpa"),
        col(&h, "acc_wk_max_pp"),
    );
    // --where, twice: every condition must hold; rows in file order, every column.
    let got = query_csv(
        &out,
        &[
            "--where",
            "safety_factor_min >= 4.4",
            "--where",
            "scenario == braking",
        ],
    );
    let want: Vec<&csv::StringRecord> = rows
        .iter()
        .filter(|r| num(r, sf).unwrap() >= 4.4 && &r[col(&h, "scenario")] == "braking")
        .collect();
    assert!(!want.is_empty() && want.len() < rows.len());
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(&want) {
        assert_eq!(g, *w);
    }
    // --sort desc --top: the N largest, largest first.
    let got = query_csv(&out, &["--sort", "stress_max_mpa:desc", "--top", "3"]);
    let mut sorted: Vec<&csv::StringRecord> = rows.iter().collect();
    sorted.sort_by(|a, b| num(b, st).unwrap().total_cmp(&num(a, st).unwrap()));
    assert_eq!(
        ids(&got),
        ids(&sorted[..3].iter().map(|r| (*r).clone()).collect::<Vec<_>>())
    );
    // --pareto: the non-dominated rows, by brute force.
    let got: BTreeSet<u64> = ids(&query_csv(
        &out,
        &["--pareto", "acc_wk_max_pp,safety_factor_min:max"],
    ))
    .into_iter()
    .collect();
    let point = |r: &csv::StringRecord| (num(r, wk).unwrap(), -num(r, sf).unwrap());
    let want: BTreeSet<u64> = rows
        .iter()
        .filter(|r| {
            let p = point(r);
            !rows.iter().any(|q| {
                let q = point(q);
                q.0 <= p.0 && q.1 <= p.1 && (q.0 < p.0 || q.1 < p.1)
            })
        })
        .map(|r| r[0].parse().unwrap())
        .collect();
    assert!(!want.is_empty());
    assert_eq!(got, want);
    // JSON keeps the column order and numbers as numbers.
    let o = elevib(&[
        "query",
        out.to_str().unwrap(),
        "--format",
        "json",
        "--columns",
        "id,scenario,stress_max_mpa",
        "--top",
        "2",
    ]);
    ok(&o);
    let text = String::from_utf8_lossy(&o.stdout);
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v.as_array().unwrap().len(), 2);
    assert!(text.contains("{\"id\":0,\"scenario\":"), "{text}");
    assert_eq!(v[1]["stress_max_mpa"].as_f64(), num(&rows[1], st));
    // The table carries units.
    let o = elevib(&["query", out.to_str().unwrap(), "--top", "1"]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("(MPa)"));
    err_with(
        &elevib(&[
            "query",
            out.to_str().unwrap(),
            "--where",
            "stres_max_mpa > 1",
        ]),
        &["`stres_max_mpa`", "did you mean `stress_max_mpa`"],
    );
    err_with(
        &elevib(&["query", out.to_str().unwrap(), "--sort", "acc_pp:up"]),
        &["`up`", "COLUMN:desc"],
    );
}

#[test]
fn simulate_from_reproduces_the_row_of_every_scenario_bit_for_bit() {
    let d = tempfile::tempdir().unwrap();
    let out = swept(d.path(), ALL_SCENARIOS, &[]);
    let (h, rows) = csv_rows(&out);
    let sc = col(&h, "scenario");
    let dir = out.to_str().unwrap();
    let mut seen = BTreeSet::new();
    for r in &rows {
        let id = r[0].to_string();
        let o = elevib(&["simulate", "--from", dir, "--id", &id]);
        ok(&o);
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(text.contains("bit for bit"), "variant {id}: {text}");
        assert!(text.contains("[set]  sim.f_cut = 60"), "{text}");
        seen.insert(r[sc].to_string());
    }
    assert_eq!(seen.len(), 5);
    // A plot of a fixed-position scenario: three charts in one SVG.
    let svg = d.path().join("h.svg");
    let o = elevib(&[
        "simulate",
        "--from",
        dir,
        "--id",
        "2",
        "--plot",
        svg.to_str().unwrap(),
    ]);
    ok(&o);
    let text = crate::common::read(&svg);
    assert_eq!(text.matches("<svg").count(), 4, "outer + three charts");
    assert!(text.contains("Wk-weighted") && text.contains("hoist_car"));
    err_with(
        &elevib(&["simulate", "--from", dir, "--id", "999"]),
        &["--id 999", "0..19"],
    );
}
