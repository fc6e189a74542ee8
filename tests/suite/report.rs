//! The reproduction report on its quick configuration, the trip simulation, the
//! calibration, the sweep plots and the results page (one integration test binary).

use elevib::calibrate::{calibrate_with, CalibrationOptions, Unknown};
use elevib::excitation::Scenario;
use elevib::report::{reproduce, ReproduceOptions, Verdict};
use elevib::travel::simulate_travel;
use elevib::view::plot_sweep;
use elevib::Params;

/// The rows of the markdown table that follows `heading` (header row first).
fn table_after(md: &str, heading: &str) -> Vec<String> {
    let start = md
        .find(heading)
        .unwrap_or_else(|| panic!("missing section {heading}"));
    md[start..]
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .filter(|l| !l.starts_with("|---"))
        .map(str::to_string)
        .collect()
}

#[test]
fn quick_report_writes_tables_plots_and_physical_facts() {
    let dir = tempfile::tempdir().unwrap();
    let t = std::time::Instant::now();
    let s = reproduce(&ReproduceOptions::new(dir.path(), true)).unwrap();
    eprintln!("quick report: {:.1} s", t.elapsed().as_secs_f64());
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();

    // Table 1: header + 3 modes x 3 segment counts (quick: n = 3, 5, 10), paper values in.
    let t1 = table_after(&md, "## Table 1");
    assert!(
        t1[0].contains("paper (Hz)") && t1[0].contains("elevib (Hz)") && t1[0].contains("ratio")
    );
    assert_eq!(t1.len(), 1 + 9);
    for v in [
        "2.4105", "7.1242", "8.0531", "2.3816", "6.9379", "7.7061", "2.2752", "6.8125", "7.6843",
    ] {
        assert!(t1.iter().any(|r| r.contains(v)), "Table 1 lacks {v}");
    }
    // Table 3: header + five modes, both paper columns.
    let t3 = table_after(&md, "## Table 3");
    assert!(
        t3[0].contains("paper ADAMS") && t3[0].contains("paper Jacobi") && t3[0].contains("ratio")
    );
    assert_eq!(t3.len(), 1 + 5);
    for v in [
        "2.3193", "6.3396", "7.8482", "10.4908", "14.3946", "13.3376",
    ] {
        assert!(t3.iter().any(|r| r.contains(v)), "Table 3 lacks {v}");
    }
    let t9 = table_after(&md, "## Fig. 9");
    assert_eq!(t9.len(), 1 + 3);
    assert!(t9[0].contains("paper P-P") && t9[0].contains("ratio"));
    for v in ["46.6", "40.8", "35.3"] {
        assert!(t9.iter().any(|r| r.contains(v)));
    }
    let t4 = table_after(&md, "## Table 4");
    assert_eq!(t4.len(), 1 + 9);
    for v in [
        "0.0446",
        "0.5280",
        "0.8540",
        "686 - 715",
        "681 - 722",
        "670 - 740",
    ] {
        assert!(t4.iter().any(|r| r.contains(v)), "Table 4 lacks {v}");
    }
    for h in [
        "## Figs. 10-11",
        "## Fig. 12",
        "## Fig. 13",
        "## Fig. 14",
        "## Fig. 15",
        "## Summary",
    ] {
        assert!(md.contains(h), "missing {h}");
    }

    // Quick mode says so at the top and in the summary, and the claim it cannot decide is
    // "not judged", never "does not hold".
    assert!(md.contains("**Quick mode.**"), "quick mode not labelled");
    assert!(s.quick);
    let cal = s
        .checks
        .iter()
        .find(|c| c.claim.contains("calibrated"))
        .expect("the calibrated-geometry claim");
    assert_eq!(cal.verdict, Verdict::NotJudged, "{cal:?}");
    assert!(!cal.holds && cal.note.contains("quick mode"));
    let unjudged = s.count(Verdict::NotJudged);
    assert_eq!(unjudged, 1);
    let summary = table_after(&md, "## Summary");
    assert!(summary.iter().any(|r| r.contains("*not judged*")));
    assert!(md.contains(&format!(
        "{} of {} checked claims hold in elevib; 1 not judged in quick mode",
        s.count(Verdict::Holds),
        s.checks.len() - 1
    )));

    // Every plot exists, is an SVG and is referenced by the report.
    assert!(s.plots.len() >= 9);
    for p in &s.plots {
        let text = std::fs::read_to_string(p).unwrap();
        assert!(text.contains("<svg"), "{} is not an SVG", p.display());
        let name = p.file_name().unwrap().to_string_lossy();
        assert!(md.contains(&*name));
        assert!(text.len() < 400_000, "{} is too big", p.display());
        // Every text inside the drawing, no "-0.0" tick (Fig. 9's zero line), x ticks apart.
        assert_readable(p);
    }

    // Physical facts.
    let pp = s.eccentric_pp;
    assert!(
        pp[0] > pp[1] && pp[1] > pp[2],
        "eccentric P-P must fall with load: {pp:?}"
    );
    assert!(
        s.rail_peak[1] > s.rail_peak[0],
        "rail peak must rise with speed"
    );
    let f = s.travel_dominant_hz.unwrap();
    let theory = 6.0 / (2.0 * std::f64::consts::PI * 0.3);
    assert!(
        (f - theory).abs() <= s.travel_bin_hz,
        "dominant {f} vs {theory}"
    );
    assert!((f - 3.18).abs() <= s.travel_bin_hz);
}

#[test]
fn calibration_recovers_known_parameters() {
    let base = Params::paper();
    let mut truth = base;
    truth.hoistway.travel = 60.0;
    truth.hoistway.position = 20.0;
    truth.tension_sheave.radius = 0.45;
    truth.run.end_height = 60.0;
    let m = elevib::Model::new(&truth).unwrap();
    let targets: Vec<f64> = elevib::modal::solve(&m, elevib::modal::Solver::Jacobi)
        .unwrap()
        .frequencies_hz()
        .into_iter()
        .take(5)
        .collect();
    let unknowns = [
        Unknown::new("hoistway.travel", 30.0, 120.0),
        Unknown::new("hoistway.position", 0.0, 30.0),
        Unknown::new("tension_sheave.radius", 0.2, 0.8),
    ];
    let t = std::time::Instant::now();
    let c = calibrate_with(&base, &unknowns, &targets, &CalibrationOptions::default()).unwrap();
    eprintln!(
        "calibration: {:.2} s, {:?}, unique {}",
        t.elapsed().as_secs_f64(),
        c.values,
        c.unique
    );
    for (v, want) in c.values.iter().zip([60.0, 20.0, 0.45]) {
        assert!((v / want - 1.0).abs() < 1e-3, "fitted {v}, true {want}");
    }
    assert!(c.max_rel_error < 1e-6);
    assert_eq!(c.rank, 3);
    assert!(c.condition.is_finite());
}

#[test]
fn calibration_rejects_bad_requests() {
    let base = Params::paper();
    assert!(calibrate_with(&base, &[], &[1.0], &Default::default()).is_err());
    assert!(calibrate_with(
        &base,
        &[Unknown::new("hoistway.segments", 3.0, 9.0)],
        &[1.0],
        &Default::default()
    )
    .is_err());
    assert!(calibrate_with(
        &base,
        &[Unknown::new("car.lod", 0.0, 1.0)],
        &[1.0],
        &Default::default()
    )
    .is_err());
    assert!(calibrate_with(
        &base,
        &[Unknown::new("car.load", 1.0, 0.0)],
        &[1.0],
        &Default::default()
    )
    .is_err());
    assert!(Unknown::parse("hoistway.travel=20:200").is_ok());
    assert!(Unknown::parse("hoistway.travel=20").is_err());
}

#[test]
fn travel_runs_the_trip_and_follows_the_speed() {
    let mut p = Params::paper();
    Scenario::Travel.apply(&mut p);
    let r = simulate_travel(&p).unwrap();
    let last = r.history.last().unwrap();
    assert!((last.z - 100.0).abs() < 1e-9 && last.v == 0.0);
    assert!(r.history.iter().all(|row| row.cabin_acc.is_finite()));
    assert!(r.metrics.stress_max_mpa > r.metrics.stress_min_mpa);
    // Downward trip in the wrong direction is a usage error.
    let mut q = p;
    q.run.direction = elevib::params::Direction::Down;
    assert!(simulate_travel(&q).is_err());
    q.run.start_height = 80.0;
    q.run.end_height = 10.0;
    let d = simulate_travel(&q).unwrap();
    assert!((d.history.last().unwrap().z - 10.0).abs() < 1e-9);
}

#[test]
fn sweep_plots_from_variants_csv() {
    let dir = tempfile::tempdir().unwrap();
    let mut csv = String::from("id,car.load,run.speed");
    for n in elevib::metrics::Metrics::names() {
        csv.push(',');
        csv.push_str(n);
    }
    csv.push_str(",error\n");
    let mut id = 0;
    for load in [0.0, 0.5, 1.0] {
        for v in [2.0, 4.0, 6.0] {
            csv.push_str(&format!("{id},{load},{v}"));
            for (k, _) in elevib::metrics::Metrics::names().enumerate() {
                // vib_duration_s empty, like a periodic run.
                if k == 6 {
                    csv.push(',');
                } else {
                    csv.push_str(&format!(",{}", 1.0 + load * 2.0 + v * 0.1 + k as f64));
                }
            }
            csv.push_str(",\n");
            id += 1;
        }
    }
    let empty = ",".repeat(elevib::metrics::Metrics::COUNT + 1);
    csv.push_str(&format!("{id},0.25,3{empty}bad variant\n"));
    std::fs::write(dir.path().join("variants.csv"), csv).unwrap();
    let plots = plot_sweep(dir.path()).unwrap();
    // Every plotted metric has values here (a trip's ride columns included).
    assert_eq!(plots.len(), 2 * elevib::view::SWEEP_METRICS.len());
    for p in plots {
        assert!(std::fs::read_to_string(p).unwrap().contains("<svg"));
    }
    assert!(plot_sweep(&dir.path().join("missing")).is_err());
}

#[test]
fn reproduce_does_not_replace_a_report_unless_told() {
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("report.md");
    std::fs::write(&report, "committed report").unwrap();
    let e = reproduce(&ReproduceOptions::new(dir.path(), true)).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("--force"), "{e}");
    assert_eq!(
        std::fs::read_to_string(&report).unwrap(),
        "committed report"
    );
    // A fresh default folder each time, under the given results folder.
    let a = elevib::report::default_out_dir(dir.path(), true).unwrap();
    let b = elevib::report::default_out_dir(dir.path(), true).unwrap();
    assert_ne!(a, b);
    assert!(a.ends_with("reproduce-quick-1") && b.ends_with("reproduce-quick-2"));
    assert!(elevib::report::default_out_dir(dir.path(), false)
        .unwrap()
        .ends_with("reproduce-1"));
}

/// A sweep with a key one scenario ignores: 3 loads x 2 eccentricities, eccentric + rail.
const PAGE_SWEEP: &str = r#"
name = "page"
scenarios = ["eccentric", "rail"]
[set]
"sim.duration" = 1.5
"sim.settle" = 0.5
"sim.dt" = 0.001
[[axis]]
key = "car.load"
min = 0.0
max = 1.0
steps = 3
[[axis]]
key = "excitation.eccentric.eccentricity"
values = [0.001, 0.003]
"#;

fn run_sweep(dir: &std::path::Path) -> std::path::PathBuf {
    let file = dir.join("page.toml");
    std::fs::write(&file, PAGE_SWEEP).unwrap();
    let out = dir.join("r");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_elevib"))
        .args([
            "sweep",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--quiet", "--backend", "cpu"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("index.html"),
        "the sweep names its page: {stdout}"
    );
    out
}

/// Tokenizes an HTML page (WHATWG tokenizer): no parse error, every non-void element
/// closed in order, and the `src` / `href` of every element, in order.
fn parse_page(html: &str) -> Vec<String> {
    use html5gum::{Token, Tokenizer};
    const VOID: &[&str] = &["meta", "img", "br", "hr", "link", "input", "col", "wbr"];
    let mut open: Vec<String> = Vec::new();
    let mut refs = Vec::new();
    for token in Tokenizer::new(html) {
        let Ok(token) = token;
        match token {
            Token::Error(e) => panic!("HTML parse error: {:?}", e.value),
            Token::StartTag(t) => {
                let name = String::from_utf8_lossy(&t.name).into_owned();
                for (k, v) in &t.attributes {
                    if &k[..] == b"src" || &k[..] == b"href" {
                        refs.push(String::from_utf8_lossy(v).into_owned());
                    }
                }
                if !VOID.contains(&name.as_str()) && !t.self_closing {
                    open.push(name);
                }
            }
            Token::EndTag(t) => {
                let name = String::from_utf8_lossy(&t.name).into_owned();
                assert_eq!(
                    open.pop().as_deref(),
                    Some(name.as_str()),
                    "misnested </{name}>"
                );
            }
            _ => {}
        }
    }
    assert!(open.is_empty(), "unclosed elements: {open:?}");
    refs
}

#[test]
fn sweep_writes_a_results_page_whose_references_exist() {
    let dir = tempfile::tempdir().unwrap();
    let out = run_sweep(dir.path());
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    let refs = parse_page(&html);
    let imgs: Vec<&String> = refs.iter().filter(|r| r.ends_with(".svg")).collect();
    assert!(!imgs.is_empty(), "no plots on the page");
    for r in &refs {
        assert!(
            !r.contains("://") && !r.starts_with('/'),
            "the page must be self-contained, relative links only: {r}"
        );
        assert!(
            out.join(r).is_file(),
            "the page references {r}, which is missing"
        );
    }
    // Facts, envelope table with units and ids, the plots.
    for needle in [
        "<style>",
        "backend",
        "variants",
        "failed",
        "wall time",
        "stress_max_mpa",
        "MPa",
        "m/s^2",
        "id of max",
        "variants.csv",
    ] {
        assert!(html.contains(needle), "page lacks {needle:?}");
    }
    // Rail does not read the eccentricity: no such plot, and the page says why.
    assert!(!out
        .join("plots/acc_pp_vs_excitation_eccentric_eccentricity_rail.svg")
        .exists());
    assert!(out
        .join("plots/acc_pp_vs_excitation_eccentric_eccentricity_eccentric.svg")
        .exists());
    assert!(html.contains("the rail scenario does not read excitation.eccentric.eccentricity"));
    // Human axis labels with units.
    let svg = std::fs::read_to_string(out.join("plots/acc_pp_vs_car_load_rail.svg")).unwrap();
    assert!(svg.contains("load ratio (-)"), "x label");
    assert!(
        svg.contains("cabin acceleration max - min in the window (m/s^2)"),
        "y label"
    );
}

/// The page shows the labelled envelopes of `summary.json` (units and ids from the
/// file, not recomputed) and no longer reads the old bare `[min, max]` pair.
#[test]
fn results_page_reads_labelled_axis_envelopes() {
    let dir = tempfile::tempdir().unwrap();
    let out = run_sweep(dir.path());
    let path = out.join("summary.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    // The labelled schema: units on metrics, {min,max,min_id,max_id,unit} along the axes.
    for (_, e) in v["metrics"].as_object_mut().unwrap() {
        e["unit"] = "UNIT-FROM-SUMMARY".into();
    }
    for (_, per) in v["axes"].as_object_mut().unwrap() {
        for (_, points) in per.as_object_mut().unwrap() {
            for p in points.as_array_mut().unwrap() {
                for (_, m) in p["metrics"].as_object_mut().unwrap() {
                    m["min_id"] = 424242.into();
                    m["max_id"] = 434343.into();
                    m["unit"] = "AXIS-UNIT".into();
                }
            }
        }
    }
    // One envelope in the old bare form, with numbers found nowhere else.
    let (_, per) = v["axes"]
        .as_object_mut()
        .unwrap()
        .iter_mut()
        .next()
        .unwrap();
    let (_, points) = per.as_object_mut().unwrap().iter_mut().next().unwrap();
    points[0]["metrics"]["acc_pp"] = serde_json::json!([111111.0, 222222.0]);
    std::fs::write(&path, serde_json::to_string(&v).unwrap()).unwrap();
    std::fs::write(
        out.join("columns.json"),
        r#"[{"name":"id","unit":"","meaning":"variant id"},{"name":"acc_pp","unit":"m/s^2","meaning":"COLUMN-MEANING"}]"#,
    )
    .unwrap();
    let plots = elevib::view::plot_sweep_detailed(&out).unwrap();
    let index = elevib::view::write_page(&out, &plots).unwrap();
    let html = std::fs::read_to_string(index).unwrap();
    parse_page(&html);
    for needle in [
        "UNIT-FROM-SUMMARY",
        "AXIS-UNIT",
        "(id 424242)",
        "(id 434343)",
        "COLUMN-MEANING",
        "columns.json",
    ] {
        assert!(html.contains(needle), "page lacks {needle:?}");
    }
    assert!(
        !html.contains("1.111e5") && !html.contains("2.222e5"),
        "a bare [min, max] pair is shown as an envelope"
    );
    // The y label of the acc_pp plots comes from columns.json.
    let svg = std::fs::read_to_string(out.join("plots/acc_pp_vs_car_load_rail.svg")).unwrap();
    assert!(svg.contains("COLUMN-MEANING (m/s^2)"));
}

/// Checks an envelope line against the rows `(x, y)` it bounds as properties of any
/// envelope, without evaluating the line the way the code draws it: every vertex height
/// is the y of a row within `reach` of the vertex along x (the line is made of the rows'
/// extremes), and no row lies beyond every vertex within `reach` of it (above all of
/// them for the upper line, below for the lower). `reach` is the width of a bin of a
/// binned envelope, 0 for an exact one.
fn check_envelope(line: &[(f64, f64)], rows: &[(f64, f64)], reach: f64, upper: bool, what: &str) {
    let reach = reach * (1.0 + 1e-9) + 1e-12;
    assert!(!line.is_empty(), "{what}: an empty envelope");
    for &(vx, vy) in line {
        assert!(
            rows.iter()
                .any(|&(x, y)| y == vy && (x - vx).abs() <= reach),
            "{what}: vertex ({vx}, {vy}) is no row's value"
        );
    }
    for &(x, y) in rows {
        let near = line
            .iter()
            .filter(|v| (v.0 - x).abs() <= reach)
            .map(|v| v.1);
        let bound = if upper {
            near.fold(f64::NEG_INFINITY, f64::max)
        } else {
            near.fold(f64::INFINITY, f64::min)
        };
        if upper {
            assert!(
                y <= bound,
                "{what}: row ({x}, {y}) above the upper envelope"
            );
        } else {
            assert!(
                y >= bound,
                "{what}: row ({x}, {y}) below the lower envelope"
            );
        }
    }
}

/// The width of one of [`elevib::view::ENVELOPE_BINS`] equal bins over the rows' x.
fn bin_width(rows: &[(f64, f64)]) -> f64 {
    let (lo, hi) = rows
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
            (a.min(r.0), b.max(r.0))
        });
    (hi - lo) / elevib::view::ENVELOPE_BINS as f64
}

/// Deterministic noise in [0, 1) (xorshift of the row number; independent of elevib).
fn noise(i: u64) -> f64 {
    let mut s = i.wrapping_mul(0x2545_F491_4F6C_DD1D) | 1;
    for _ in 0..3 {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
    }
    (s >> 11) as f64 / (1u64 << 53) as f64
}

/// Rows of the synthetic sweep: 50 speeds (a grid: exact envelope points) x 4000
/// eccentricities (dense: binned), every 997th row failed.
const SYN_ROWS: u64 = 200_000;

fn syn_row(i: u64) -> (f64, f64, Option<(f64, f64)>) {
    let speed = 1.0 + (i % 50) as f64 * 0.1;
    let ecc = 0.0005 + (i / 50) as f64 * 1e-6;
    let ok = i % 997 != 13;
    let stress = 300.0 + 2.0 * speed + 1e4 * ecc + 5.0 * noise(i);
    let acc = 0.01 * speed * (1.0 + noise(i + SYN_ROWS));
    (speed, ecc, ok.then_some((stress, acc)))
}

/// Issue 10 item 4 for the page step: the plots of a large `variants.csv` hold a bounded
/// sample of points and bounded envelopes (sizes asserted, not RSS or time), while the
/// envelope is still exact over every row, checked here against the rows themselves.
#[test]
fn sweep_plots_of_a_large_csv_hold_a_bounded_sample_and_an_exact_envelope() {
    use elevib::view::{
        SweepScan, ENVELOPE_BINS, MAX_ENVELOPE_POINTS, MAX_PLOT_POINTS, SWEEP_METRICS,
    };
    use std::io::Write as _;
    let dir = tempfile::tempdir().unwrap();
    let keys = ["run.speed", "excitation.eccentric.eccentricity"];
    {
        let f = std::fs::File::create(dir.path().join("variants.csv")).unwrap();
        let mut w = std::io::BufWriter::new(f);
        writeln!(
            w,
            "id,{},{},scenario,stress_max_mpa,acc_pp,error,check",
            keys[0], keys[1]
        )
        .unwrap();
        for i in 0..SYN_ROWS {
            let (s, e, m) = syn_row(i);
            match m {
                Some((y1, y2)) => writeln!(w, "{i},{s},{e},eccentric,{y1},{y2},,0").unwrap(),
                None => writeln!(w, "{i},{s},{e},eccentric,,,\"bad\",0").unwrap(),
            }
        }
    }
    let ok = (0..SYN_ROWS).filter(|&i| syn_row(i).2.is_some()).count() as u64;
    let scan = SweepScan::read(dir.path()).unwrap();
    let held = scan.held();
    assert_eq!(held.rows, SYN_ROWS);
    assert_eq!(held.scenarios, 1);
    assert!(!held.ranges_from_manifest, "there is no manifest here");
    // Two plotted metrics, each with one bounded sample shared by its plots.
    assert_eq!(held.points_max, MAX_PLOT_POINTS);
    assert_eq!(held.points_total, 2 * MAX_PLOT_POINTS);
    assert!(held.envelope_slots_max <= MAX_ENVELOPE_POINTS, "{held:?}");
    assert!(held.distinct_max <= 9, "{held:?}");

    // Exact over every successful row: at each speed the upper and lower lines go
    // through that speed's extremes; along the eccentricity (binned) no row is outside.
    let speed_env = scan
        .envelope("eccentric", "stress_max_mpa", keys[0])
        .unwrap();
    let ecc_env = scan
        .envelope("eccentric", "stress_max_mpa", keys[1])
        .unwrap();
    assert!(!speed_env.binned() && speed_env.slots() == 50);
    assert!(ecc_env.binned() && ecc_env.slots() == ENVELOPE_BINS);
    let (su, sl) = speed_env.lines();
    let (eu, el) = ecc_env.lines();
    let mut hi = [f64::NEG_INFINITY; 50];
    let mut lo = [f64::INFINITY; 50];
    let mut by_ecc = Vec::new();
    for i in 0..SYN_ROWS {
        let (_, e, m) = syn_row(i);
        let Some((y, _)) = m else { continue };
        let k = (i % 50) as usize;
        hi[k] = hi[k].max(y);
        lo[k] = lo[k].min(y);
        by_ecc.push((e, y));
    }
    let reach = bin_width(&by_ecc);
    check_envelope(&eu, &by_ecc, reach, true, "eccentricity, upper");
    check_envelope(&el, &by_ecc, reach, false, "eccentricity, lower");
    for k in 0..50 {
        assert_eq!(su[k], (1.0 + k as f64 * 0.1, hi[k]), "upper at speed {k}");
        assert_eq!(sl[k], (1.0 + k as f64 * 0.1, lo[k]), "lower at speed {k}");
    }

    // The plots: every one a sample of MAX_PLOT_POINTS that says so, of a bounded size.
    let plots = scan.plot(dir.path()).unwrap();
    assert_eq!(plots.plots.len(), 2 * 2);
    for p in &plots.plots {
        assert!(SWEEP_METRICS.contains(&p.metric.as_str()));
        assert_eq!((p.variants, p.shown), (ok, MAX_PLOT_POINTS));
        assert!(p.sampled());
        let svg = std::fs::read_to_string(&p.path).unwrap();
        let circles = svg.matches("<circle").count();
        // The points plus one legend marker per colour.
        assert!(
            (MAX_PLOT_POINTS..=MAX_PLOT_POINTS + 8).contains(&circles),
            "{}: {circles} circles",
            p.path.display()
        );
        assert!(svg.contains(&format!("{MAX_PLOT_POINTS} of {ok} variants shown")));
        assert!(
            svg.len() < 1_000_000,
            "{}: {} bytes",
            p.path.display(),
            svg.len()
        );
    }
    // The same sample on every read.
    let again = SweepScan::read(dir.path())
        .unwrap()
        .plot(dir.path())
        .unwrap();
    for (a, b) in plots.plots.iter().zip(&again.plots) {
        assert_eq!(
            std::fs::read(&a.path).unwrap(),
            std::fs::read(&b.path).unwrap()
        );
    }
}

/// A real sweep of more variants than a plot shows, with an axis of more than 64 values:
/// the bins come from the manifest's axis ranges, the page says the plots are samples and
/// the envelope still bounds every row of `variants.csv`.
#[test]
fn a_sampled_sweep_plot_bounds_every_row_with_the_manifest_ranges() {
    use elevib::view::{SweepScan, MAX_PLOT_POINTS};
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("dense.toml");
    std::fs::write(
        &file,
        r#"
name = "dense"
scenario = "eccentric"
[set]
"sim.duration" = 0.02
"sim.settle" = 0.01
"sim.dt" = 0.001
[[axis]]
key = "run.speed"
min = 1.0
max = 7.0
steps = 100
[[axis]]
key = "excitation.eccentric.eccentricity"
min = 0.0005
max = 0.004
steps = 60
"#,
    )
    .unwrap();
    let out = dir.path().join("r");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_elevib"))
        .args(["sweep", file.to_str().unwrap(), "--out"])
        .arg(&out)
        .args(["--quiet", "--backend", "cpu"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let scan = SweepScan::read(&out).unwrap();
    assert!(scan.held().ranges_from_manifest);
    assert_eq!(scan.held().points_max, MAX_PLOT_POINTS);
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(
        html.contains(&format!(
            "{MAX_PLOT_POINTS} of 6000 variants shown, envelope over all"
        )),
        "the page says the plots are samples"
    );
    // Every row of the file under the envelope along both keys.
    let mut rdr = csv::Reader::from_path(out.join("variants.csv")).unwrap();
    let h = rdr.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (cs, ce) = (col("run.speed"), col("excitation.eccentric.eccentricity"));
    let metric_cols: Vec<(&str, usize)> = ["stress_max_mpa", "acc_pp", "acc_peak"]
        .iter()
        .map(|&m| (m, col(m)))
        .collect();
    let mut lines = Vec::new();
    for &(m, _) in &metric_cols {
        for (k, c) in [("run.speed", cs), ("excitation.eccentric.eccentricity", ce)] {
            let e = scan.envelope("eccentric", m, k).unwrap();
            assert_eq!(e.binned(), k == "run.speed", "{m} vs {k}");
            lines.push((m, c, e.lines()));
        }
    }
    let records: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    assert_eq!(records.len(), 6000);
    for (m, xc, (upper, lower)) in &lines {
        let mc = metric_cols.iter().find(|q| q.0 == *m).unwrap().1;
        let rows: Vec<(f64, f64)> = records
            .iter()
            .map(|rec| (rec[*xc].parse().unwrap(), rec[mc].parse().unwrap()))
            .collect();
        // Speed is binned (100 values), the eccentricity exact (60 values).
        let reach = if *xc == cs { bin_width(&rows) } else { 0.0 };
        check_envelope(upper, &rows, reach, true, &format!("{m}, upper"));
        check_envelope(lower, &rows, reach, false, &format!("{m}, lower"));
    }
}

/// One element of an SVG: its tag name, attributes and text content.
struct SvgEl {
    tag: String,
    attrs: Vec<(String, String)>,
    text: String,
}

impl SvgEl {
    fn attr(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }

    fn num(&self, name: &str) -> f64 {
        self.attr(name)
            .and_then(|v| v.parse().ok())
            .unwrap_or(f64::NAN)
    }
}

/// The elements of an SVG as plotters writes it (one tag per element, text between tags),
/// read without elevib's code.
fn svg_elements(svg: &str) -> Vec<SvgEl> {
    let mut out = Vec::new();
    for chunk in svg.split('<').skip(1) {
        if chunk.starts_with('/') || chunk.starts_with('?') || chunk.starts_with('!') {
            continue;
        }
        let (tag_part, text) = chunk.split_once('>').unwrap_or((chunk, ""));
        let tag_part = tag_part.trim_end_matches('/');
        let tag = tag_part.split_whitespace().next().unwrap_or("").to_string();
        let mut attrs = Vec::new();
        let mut rest = &tag_part[tag.len()..];
        while let Some(eq) = rest.find("=\"") {
            let name = rest[..eq].trim().to_string();
            let after = &rest[eq + 2..];
            let end = after.find('"').unwrap_or(after.len());
            attrs.push((name, after[..end].to_string()));
            rest = &after[(end + 1).min(after.len())..];
        }
        out.push(SvgEl {
            tag,
            attrs,
            text: text.trim().to_string(),
        });
    }
    out
}

/// The SVG's width and height.
fn svg_size(els: &[SvgEl]) -> (f64, f64) {
    let root = els.iter().find(|e| e.tag == "svg").unwrap();
    (root.num("width"), root.num("height"))
}

/// The horizontal extent of a text element: its anchor and an estimated width of 0.65 em
/// per character (DejaVu Sans digits are 0.64 em; most letters narrower).
fn text_extent(t: &SvgEl) -> (f64, f64) {
    let w = t.text.chars().count() as f64 * 0.65 * t.num("font-size");
    let x = t.num("x");
    match t.attr("text-anchor") {
        Some("middle") => (x - w / 2.0, x + w / 2.0),
        Some("end") => (x - w, x),
        _ => (x, x + w),
    }
}

/// The x tick labels: horizontal texts hanging below a line (`dy="0.76em"`), centred, in
/// the lower part of the plot.
fn x_ticks(els: &[SvgEl]) -> Vec<&SvgEl> {
    let (_, h) = svg_size(els);
    els.iter()
        .filter(|e| {
            e.tag == "text"
                && e.attr("text-anchor") == Some("middle")
                && e.attr("dy") == Some("0.76em")
                && e.attr("transform").is_none()
                && e.num("y") > h * 0.7
        })
        .collect()
}

/// The y tick labels: right-aligned texts left of the plot.
fn y_ticks(els: &[SvgEl]) -> Vec<&SvgEl> {
    els.iter()
        .filter(|e| e.tag == "text" && e.attr("text-anchor") == Some("end"))
        .collect()
}

/// Asserts what every chart must hold: every text inside the drawing, no tick "-0.0"
/// (nor "-0"), the x tick labels apart from each other.
fn assert_readable(path: &std::path::Path) {
    let svg = std::fs::read_to_string(path).unwrap();
    let els = svg_elements(&svg);
    let (w, h) = svg_size(&els);
    for t in els.iter().filter(|e| e.tag == "text") {
        let is_negative_zero =
            t.text.starts_with('-') && t.text[1..].chars().all(|c| c == '0' || c == '.');
        assert!(!is_negative_zero, "{}: tick {:?}", path.display(), t.text);
        if t.attr("transform").is_some() {
            // The rotated y label: its centre and half its length along the height.
            let half = t.text.chars().count() as f64 * 0.65 * t.num("font-size") / 2.0;
            let y = t.num("y");
            assert!(
                y - half >= 0.0 && y + half <= h,
                "{}: y label {:?} runs out of the drawing",
                path.display(),
                t.text
            );
            continue;
        }
        let (a, b) = text_extent(t);
        assert!(
            a >= 0.0 && b <= w && t.num("y") >= 0.0 && t.num("y") <= h,
            "{}: text {:?} at ({a:.0}..{b:.0}, {}) outside {w} x {h}",
            path.display(),
            t.text,
            t.num("y")
        );
    }
    let mut xs: Vec<(f64, f64, &str)> = x_ticks(&els)
        .iter()
        .map(|t| {
            let (a, b) = text_extent(t);
            (a, b, t.text.as_str())
        })
        .collect();
    xs.sort_by(|p, q| p.0.total_cmp(&q.0));
    for pair in xs.windows(2) {
        assert!(
            pair[0].1 < pair[1].0,
            "{}: x ticks {:?} and {:?} overlap",
            path.display(),
            pair[0].2,
            pair[1].2
        );
    }
}

/// A synthetic grid sweep: 11 loads x 4 rope moduli (1.0e11..1.35e11 Pa) x 3 speeds, one
/// scenario, with a fatigue damage over 1e-15..1e-6 and a stress known in closed form.
fn write_grid_csv(dir: &std::path::Path) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    use std::io::Write as _;
    let loads: Vec<f64> = (0..11).map(|i| i as f64 / 10.0).collect();
    let moduli = vec![1.0e11, 1.1e11, 1.2e11, 1.35e11];
    let speeds = vec![2.0, 4.0, 6.0];
    let mut f = std::fs::File::create(dir.join("variants.csv")).unwrap();
    writeln!(
        f,
        "id,car.load,hoist_rope.modulus,run.speed,scenario,acc_wk_max_pp,stress_max_mpa,fatigue_damage,error,check"
    )
    .unwrap();
    let mut id = 0;
    for (il, &l) in loads.iter().enumerate() {
        for (im, &m) in moduli.iter().enumerate() {
            for (is, &v) in speeds.iter().enumerate() {
                let stress = 300 + 10 * il + 2 * im + is;
                // Spread over nine decades, most of them far below the largest.
                let damage =
                    10f64.powf(-15.0 + 9.0 * ((il * 12 + im * 3 + is) as f64 / 131.0).powi(3));
                let wk = 0.1 + 0.05 * v + 0.01 * l;
                writeln!(f, "{id},{l},{m},{v},eccentric,{wk},{stress},{damage},,0").unwrap();
                id += 1;
            }
        }
    }
    (loads, moduli, speeds)
}

#[test]
fn sweep_plots_are_readable_log_where_needed_and_coloured_apart() {
    let dir = tempfile::tempdir().unwrap();
    let (loads, moduli, speeds) = write_grid_csv(dir.path());
    let plots = elevib::view::plot_sweep_detailed(dir.path()).unwrap();
    assert!(!plots.plots.is_empty());
    for p in plots
        .plots
        .iter()
        .map(|p| &p.path)
        .chain(plots.maps.iter().map(|m| &m.path))
    {
        assert_readable(p);
    }
    let read = |name: &str| {
        let svg = std::fs::read_to_string(dir.path().join("plots").join(name)).unwrap();
        svg_elements(&svg)
    };

    // The damage, 1e-15..1e-6: a log axis, its ticks decades, distinct, not "0.0".
    let els = read("fatigue_damage_vs_car_load.svg");
    let ticks: Vec<&str> = y_ticks(&els).iter().map(|t| t.text.as_str()).collect();
    assert!(ticks.len() >= 4, "{ticks:?}");
    let mut distinct = ticks.clone();
    distinct.sort();
    distinct.dedup();
    assert_eq!(distinct.len(), ticks.len(), "{ticks:?}");
    assert!(ticks.iter().all(|t| t.starts_with("1e-")), "{ticks:?}");
    assert!(
        ticks.contains(&"1e-12") || ticks.contains(&"1e-13"),
        "{ticks:?}"
    );
    // A short axis label with its unit; the long meaning goes to the description.
    let y_label = els
        .iter()
        .find(|e| e.tag == "text" && e.attr("transform").is_some())
        .unwrap();
    assert!(y_label.text.chars().count() <= 40, "{:?}", y_label.text);
    assert!(y_label.text.ends_with("(-)"), "{:?}", y_label.text);
    assert!(els
        .iter()
        .any(|e| e.tag == "desc" && e.text.contains("Miner damage")));

    // The rope modulus, 1e11 Pa: ticks in GPa, apart, and no long digit strings.
    let els = read("stress_max_mpa_vs_hoist_rope_modulus.svg");
    let xt: Vec<&str> = x_ticks(&els).iter().map(|t| t.text.as_str()).collect();
    assert!(xt.len() >= 3, "{xt:?}");
    assert!(xt.iter().all(|t| t.len() <= 7), "{xt:?}");
    assert!(
        els.iter()
            .any(|e| e.tag == "text" && e.text.contains("(GPa)")),
        "the modulus axis is in GPa"
    );

    // Coloured by the 11 loads: more levels than the palette's 8, so a colour bar and a
    // colour per load (the loads are the bar's steps here).
    let els = read("stress_max_mpa_vs_run_speed.svg");
    let (w, _) = svg_size(&els);
    let plot_w = 900.0;
    let mut fills: Vec<&str> = els
        .iter()
        .filter(|e| e.tag == "circle" && e.num("cx") < plot_w)
        .filter_map(|e| e.attr("fill"))
        .collect();
    fills.sort();
    fills.dedup();
    let bar_steps = els
        .iter()
        .filter(|e| e.tag == "rect" && e.num("x") > plot_w && e.num("width") < w)
        .count();
    assert!(
        fills.len() >= loads.len() || bar_steps >= 20,
        "{} colours for {} loads, {bar_steps} colour bar steps",
        fills.len(),
        loads.len()
    );
    assert!(fills.len() > 8, "{fills:?}");
    assert!(bar_steps >= 20, "a colour bar: {bar_steps}");

    // The heat map of the first two grid axes: a cell per (load, modulus), each the
    // largest stress over the speeds: 300 + 10 il + 2 im + 2.
    let map = plots
        .maps
        .iter()
        .find(|m| m.metric == "stress_max_mpa")
        .expect("a stress map");
    assert_eq!(
        (map.x_key.as_str(), map.y_key.as_str()),
        ("car.load", "hoist_rope.modulus")
    );
    assert_eq!((map.x_levels, map.y_levels), (loads.len(), moduli.len()));
    let svg = std::fs::read_to_string(&map.path).unwrap();
    let els = svg_elements(&svg);
    let (w, _) = svg_size(&els);
    let cells: Vec<&SvgEl> = els
        .iter()
        .filter(|e| e.tag == "rect" && e.num("x") < plot_w && e.num("width") < w)
        .collect();
    assert_eq!(cells.len(), loads.len() * moduli.len());
    let texts: Vec<&str> = els
        .iter()
        .filter(|e| e.tag == "text")
        .map(|e| e.text.as_str())
        .collect();
    for il in 0..loads.len() {
        for im in 0..moduli.len() {
            let want = (300 + 10 * il + 2 * im + speeds.len() - 1).to_string();
            assert!(texts.contains(&want.as_str()), "cell {il},{im}: {want}");
        }
    }
    // Fatigue over nine decades: its map's colour bar is log.
    let damage_map = plots
        .maps
        .iter()
        .find(|m| m.metric == "fatigue_damage")
        .unwrap();
    let svg = std::fs::read_to_string(&damage_map.path).unwrap();
    assert!(svg.contains("1e-"), "log colour bar ticks");
}

#[test]
fn color_by_picks_the_key_and_refuses_one_that_is_not_swept() {
    let dir = tempfile::tempdir().unwrap();
    write_grid_csv(dir.path());
    let options = elevib::view::PlotOptions {
        colour_by: Some("hoist_rope.modulus".into()),
    };
    let plots = elevib::view::plot_sweep_with(dir.path(), &options).unwrap();
    let p = plots
        .plots
        .iter()
        .find(|p| p.metric == "acc_wk_max_pp" && p.key == "car.load")
        .unwrap();
    let svg = std::fs::read_to_string(&p.path).unwrap();
    let els = svg_elements(&svg);
    // Four moduli: four legend entries in GPa, four colours.
    let legend: Vec<&str> = els
        .iter()
        .filter(|e| e.tag == "text" && e.text.contains("GPa"))
        .map(|e| e.text.as_str())
        .collect();
    assert_eq!(legend.len(), 4, "{legend:?}");
    assert!(
        legend.iter().any(|t| t.ends_with("= 135 GPa")),
        "{legend:?}"
    );
    // The modulus' own plot is coloured by the default key instead.
    assert!(plots.plots.iter().any(|p| p.key == "hoist_rope.modulus"));

    let bad = elevib::view::PlotOptions {
        colour_by: Some("car.lod".into()),
    };
    let e = elevib::view::plot_sweep_with(dir.path(), &bad).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    let msg = e.to_string();
    assert!(
        msg.contains("car.lod") && msg.contains("car.load, hoist_rope.modulus, run.speed"),
        "{msg}"
    );

    // The command takes the flag.
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_elevib"))
        .args(["plot", dir.path().to_str().unwrap(), "--color-by", "nope"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a swept key"));
}

#[test]
fn results_page_reads_ride_first_and_says_what_check_means() {
    let dir = tempfile::tempdir().unwrap();
    let out = run_sweep(dir.path());
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    parse_page(&html);
    // The ride metrics are listed and plotted.
    for m in ["acc_wk_max_pp", "acc_wk_a95_pp"] {
        assert!(html.contains(&format!("<code>{m}</code>")), "{m} listed");
        assert!(
            html.contains(&format!("plots/{m}_vs_car_load_rail.svg")),
            "{m} plotted"
        );
        assert!(out
            .join(format!("plots/{m}_vs_car_load_rail.svg"))
            .is_file());
    }
    // Envelope table in reading order, the bookkeeping apart after it.
    let envelopes = &html[html.find("id=\"envelopes\"").unwrap()..];
    let at = |s: &str| envelopes.find(&format!("<code>{s}</code>")).unwrap();
    assert!(at("acc_wk_max_pp") < at("acc_pp"));
    assert!(at("acc_pp") < at("stress_max_mpa"));
    assert!(at("stress_max_mpa") < at("safety_factor_min"));
    assert!(at("safety_factor_min") < at("fatigue_damage"));
    let book = envelopes.find("Bookkeeping").unwrap();
    assert!(at("fatigue_life_hours") < book && book < at("dt") && at("dt") < at("steps"));
    // Every meaning in columns.json's words, check's included, and no other wording.
    let columns: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("columns.json")).unwrap()).unwrap();
    let list = columns["columns"].as_array().unwrap();
    for c in list {
        let name = c["name"].as_str().unwrap();
        if name.starts_with("ride_") {
            continue;
        }
        let meaning = elevib::view::escape(c["meaning"].as_str().unwrap());
        assert!(html.contains(&meaning), "{name}: {meaning}");
    }
    assert!(html.contains("16 hex digits of SHA-256"), "check's meaning");
    assert!(!html.contains("which excitations the variant runs"));
    // Not a trip: no ride_* column listed, nor named in the "Not drawn" note.
    assert!(
        !html.contains("ride_"),
        "a ride_* column on a page without a trip"
    );
    // Two grid axes for the eccentric scenario: its maps are on the page.
    assert!(html.contains(
        "plots/map_stress_max_mpa_car_load_excitation_eccentric_eccentricity_eccentric.svg"
    ));
    assert!(!html.contains("map_stress_max_mpa_car_load_excitation_eccentric_eccentricity_rail"));
}

/// Every time-history CSV has its columns' units and meanings beside it, one entry per
/// header column in the same order, none without a unit or a meaning.
#[test]
fn a_time_history_csv_has_its_units_beside_it() {
    let dir = tempfile::tempdir().unwrap();
    for scenario in ["eccentric", "travel"] {
        let csv = dir.path().join(format!("{scenario}.csv"));
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_elevib"))
            .args(["simulate", "--scenario", scenario, "--out"])
            .arg(&csv)
            .args(["--set", "sim.duration=1.5", "--set", "sim.settle=0.5"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let text = std::fs::read_to_string(&csv).unwrap();
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let side = elevib::io::columns::columns_path(&csv);
        assert_eq!(side, dir.path().join(format!("{scenario}.columns.json")));
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&side).unwrap()).unwrap();
        let cols = v["columns"].as_array().unwrap();
        let names: Vec<&str> = cols.iter().map(|c| c["name"].as_str().unwrap()).collect();
        assert_eq!(names, header, "{scenario}");
        for c in cols {
            assert!(!c["unit"].as_str().unwrap().is_empty(), "{c}");
            assert!(!c["meaning"].as_str().unwrap().is_empty(), "{c}");
        }
        let unit = |n: &str| cols.iter().find(|c| c["name"] == n).unwrap()["unit"].clone();
        assert_eq!(unit("t"), "s");
        assert_eq!(unit("cabin_acc"), "m/s^2");
        assert_eq!(unit("stress_hoist_car_mpa"), "MPa");
    }
}
