use super::morris::morris_candidate;
use super::points::in_stratum;
use super::sobol::{direction_numbers, sobol_u32};
use super::*;

fn lin(key: &str, min: f64, max: f64, steps: usize) -> Axis {
    Axis::range(key, min, max, steps, Spacing::Linear)
}

fn log(key: &str, min: f64, max: f64, steps: usize) -> Axis {
    Axis::range(key, min, max, steps, Spacing::Log)
}

fn all_points(design: &Design) -> Vec<Vec<f64>> {
    (0..design.len())
        .map(|id| design.point(id).unwrap_or_default())
        .collect()
}

fn all_units(design: &Design) -> Vec<Vec<f64>> {
    (0..design.len())
        .map(|id| design.unit_point(id).unwrap_or_default())
        .collect()
}

/// Each of the `n` strata `[k/n, (k+1)/n)` (as computed in f64) holds exactly
/// one of `values`.
fn assert_latin(values: &[f64], n: usize, what: &str) {
    assert_eq!(values.len(), n, "{what}: wrong number of values");
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let nf = n as f64;
    for (k, &u) in sorted.iter().enumerate() {
        let (lo, hi) = (k as f64 / nf, (k as f64 + 1.0) / nf);
        assert!(
            lo <= u && u < hi,
            "{what}: stratum {k} of {n} is [{lo}, {hi}) but the {k}-th smallest value is {u}"
        );
    }
}

// ---- grid ----------------------------------------------------------------

#[test]
fn grid_2x3_count_and_order() {
    let axes = vec![
        Axis::list("cars", vec![1.0, 2.0]),
        lin("speed", 10.0, 30.0, 3),
    ];
    assert_eq!(point_count(&axes, &Method::Grid), Ok(6));
    let design = Design::new(axes, Method::Grid).unwrap();
    assert_eq!(design.len(), 6);
    assert!(!design.is_empty());
    assert_eq!(design.keys(), vec!["cars", "speed"]);
    let expected = vec![
        vec![1.0, 10.0],
        vec![1.0, 20.0],
        vec![1.0, 30.0],
        vec![2.0, 10.0],
        vec![2.0, 20.0],
        vec![2.0, 30.0],
    ];
    assert_eq!(all_points(&design), expected);
    assert_eq!(design.point(6), None);
    assert_eq!(design.point(u64::MAX), None);
}

#[test]
fn grid_three_axes_last_fastest_and_list_order_kept() {
    let axes = vec![
        Axis::list("a", vec![3.0, 1.0]),
        Axis::list("b", vec![5.0, 4.0, 6.0]),
        lin("c", 0.0, 1.0, 2),
    ];
    let design = Design::new(axes, Method::Grid).unwrap();
    assert_eq!(design.len(), 12);
    // id = ((a * 3) + b) * 2 + c, like nested loops over a, b, c.
    assert_eq!(design.point(0), Some(vec![3.0, 5.0, 0.0]));
    assert_eq!(design.point(1), Some(vec![3.0, 5.0, 1.0]));
    assert_eq!(design.point(2), Some(vec![3.0, 4.0, 0.0]));
    assert_eq!(design.point(5), Some(vec![3.0, 6.0, 1.0]));
    assert_eq!(design.point(6), Some(vec![1.0, 5.0, 0.0]));
    assert_eq!(design.point(11), Some(vec![1.0, 6.0, 1.0]));
}

#[test]
fn linear_grid_ends_exact() {
    // Guard: the naive last point min + (max - min) misses max for these.
    let (min, max) = (0.2, 0.9);
    assert_ne!(min + (max - min), max);
    for steps in [2, 3, 7, 1000] {
        let design = Design::new(vec![lin("x", min, max, steps)], Method::Grid).unwrap();
        let pts = all_points(&design);
        assert_eq!(pts[0][0], min, "steps {steps}");
        assert_eq!(pts[steps - 1][0], max, "steps {steps}");
        assert!(pts.windows(2).all(|w| w[0][0] < w[1][0]), "steps {steps}");
    }
    let design = Design::new(vec![lin("x", 0.0, 1.0, 11)], Method::Grid).unwrap();
    let got: Vec<f64> = all_points(&design).into_iter().map(|p| p[0]).collect();
    let want: Vec<f64> = (0..11).map(|i| f64::from(i) / 10.0).collect();
    assert_eq!(got, want);
}

#[test]
fn log_grid_ends_exact_and_geometric() {
    // Guard: exp(ln(x)) != x for these, so the ends must be set, not computed.
    let (min, max) = (3.7f64, 1000.0f64);
    assert_ne!(min.ln().exp(), min);
    assert_ne!(max.ln().exp(), max);
    let design = Design::new(vec![log("k", min, max, 5)], Method::Grid).unwrap();
    let pts: Vec<f64> = all_points(&design).into_iter().map(|p| p[0]).collect();
    assert_eq!(pts[0], min);
    assert_eq!(pts[4], max);
    let ratio = (max / min).powf(0.25);
    for w in pts.windows(2) {
        assert!((w[1] / w[0] - ratio).abs() < 1e-12, "{pts:?}");
    }
    let design = Design::new(vec![log("k", 1.0, 1000.0, 4)], Method::Grid).unwrap();
    let pts: Vec<f64> = all_points(&design).into_iter().map(|p| p[0]).collect();
    for (got, want) in pts.iter().zip([1.0, 10.0, 100.0, 1000.0]) {
        assert!((got / want - 1.0).abs() < 1e-14, "{pts:?}");
    }
}

#[test]
fn grid_single_step_needs_equal_ends() {
    let design = Design::new(vec![lin("m", 4.5, 4.5, 1)], Method::Grid).unwrap();
    assert_eq!(all_points(&design), vec![vec![4.5]]);
    let design = Design::new(vec![log("m", 4.5, 4.5, 1)], Method::Grid).unwrap();
    assert_eq!(all_points(&design), vec![vec![4.5]]);
    let err = validate(&[lin("m", 1.0, 2.0, 1)], &Method::Grid).unwrap_err();
    assert!(matches!(err, DesignError::SingleStepSpan { .. }), "{err:?}");
    assert!(err.to_string().contains("`m`"), "{err}");
    let err = validate(&[lin("m", 2.0, 2.0, 3)], &Method::Grid).unwrap_err();
    assert!(
        matches!(err, DesignError::DegenerateRange { .. }),
        "{err:?}"
    );
    assert!(err.to_string().contains("`m`"), "{err}");
}

#[test]
fn grid_count_overflow_is_an_error() {
    let lens = [1usize << 16, 1 << 16, 1 << 16, 1 << 15, 2];
    let axes: Vec<Axis> = lens
        .iter()
        .enumerate()
        .map(|(i, &n)| lin(&format!("x{i}"), 0.0, 1.0, n))
        .collect();
    let err = point_count(&axes, &Method::Grid).unwrap_err();
    assert_eq!(
        err,
        DesignError::GridTooLarge {
            key: "x4".into(),
            so_far: 1 << 63,
            len: 2
        }
    );
    assert!(err.to_string().contains("`x4`"), "{err}");
    // Large but representable grids are counted without generating anything.
    assert_eq!(point_count(&axes[..4], &Method::Grid), Ok(1 << 63));
    let design = Design::new(axes[..4].to_vec(), Method::Grid).unwrap();
    assert_eq!(design.point((1 << 63) - 1), Some(vec![1.0; 4]));
    assert_eq!(design.point(1 << 63), None);
}

// ---- LHS -----------------------------------------------------------------

fn lhs_axes() -> Vec<Axis> {
    vec![
        lin("unit", 0.0, 1.0, 0),
        lin("neg", -5.0, -2.0, 0),
        log("stiff", 1e3, 1e9, 0),
        Axis::list("ropes", vec![4.0, 6.0, 8.0]),
        lin("fixed", 7.0, 7.0, 10),
    ]
}

#[test]
fn lhs_each_stratum_holds_one_point() {
    for count in [1usize, 2, 97, 1000] {
        let design = Design::new(lhs_axes(), Method::Lhs { count, seed: 42 }).unwrap();
        assert_eq!(design.len(), count as u64);
        let units = all_units(&design);
        for d in 0..design.axes().len() {
            let column: Vec<f64> = units.iter().map(|p| p[d]).collect();
            assert_latin(&column, count, &format!("count {count}, axis {d}"));
        }
        // On [0, 1] the mapped values are the unit values: Latin there too.
        let column: Vec<f64> = all_points(&design).iter().map(|p| p[0]).collect();
        assert_latin(&column, count, "mapped unit axis");
        // In log space the strata are equal ratios.
        let column: Vec<f64> = all_points(&design)
            .iter()
            .map(|p| (p[2].ln() - 1e3f64.ln()) / (1e9f64.ln() - 1e3f64.ln()))
            .collect();
        for (k, &u) in column.iter().enumerate() {
            assert!((units[k][2] - u).abs() < 1e-12, "log map, point {k}");
        }
    }
}

#[test]
fn lhs_is_deterministic_and_seed_sensitive() {
    let a = Design::new(lhs_axes(), Method::Lhs { count: 64, seed: 7 }).unwrap();
    let b = Design::new(lhs_axes(), Method::Lhs { count: 64, seed: 7 }).unwrap();
    let c = Design::new(lhs_axes(), Method::Lhs { count: 64, seed: 8 }).unwrap();
    let (pa, pb, pc) = (all_points(&a), all_points(&b), all_points(&c));
    assert_eq!(pa, pb);
    // Continuous axes differ in every point for another seed.
    for (x, y) in pa.iter().zip(&pc) {
        assert_ne!(x[0], y[0]);
        assert_ne!(x[2], y[2]);
    }
    // Axes are permuted independently: not all columns in the same order.
    let units = all_units(&a);
    let order = |d: usize| {
        let mut idx: Vec<usize> = (0..units.len()).collect();
        idx.sort_by(|&i, &j| units[i][d].total_cmp(&units[j][d]));
        idx
    };
    assert_ne!(order(0), order(1));
    assert_ne!(order(0), order(2));
}

#[test]
fn lhs_points_inside_bounds() {
    let design = Design::new(
        lhs_axes(),
        Method::Lhs {
            count: 500,
            seed: 1,
        },
    )
    .unwrap();
    let mut ropes = [0usize; 3];
    for p in all_points(&design) {
        assert!((0.0..=1.0).contains(&p[0]), "{p:?}");
        assert!((-5.0..=-2.0).contains(&p[1]), "{p:?}");
        assert!((1e3..=1e9).contains(&p[2]), "{p:?}");
        let slot = [4.0, 6.0, 8.0].iter().position(|&v| v == p[3]);
        ropes[slot.unwrap_or_else(|| panic!("{} is not a listed value", p[3]))] += 1;
        assert_eq!(p[4], 7.0);
    }
    // Latin strata make categorical shares differ by at most one point.
    assert!(ropes.iter().all(|&n| (166..=167).contains(&n)), "{ropes:?}");
}

#[test]
fn lhs_stratum_clamp_holds_at_the_top() {
    // (n - 1 + offset) / n can round up to 1.0 for an offset near 1.
    let n = 1e7;
    let top = 1.0 - f64::EPSILON / 2.0;
    assert_eq!((n - 1.0 + top) / n, 1.0);
    let u = in_stratum(n - 1.0, top, n);
    assert!(u < 1.0 && u >= (n - 1.0) / n, "{u}");
}

// ---- Sobol ---------------------------------------------------------------

fn unscrambled(dim: usize, index: u32) -> f64 {
    let dirs = direction_numbers(dim).unwrap();
    f64::from(sobol_u32(&dirs, index)) / 4_294_967_296.0
}

#[test]
fn sobol_unscrambled_first_points_are_known() {
    let want = [
        (0.0, 0.0),
        (0.5, 0.5),
        (0.75, 0.25),
        (0.25, 0.75),
        (0.375, 0.375),
        (0.875, 0.875),
        (0.625, 0.125),
        (0.125, 0.625),
    ];
    for (i, &(x, y)) in want.iter().enumerate() {
        let i = i as u32;
        assert_eq!((unscrambled(0, i), unscrambled(1, i)), (x, y), "point {i}");
    }
}

#[test]
fn sobol_unscrambled_matches_scipy_in_all_dimensions() {
    // scipy.stats.qmc.Sobol(32, scramble=False, bits=32), fast_forward(i),
    // values times 2^32.
    let rows: [(u32, [u32; 32]); 4] = [
        (
            37,
            [
                3959422976, 2751463424, 2483027968, 3959422976, 3288334336, 1275068416, 738197504,
                3422552064, 2617245696, 738197504, 67108864, 335544320, 2483027968, 3690987520,
                469762048, 2080374784, 3422552064, 1811939328, 201326592, 603979776, 4093640704,
                335544320, 2348810240, 2751463424, 1275068416, 1543503872, 3422552064, 1677721600,
                2214592512, 469762048, 1543503872, 603979776,
            ],
        ),
        (
            1000003,
            [
                1187450880, 2413424640, 334991360, 1796354048, 3773812736, 2341023744, 948097024,
                1145868288, 216535040, 18903040, 3815354368, 2925629440, 2247200768, 1216950272,
                3861630976, 2001866752, 828977152, 2179633152, 3620204544, 2715676672, 3393581056,
                877473792, 3925905408, 1028861952, 1705889792, 1234472960, 3797078016, 2389913600,
                4046352384, 1217761280, 2802405376, 1251569664,
            ],
        ),
        (
            3000000001,
            [
                2156797399, 2353488425, 1806415863, 3428090197, 384687691, 4205072825, 1794970117,
                1348857399, 358531815, 302324287, 761115227, 2744170363, 3906817801, 509206005,
                3520162403, 3267287463, 2352774437, 855509407, 985010369, 3338567993, 4184869279,
                3782877887, 2014054431, 3611367667, 2064294011, 3053377109, 973390421, 3899706391,
                868309927, 2625387371, 2966862443, 1523638945,
            ],
        ),
        (
            u32::MAX,
            [
                1, 4294967295, 3305133397, 1342505107, 2953698205, 1086045115, 3222291575,
                2271450689, 2218067473, 2197780721, 2177894957, 2267256725, 2185692887, 638582947,
                3642593693, 1925502805, 2471086999, 532609949, 3019960555, 4043309067, 1090715661,
                2003894285, 2264240137, 2882351117, 3841729797, 3643937035, 1236715779, 1263553293,
                1131616469, 842809145, 575750877, 789438707,
            ],
        ),
    ];
    assert_eq!(MAX_SOBOL_AXES, 32);
    for (index, want) in rows {
        for (dim, &w) in want.iter().enumerate() {
            let dirs = direction_numbers(dim).unwrap();
            assert_eq!(sobol_u32(&dirs, index), w, "index {index}, dim {dim}");
        }
    }
    assert_eq!(direction_numbers(MAX_SOBOL_AXES), None);
}

/// Every elementary interval of area 2^-m with sides 2^-a x 2^-(m-a) holds
/// exactly one of the `2^m` points: a (0, m, 2)-net.
fn assert_02_net(points: &[(f64, f64)], m: u32, what: &str) {
    assert_eq!(points.len(), 1 << m);
    for a in 0..=m {
        let mut hits = vec![0u32; 1 << m];
        for &(x, y) in points {
            let cx = (x * f64::from(1u32 << a)) as usize;
            let cy = (y * f64::from(1u32 << (m - a))) as usize;
            hits[(cx << (m - a)) | cy] += 1;
        }
        assert!(
            hits.iter().all(|&h| h == 1),
            "{what}: m = {m}, boxes 2^-{a} x 2^-{}: counts {hits:?}",
            m - a
        );
    }
}

#[test]
fn sobol_unscrambled_is_stratified() {
    let m = 10;
    for dim in 0..MAX_SOBOL_AXES {
        let column: Vec<f64> = (0..1u32 << m).map(|i| unscrambled(dim, i)).collect();
        assert_latin(&column, 1 << m, &format!("unscrambled dim {dim}"));
    }
    let pts: Vec<(f64, f64)> = (0..1u32 << m)
        .map(|i| (unscrambled(0, i), unscrambled(1, i)))
        .collect();
    assert_02_net(&pts, m, "unscrambled");
}

fn sobol_axes(n: usize) -> Vec<Axis> {
    (0..n).map(|i| lin(&format!("x{i}"), 0.0, 1.0, 0)).collect()
}

#[test]
fn sobol_scrambled_points_in_unit_interval_and_nets() {
    let m = 12u32;
    let count = 1usize << m;
    for seed in [0u64, 1, 0xDEAD_BEEF] {
        let design =
            Design::new(sobol_axes(MAX_SOBOL_AXES), Method::Sobol { count, seed }).unwrap();
        let units = all_units(&design);
        assert!(units.iter().flatten().all(|u| (0.0..1.0).contains(u)));
        for k in 1..=m {
            let prefix = &units[..1 << k];
            let pts: Vec<(f64, f64)> = prefix.iter().map(|p| (p[0], p[1])).collect();
            assert_02_net(&pts, k, &format!("seed {seed}"));
            for d in 0..MAX_SOBOL_AXES {
                let column: Vec<f64> = prefix.iter().map(|p| p[d]).collect();
                assert_latin(
                    &column,
                    1 << k,
                    &format!("seed {seed}, 2^{k} points, dim {d}"),
                );
            }
        }
        // On [0, 1] the mapped points are the unit points.
        assert_eq!(all_points(&design), units);
    }
}

#[test]
fn sobol_scramble_is_deterministic_seeded_and_moves_the_origin() {
    let mk = |seed| Design::new(sobol_axes(4), Method::Sobol { count: 256, seed }).unwrap();
    let (a, b, c) = (mk(3), mk(3), mk(4));
    assert_eq!(all_points(&a), all_points(&b));
    for (x, y) in all_points(&a).iter().zip(&all_points(&c)) {
        assert_ne!(x, y);
    }
    // Point 0 is kept (no skip) and, scrambled, is not the origin.
    let first = a.point(0).unwrap();
    assert!(first.iter().all(|&u| u != 0.0), "{first:?}");
    // Random access gives the same point whatever was asked before.
    assert_eq!(mk(3).point(200), a.point(200));
}

#[test]
fn sobol_maps_into_bounds_and_categories() {
    let axes = vec![
        lin("a", -1.0, 3.0, 0),
        log("b", 0.01, 100.0, 0),
        Axis::list("c", vec![1.0, 2.0, 3.0, 4.0]),
    ];
    let design = Design::new(
        axes,
        Method::Sobol {
            count: 1024,
            seed: 9,
        },
    )
    .unwrap();
    let mut cats = [0usize; 4];
    for p in all_points(&design) {
        assert!((-1.0..=3.0).contains(&p[0]), "{p:?}");
        assert!((0.01..=100.0).contains(&p[1]), "{p:?}");
        cats[p[2] as usize - 1] += 1;
    }
    // 1024 points stratify a 4-entry categorical exactly.
    assert_eq!(cats, [256; 4]);
}

#[test]
fn golden_values_never_change() {
    // Pinned streams: a change here changes every stored sweep. Unit points
    // and linear/list values use only exact IEEE operations, so they are pinned
    // to the bit; log values go through the platform's ln/exp (may differ in
    // the last bit between libms), so they are pinned to 1e-12.
    let cases = [
        (
            Method::Lhs {
                count: 10,
                seed: 2024,
            },
            [
                4606797773443733232u64,
                4579463663412669978,
                4600796386398087599,
                4604976805832322738,
                4604702293904213746,
            ],
            [0.9572957869138161, -4.956753127085871, 8.0, 7.0],
            236060.83414386777,
        ),
        (
            Method::Sobol {
                count: 10,
                seed: 2024,
            },
            [
                4604969163996512784,
                4600770859131301082,
                4603219253413204699,
                4599063116519775630,
                4585801562656766656,
            ],
            [0.754279355778694, -3.817739175195036, 4.0, 7.0],
            2290875.6827776767,
        ),
    ];
    for (method, unit_bits, exact, log_value) in cases {
        let design = Design::new(lhs_axes(), method).unwrap();
        let unit: Vec<u64> = design
            .unit_point(3)
            .unwrap()
            .iter()
            .map(|u| u.to_bits())
            .collect();
        assert_eq!(unit, unit_bits, "{method:?}");
        let p = design.point(3).unwrap();
        let got = [p[0], p[1], p[3], p[4]].map(f64::to_bits);
        assert_eq!(got, exact.map(f64::to_bits), "{method:?}: {p:?}");
        assert!((p[2] / log_value - 1.0).abs() < 1e-12, "{method:?}: {p:?}");
    }
}

// ---- errors --------------------------------------------------------------

fn err_of(axes: &[Axis], method: Method) -> DesignError {
    let err = validate(axes, &method).unwrap_err();
    // Compare messages: NaN payloads make `==` on the errors false.
    let msg = err.to_string();
    assert_eq!(
        Design::new(axes.to_vec(), method).unwrap_err().to_string(),
        msg
    );
    assert_eq!(point_count(axes, &method).unwrap_err().to_string(), msg);
    err
}

const LHS: Method = Method::Lhs { count: 10, seed: 0 };
const SOBOL: Method = Method::Sobol { count: 10, seed: 0 };

#[test]
fn inverted_range_is_rejected_for_every_method() {
    for method in [Method::Grid, LHS, SOBOL] {
        let err = err_of(
            &[lin("ok", 0.0, 1.0, 2), lin("car.mass", 9.0, 2.0, 3)],
            method,
        );
        assert_eq!(
            err,
            DesignError::InvertedRange {
                key: "car.mass".into(),
                min: 9.0,
                max: 2.0
            }
        );
        let msg = err.to_string();
        assert!(
            msg.contains("`car.mass`") && msg.contains('9') && msg.contains("min <= max"),
            "{msg}"
        );
    }
}

#[test]
fn empty_list_is_rejected() {
    for method in [Method::Grid, LHS, SOBOL] {
        let err = err_of(&[Axis::list("ropes", vec![])], method);
        assert_eq!(
            err,
            DesignError::EmptyList {
                key: "ropes".into()
            }
        );
        assert!(err.to_string().contains("`ropes`"), "{err}");
    }
}

#[test]
fn zero_count_is_rejected() {
    let axes = [lin("x", 0.0, 1.0, 0)];
    let err = err_of(&axes, Method::Lhs { count: 0, seed: 1 });
    assert_eq!(err, DesignError::ZeroCount { method: "lhs" });
    assert!(err.to_string().contains("count = 0"), "{err}");
    let err = err_of(&axes, Method::Sobol { count: 0, seed: 1 });
    assert_eq!(err, DesignError::ZeroCount { method: "sobol" });
}

#[test]
fn log_with_nonpositive_min_is_rejected() {
    for min in [0.0, -1.0, -0.0] {
        for method in [Method::Grid, LHS, SOBOL] {
            let err = err_of(&[log("damping", min, 1.0, 3)], method);
            assert!(
                matches!(err, DesignError::LogNonPositive { ref key, .. } if key == "damping"),
                "{err:?}"
            );
            assert!(err.to_string().contains("`damping`"), "{err}");
        }
    }
}

#[test]
fn non_finite_values_are_rejected() {
    let cases = [
        (lin("k", f64::NAN, 1.0, 2), "min"),
        (lin("k", 0.0, f64::NAN, 2), "max"),
        (lin("k", 0.0, f64::INFINITY, 2), "max"),
        (lin("k", f64::NEG_INFINITY, 0.0, 2), "min"),
        (Axis::list("k", vec![1.0, f64::NAN]), "list entry #1"),
    ];
    for (axis, field) in cases {
        for method in [Method::Grid, LHS, SOBOL] {
            let err = err_of(std::slice::from_ref(&axis), method);
            assert!(
                matches!(&err, DesignError::NonFinite { key, field: f, .. } if key == "k" && f == field),
                "{err:?}"
            );
            let msg = err.to_string();
            assert!(
                msg.contains("`k`") && msg.contains(field) && msg.contains("finite"),
                "{msg}"
            );
        }
    }
}

#[test]
fn other_axis_errors() {
    let err = err_of(&[lin("s", 0.0, 1.0, 0)], Method::Grid);
    assert_eq!(err, DesignError::ZeroSteps { key: "s".into() });
    assert!(err.to_string().contains("`s`"), "{err}");
    // steps is ignored by the samplers, so the same axis is fine there.
    assert!(validate(&[lin("s", 0.0, 1.0, 0)], &LHS).is_ok());
    assert!(validate(&[lin("s", 2.0, 2.0, 5)], &SOBOL).is_ok());

    let err = err_of(&[Axis::list("l", vec![1.0, 2.0, 1.0])], LHS);
    assert_eq!(
        err,
        DesignError::DuplicateListValue {
            key: "l".into(),
            value: 1.0,
            first: 0,
            second: 2
        }
    );
    let err = err_of(&[lin("w", -f64::MAX, f64::MAX, 2)], Method::Grid);
    assert!(matches!(err, DesignError::SpanOverflow { .. }), "{err:?}");
    assert!(err.to_string().contains("`w`"), "{err}");
}

#[test]
fn axis_set_errors() {
    assert_eq!(err_of(&[], Method::Grid), DesignError::NoAxes);
    let err = err_of(&[lin("a", 0.0, 1.0, 2), lin(" ", 0.0, 1.0, 2)], LHS);
    assert_eq!(err, DesignError::EmptyKey { index: 1 });
    let err = err_of(
        &[
            lin("a", 0.0, 1.0, 2),
            lin("b", 0.0, 1.0, 2),
            lin("a", 0.0, 2.0, 2),
        ],
        Method::Grid,
    );
    assert_eq!(
        err,
        DesignError::DuplicateKey {
            key: "a".into(),
            first: 0,
            second: 2
        }
    );
    assert!(err.to_string().contains("`a`"), "{err}");
}

#[test]
fn size_limits() {
    let err = err_of(&sobol_axes(MAX_SOBOL_AXES + 1), SOBOL);
    assert_eq!(
        err,
        DesignError::TooManySobolAxes {
            key: "x32".into(),
            dimension: 33,
            max: 32
        }
    );
    assert!(err.to_string().contains("`x32`"), "{err}");
    let big = usize::try_from(MAX_SOBOL_COUNT + 1).unwrap();
    let err = err_of(
        &sobol_axes(2),
        Method::Sobol {
            count: big,
            seed: 0,
        },
    );
    assert!(
        matches!(
            err,
            DesignError::CountTooLarge {
                method: "sobol",
                ..
            }
        ),
        "{err:?}"
    );
    assert_eq!(
        point_count(
            &sobol_axes(2),
            &Method::Sobol {
                count: big - 1,
                seed: 0
            }
        ),
        Ok(MAX_SOBOL_COUNT)
    );
    // The LHS cap is checked before anything is allocated.
    let count = usize::try_from(MAX_LHS_CELLS / 16 + 1).unwrap();
    let err = err_of(&sobol_axes(16), Method::Lhs { count, seed: 0 });
    assert_eq!(
        err,
        DesignError::CountTooLarge {
            method: "lhs",
            count: count as u64,
            axes: 16,
            max: 10_000_000
        }
    );
    assert_eq!(
        point_count(
            &sobol_axes(16),
            &Method::Lhs {
                count: count - 1,
                seed: 0
            }
        ),
        Ok(10_000_000)
    );
}

// ---- saltelli / morris / distributions -------------------------------------

fn unit_axes(k: usize) -> Vec<Axis> {
    (0..k).map(|i| lin(&format!("x{i}"), 0.0, 1.0, 0)).collect()
}

#[test]
fn saltelli_rows_follow_salib_order_on_the_2k_dimensional_sobol_points() {
    let (k, n, seed) = (3, 8, 5);
    for second_order in [false, true] {
        let design = Design::new(
            unit_axes(k),
            Method::Saltelli {
                count: n,
                seed,
                second_order,
            },
        )
        .unwrap();
        let rows = if second_order { 2 * k + 2 } else { k + 2 };
        assert_eq!(design.len(), (n * rows) as u64);
        assert_eq!(design.saltelli_shape(), Some((n as u64, rows)));
        // An independent source of A and B: a 2k-axis Sobol design with the same seed.
        let sobol = Design::new(unit_axes(2 * k), Method::Sobol { count: n, seed }).unwrap();
        for j in 0..n {
            let s = sobol.point(j as u64).unwrap();
            let (a, b) = (&s[..k], &s[k..]);
            let row = |r: usize| design.point((j * rows + r) as u64).unwrap();
            assert_eq!(row(0), a, "A of base point {j}");
            assert_eq!(row(rows - 1), b, "B of base point {j}");
            for i in 0..k {
                let mut ab = a.to_vec();
                ab[i] = b[i];
                assert_eq!(row(1 + i), ab, "AB_{} of base point {j}", i + 1);
                assert_eq!(design.saltelli_row(1 + i), Some(SaltelliRow::AB(i)));
                if second_order {
                    let mut ba = b.to_vec();
                    ba[i] = a[i];
                    assert_eq!(row(1 + k + i), ba, "BA_{} of base point {j}", i + 1);
                    assert_eq!(design.saltelli_row(1 + k + i), Some(SaltelliRow::BA(i)));
                }
            }
        }
        assert_eq!(design.saltelli_row(0), Some(SaltelliRow::A));
        assert_eq!(design.saltelli_row(rows - 1), Some(SaltelliRow::B));
        assert_eq!(design.saltelli_row(rows), None);
    }
}

#[test]
fn morris_trajectories_move_each_factor_once_by_delta_on_the_grid() {
    let k = 4;
    let axes: Vec<Axis> = (0..k)
        .map(|i| lin(&format!("x{i}"), 10.0 * i as f64, 10.0 * i as f64 + 2.0, 0))
        .collect();
    for (levels, candidates) in [(4, None), (6, None), (4, Some(30))] {
        let r = 10;
        let design = Design::new(
            axes.clone(),
            Method::Morris {
                trajectories: r,
                levels,
                seed: 8,
                candidates,
            },
        )
        .unwrap();
        assert_eq!(design.len(), (r * (k + 1)) as u64);
        let delta = morris_delta(levels);
        assert_eq!(design.morris_shape(), Some((r as u64, delta)));
        let grid = |u: f64| {
            let g = u * (levels - 1) as f64;
            (g - g.round()).abs() < 1e-12
        };
        for t in 0..r as u64 {
            let tr = design.morris_trajectory(t).unwrap();
            let pts: Vec<Vec<f64>> = (0..=k as u64)
                .map(|s| design.point(t * (k as u64 + 1) + s).unwrap())
                .collect();
            let mut moved = vec![0; k];
            for s in 0..k {
                let changed: Vec<usize> = (0..k).filter(|&i| pts[s][i] != pts[s + 1][i]).collect();
                assert_eq!(changed, vec![tr.order[s]], "trajectory {t} step {s}");
                let i = changed[0];
                moved[i] += 1;
                let step = (pts[s + 1][i] - pts[s][i]) / 2.0; // range 2
                let want = if tr.up[i] { delta } else { -delta };
                assert!((step - want).abs() < 1e-12, "step {step} vs {want}");
            }
            assert_eq!(moved, vec![1; k]);
            for p in &pts {
                for (i, v) in p.iter().enumerate() {
                    let u = (v - 10.0 * i as f64) / 2.0;
                    assert!((0.0..=1.0).contains(&u) && grid(u), "unit {u} off the grid");
                }
            }
        }
    }
}

#[test]
fn morris_spread_optimisation_beats_the_unoptimised_draw_and_is_deterministic() {
    let (k, r, m, levels, seed) = (5, 6, 60, 4, 21);
    let make = |candidates| {
        Design::new(
            unit_axes(k),
            Method::Morris {
                trajectories: r,
                levels,
                seed,
                candidates,
            },
        )
        .unwrap()
    };
    let spread = |d: &Design| {
        let ts: Vec<Trajectory> = (0..r as u64)
            .map(|t| d.morris_trajectory(t).unwrap())
            .collect();
        morris_spread(&ts, morris_delta(levels))
    };
    let plain = make(None);
    let opt = make(Some(m));
    assert!(
        spread(&opt) > spread(&plain),
        "{} vs {}",
        spread(&opt),
        spread(&plain)
    );
    // Better than every one of 200 random r-subsets of the same candidates.
    let candidates: Vec<Trajectory> = (0..m as u64)
        .map(|c| morris_candidate(seed, levels, k, c))
        .collect();
    let mut rng = SplitMix64(99);
    for _ in 0..200 {
        let mut idx: Vec<usize> = (0..m).collect();
        for i in (1..m).rev() {
            idx.swap(i, rng.below(i as u64 + 1) as usize);
        }
        let subset: Vec<Trajectory> = idx[..r].iter().map(|&i| candidates[i].clone()).collect();
        assert!(spread(&opt) >= morris_spread(&subset, morris_delta(levels)));
    }
    assert_eq!(all_points(&opt), all_points(&make(Some(m))));
}

#[test]
fn sensitivity_design_errors_and_warnings() {
    let salt = |count| Method::Saltelli {
        count,
        seed: 0,
        second_order: false,
    };
    let morris = |trajectories, levels, candidates| Method::Morris {
        trajectories,
        levels,
        seed: 0,
        candidates,
    };
    assert!(matches!(
        err_of(&unit_axes(1), salt(8)),
        DesignError::TooFewFactors { found: 1, .. }
    ));
    assert!(matches!(
        err_of(&unit_axes(1), morris(4, 4, None)),
        DesignError::TooFewFactors { .. }
    ));
    assert!(matches!(
        err_of(&unit_axes(17), salt(8)),
        DesignError::TooManySaltelliFactors {
            found: 17,
            max: 16,
            ..
        }
    ));
    assert!(Design::new(unit_axes(16), salt(8)).is_ok());
    assert!(matches!(
        err_of(&unit_axes(2), morris(4, 1, None)),
        DesignError::MorrisLevels { levels: 1 }
    ));
    assert!(matches!(
        err_of(&unit_axes(2), morris(1, 4, None)),
        DesignError::MorrisTrajectories { .. }
    ));
    assert!(matches!(
        err_of(&unit_axes(2), morris(5, 4, Some(3))),
        DesignError::MorrisCandidates { .. }
    ));
    assert!(matches!(
        err_of(&unit_axes(8), morris(5, 4, Some(100_000))),
        DesignError::MorrisOptimiseTooLarge { .. }
    ));
    assert!(matches!(
        err_of(&unit_axes(2), salt(0)),
        DesignError::ZeroCount { .. }
    ));
    let w = Design::new(unit_axes(2), salt(1000)).unwrap().warnings();
    assert!(w.len() == 1 && w[0].contains("512 or 1024"), "{w:?}");
    assert!(Design::new(unit_axes(2), salt(1024))
        .unwrap()
        .warnings()
        .is_empty());
    let w = Design::new(unit_axes(2), morris(4, 5, None))
        .unwrap()
        .warnings();
    assert!(w.len() == 1 && w[0].contains("odd"), "{w:?}");
    // Distributions: not on a grid, bounded for Morris, valid parameters.
    let dist = |d: Distribution| {
        vec![
            Axis {
                key: "d".into(),
                values: AxisValues::Dist(d),
            },
            lin("x", 0.0, 1.0, 2),
        ]
    };
    let normal = Distribution::Normal {
        mean: 1.0,
        sd: 0.1,
        min: None,
        max: None,
    };
    assert!(matches!(
        err_of(&dist(normal), Method::Grid),
        DesignError::DistOnGrid { .. }
    ));
    let mut axes = dist(normal);
    axes[1] = lin("x", 0.0, 1.0, 0);
    assert!(matches!(
        err_of(&axes, morris(4, 4, None)),
        DesignError::MorrisUnbounded { .. }
    ));
    assert!(validate(&axes, &salt(8)).is_ok());
    for bad in [
        Distribution::Normal {
            mean: 1.0,
            sd: 0.0,
            min: None,
            max: None,
        },
        Distribution::Normal {
            mean: 1.0,
            sd: 0.1,
            min: Some(2.0),
            max: Some(1.0),
        },
        // Bounds 40 sd out keep no mass.
        Distribution::Normal {
            mean: 0.0,
            sd: 1.0,
            min: Some(40.0),
            max: Some(41.0),
        },
        Distribution::LogNormal {
            median: -1.0,
            sigma: 0.1,
            min: None,
            max: None,
        },
        Distribution::LogNormal {
            median: 1.0,
            sigma: 0.1,
            min: Some(-1.0),
            max: None,
        },
        Distribution::Triangular {
            min: 0.0,
            mode: 2.0,
            max: 1.0,
        },
        Distribution::Triangular {
            min: 1.0,
            mode: 1.0,
            max: 1.0,
        },
    ] {
        let mut axes = dist(bad);
        axes[1] = lin("x", 0.0, 1.0, 0);
        assert!(
            matches!(err_of(&axes, salt(8)), DesignError::DistParam { .. }),
            "{bad:?}"
        );
    }
}

#[test]
fn truncated_distributions_stay_inside_and_far_tails_keep_digits() {
    let axes = vec![
        Axis {
            key: "tail".into(),
            // Truncated 6..7 sd above the mean: needs the upper-tail branch.
            values: AxisValues::Dist(Distribution::Normal {
                mean: 0.0,
                sd: 1.0,
                min: Some(6.0),
                max: Some(7.0),
            }),
        },
        Axis {
            key: "ln".into(),
            values: AxisValues::Dist(Distribution::LogNormal {
                median: 2.0,
                sigma: 1.0,
                min: Some(1.0),
                max: Some(3.0),
            }),
        },
    ];
    let design = Design::new(
        axes,
        Method::Lhs {
            count: 512,
            seed: 1,
        },
    )
    .unwrap();
    let pts = all_points(&design);
    let mut tail: Vec<f64> = pts.iter().map(|p| p[0]).collect();
    tail.sort_by(f64::total_cmp);
    assert!(
        tail[0] >= 6.0 && tail[511] <= 7.0,
        "{} {}",
        tail[0],
        tail[511]
    );
    // Density ~ exp(-6 x') beyond 6 to first order: median near 6 + ln 2 / 6.
    let med = tail[256];
    assert!((med - (6.0 + 2f64.ln() / 6.1)).abs() < 0.01, "median {med}");
    assert!(pts.iter().all(|p| (1.0..=3.0).contains(&p[1])));
    // Morris takes both ends of a bounded distribution exactly.
    let axes = vec![
        Axis {
            key: "t".into(),
            values: AxisValues::Dist(Distribution::Triangular {
                min: 1.0,
                mode: 2.0,
                max: 5.0,
            }),
        },
        lin("x", 0.0, 1.0, 0),
    ];
    let m = Design::new(
        axes,
        Method::Morris {
            trajectories: 20,
            levels: 2,
            seed: 0,
            candidates: None,
        },
    )
    .unwrap();
    let vals: Vec<f64> = all_points(&m).iter().map(|p| p[0]).collect();
    assert!(vals.iter().all(|&v| v == 1.0 || v == 5.0), "{vals:?}");
}

// ---------------------------------------------------------------------------
// eFAST, finite-difference and fractional-factorial designs, groups: each design's rows
// rebuilt from the reference sampler of its row order.

#[test]
fn fast_design_rows_are_the_search_curves_of_its_plan_bit_for_bit() {
    let method = Method::Fast {
        n: 129,
        m: 4,
        resamples: 3,
        seed: 5,
    };
    let design = Design::new(unit_axes(3), method).unwrap();
    let plan = design.fast_plan().unwrap();
    assert_eq!(design.len(), 129 * 3 * 3);
    let want = plan.unit_rows().unwrap();
    for (id, row) in all_units(&design).iter().enumerate() {
        let w = &want[id * 3..id * 3 + 3];
        assert!(
            row.iter().zip(w).all(|(a, b)| a.to_bits() == b.to_bits()),
            "row {id}: {row:?} against {w:?}"
        );
    }
    // Physical values are the axes' maps of those coordinates.
    let axes = vec![
        lin("a", 2.0, 6.0, 0),
        log("b", 1.0, 100.0, 0),
        lin("c", -1.0, 0.0, 0),
    ];
    let mapped = Design::new(axes.clone(), method).unwrap();
    let p = mapped.point(200).unwrap();
    let u = &want[600..603];
    assert_eq!(p[0], 2.0 + 4.0 * u[0]);
    assert!((p[1] - 100f64.powf(u[1])).abs() < 1e-12 * p[1]);
    // Doubling the replicates keeps every earlier row and id.
    let twice = design.doubled().unwrap().unwrap();
    assert_eq!(twice.len(), 2 * design.len());
    assert_eq!(twice.fast_plan().unwrap().resamples, 6);
    for id in 0..design.len() {
        assert_eq!(twice.unit_point(id), design.unit_point(id), "row {id}");
    }
}

#[test]
fn finite_diff_design_rows_are_the_reference_rows() {
    let (k, n, h, seed) = (4, 16, 0.05, 7);
    let method = Method::FiniteDiff {
        count: n,
        step: h,
        seed,
    };
    let design = Design::new(unit_axes(k), method).unwrap();
    assert_eq!(design.len(), (n * (k + 1)) as u64);
    assert_eq!(design.finite_diff_shape(), Some((16, 5, 0.05)));
    let want = finite_diff::finite_diff_sobol(k, n, h, seed).unwrap();
    let got: Vec<f64> = all_units(&design).concat();
    assert_eq!(got, want);
    // The base points are those of a sobol design with the same seed.
    let sobol = Design::new(unit_axes(k), Method::Sobol { count: n, seed }).unwrap();
    assert_eq!(design.unit_point(5 * 3), sobol.unit_point(3));
    let twice = design.doubled().unwrap().unwrap();
    for id in 0..design.len() {
        assert_eq!(twice.unit_point(id), design.unit_point(id));
    }
    assert!(design.warnings().is_empty());
    let odd = Design::new(
        unit_axes(2),
        Method::FiniteDiff {
            count: 10,
            step: h,
            seed,
        },
    )
    .unwrap();
    assert!(
        odd.warnings()[0].contains("not a power of two"),
        "{:?}",
        odd.warnings()
    );
}

#[test]
fn ff_design_rows_are_the_foldover_at_the_axis_ends() {
    let axes = vec![
        lin("a", 2.0, 6.0, 0),
        Axis::list("b", vec![10.0, 20.0, 30.0]),
        Axis {
            key: "c".into(),
            values: AxisValues::Dist(Distribution::Triangular {
                min: 1.0,
                mode: 2.0,
                max: 4.0,
            }),
        },
    ];
    let design = Design::new(axes, Method::Ff).unwrap();
    let plan = design.ff_plan().unwrap();
    assert_eq!((plan.columns(), design.len()), (4, 8));
    let units = plan.unit_rows();
    for id in 0..8u64 {
        let p = design.point(id).unwrap();
        let u = &units[id as usize * 4..id as usize * 4 + 3];
        let ends = [[2.0, 6.0], [10.0, 30.0], [1.0, 4.0]];
        for c in 0..3 {
            let want = if u[c] == 1.0 { ends[c][1] } else { ends[c][0] };
            assert!((p[c] - want).abs() < 1e-12, "row {id} col {c}: {}", p[c]);
        }
    }
    let normal = Axis {
        key: "n".into(),
        values: AxisValues::Dist(Distribution::Normal {
            mean: 1.0,
            sd: 0.1,
            min: None,
            max: None,
        }),
    };
    let e = Design::new(vec![lin("a", 0.0, 1.0, 0), normal], Method::Ff).unwrap_err();
    assert!(
        e.to_string().contains("axis `n`") && e.to_string().contains("give `min` and `max`"),
        "{e}"
    );
}

#[test]
fn sampler_parameters_are_refused_with_the_key_value_and_what_is_valid() {
    let fast = |n, m| {
        Design::new(
            unit_axes(2),
            Method::Fast {
                n,
                m,
                resamples: 1,
                seed: 0,
            },
        )
        .unwrap_err()
        .to_string()
    };
    let e = fast(64, 4);
    assert!(
        e.contains("n = 64") && e.contains("more than 4 m^2 = 64"),
        "{e}"
    );
    assert!(fast(100, 0).contains("m = 0"), "{}", fast(100, 0));
    let fd = |step| {
        Design::new(
            unit_axes(2),
            Method::FiniteDiff {
                count: 8,
                step,
                seed: 0,
            },
        )
        .unwrap_err()
        .to_string()
    };
    assert!(fd(0.0).contains("step = 0") && fd(0.7).contains("(0, 0.5]"));
    let one = Design::new(unit_axes(1), Method::Ff)
        .unwrap_err()
        .to_string();
    assert!(one.contains("at least 2 axes"), "{one}");
    let groups = Groups::new(&["a", "b"]).unwrap();
    let e = Design::with_groups(
        unit_axes(2),
        Method::Lhs { count: 4, seed: 0 },
        Some(groups),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("`group` applies to method = \"saltelli\""),
        "{e}"
    );
}

#[test]
fn grouped_saltelli_rows_take_a_whole_group_from_b() {
    use crate::sensitivity::estimators::groups::saltelli_group_rows;
    let k = 4;
    for second_order in [false, true] {
        let method = Method::Saltelli {
            count: 8,
            seed: 11,
            second_order,
        };
        let labels = [Some("g1".to_string()), None, Some("g1".to_string()), None];
        let keys = ["x0", "x1", "x2", "x3"];
        let groups = Groups::from_labels(&labels, &keys).unwrap().unwrap();
        assert_eq!(groups.names, ["g1", "x1", "x3"]);
        let grouped = Design::with_groups(unit_axes(k), method, Some(groups.clone())).unwrap();
        let plain = Design::new(unit_axes(k), method).unwrap();
        let (_, per) = plain.saltelli_shape().unwrap();
        let (n, gper) = grouped.saltelli_shape().unwrap();
        assert_eq!(gper, if second_order { 8 } else { 5 });
        assert_eq!(grouped.len(), n * gper as u64);
        // A and B of every base point, from the ungrouped design.
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for j in 0..n {
            a.extend(plain.unit_point(j * per as u64).unwrap());
            b.extend(plain.unit_point(j * per as u64 + per as u64 - 1).unwrap());
        }
        let want = saltelli_group_rows(&a, &b, &groups, second_order);
        assert_eq!(all_units(&grouped).concat(), want);
    }
}

#[test]
fn grouped_morris_trajectories_move_one_whole_group_per_step() {
    let labels = [
        Some("front".to_string()),
        Some("back".to_string()),
        Some("front".to_string()),
        None,
    ];
    let groups = Groups::from_labels(&labels, &["a", "b", "c", "d"])
        .unwrap()
        .unwrap();
    for candidates in [None, Some(12)] {
        let method = Method::Morris {
            trajectories: 6,
            levels: 4,
            seed: 2,
            candidates,
        };
        let design = Design::with_groups(unit_axes(4), method, Some(groups.clone())).unwrap();
        assert_eq!(design.len(), 6 * 4);
        let delta = morris_delta(4);
        let units = all_units(&design);
        for t in 0..6 {
            let mut moved = [false; 3];
            for s in 0..3 {
                let (p, q) = (&units[t * 4 + s], &units[t * 4 + s + 1]);
                let changed: Vec<usize> = (0..4).filter(|&i| p[i] != q[i]).collect();
                let g = groups.of_factor[changed[0]];
                assert_eq!(changed, groups.members(g), "trajectory {t} step {s}");
                assert!(!std::mem::replace(&mut moved[g], true));
                for &i in &changed {
                    assert!(((q[i] - p[i]).abs() - delta).abs() < 1e-12);
                }
            }
        }
        // The grouped estimator accepts the rows as grouped trajectories.
        let x: Vec<f64> = units.concat();
        let y: Vec<f64> = units.iter().map(|u| u[0] + 2.0 * u[1]).collect();
        let inputs = crate::sensitivity::estimators::Inputs::new("t", &x, 4).unwrap();
        let boot = crate::sensitivity::estimators::Bootstrap {
            resamples: 10,
            ..Default::default()
        };
        crate::sensitivity::estimators::groups::morris(&inputs, &y, &groups, &boot).unwrap();
    }
    // Ungrouped trajectories are the ones they always were.
    let method = Method::Morris {
        trajectories: 3,
        levels: 4,
        seed: 2,
        candidates: None,
    };
    let plain = Design::new(unit_axes(3), method).unwrap();
    assert_eq!(
        plain.morris_trajectory(1),
        Some(morris_candidate(2, 4, 3, 1))
    );
}

#[test]
fn saltelli_doubling_keeps_every_earlier_row_and_id() {
    let method = Method::Saltelli {
        count: 16,
        seed: 3,
        second_order: true,
    };
    let d = Design::new(unit_axes(3), method).unwrap();
    let twice = d.doubled().unwrap().unwrap();
    assert_eq!(twice.len(), 2 * d.len());
    for id in 0..d.len() {
        assert_eq!(twice.point(id), d.point(id));
    }
    assert!(Design::new(unit_axes(2), Method::Lhs { count: 4, seed: 0 })
        .unwrap()
        .doubled()
        .is_none());
}
