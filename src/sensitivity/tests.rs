//! Published test functions with known indices, run through the same design
//! (`crate::sweep::design`) and estimator code as a sweep, a function in place of the
//! elevator model.

use super::bench::g_function;
use super::*;
use crate::metrics::Metrics;
use crate::sweep::design::{Axis, AxisValues, Design, Distribution, Method, Spacing};
use std::f64::consts::PI;

fn uniform(key: &str, min: f64, max: f64) -> Axis {
    Axis::range(key, min, max, 0, Spacing::Linear)
}

fn saltelli(axes: Vec<Axis>, count: usize, seed: u64, second_order: bool) -> Design {
    Design::new(
        axes,
        Method::Saltelli {
            count,
            seed,
            second_order,
        },
    )
    .unwrap()
}

fn sobol_of(a: &OutputAnalysis) -> &SobolResult {
    match &a.indices {
        Some(Indices::Sobol(r)) => r,
        other => panic!("expected Sobol indices, got {other:?} ({:?})", a.note),
    }
}

fn morris_of(a: &OutputAnalysis) -> &MorrisResult {
    match &a.indices {
        Some(Indices::Morris(r)) => r,
        other => panic!("expected Morris results, got {other:?} ({:?})", a.note),
    }
}

/// Ishigami & Homma (1990): sin x1 + a sin^2 x2 + b x3^4 sin x1, on [-pi, pi]^3.
pub(super) fn ishigami(x: &[f64]) -> f64 {
    let (a, b) = (7.0, 0.1);
    x[0].sin() + a * x[1].sin().powi(2) + b * x[2].powi(4) * x[0].sin()
}

/// Analytic Ishigami indices for a = 7, b = 0.1 (Sobol' & Levitan 1999):
/// V1 = 1/2 (1 + b pi^4 / 5)^2, V2 = a^2 / 8, V13 = b^2 pi^8 (1/18 - 1/50), V = sum.
pub(super) fn ishigami_exact() -> ([f64; 3], [f64; 3], f64) {
    let (a, b) = (7.0f64, 0.1f64);
    let v1 = 0.5 * (1.0 + b * PI.powi(4) / 5.0).powi(2);
    let v2 = a * a / 8.0;
    let v13 = b * b * PI.powi(8) * (1.0 / 18.0 - 1.0 / 50.0);
    let v = v1 + v2 + v13;
    (
        [v1 / v, v2 / v, 0.0],
        [(v1 + v13) / v, v2 / v, v13 / v],
        v13 / v,
    )
}

fn ishigami_axes() -> Vec<Axis> {
    (1..=3)
        .map(|i| uniform(&format!("x{i}"), -PI, PI))
        .collect()
}

#[test]
fn analytic_ishigami_values_are_the_published_ones() {
    // The published figures: S1 = (0.3139, 0.4424, 0), ST = (0.5576, 0.4424, 0.2437).
    let (s1, st, s13) = ishigami_exact();
    for (got, want) in s1.iter().zip([0.3139, 0.4424, 0.0]) {
        assert!((got - want).abs() < 1e-4, "{s1:?}");
    }
    for (got, want) in st.iter().zip([0.5576, 0.4424, 0.2437]) {
        assert!((got - want).abs() < 1e-4, "{st:?}");
    }
    assert!((s13 - 0.2437).abs() < 1e-4);
}

#[test]
fn ishigami_indices_within_0_02_at_8192() {
    let (s1, st, s13) = ishigami_exact();
    for second in [false, true] {
        let design = saltelli(ishigami_axes(), 8192, 2026, second);
        let samples = evaluate(&design, &["y"], |x| Ok(vec![ishigami(x)]));
        let settings = Settings {
            bootstrap: 200,
            ..Settings::default()
        };
        let res = analyse(&design, &samples, &settings).unwrap();
        let r = sobol_of(&res[0]);
        assert_eq!(r.base_points, 8192);
        for i in 0..3 {
            let f = &r.factors[i];
            assert!(
                (f.s1.value - s1[i]).abs() < 0.02,
                "S1 x{}: {} vs {}",
                i + 1,
                f.s1.value,
                s1[i]
            );
            assert!(
                (f.st.value - st[i]).abs() < 0.02,
                "ST x{}: {} vs {}",
                i + 1,
                f.st.value,
                st[i]
            );
            // The convergence column is the first half of the same points.
            assert!((f.st_half.unwrap() - st[i]).abs() < 0.04);
        }
        assert_eq!(r.half_base_points, 4096);
        assert!((r.sum_s1.value - s1.iter().sum::<f64>()).abs() < 0.03);
        if second {
            let want = [(0, 1, 0.0), (0, 2, s13), (1, 2, 0.0)];
            assert_eq!(r.pairs.len(), 3);
            for (p, (a, b, v)) in r.pairs.iter().zip(want) {
                assert_eq!(
                    (p.a.as_str(), p.b.as_str()),
                    (design.keys()[a], design.keys()[b])
                );
                assert!(
                    (p.s2.value - v).abs() < 0.02,
                    "S2 {a}{b}: {} vs {v}",
                    p.s2.value
                );
            }
        } else {
            assert!(r.pairs.is_empty());
        }
    }
}

#[test]
fn sobol_g_function_indices_within_0_02() {
    let a = [0.0, 1.0, 4.5, 9.0, 99.0];
    // Sobol' (1993): V_i = 1 / (3 (1 + a_i)^2), V = prod (1 + V_i) - 1,
    // S1_i = V_i / V, ST_i = V_i prod_{j != i} (1 + V_j) / V.
    let vi: Vec<f64> = a
        .iter()
        .map(|ai| 1.0 / (3.0 * (1.0 + ai) * (1.0 + ai)))
        .collect();
    let v = vi.iter().map(|x| 1.0 + x).product::<f64>() - 1.0;
    let axes = (0..5)
        .map(|i| uniform(&format!("x{i}"), 0.0, 1.0))
        .collect();
    let design = saltelli(axes, 8192, 7, false);
    let samples = evaluate(&design, &["g"], |x| Ok(vec![g_function(&a, x)]));
    let res = analyse(
        &design,
        &samples,
        &Settings {
            bootstrap: 0,
            ..Settings::default()
        },
    )
    .unwrap();
    let r = sobol_of(&res[0]);
    for i in 0..5 {
        let s1 = vi[i] / v;
        let st = vi[i]
            * (0..5)
                .filter(|&j| j != i)
                .map(|j| 1.0 + vi[j])
                .product::<f64>()
            / v;
        let f = &r.factors[i];
        assert!(
            (f.s1.value - s1).abs() < 0.02,
            "S1 x{i}: {} vs {s1}",
            f.s1.value
        );
        assert!(
            (f.st.value - st).abs() < 0.02,
            "ST x{i}: {} vs {st}",
            f.st.value
        );
        assert!(f.s1.ci.is_none(), "no bootstrap asked");
    }
}

#[test]
fn morris_on_a_linear_function_gives_range_times_slope_and_no_spread() {
    let c = [3.0, -2.0, 0.5, 0.0];
    let ranges = [(0.0, 1.0), (10.0, 14.0), (-5.0, 5.0), (1.0, 2.0)];
    let axes: Vec<Axis> = ranges
        .iter()
        .enumerate()
        .map(|(i, &(lo, hi))| uniform(&format!("x{i}"), lo, hi))
        .collect();
    for candidates in [None, Some(40)] {
        for levels in [4, 6] {
            let design = Design::new(
                axes.clone(),
                Method::Morris {
                    trajectories: 12,
                    levels,
                    seed: 3,
                    candidates,
                },
            )
            .unwrap();
            let samples = evaluate(&design, &["y"], |x| {
                Ok(vec![x.iter().zip(&c).map(|(x, c)| x * c).sum()])
            });
            let res = analyse(&design, &samples, &Settings::default()).unwrap();
            let r = morris_of(&res[0]);
            assert_eq!(r.trajectories, 12);
            for (i, f) in r.factors.iter().enumerate() {
                let want = c[i] * (ranges[i].1 - ranges[i].0);
                let tol = 1e-9 * want.abs().max(1.0);
                assert!((f.mu - want).abs() < tol, "mu x{i}: {} vs {want}", f.mu);
                assert!(
                    (f.mu_star.value - want.abs()).abs() < tol,
                    "mu* x{i}: {}",
                    f.mu_star.value
                );
                assert!(f.sigma < tol, "sigma x{i}: {}", f.sigma);
                let [lo, hi] = f.mu_star.ci.unwrap();
                assert!((lo - want.abs()).abs() < tol && (hi - want.abs()).abs() < tol);
            }
        }
    }
}

#[test]
fn morris_ranks_ishigami_factors_and_sees_the_interaction() {
    let design = Design::new(
        ishigami_axes(),
        Method::Morris {
            trajectories: 100,
            levels: 4,
            seed: 11,
            candidates: Some(300),
        },
    )
    .unwrap();
    let samples = evaluate(&design, &["y"], |x| Ok(vec![ishigami(x)]));
    let r = morris_of(&analyse(&design, &samples, &Settings::default()).unwrap()[0]).clone();
    // x3 acts only through its interaction with x1: mu near 0, sigma large.
    let x3 = &r.factors[2];
    assert!(x3.sigma > 2.0 * x3.mu.abs(), "{x3:?}");
    assert!(r.factors[1].mu_star.value > x3.mu_star.value * 0.5);
}

#[test]
fn bootstrap_intervals_cover_the_ishigami_indices_in_90_percent_of_50_runs() {
    let (s1, st, _) = ishigami_exact();
    let settings = Settings {
        bootstrap: 500,
        confidence: 0.95,
        seed: 0,
        metrics: Vec::new(),
    };
    let mut covered = [[0usize; 3]; 2];
    let mut width = [[0.0f64; 3]; 2];
    let runs = 50;
    for rep in 0..runs {
        // A fresh scramble per run: independent randomised QMC estimates.
        let design = saltelli(ishigami_axes(), 1024, 1000 + rep, false);
        let samples = evaluate(&design, &["y"], |x| Ok(vec![ishigami(x)]));
        let s = Settings {
            seed: rep,
            ..settings.clone()
        };
        let res = analyse(&design, &samples, &s).unwrap();
        let r = sobol_of(&res[0]);
        for i in 0..3 {
            let [lo, hi] = r.factors[i].s1.ci.unwrap();
            covered[0][i] += usize::from(lo <= s1[i] && s1[i] <= hi);
            width[0][i] += (hi - lo) / runs as f64;
            let [lo, hi] = r.factors[i].st.ci.unwrap();
            covered[1][i] += usize::from(lo <= st[i] && st[i] <= hi);
            width[1][i] += (hi - lo) / runs as f64;
        }
    }
    eprintln!("coverage {covered:?}, mean widths {width:?}");
    for (what, c) in ["S1", "ST"].iter().zip(covered) {
        for (i, n) in c.iter().enumerate() {
            assert!(
                *n * 10 >= runs as usize * 9,
                "{what} x{}: covered in {n} of {runs}",
                i + 1
            );
        }
    }
    // Covering by being uselessly wide does not count: at N = 1024 the 95 % interval of
    // an index is a few hundredths wide (about 4 standard errors of 1 / sqrt(N) order).
    for w in width.iter().flatten() {
        assert!(*w > 0.0 && *w < 0.2, "mean interval widths {width:?}");
    }
}

#[test]
fn failed_points_exclude_their_whole_base_point() {
    let design = saltelli(ishigami_axes(), 64, 1, false);
    let rows = 5;
    // Fail two rows of base point 3 and one of base point 10; leave one value empty in 20.
    let samples = evaluate(&design, &["y"], |x| Ok(vec![ishigami(x)]));
    let mut s = samples.clone();
    for p in [3 * rows + 1, 3 * rows + 4, 10 * rows] {
        s.failed[p] = true;
        s.values[0][p] = f64::NAN;
    }
    s.values[0][20 * rows + 2] = f64::NAN;
    let res = analyse(
        &design,
        &s,
        &Settings {
            bootstrap: 0,
            ..Settings::default()
        },
    )
    .unwrap();
    let e = res[0].exclusions;
    assert_eq!((e.units, e.failed, e.empty, e.missing), (64, 2, 1, 0));
    let r = sobol_of(&res[0]);
    assert_eq!(r.base_points, 61);
    // Same indices as the analysis of the remaining base points alone, by hand.
    let keep: Vec<usize> = (0..64).filter(|j| ![3, 10, 20].contains(j)).collect();
    let y = &samples.values[0];
    let m: f64 = keep
        .iter()
        .flat_map(|&j| (0..rows).map(move |r| y[j * rows + r]))
        .sum::<f64>()
        / (keep.len() * rows) as f64;
    let ab: Vec<f64> = keep
        .iter()
        .flat_map(|&j| [y[j * rows] - m, y[j * rows + 4] - m])
        .collect();
    let mean_ab = ab.iter().sum::<f64>() / ab.len() as f64;
    let var = ab
        .iter()
        .map(|v| (v - mean_ab) * (v - mean_ab))
        .sum::<f64>()
        / ab.len() as f64;
    let s1_0: f64 = keep
        .iter()
        .map(|&j| (y[j * rows + 4] - m) * (y[j * rows + 1] - y[j * rows]))
        .sum::<f64>()
        / keep.len() as f64
        / var;
    assert!(
        (r.factors[0].s1.value - s1_0).abs() < 1e-9,
        "{} vs {s1_0}",
        r.factors[0].s1.value
    );
}

#[test]
fn bootstrap_is_the_same_on_one_or_two_threads() {
    let design = saltelli(ishigami_axes(), 256, 4, true);
    let samples = evaluate(&design, &["y"], |x| Ok(vec![ishigami(x)]));
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| analyse(&design, &samples, &Settings::default()).unwrap())
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn distributions_reach_their_moments_through_the_design() {
    let axes = vec![
        Axis {
            key: "n".into(),
            values: AxisValues::Dist(Distribution::Normal {
                mean: 10.0,
                sd: 2.0,
                min: None,
                max: None,
            }),
        },
        Axis {
            key: "ln".into(),
            values: AxisValues::Dist(Distribution::LogNormal {
                median: 3.0,
                sigma: 0.5,
                min: None,
                max: None,
            }),
        },
        Axis {
            key: "tri".into(),
            values: AxisValues::Dist(Distribution::Triangular {
                min: 0.0,
                mode: 1.0,
                max: 4.0,
            }),
        },
        Axis {
            key: "tn".into(),
            values: AxisValues::Dist(Distribution::Normal {
                mean: 0.0,
                sd: 1.0,
                min: Some(-1.0),
                max: Some(2.0),
            }),
        },
    ];
    let n = 1 << 14;
    let design = Design::new(axes, Method::Sobol { count: n, seed: 9 }).unwrap();
    let pts: Vec<Vec<f64>> = (0..n as u64).map(|i| design.point(i).unwrap()).collect();
    let mean = |c: usize, f: fn(f64) -> f64| pts.iter().map(|p| f(p[c])).sum::<f64>() / n as f64;
    assert!((mean(0, |x| x) - 10.0).abs() < 0.01);
    assert!((mean(0, |x| (x - 10.0).powi(2)) - 4.0).abs() < 0.02);
    // ln of the lognormal is normal(ln 3, 0.5).
    assert!((mean(1, f64::ln) - 3f64.ln()).abs() < 0.005);
    assert!((mean(1, |x| (x.ln() - 3f64.ln()).powi(2)) - 0.25).abs() < 0.005);
    // Triangular(0, 1, 4): mean (a + b + c) / 3 = 5/3; P(x < 1) = (c - a) / (b - a) = 1/4.
    assert!((mean(2, |x| x) - 5.0 / 3.0).abs() < 0.002);
    assert!((mean(2, |x| f64::from(u8::from(x < 1.0))) - 0.25).abs() < 0.001);
    // Truncated standard normal on [-1, 2]: inside, mean (phi(-1) - phi(2)) / (Phi(2) - Phi(-1)).
    let phi = |z: f64| (-0.5 * z * z).exp() / (2.0 * PI).sqrt();
    let want = (phi(-1.0) - phi(2.0)) / (0.977_249_868_051_820_8 - 0.158_655_253_931_457_05);
    assert!(pts.iter().all(|p| (-1.0..=2.0).contains(&p[3])));
    assert!(
        (mean(3, |x| x) - want).abs() < 0.002,
        "{} vs {want}",
        mean(3, |x| x)
    );
}

#[test]
fn normal_quantile_matches_published_values() {
    use crate::sweep::design::{normal_cdf, normal_quantile};
    // Abramowitz & Stegun table 26.5 / common critical values.
    for (p, z) in [
        (0.975, 1.959_963_984_540_054),
        (0.5, 0.0),
        (0.841_344_746_068_542_9, 1.0),
        (1e-10, -6.361_340_902_404_056),
    ] {
        assert!(
            (normal_quantile(p) - z).abs() < 1e-12,
            "p = {p}: {}",
            normal_quantile(p)
        );
        assert!(
            (normal_cdf(z) / p - 1.0).abs() < 1e-14,
            "Phi({z}) = {}",
            normal_cdf(z)
        );
    }
}

#[test]
fn unknown_metric_suggests_the_nearest() {
    let e = check_metric("stres_max_mpa").unwrap_err().to_string();
    assert!(
        e.contains("stres_max_mpa") && e.contains("`stress_max_mpa`"),
        "{e}"
    );
    assert_eq!(check_metric("acc_pp").unwrap().unit, "m/s^2");
    // The default list follows Metrics::COLUMNS.
    let d = default_metrics();
    assert_eq!(d.len(), Metrics::COUNT - 2);
    assert!(!d.contains(&"dt".to_string()));
}

#[test]
fn quantile_is_numpy_type_7() {
    let v = [1.0, 2.0, 3.0, 4.0];
    assert_eq!(quantile(&v, 0.0), 1.0);
    assert_eq!(quantile(&v, 1.0), 4.0);
    assert!((quantile(&v, 0.25) - 1.75).abs() < 1e-15);
    assert!((quantile(&v, 0.975) - 3.925).abs() < 1e-12);
}
