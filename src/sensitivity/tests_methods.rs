//! The methods beside Sobol and Morris through the same design and analysis code a sweep
//! folder goes through (a test function in place of the elevator model): analytic
//! values (Ishigami for eFAST and RBD-FAST, the linear model's DGSM and main effects,
//! grouped Ishigami), regional sensitivity on a known split, failed rows, the
//! comparison across methods, refusals; and a synthetic results folder in the
//! documented format analysed end to end.

use std::f64::consts::PI;

use super::dir::{analyse_dir, DirOptions};
use super::tests::ishigami;
use super::*;
use crate::limits::Limit;
use crate::sweep::design::{Axis, Design, Groups, Method, Spacing};

fn uniform(key: &str, min: f64, max: f64) -> Axis {
    Axis::range(key, min, max, 0, Spacing::Linear)
}

/// Ishigami's (S1, ST) for a = 7, b = 0.1.
fn ishigami_exact() -> ([f64; 3], [f64; 3]) {
    let (s1, st, _) = super::tests::ishigami_exact();
    (s1, st)
}

fn ishigami_axes() -> Vec<Axis> {
    (1..=3)
        .map(|i| uniform(&format!("x{i}"), -PI, PI))
        .collect()
}

fn settings(bootstrap: usize) -> Settings {
    Settings {
        bootstrap,
        seed: 3,
        ..Settings::default()
    }
}

fn request(methods: &[AnalysisMethod]) -> Request {
    Request {
        methods: methods.to_vec(),
        keep_empty: true,
        strict: true,
        ..Request::default()
    }
}

fn table(a: &OutputAnalysis) -> &TableResult {
    a.indices
        .as_ref()
        .and_then(Indices::table)
        .unwrap_or_else(|| panic!("no table: {:?}", a.note))
}

fn value(t: &TableResult, name: &str, col: &str) -> Estimate {
    t.get(name, col)
        .unwrap_or_else(|| panic!("no {col} of {name} in {:?}", t.terms))
}

fn near(got: f64, want: f64, tol: f64, what: &str) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: {got} against {want} (+- {tol})"
    );
}

#[test]
fn efast_through_the_design_gives_ishigami_indices() {
    let design = Design::new(
        ishigami_axes(),
        Method::Fast {
            n: 1025,
            m: 4,
            resamples: 8,
            seed: 2,
        },
    )
    .unwrap();
    let s = evaluate(&design, &["y"], |x| Ok(vec![ishigami(x)]));
    let out = analyse_request(
        &design,
        &s,
        &settings(500),
        &request(&[AnalysisMethod::Fast]),
    )
    .unwrap();
    let t = table(&out[0]);
    let (s1, st) = ishigami_exact();
    for i in 0..3 {
        let name = format!("x{}", i + 1);
        let e1 = value(t, &name, "S1");
        let et = value(t, &name, "ST");
        // eFAST's interference bias is of the order of 0.01-0.03 at M = 4 (Saltelli 1999).
        near(e1.value, s1[i], 0.03, &format!("S1 {name}"));
        near(et.value, st[i], 0.05, &format!("ST {name}"));
        assert!(e1.ci.is_some(), "8 replicates give an interval");
    }
    // The default of a fast design is eFAST.
    let default = analyse(&design, &s, &settings(0)).unwrap();
    assert_eq!(default[0].method, Some(AnalysisMethod::Fast));
}

#[test]
fn a_failed_row_drops_only_its_curves_replicate() {
    let design = Design::new(
        ishigami_axes(),
        Method::Fast {
            n: 257,
            m: 4,
            resamples: 4,
            seed: 1,
        },
    )
    .unwrap();
    // Row 300 lies on replicate 0, factor 1's curve (rows 257..514).
    let s = evaluate(&design, &["y"], |x| {
        if x == design.point(300).unwrap().as_slice() {
            Err("diverged".into())
        } else {
            Ok(vec![ishigami(x)])
        }
    });
    let out = analyse_request(
        &design,
        &s,
        &settings(100),
        &request(&[AnalysisMethod::Fast]),
    )
    .unwrap();
    let a = &out[0];
    assert_eq!(a.exclusions.units, 12);
    assert_eq!(a.exclusions.failed, 1);
    let t = table(a);
    assert!(
        t.notes.iter().any(|n| n.contains("factor 1: 1 of 4")),
        "{:?}",
        t.notes
    );
    assert!(value(t, "x2", "S1").value > 0.3);
}

#[test]
fn rbd_fast_delta_pawn_and_hdmr_on_an_lhs_sample_of_ishigami() {
    let design = Design::new(
        ishigami_axes(),
        Method::Lhs {
            count: 4000,
            seed: 5,
        },
    )
    .unwrap();
    let s = evaluate(&design, &["y"], |x| Ok(vec![ishigami(x)]));
    let out = analyse(&design, &s, &settings(100)).unwrap();
    let methods: Vec<_> = out.iter().map(|a| a.method.unwrap()).collect();
    assert_eq!(methods, AnalysisMethod::GIVEN_DATA);
    let (s1, _) = ishigami_exact();
    let rbd = table(&out[0]);
    for (i, &want) in s1.iter().enumerate() {
        let name = format!("x{}", i + 1);
        // RBD-FAST at 4000 rows: bias and noise about 0.02 (Plischke 2010).
        near(
            value(rbd, &name, "S1").value,
            want,
            0.04,
            &format!("rbd S1 {name}"),
        );
    }
    // HDMR's two-interval cubic splines (SALib's default) follow sin x1 but not the two
    // periods of sin^2 x2: its S is below x2's S1 there, and x3 (no first order) is ~0.
    let h = table(&out[3]);
    near(value(h, "x1", "S").value, s1[0], 0.05, "hdmr S x1");
    assert!(value(h, "x3", "S").value < 0.02);
    // x3 acts only with x1: delta and PAWN see it, below x2.
    let d = table(&out[1]);
    assert!(value(d, "x2", "delta").value > value(d, "x3", "delta").value);
    let p = table(&out[2]);
    assert!(value(p, "x2", "median").value > value(p, "x3", "median").value);
}

#[test]
fn dgsm_of_a_linear_model_is_its_exact_bound() {
    let a = [1.0, 2.0, 0.5];
    let axes: Vec<Axis> = (0..3)
        .map(|i| uniform(&format!("x{i}"), 0.0, 1.0))
        .collect();
    let design = Design::new(
        axes,
        Method::FiniteDiff {
            count: 256,
            step: 0.01,
            seed: 4,
        },
    )
    .unwrap();
    let s = evaluate(&design, &["y"], |x| {
        Ok(vec![x.iter().zip(&a).map(|(x, a)| x * a).sum::<f64>()])
    });
    let out = analyse(&design, &s, &settings(200)).unwrap();
    let t = table(&out[0]);
    let sum: f64 = a.iter().map(|v| v * v).sum();
    for (i, ai) in a.iter().enumerate() {
        let name = format!("x{i}");
        // The derivative is exact for a linear model: vi = a_i^2 per unit range.
        near(value(t, &name, "vi").value, ai * ai, 1e-9, "vi");
        // dgsm = a_i^2 / (pi^2 V), V = sum a^2 / 12 up to the sample variance.
        let exact = 12.0 * ai * ai / (PI * PI * sum);
        near(value(t, &name, "dgsm").value, exact, 0.1 * exact, "dgsm");
        assert!(
            value(t, &name, "dgsm").value >= ai * ai / sum,
            "the bound is above ST"
        );
    }
}

#[test]
fn ff_main_effects_of_a_linear_model_at_the_axis_ends() {
    let axes = vec![
        uniform("a", 0.0, 1.0),
        uniform("b", 10.0, 20.0),
        Axis::list("c", vec![1.0, 2.0, 4.0]),
    ];
    let design = Design::new(axes, Method::Ff).unwrap();
    let s = evaluate(&design, &["y"], |x| {
        Ok(vec![3.0 + 2.0 * x[0] - 0.1 * x[1] + x[2]])
    });
    let out = analyse(&design, &s, &settings(0)).unwrap();
    let t = table(&out[0]);
    // ME is half the high-minus-low difference: 2 * 1 / 2, -0.1 * 10 / 2, (4 - 1) / 2.
    near(value(t, "a", "ME").value, 1.0, 1e-12, "a");
    near(value(t, "b", "ME").value, -0.5, 1e-12, "b");
    near(value(t, "c", "ME").value, 1.5, 1e-12, "c");
    near(value(t, "dummy_0", "ME").value, 0.0, 1e-12, "dummy");
    // A failed row leaves a saturated design unanalysable, saying so.
    let bad = evaluate(&design, &["y"], |x| {
        if x[0] == 1.0 && x[1] == 20.0 {
            Err("x".into())
        } else {
            Ok(vec![x[0]])
        }
    });
    let e = analyse(&design, &bad, &settings(0))
        .unwrap_err()
        .to_string();
    assert!(e.contains("needs every row"), "{e}");
}

#[test]
fn grouped_sobol_of_ishigami_and_grouped_morris_of_a_linear_model() {
    let labels = [Some("x1x3".to_string()), None, Some("x1x3".to_string())];
    let groups = Groups::from_labels(&labels, &["x1", "x2", "x3"]).unwrap();
    let design = Design::with_groups(
        ishigami_axes(),
        Method::Saltelli {
            count: 4096,
            seed: 1,
            second_order: false,
        },
        groups.clone(),
    )
    .unwrap();
    let s = evaluate(&design, &["y"], |x| Ok(vec![ishigami(x)]));
    let out = analyse(&design, &s, &settings(200)).unwrap();
    let Some(Indices::Sobol(r)) = &out[0].indices else {
        panic!("{:?}", out[0].note)
    };
    let (s1, _) = ishigami_exact();
    let names: Vec<&str> = r.factors.iter().map(|f| f.factor.as_str()).collect();
    assert_eq!(names, ["x1x3", "x2"]);
    // The group {x1, x3}: S1 = S1 + S3 + S13 = 1 - S2, ST likewise; x2 alone S1 = ST.
    near(r.factors[0].s1.value, 1.0 - s1[1], 0.03, "S1 of {x1, x3}");
    near(r.factors[0].st.value, 1.0 - s1[1], 0.03, "ST of {x1, x3}");
    near(r.factors[1].st.value, s1[1], 0.03, "ST of x2");
    // Morris: a group's mu* is the mean of its members' |effect| per unit range.
    let axes: Vec<Axis> = (0..4)
        .map(|i| uniform(&format!("x{i}"), 0.0, 1.0))
        .collect();
    let g = Groups::new(&["ab", "ab", "c", "d"]).unwrap();
    let design = Design::with_groups(
        axes,
        Method::Morris {
            trajectories: 20,
            levels: 4,
            seed: 3,
            candidates: None,
        },
        Some(g),
    )
    .unwrap();
    let s = evaluate(&design, &["y"], |x| {
        Ok(vec![x[0] + 3.0 * x[1] - 2.0 * x[2]])
    });
    let out = analyse(&design, &s, &settings(100)).unwrap();
    let Some(Indices::Morris(m)) = &out[0].indices else {
        panic!("{:?}", out[0].note)
    };
    let mu: Vec<(String, f64)> = m
        .factors
        .iter()
        .map(|f| (f.factor.clone(), f.mu_star.value))
        .collect();
    assert_eq!(mu.len(), 3);
    // Both members of `ab` move in one step, each by delta in its own direction, so
    // each gets |dy / du| = |1 +- 3|, 2 or 4: the group's mu* lies between; a
    // one-member group has its exact |a|.
    near(mu[1].1, 2.0, 1e-9, "mu* of c");
    near(mu[2].1, 0.0, 1e-9, "mu* of d");
    assert!(mu[0].1 > 0.5, "{mu:?}");
}

#[test]
fn regional_sensitivity_finds_the_factor_that_decides_a_limit() {
    let axes = vec![uniform("a", 0.0, 1.0), uniform("b", 0.0, 1.0)];
    let design = Design::new(
        axes,
        Method::Lhs {
            count: 2000,
            seed: 1,
        },
    )
    .unwrap();
    let s = evaluate(&design, &["stress_max_mpa"], |x| {
        Ok(vec![300.0 + 100.0 * x[0] + 1e-3 * x[1]])
    });
    let limit = Limit::parse("stress_max_mpa<=350").unwrap();
    let req = Request {
        methods: vec![AnalysisMethod::Delta],
        limits: vec![limit],
        keep_empty: true,
        strict: true,
        ..Request::default()
    };
    let out = analyse_request(&design, &s, &settings(100), &req).unwrap();
    assert_eq!(out.len(), 2);
    let t = table(&out[1]);
    let split = t.split.as_ref().unwrap();
    assert_eq!(split.text, "stress_max_mpa <= 350 MPa");
    assert!(
        (split.passing as f64 - 1000.0).abs() < 30.0,
        "{}",
        split.passing
    );
    near(value(t, "a", "KS").value, 1.0, 0.01, "KS a");
    assert!(value(t, "b", "KS").value < 0.1);
    let a_bins: Vec<f64> = split
        .bins
        .iter()
        .filter(|b| b.factor == "a")
        .map(|b| b.pass_fraction.unwrap().value)
        .collect();
    assert_eq!(a_bins.len(), 10);
    assert_eq!(a_bins[0], 1.0);
    assert_eq!(a_bins[9], 0.0);
    // rsa without a limit, or a limit nothing fails, is refused with advice.
    let e = analyse_request(&design, &s, &settings(0), &request(&[AnalysisMethod::Rsa]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("--limit"), "{e}");
    let all_pass = Request {
        limits: vec![Limit::parse("stress_max_mpa<=1000").unwrap()],
        ..req
    };
    let e = analyse_request(&design, &s, &settings(0), &all_pass).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("move the limit"), "{e}");
}

#[test]
fn refusals_say_what_to_do_instead() {
    let design = Design::new(
        ishigami_axes(),
        Method::Lhs {
            count: 200,
            seed: 1,
        },
    )
    .unwrap();
    let s = evaluate(&design, &["y", "flat"], |x| Ok(vec![ishigami(x), 2.0]));
    // A method that needs its own design.
    for m in [
        AnalysisMethod::Fast,
        AnalysisMethod::Sobol,
        AnalysisMethod::Dgsm,
    ] {
        let e = analyse_request(&design, &s, &settings(0), &request(&[m])).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("needs the rows of a"), "{e}");
    }
    // A constant output: an error when named, a note in a default analysis.
    let e = analyse_request(
        &design,
        &s,
        &settings(0),
        &request(&[AnalysisMethod::Delta]),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("flat") && e.contains("constant"), "{e}");
    let lenient = Request {
        strict: false,
        ..request(&[AnalysisMethod::Delta])
    };
    let out = analyse_request(&design, &s, &settings(0), &lenient).unwrap();
    assert!(out[1].note.as_deref().unwrap_or("").contains("constant"));
    // Too few rows for HDMR (300).
    let e = analyse_request(&design, &s, &settings(0), &request(&[AnalysisMethod::Hdmr]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("at least 300 rows"), "{e}");
}

#[test]
fn the_methods_are_compared_and_a_factor_without_effect_can_be_fixed() {
    let mut axes = ishigami_axes();
    axes.push(uniform("idle", 0.0, 1.0));
    let design = Design::new(
        axes,
        Method::Saltelli {
            count: 2048,
            seed: 7,
            second_order: false,
        },
    )
    .unwrap();
    let s = evaluate(&design, &["y"], |x| Ok(vec![ishigami(x)]));
    let methods = [
        AnalysisMethod::Sobol,
        AnalysisMethod::RbdFast,
        AnalysisMethod::Delta,
    ];
    let out = analyse_request(&design, &s, &settings(200), &request(&methods)).unwrap();
    let pairs: Vec<(AnalysisMethod, &OutputAnalysis)> =
        out.iter().map(|a| (a.method.unwrap(), a)).collect();
    let sum = summary::summarise("eccentric", "y", &pairs, 0.01).unwrap();
    assert_eq!(sum.measures.len(), 3);
    let order: Vec<&str> = sum.ranking.iter().map(|r| r.factor.as_str()).collect();
    assert_eq!(order[3], "idle", "{order:?}");
    assert_eq!(sum.fixing_measures, ["sobol ST"]);
    let fixed: Vec<&str> = sum.fixable.iter().map(|f| f.factor.as_str()).collect();
    assert_eq!(fixed, ["idle"]);
    // ST counts x1's interaction with x3, a first order does not: Sobol's ST puts x1
    // above x2 and RBD-FAST's S1 below it, both with separate intervals.
    assert!(
        sum.disagreements
            .iter()
            .any(|d| d.contains("`x1` above `x2` by sobol ST") && d.contains("rbd-fast S1")),
        "{:?}",
        sum.disagreements
    );
}

/// A results folder in the documented format (sweep file, `manifest.json`,
/// `variants.csv` with id, the swept keys, scenario, the metric columns and error),
/// its metric a known function of the factors.
#[test]
fn a_synthetic_results_folder_is_analysed_into_its_own_output_folder() {
    let d = tempfile::tempdir().unwrap();
    let sweep = d.path().join("s.toml");
    std::fs::write(
        &sweep,
        "name = \"synthetic\"\nscenario = \"eccentric\"\n[set]\n\"sim.duration\" = 0.05\n\"sim.settle\" = 0.0\n[design]\nmethod = \"lhs\"\ncount = 600\nseed = 4\n[[axis]]\nkey = \"car.load\"\nmin = 0.0\nmax = 1.0\n[[axis]]\nkey = \"run.speed\"\nmin = 2.0\nmax = 6.0\n[[axis]]\nkey = \"hoistway.position\"\nmin = 10.0\nmax = 90.0\n",
    )
    .unwrap();
    let spec = crate::sweep::spec::SweepSpec::load(&sweep).unwrap();
    // A real (short) run of the design makes a verified folder; its rows are then
    // rewritten with a known output and fresh checks, as a sweep would write them.
    let dir = d.path().join("results");
    crate::sweep::run_on(
        &spec,
        &crate::sweep::SweepOptions::new(&dir),
        crate::sweep::Engine::Cpu,
        "cpu".into(),
        &mut crate::sweep::Silent,
    )
    .unwrap();
    let manifest = crate::sweep::results::Manifest::read(&dir).unwrap();
    let names: Vec<&str> = manifest.metric_set().names().collect();
    let mut csv = crate::sweep::results::header_line(&manifest.keys, manifest.metric_set());
    for id in 0..spec.design.len() {
        let x = spec.design.point(id).unwrap();
        // Load matters most, speed (squared) less, position not at all; the other
        // metrics have no value.
        let y = 300.0 + 100.0 * x[0] + 2.0 * x[1] * x[1];
        let cells: Vec<String> = names
            .iter()
            .map(|&n| {
                if n == "stress_max_mpa" {
                    y.to_string()
                } else {
                    String::new()
                }
            })
            .collect();
        let body = format!(
            "{id},{},{},{},eccentric,{},",
            x[0],
            x[1],
            x[2],
            cells.join(",")
        );
        let check = crate::sweep::results::row_check(&manifest.identity.sha256, &body);
        csv.push_str(&format!("{body},{check}\n"));
    }
    std::fs::write(dir.join("variants.csv"), csv).unwrap();
    let out = dir.join("sensitivity");
    let opts = DirOptions {
        limits: vec![Limit::parse("stress_max_mpa<=350").unwrap()],
        out: Some(out.clone()),
        ..DirOptions::default()
    };
    let (report, files) = analyse_dir(&dir, None, &opts).unwrap();
    // The other metrics have no value in this sweep: left out, not blocks of "0 of
    // 600 rows used".
    assert!(report.results.iter().all(|r| r.metric == "stress_max_mpa"));
    let methods: Vec<String> = report
        .results
        .iter()
        .map(|r| r.method(&report.design).name().to_string())
        .collect();
    assert_eq!(methods, ["rbd-fast", "delta", "pawn", "hdmr", "rsa"]);
    assert!(files.iter().all(|f| f.starts_with(&out)), "{files:?}");
    assert!(!dir.join("sensitivity.md").exists());
    let md = std::fs::read_to_string(out.join("sensitivity.md")).unwrap();
    assert!(
        md.contains("### RBD-FAST") && md.contains("## Across the methods"),
        "{md}"
    );
    assert!(
        md.contains("stress_max_mpa <= 350 MPa") && md.contains("best bin"),
        "{md}"
    );
    assert!(out
        .join("plots/sensitivity_stress_max_mpa_delta.svg")
        .exists());
    assert!(out
        .join("plots/sensitivity_stress_max_mpa_rsa_le_350.svg")
        .exists());
    let sum = report.summary.as_ref().unwrap();
    let order: Vec<&str> = sum.outputs[0]
        .ranking
        .iter()
        .map(|r| r.factor.as_str())
        .collect();
    assert_eq!(order, ["car.load", "run.speed", "hoistway.position"]);
    // The JSON reads back (the plot command draws from it).
    let text = std::fs::read_to_string(out.join("sensitivity.json")).unwrap();
    let back: super::result::Report = serde_json::from_str(&text).unwrap();
    assert_eq!(back.results.len(), report.results.len());
}
