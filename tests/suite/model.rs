//! Core model: matrix properties, solvers against each other, the rope against the
//! continuum, hand-derived substructures, physical trends.

use approx::assert_relative_eq;
use elevib::modal::{self, jacobi::threshold_jacobi, Solver};
use elevib::model::dofs::{Dof, RopeSection};
use elevib::model::substructures::{self, RopeSegments, Traction};
use elevib::model::{assemble, Model};
use elevib::params::keys::Value;
use elevib::Params;
use nalgebra::{DMatrix, SymmetricEigen};

fn model_with(f: impl Fn(&mut Params)) -> Model {
    let mut p = Params::paper();
    f(&mut p);
    Model::new(&p).expect("valid parameters")
}

fn is_symmetric(a: &DMatrix<f64>) -> bool {
    let scale = a.amax();
    (a - a.transpose()).amax() <= 1e-14 * scale
}

#[test]
fn matrices_symmetric_mass_pd_stiffness_psd_with_one_rigid_mode() {
    for n in [1, 2, 5, 12] {
        let m = model_with(|p| p.hoistway.segments = n);
        assert_eq!(m.n(), 10 + 4 * (n as usize - 1));
        assert!(is_symmetric(&m.m) && is_symmetric(&m.k) && is_symmetric(&m.c));
        assert!(
            m.m.clone().cholesky().is_some(),
            "M must be positive definite"
        );
        let ek = SymmetricEigen::new(m.k.clone());
        let kmax = ek.eigenvalues.amax();
        let zeros: Vec<usize> = (0..m.n())
            .filter(|&i| ek.eigenvalues[i].abs() < 1e-9 * kmax)
            .collect();
        assert!(
            ek.eigenvalues.iter().all(|&l| l > -1e-9 * kmax),
            "K must be PSD"
        );
        assert_eq!(zeros.len(), 1, "exactly one zero eigenvalue of K");
        // Its null vector: every loop node and the cabin alike, the machine still.
        let v = ek.eigenvectors.column(zeros[0]);
        let r = m.rigid_shape();
        let cos = v.dot(&r).abs() / r.norm();
        assert_relative_eq!(cos, 1.0, epsilon = 1e-9);
        assert!(v[m.index(Dof::Machine)].abs() < 1e-9);
        assert!(
            (&m.k * &r).amax() <= 1e-12 * m.k.amax(),
            "K r = 0 to round-off"
        );
    }
}

#[test]
fn threshold_jacobi_agrees_with_nalgebra_to_1e9() {
    for (n, load, z) in [
        (3, 0.0, 50.0),
        (5, 0.5, 20.0),
        (10, 1.0, 80.0),
        (20, 0.2, 50.0),
    ] {
        let m = model_with(|p| {
            p.hoistway.segments = n;
            p.car.load = load;
            p.hoistway.position = z;
        });
        let a = modal::solve(&m, Solver::Jacobi).unwrap().frequencies_hz();
        let b = modal::solve(&m, Solver::Nalgebra).unwrap().frequencies_hz();
        assert_eq!(a.len(), m.n() - 1);
        for (x, y) in a.iter().zip(&b) {
            assert!(
                (x - y).abs() <= 1e-9 * y,
                "n={n}: jacobi {x} vs nalgebra {y}"
            );
        }
    }
}

#[test]
fn jacobi_diagonalises_a_random_symmetric_matrix() {
    // A reproducible dense matrix with clustered and negative eigenvalues.
    let n = 17;
    let a = DMatrix::from_fn(n, n, |i, j| {
        let (i, j) = (i.min(j) as f64, i.max(j) as f64);
        ((i * 7.0 + j * 3.0).sin() * 10.0).round() / 3.0 + if i == j { i } else { 0.0 }
    });
    let e = threshold_jacobi(&a).unwrap();
    let recon = &e.vectors
        * DMatrix::from_diagonal(&nalgebra::DVector::from_vec(e.values.clone()))
        * e.vectors.transpose();
    assert!((recon - &a).amax() < 1e-12 * a.amax());
    let vtv = e.vectors.transpose() * &e.vectors;
    assert!((vtv - DMatrix::identity(n, n)).amax() < 1e-13);
}

#[test]
fn mode_shapes_are_mass_normalised_and_stiffness_orthogonal() {
    let m = model_with(|_| {});
    let modes = modal::solve(&m, Solver::Jacobi).unwrap();
    let phi = &modes.shapes;
    let mm = phi.transpose() * &m.m * phi;
    let kk = phi.transpose() * &m.k * phi;
    let k = modes.count();
    assert!((mm - DMatrix::identity(k, k)).amax() < 1e-10);
    let w2 = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(modes.omega2.clone()));
    assert!((kk - w2).amax() < 1e-8 * modes.omega2[k - 1]);
    // The rigid mode is M-orthogonal to every elastic mode.
    let c = phi.transpose() * &m.m * &modes.rigid;
    assert!(c.amax() < 1e-9);
    assert_relative_eq!(
        (modes.rigid.transpose() * &m.m * &modes.rigid)[(0, 0)],
        1.0,
        epsilon = 1e-12
    );
}

/// The first root of beta tan beta = r on (0, pi/2), by bisection.
fn continuum_beta(r: f64) -> f64 {
    let (mut lo, mut hi) = (1e-12, std::f64::consts::FRAC_PI_2 - 1e-12);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid * mid.tan() < r {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Lowest frequency of a rope fixed at the top with a tip mass, from the rope code.
fn hanging_rope_frequency(n: u32, length: f64, tip: f64) -> (f64, f64) {
    let rope = RopeSegments {
        section: RopeSection::HoistCar,
        length,
        count: 15,
        density: 0.494,
        area: 1.2e-5,
        modulus: 1.176e11,
        beta: 0.0,
        segments: n,
    };
    let c = rope.contribution();
    // Drop node 0 (fixed sheave), add the tip mass to the last node.
    let k = c.k.view((1, 1), (n as usize, n as usize)).into_owned();
    let mut m = c.m.view((1, 1), (n as usize, n as usize)).into_owned();
    m[(n as usize - 1, n as usize - 1)] += tip;
    let l = m.clone().cholesky().unwrap().l();
    let li = l.clone().try_inverse().unwrap();
    let s = &li * k * li.transpose();
    let e = SymmetricEigen::new(s);
    let w = e.eigenvalues.min().sqrt();
    let ea = 15.0 * 1.176e11 * 1.2e-5;
    let rho = 15.0 * 0.494;
    let beta = continuum_beta(rho * length / tip);
    let exact = beta / length * (ea / rho).sqrt();
    (w, exact)
}

#[test]
fn single_rope_converges_to_the_continuum_tip_mass_solution() {
    let (length, tip) = (100.0, 500.0); // heavy rope vs tip: a demanding case
    let errors: Vec<f64> = [2, 5, 10, 20, 40]
        .iter()
        .map(|&n| {
            let (w, exact) = hanging_rope_frequency(n, length, tip);
            (w - exact).abs() / exact
        })
        .collect();
    eprintln!("relative error at n = 2, 5, 10, 20, 40: {errors:?}");
    assert!(errors[3] < 0.005, "n = 20 error {:.4} %", errors[3] * 100.0);
    for w in errors.windows(2) {
        assert!(w[1] < w[0], "error must fall as n grows: {errors:?}");
    }
    // Second-order convergence of the lumped-mass model: ~4x per doubling.
    assert!(errors[3] / errors[4] > 3.5, "{errors:?}");
}

#[test]
fn substructures_match_hand_derived_matrices_for_n1() {
    let p = Params::paper();
    let t = Traction {
        machine_mass: 2835.0,
        k1: 1.08e8,
        c1: 5e4,
        k2: 6.4e7,
        c2: 3e4,
        sheave_mass: 198.45,
        inertia: 50.0,
        radius: 0.3,
    }
    .contribution();
    let j = 50.0 / 0.09;
    let (a, b) = ((198.45 + j) / 4.0, (j - 198.45) / 4.0);
    let m_hand = DMatrix::from_row_slice(3, 3, &[a, b, 0.0, b, a, 0.0, 0.0, 0.0, 2835.0]);
    let k2 = 6.4e7;
    let k_hand = DMatrix::from_row_slice(
        3,
        3,
        &[
            k2 / 4.0,
            -k2 / 4.0,
            -k2 / 2.0,
            -k2 / 4.0,
            k2 / 4.0,
            k2 / 2.0,
            -k2 / 2.0,
            k2 / 2.0,
            k2 + 1.08e8,
        ],
    );
    assert!((t.m - m_hand).amax() < 1e-9);
    assert!((t.k - k_hand).amax() < 1e-6);
    assert_eq!(t.dofs, vec![Dof::SheaveCar, Dof::SheaveCwt, Dof::Machine]);

    // n = 1 global model: each rope is one spring between its two end nodes.
    let mut q = p;
    q.set("hoistway.segments", &Value::Int(1)).unwrap();
    let m = Model::new(&q).unwrap();
    assert_eq!(m.n(), 10);
    let parts = substructures::all(&q, 50.0);
    let [mm, _, kk] = assemble(&m.dofs, &parts);
    assert_eq!(mm, m.m);
    let ks_hc = 15.0 * 1.176e11 * 1.2e-5 / 55.0; // hoist_car: 5 + (100 - 50)
    let (i, h) = (m.index(Dof::SheaveCar), m.index(Dof::CarHitch));
    assert_relative_eq!(kk[(i, h)], -ks_hc, max_relative = 1e-12);
    // car.hitch: hoist rope + hitch springs; car.frame: hitch + floor + comp rope.
    let ks_cc = 7.0 * 9.8e10 * 1.6e-5 / 53.0;
    assert_relative_eq!(kk[(h, h)], ks_hc + 4.08e6, max_relative = 1e-12);
    let f = m.index(Dof::CarFrame);
    assert_relative_eq!(kk[(f, f)], 4.08e6 + 5.88e6 + ks_cc, max_relative = 1e-12);
    // Lumped rope masses: half of each rope to each end.
    let cabin = m.index(Dof::CarCabin);
    assert_relative_eq!(mm[(cabin, cabin)], 2282.0, max_relative = 1e-15);
    let hm = 15.0 * 0.494 * 55.0 / 2.0;
    assert_relative_eq!(mm[(h, h)], hm, max_relative = 1e-12);
    let cm = 7.0 * 0.878 * 53.0 / 2.0;
    assert_relative_eq!(mm[(f, f)], 1805.0 + cm, max_relative = 1e-12);
    // Tension sheave: mass [[a,b],[b,a]], damper c8/4 [[1,-1],[-1,1]], no stiffness.
    let tn = substructures::Tension {
        mass: 1260.0,
        inertia: 51.5,
        radius: 0.3,
        damping: 1000.0,
    }
    .contribution();
    assert_eq!(tn.k, DMatrix::zeros(2, 2));
    assert_relative_eq!(tn.c[(0, 1)], -250.0);
    assert_relative_eq!(tn.m[(0, 1)], (51.5 / 0.09 - 1260.0) / 4.0);
}

#[test]
fn frequencies_fall_with_payload_and_car_side_stiffness_rises_going_up() {
    let f = |load: f64| {
        let m = model_with(|p| p.car.load = load);
        modal::solve(&m, Solver::Jacobi).unwrap().frequencies_hz()
    };
    let (f0, f5, f1) = (f(0.0), f(0.5), f(1.0));
    for k in 0..3 {
        assert!(
            f0[k] > f5[k] && f5[k] > f1[k],
            "mode {}: {} {} {}",
            k + 1,
            f0[k],
            f5[k],
            f1[k]
        );
    }
    let ks = |z: f64| {
        model_with(|p| p.hoistway.position = z)
            .rope(RopeSection::HoistCar)
            .segment_stiffness()
    };
    let n = 5.0;
    assert_relative_eq!(
        ks(50.0),
        n * 15.0 * 1.176e11 * 1.2e-5 / 55.0,
        max_relative = 1e-12
    );
    assert!(ks(0.0) < ks(50.0) && ks(50.0) < ks(100.0));
}

#[test]
fn static_stress_matches_a_hand_calculation() {
    let m = model_with(|p| p.car.load = 0.5);
    let g = elevib::params::GRAVITY;
    // Top of the car-side hoist rope: car + half load + car-side comp rope + half tension
    // sheave + the whole 55 m of hoist rope.
    let w = 1805.0 + 2282.0 + 800.0 + 7.0 * 0.878 * 53.0 + 630.0 + 15.0 * 0.494 * 55.0;
    let top = g * w / (15.0 * 1.2e-5);
    let s = m.static_stress(RopeSection::HoistCar);
    assert_relative_eq!(s.segments[0].0, top, max_relative = 1e-12);
    // Bottom of the last segment: the rope weight is gone.
    let bottom = g * (w - 15.0 * 0.494 * 55.0) / (15.0 * 1.2e-5);
    assert_relative_eq!(s.segments[4].1, bottom, max_relative = 1e-12);
    // Counterweight side: top is the last segment (loop order runs upwards there).
    let wc = 4887.4 + 7.0 * 0.878 * 53.0 + 630.0 + 15.0 * 0.494 * 55.0;
    let sc = m.static_stress(RopeSection::HoistCwt);
    assert_relative_eq!(
        sc.segments[4].0,
        g * wc / (15.0 * 1.2e-5),
        max_relative = 1e-12
    );
    let comp = m.static_stress(RopeSection::CompCar);
    assert_relative_eq!(
        comp.segments[0].0,
        g * (630.0 + 7.0 * 0.878 * 53.0) / (7.0 * 1.6e-5),
        max_relative = 1e-12
    );
}

#[test]
fn matrix_market_export_round_trips() {
    let m = model_with(|_| {});
    let text = elevib::io::mtx::to_matrix_market(&m.k, "test");
    assert!(text.starts_with("%%MatrixMarket matrix coordinate real symmetric"));
    let back = elevib::io::mtx::from_matrix_market(&text).unwrap();
    assert_eq!(back, m.k);
}
