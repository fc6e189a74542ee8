//! Time-domain engine against exact solutions: matrix exponential, frequency response,
//! the rigid-mode law under braking, energy conservation, the eccentric frequency.

#![allow(clippy::needless_range_loop)] // index loops mirror the formulas

use crate::common::batches::kernel_batch;
use crate::common::exact;
use approx::assert_relative_eq;
use elevib::excitation::{Scenario, INPUTS};
use elevib::integrate::{self, Observer, Scratch};
use elevib::metrics::Metrics;
use elevib::model::dofs::Dof;
use elevib::model::Model;
use elevib::params::{Initial, ModalCut};
use elevib::reduced::complex_modes::C64;
use elevib::reduced::layout::{OUT_CABIN, OUT_STRESS};
use elevib::reduced::{physical_output_rows, physical_state_space, Reduced, TimeGrid};
use elevib::simulate::{with_scenario, Prepared};
use elevib::Params;
use nalgebra::{DMatrix, DVector};

/// Records every `every`-th output vector.
struct Keep {
    every: u64,
    rows: Vec<Vec<f64>>,
}

impl Observer for Keep {
    fn observe(&mut self, step: u64, _t: f64, y: &[f64], _u: &[f64; INPUTS]) {
        if step.is_multiple_of(self.every) {
            self.rows.push(y.to_vec());
        }
    }
}

fn eccentric_params(dt: Option<f64>, duration: f64) -> Params {
    let mut p = with_scenario(&Params::paper(), Some(Scenario::Eccentric));
    p.sim.dt = dt;
    p.sim.duration = duration;
    p.sim.settle = 0.0;
    // From rest at t = 0, as the exponential below.
    p.sim.initial = Initial::Rest;
    p.excitation.eccentric.phase = 0.4;
    p
}

/// Outputs sampled every `sample` s from the exact solution of the physical system under
/// the eccentric input, via exp of the system augmented with the harmonic generator.
fn exact_eccentric(p: &Params, sample: f64, count: usize) -> Vec<Vec<f64>> {
    let model = Model::new(p).unwrap();
    let (a, b) = physical_state_space(&model).unwrap();
    let n2 = a.nrows();
    let n = n2 / 2;
    let exc = elevib::excitation::Excitation::new(p);
    let mut aug = DMatrix::zeros(n2 + 2, n2 + 2);
    aug.view_mut((0, 0), (n2, n2)).copy_from(&a);
    // u0 = ecc_k cos(theta) - ecc_c sin(theta), w = (cos, sin), w' = Omega (-sin, cos).
    for r in 0..n2 {
        aug[(r, n2)] = b[(r, 0)] * exc.ecc_k;
        aug[(r, n2 + 1)] = -b[(r, 0)] * exc.ecc_c;
    }
    aug[(n2, n2 + 1)] = -exc.omega;
    aug[(n2 + 1, n2)] = exc.omega;
    let e = (aug.clone() * sample).exp();
    let rows = physical_output_rows(&model);
    let cab = model.index(Dof::CarCabin);
    let mut x = DVector::zeros(n2 + 2);
    x[n2] = exc.phase.cos();
    x[n2 + 1] = exc.phase.sin();
    let mut out = Vec::with_capacity(count);
    for _ in 0..count {
        x = &e * &x;
        let xdot = &aug * &x;
        let mut y = vec![xdot[n + cab], 0.0];
        for r in rows.iter().skip(OUT_STRESS) {
            y.push(r.dot(&x.rows(0, n)));
        }
        out.push(y);
    }
    out
}

/// RK4 outputs sampled every `every` steps; also returns the step.
fn rk4_eccentric(p: &Params, every: u64) -> (Vec<Vec<f64>>, f64) {
    let prep = Prepared::new(p).unwrap();
    let mut keep = Keep {
        every,
        rows: vec![],
    };
    integrate::run(&prep.packed, &mut Scratch::default(), &mut keep).unwrap();
    (keep.rows, prep.grid.dt)
}

/// Max error relative to the peak, separately for acceleration and stress outputs.
fn rel_errors(a: &[Vec<f64>], b: &[Vec<f64>]) -> (f64, f64) {
    let (mut ea, mut pa, mut es, mut ps) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
    for (ya, yb) in a.iter().zip(b) {
        ea = ea.max((ya[OUT_CABIN] - yb[OUT_CABIN]).abs());
        pa = pa.max(yb[OUT_CABIN].abs());
        for k in OUT_STRESS..yb.len() {
            es = es.max((ya[k] - yb[k]).abs());
            ps = ps.max(yb[k].abs());
        }
    }
    (ea / pa, es / ps)
}

#[test]
fn rk4_matches_the_matrix_exponential_and_converges_at_fourth_order() {
    let duration = 2.0;
    let p = eccentric_params(None, duration);
    let auto_dt = Prepared::new(&p).unwrap().grid.dt;
    // Sample every 50 auto steps (the auto step divides the duration exactly).
    let (rk, dt) = rk4_eccentric(&p, 50);
    let count = rk.len();
    let exact = exact_eccentric(&p, 50.0 * auto_dt, count);
    let (ea, es) = rel_errors(&rk, &exact);
    eprintln!("default dt {dt:.2e}: acc error {ea:.2e}, stress error {es:.2e} of the peak");
    assert!(
        ea < 1e-4 && es < 1e-4,
        "default dt: acc {ea:.2e}, stress {es:.2e}"
    );

    let sample = 0.02;
    let exact = exact_eccentric(&p, sample, 100);
    let err = |dt: f64| {
        let (rk, _) = rk4_eccentric(
            &eccentric_params(Some(dt), duration),
            (sample / dt).round() as u64,
        );
        rel_errors(&rk, &exact)
    };
    let (a1, s1) = err(1e-3);
    let (a2, s2) = err(5e-4);
    eprintln!(
        "dt 1e-3: {a1:.3e} {s1:.3e}; dt 5e-4: {a2:.3e} {s2:.3e}; ratios {:.1} {:.1}",
        a1 / a2,
        s1 / s2
    );
    for r in [a1 / a2, s1 / s2] {
        assert!(
            (12.0..20.0).contains(&r),
            "halving dt must cut the error ~16x, got {r:.2}"
        );
    }
}

#[test]
fn modal_model_reproduces_the_physical_frequency_response_to_round_off() {
    let mut p = Params::paper();
    p.car.load = 0.3;
    let model = Model::new(&p).unwrap();
    let red = Reduced::from_model(&model).unwrap();
    let rows = physical_output_rows(&model);
    let forces = elevib::excitation::input_vectors(&model);
    let cab = model.index(Dof::CarCabin);
    for omega in [2.0, 20.0, 300.0] {
        let i_w = C64::new(0.0, omega);
        let lu = exact::dynamic_stiffness(&model, omega).lu();
        for i in 0..INPUTS {
            let x = lu.solve(&forces[i].map(|v| C64::new(v, 0.0))).unwrap();
            // Physical H for each output (acceleration = -w^2 x for the cabin).
            let mut h = vec![x[cab] * (-omega * omega), C64::new(0.0, 0.0)];
            h.extend(
                rows.iter()
                    .skip(OUT_STRESS)
                    .map(|r| r.iter().zip(x.iter()).map(|(a, b)| b * *a).sum::<C64>()),
            );
            // Modal steady state for u_i = cos(w t), at t = 0 and t = T/4.
            for (phase, pick) in [(C64::new(1.0, 0.0), 0), (C64::new(0.0, 1.0), 1)] {
                let mut scale = 0.0_f64;
                let mut worst = 0.0_f64;
                for k in (0..h.len()).filter(|&k| k != 1) {
                    let mut y: f64 = red.d[i][k] * phase.re;
                    for (j, m) in red.modes.iter().enumerate() {
                        let z = red.b[j][i]
                            * 0.5
                            * (phase / (i_w - m.lambda) + phase.conj() / (-i_w - m.lambda));
                        y += (red.cz[j][k] * z).re;
                    }
                    let want = if pick == 0 { h[k].re } else { -h[k].im };
                    scale = scale.max(h[k].norm());
                    worst = worst.max((y - want).abs());
                }
                if scale > 0.0 {
                    assert!(
                        worst <= 1e-9 * scale,
                        "w {omega}, input {i}: error {worst:e} vs scale {scale:e}"
                    );
                }
            }
        }
    }
}

#[test]
fn eccentric_steady_state_pp_matches_the_frequency_domain_solution() {
    let mut p = with_scenario(&Params::paper(), Some(Scenario::Eccentric));
    p.car.load = 0.5;
    p.sim.duration = 160.0;
    p.sim.settle = 150.0;
    let m = elevib::simulate::simulate(&p, None).unwrap();
    let model = Model::new(&p).unwrap();
    let pp = exact::eccentric_cabin_pp(&p, &model);
    eprintln!("P-P: rk4 {} vs frequency domain {pp}", m.acc_pp);
    assert_relative_eq!(m.acc_pp, pp, max_relative = 1e-3);
}

#[test]
fn braking_mean_acceleration_is_the_rigid_mode_law() {
    let mut p = with_scenario(&Params::paper(), Some(Scenario::Braking));
    p.car.load = 1.0;
    p.sim.duration = 70.0;
    p.sim.settle = 0.0;
    let b = &mut p.excitation.braking;
    b.hold_end = 65.0;
    b.end = 66.0;
    let prep = Prepared::new(&p).unwrap();
    let (_, rows) = prep.run_recorded(1);
    let window: Vec<f64> = rows
        .iter()
        .filter(|r| r.t >= 35.0 && r.t < 65.0)
        .map(|r| r.cabin_acc)
        .collect();
    let mean = window.iter().sum::<f64>() / window.len() as f64;
    let model = Model::new(&p).unwrap();
    let want = -p.excitation.braking.torque_max / (p.sheave.radius * model.rigid_modal_mass());
    eprintln!("mean {mean} vs -M/(r m_eq) = {want}");
    assert_relative_eq!(mean, want, max_relative = 1e-4);
}

#[test]
fn undamped_free_vibration_conserves_energy_to_rk4_accuracy() {
    let mut p = Params::paper();
    p.machine.rubber_lower_c = 0.0;
    p.machine.rubber_upper_c = 0.0;
    p.car.hitch_c = 0.0;
    p.car.floor_c = 0.0;
    p.counterweight.hitch_c = 0.0;
    p.tension_sheave.damping = 0.0;
    p.hoist_rope.damping_beta = 0.0;
    p.comp_rope.damping_beta = 0.0;
    p.excitation.eccentric.enabled = false;
    let model = Model::new(&p).unwrap();
    let red = Reduced::from_model(&model).unwrap();
    let w2 = elevib::modal::solve(&model, elevib::modal::Solver::Jacobi)
        .unwrap()
        .omega2;
    for m in &red.modes {
        assert!(
            m.lambda.re.abs() < 1e-9 * m.lambda.norm(),
            "undamped: purely imaginary"
        );
    }
    let grid = TimeGrid {
        dt: 1e-3,
        steps: 10_000,
        window_start: 1,
        first_step: 0,
        steady: false,
    };
    let packed = red.pack(&grid);
    let energy = |zre: &[f64], zim: &[f64]| {
        let nm = red.retained;
        let mut q = DVector::<f64>::zeros(nm);
        let mut qd = DVector::<f64>::zeros(nm);
        for (j, m) in red.modes.iter().enumerate() {
            let z = C64::new(zre[j], zim[j]);
            q += m.v.map(|v| (v * z).re * m.weight);
            qd += m.v.map(|v| (v * z * m.lambda).re * m.weight);
        }
        // Mass-normalised modal coordinates: E = |q'|^2 / 2 + sum w_k^2 q_k^2 / 2.
        let pot: f64 = (0..nm).map(|k| 0.5 * w2[k] * q[k] * q[k]).sum();
        0.5 * qd.norm_squared() + pot
    };
    // Energy in the first five modes only (the low-frequency content a ride sees).
    let s = red.slots();
    let zre: Vec<f64> = (0..s)
        .map(|j| if j < 5 { 1e-3 * (j + 1) as f64 } else { 0.0 })
        .collect();
    let zim: Vec<f64> = (0..s).map(|j| if j < 5 { -2e-3 } else { 0.0 }).collect();
    let e0 = energy(&zre, &zim);
    let mut scratch = Scratch::default();
    scratch.set_initial_state(&zre, &zim);
    integrate::run(
        &packed,
        &mut scratch,
        &mut Keep {
            every: u64::MAX,
            rows: vec![],
        },
    )
    .unwrap();
    let (fre, fim) = scratch.state();
    let e1 = energy(fre, fim);
    // RK4's exact amplification on each mode: |P(i h w)|^(2N).
    let mut pre = zre.clone();
    let mut pim = zim.clone();
    for (j, m) in red.modes.iter().enumerate() {
        let (pj, _) = elevib::reduced::rk4_weights(m.lambda, grid.dt);
        let z = C64::new(zre[j], zim[j]) * pj.powu(grid.steps as u32);
        pre[j] = z.re;
        pim[j] = z.im;
    }
    let e_pred = energy(&pre, &pim);
    eprintln!("energy {e0:e} -> {e1:e} (RK4 prediction {e_pred:e})");
    assert_relative_eq!(e1, e_pred, max_relative = 1e-9);
    assert!((e1 / e0 - 1.0).abs() < 1e-4, "drift {}", e1 / e0 - 1.0);
}

#[test]
fn dominant_frequency_under_eccentricity_is_the_sheave_rotation() {
    let p = Params::paper(); // v = 6 m/s, r1 = 0.3 m
    let m = elevib::simulate::simulate(&p, Some(Scenario::Eccentric)).unwrap();
    let f = m.dominant_freq_hz.unwrap();
    let bin = 1.0 / (p.sim.duration - p.sim.settle);
    let exact = 6.0 / (2.0 * std::f64::consts::PI * 0.3);
    assert!(
        (f - 3.18).abs() < bin && (f - exact).abs() < bin / 2.0,
        "{f} Hz"
    );
}

#[test]
fn metrics_are_consistent_and_periodic_runs_have_no_duration() {
    let p = Params::paper();
    let m = elevib::simulate::simulate(&p, Some(Scenario::Combined)).unwrap();
    assert!(m.vib_duration_s.is_none());
    assert!(m.acc_pp >= m.acc_peak && m.acc_peak >= m.acc_rms);
    assert!(m.stress_max_mpa > m.stress_min_mpa);
    let hoist_max = m
        .sections
        .iter()
        .filter(|s| s.section.is_hoist())
        .map(|s| s.stress_max_mpa)
        .fold(0.0, f64::max);
    assert_relative_eq!(
        m.safety_factor_min,
        1770.0 / hoist_max,
        max_relative = 1e-12
    );
    let b = elevib::simulate::simulate(&p, Some(Scenario::Braking)).unwrap();
    let d = b.vib_duration_s.unwrap();
    assert!(d > 0.0 && d < p.sim.duration - p.sim.settle);
}

#[test]
fn f_cut_with_static_correction_keeps_stresses() {
    // Car near the top: short car-side hoist rope, stiff overdamped modes (docs/model.md 5a).
    let mut p = with_scenario(&Params::paper(), Some(Scenario::Rail));
    p.hoistway.position = 100.0;
    p.sim.duration = 4.0;
    p.sim.settle = 1.0;
    p.sim.f_cut = ModalCut::Off;
    let full = Prepared::new(&p).unwrap();
    let mut q = p;
    q.sim.f_cut = ModalCut::Hz(60.0);
    let cut = Prepared::new(&q).unwrap();
    assert!(
        cut.reduced.dropped > 0 && cut.grid.dt > 5.0 * full.grid.dt,
        "{} vs {}",
        cut.grid.dt,
        full.grid.dt
    );
    let (a, b) = (full.run(), cut.run());
    eprintln!(
        "full dt {:.2e}: {} MPa; cut dt {:.2e}: {} MPa",
        full.grid.dt, a.stress_max_mpa, cut.grid.dt, b.stress_max_mpa
    );
    assert!(
        (a.stress_max_mpa - b.stress_max_mpa).abs() < 0.05 * (a.stress_max_mpa - a.stress_min_mpa)
    );
    assert_relative_eq!(a.acc_pp, b.acc_pp, max_relative = 0.05);
}

#[test]
fn complex_modes_are_complete_across_the_design_space() {
    // Ends of travel (overdamped short-rope modes), undamped-like light damping, heavy
    // rope damping, one and many segments: the completeness check must pass everywhere.
    let mut built = 0;
    for n in [1, 2, 5, 12] {
        for z in [0.0, 0.5, 50.0, 99.5, 100.0] {
            for (load, beta) in [(0.0, 0.004), (1.0, 0.004), (0.5, 1e-5), (0.5, 0.05)] {
                for f_cut in [ModalCut::Off, ModalCut::Hz(40.0)] {
                    let mut p = Params::paper();
                    p.hoistway.segments = n;
                    p.hoistway.position = z;
                    p.car.load = load;
                    p.hoist_rope.damping_beta = beta;
                    p.comp_rope.damping_beta = beta;
                    p.sim.f_cut = f_cut;
                    let model = Model::new(&p).unwrap();
                    let r = Reduced::from_model(&model);
                    assert!(
                        r.is_ok(),
                        "n {n}, z {z}, load {load}, beta {beta}, f_cut {f_cut:?}: {:?}",
                        r.err()
                    );
                    built += 1;
                }
            }
        }
    }
    assert_eq!(built, 160);
}

// --- Issue 9: metrics that are properties of the design --------------------------------

/// The scalar metrics other than dt and steps, by name.
fn scalars(m: &Metrics) -> Vec<(&'static str, Option<f64>)> {
    Metrics::names()
        .zip(m.values())
        .filter(|(n, _)| *n != "dt" && *n != "steps")
        .collect()
}

/// Largest relative difference over the scalar metrics (both missing counts as equal).
fn worst_rel(a: &Metrics, b: &Metrics) -> (f64, &'static str) {
    let mut worst = (0.0, "");
    for ((name, x), (_, y)) in scalars(a).into_iter().zip(scalars(b)) {
        let r = match (x, y) {
            (None, None) => 0.0,
            (Some(x), Some(y)) => (x - y).abs() / y.abs().max(1e-12),
            _ => f64::INFINITY,
        };
        if r > worst.0 {
            worst = (r, name);
        }
    }
    worst
}

#[test]
fn steady_start_makes_the_window_independent_of_settle_and_phase_reference() {
    // dt = 2^-11 s divides both durations exactly, so both windows hold the same 16384
    // samples at the same phases.
    for sc in [Scenario::Eccentric, Scenario::Combined] {
        for phi0 in [0.0, 1.0, 2.0, 3.0] {
            let run = |settle: f64| {
                let mut p = with_scenario(&Params::paper(), Some(sc));
                p.sim.dt = Some(2f64.powi(-11));
                p.sim.settle = settle;
                p.sim.duration = settle + 8.0;
                p.excitation.eccentric.phase = phi0;
                Prepared::new(&p).unwrap().run()
            };
            let (a, b) = (run(0.0), run(150.0));
            let (r, name) = worst_rel(&b, &a);
            assert!(
                r < 1e-6,
                "{} phi0 {phi0}: {name} differs by {r:e} between settle 0 and 150",
                sc.name()
            );
            // The 150 s before the window are not integrated.
            assert_eq!((a.steps, b.steps), (16384, 16384));
        }
    }
}

#[test]
fn steady_start_is_the_limit_of_a_run_from_rest() {
    // Independent of the steady-state formula: from rest, 150 s is 27 time constants of
    // the least-damped mode (5.5 s), after which the same RK4 recursion is periodic.
    let mut p = with_scenario(&Params::paper(), Some(Scenario::Eccentric));
    p.car.load = 0.3;
    p.excitation.eccentric.phase = 2.2;
    p.sim.settle = 150.0;
    p.sim.duration = 158.0;
    let steady = Prepared::new(&p).unwrap().run();
    p.sim.initial = Initial::Rest;
    let rest = Prepared::new(&p).unwrap().run();
    let (r, name) = worst_rel(&steady, &rest);
    eprintln!("steady vs 150 s from rest: worst {name} {r:e}");
    assert!(r < 1e-9, "{name} differs by {r:e}");
    assert!(steady.steps < rest.steps / 10);
}

#[test]
fn steady_pp_equals_the_frequency_domain_amplitude_from_the_first_step() {
    let mut p = with_scenario(&Params::paper(), Some(Scenario::Eccentric));
    p.car.load = 0.5;
    p.excitation.eccentric.phase = 0.9;
    let omega = p.run.speed / p.sheave.radius;
    // Exactly 10 periods of 1000 steps from t = 0: the sampled mean square of the sine
    // is exactly half its amplitude squared.
    let period = 2.0 * std::f64::consts::PI / omega;
    p.sim.settle = 0.0;
    p.sim.duration = 10.0 * period;
    p.sim.dt = Some(period / 1000.0);
    let m = elevib::simulate::simulate(&p, None).unwrap();
    assert_eq!(m.steps, 10_000);
    let model = Model::new(&p).unwrap();
    let pp = exact::eccentric_cabin_pp(&p, &model);
    let wk = elevib::metrics::signal::wk_magnitude(omega / (2.0 * std::f64::consts::PI));
    eprintln!(
        "P-P: rk4 {} vs frequency domain {pp}; Wk P-P {} vs {}",
        m.acc_pp,
        m.acc_wk_max_pp,
        pp * wk
    );
    // Sampled peaks of a 3.18 Hz sine, 1000 samples a period: within 5e-6; RK4's
    // amplitude error (|Omega dt| = 6e-3) far below that.
    assert_relative_eq!(m.acc_pp, pp, max_relative = 1e-5);
    assert_relative_eq!(
        m.acc_rms,
        pp / 2.0 / std::f64::consts::SQRT_2,
        max_relative = 1e-7
    );
    // The weighted P-P from the first step on: the digital Wk within 0.1 % of the analog.
    assert_relative_eq!(m.acc_wk_max_pp, pp * wk, max_relative = 1e-3);
    assert_relative_eq!(m.acc_wk_a95_pp, pp * wk, max_relative = 1e-3);
}

/// The Wk-weighted cabin acceleration of a recorded run, from its own filter.
fn weighted(p: &Prepared) -> Vec<f64> {
    let (_, rows) = p.run_recorded(1);
    let mut wk = elevib::metrics::signal::WkFilter::new(p.grid.dt).unwrap();
    rows.iter()
        .filter(|r| r.t > p.params.sim.settle)
        .map(|r| wk.step(r.cabin_acc))
        .collect()
}

#[test]
fn braking_counts_its_first_swing_and_ignores_a_negligible_added_input() {
    let braking = with_scenario(&Params::paper(), Some(Scenario::Braking));
    let b = Prepared::new(&braking).unwrap();
    let m0 = b.run();
    // Hand scan of the weighted record: half-cycle peaks beyond the band, in order.
    let band = elevib::metrics::PP_HYSTERESIS;
    let mut peaks: Vec<f64> = Vec::new();
    let mut sign = 0.0_f64;
    for w in weighted(&b) {
        if w.abs() <= band && (sign == 0.0 || w * sign <= 0.0) {
            continue;
        }
        if w * sign > 0.0 {
            let last = peaks.last_mut().unwrap();
            *last = last.max(w.abs());
        } else if w.abs() > band {
            sign = w.signum();
            peaks.push(w.abs());
        }
    }
    let first_pair = peaks[0] + peaks[1];
    eprintln!(
        "braking: first swing {:.4}, first pair {first_pair:.4}; max P-P {:.4}, A95 {:.4}",
        peaks[0], m0.acc_wk_max_pp, m0.acc_wk_a95_pp
    );
    // The largest swing is the first: the event starts at the window opening.
    assert!(peaks.iter().skip(2).all(|&p| p < peaks[0]));
    assert_relative_eq!(m0.acc_wk_max_pp, first_pair, max_relative = 1e-12);
    // A95: with n values the (floor(n / 20) + 1)-th largest; here the first swing from
    // rest, counted as its own P-P.
    assert_eq!(peaks.len() / 20, 1);
    assert_relative_eq!(m0.acc_wk_a95_pp, peaks[0], max_relative = 1e-12);

    // 1e-6 m of eccentricity (its own Wk P-P 3e-4 m/s^2) at any phase.
    for k in 0..13 {
        let mut p = with_scenario(&Params::paper(), Some(Scenario::Combined));
        p.excitation.rail.step = 0.0;
        p.excitation.eccentric.eccentricity = 1e-6;
        p.excitation.eccentric.phase = 0.5 * k as f64;
        let m = Prepared::new(&p).unwrap().run();
        let dmax = (m.acc_wk_max_pp / m0.acc_wk_max_pp - 1.0).abs();
        let da95 = (m.acc_wk_a95_pp / m0.acc_wk_a95_pp - 1.0).abs();
        assert!(
            dmax < 1e-3 && da95 < 1e-3,
            "phase {}: max P-P {} vs {}, A95 {} vs {}",
            p.excitation.eccentric.phase,
            m.acc_wk_max_pp,
            m0.acc_wk_max_pp,
            m.acc_wk_a95_pp,
            m0.acc_wk_a95_pp
        );
    }
}

#[test]
fn wk_is_refused_above_its_step_limit_never_unweighted() {
    let mut p = with_scenario(&Params::paper(), Some(Scenario::Eccentric));
    p.sim.f_cut = ModalCut::Hz(5.0); // stable well beyond 0.01 s
    p.sim.dt = Some(0.012);
    let e = Prepared::new(&p).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    let msg = e.to_string();
    assert!(
        msg.contains("sim.dt") && msg.contains("0.012") && msg.contains("0.01"),
        "{msg}"
    );
    p.sim.dt = Some(0.01);
    let m = Prepared::new(&p).unwrap().run();
    // At the limit the weighting is applied: the 3.18 Hz P-P is scaled by |Wk| ~ 0.81.
    let ratio = m.acc_wk_max_pp / m.acc_pp;
    assert!((0.75..0.85).contains(&ratio), "Wk / unweighted = {ratio}");
}

#[test]
fn rectangular_rail_pulses_converge_at_the_auto_step() {
    for sc in [Scenario::Rail, Scenario::Combined] {
        let mut p = with_scenario(&Params::paper(), Some(sc));
        p.excitation.rail.shape = elevib::params::PulseShape::Rectangular;
        p.sim.duration = 6.0;
        let auto = Prepared::new(&p).unwrap();
        p.sim.dt = Some(auto.grid.dt / 16.0);
        let fine = Prepared::new(&p).unwrap();
        let (a, f) = (auto.run(), fine.run());
        let (r, name) = worst_rel(&a, &f);
        eprintln!(
            "{}: auto dt {:.3e}, worst {name} {r:.2e}",
            sc.name(),
            auto.grid.dt
        );
        assert!(
            r < 1e-3,
            "{}: {name} off by {r:e} at the auto dt",
            sc.name()
        );
    }
}

#[test]
fn rail_duration_is_the_ringing_after_the_pulse() {
    let p = with_scenario(&Params::paper(), Some(Scenario::Rail));
    let prep = Prepared::new(&p).unwrap();
    let m = prep.run();
    let e = &prep.reduced.excitation;
    let d = m.vib_duration_s.unwrap();
    // Independent scan of the recorded history: after the pulse, until the next joint.
    let (_, rows) = prep.run_recorded(1);
    let (t_end, t_next) = (e.rail_start + e.pulse, e.rail_start + e.period);
    let after: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.t >= t_end && r.t <= t_next)
        .map(|r| (r.t, r.cabin_acc.abs()))
        .collect();
    let peak = after.iter().fold(0.0_f64, |m, r| m.max(r.1));
    let last = after.iter().rev().find(|r| r.1 > 0.1 * peak).unwrap().0;
    eprintln!(
        "rail: pulse {:.4} s, rings {d:.4} s (scan {:.4} s)",
        e.pulse,
        last - t_end
    );
    assert!(
        (d - (last - t_end)).abs() <= prep.grid.dt,
        "{d} vs {}",
        last - t_end
    );
    assert!(d > 10.0 * e.pulse && d < e.period - e.pulse);
}

#[test]
fn dominant_frequency_of_a_braking_run_is_a_damped_mode_not_the_deceleration() {
    let p = with_scenario(&Params::paper(), Some(Scenario::Braking));
    let prep = Prepared::new(&p).unwrap();
    let f = prep.run().dominant_freq_hz.unwrap();
    // Within the half-power band of a damped mode: |f - Im(lambda) / 2 pi| <=
    // |Re(lambda)| / 2 pi (the peak of a damped mode's response moves within it with
    // the forcing's spectrum).
    let tau = 2.0 * std::f64::consts::PI;
    let mode = prep
        .reduced
        .modes
        .iter()
        .min_by(|a, b| {
            (a.lambda.im / tau - f)
                .abs()
                .total_cmp(&(b.lambda.im / tau - f).abs())
        })
        .unwrap();
    let (fd, half_band) = (mode.lambda.im / tau, mode.lambda.re.abs() / tau);
    eprintln!("braking dominant {f:.4} Hz; nearest damped mode {fd:.4} +- {half_band:.4} Hz");
    assert!(f >= elevib::metrics::signal::DOMINANT_FLOOR_HZ);
    assert!(
        (f - fd).abs() <= half_band,
        "{f} Hz vs mode {fd} +- {half_band} Hz"
    );
}

// --- rope fatigue ---------------------------------------------------------------------

/// Every output vector of a run (step k at index k - 1).
fn all_outputs(prep: &Prepared) -> Vec<Vec<f64>> {
    let mut keep = Keep {
        every: 1,
        rows: Vec::new(),
    };
    integrate::run(&prep.packed, &mut Scratch::default(), &mut keep).unwrap();
    keep.rows
}

#[test]
fn streamed_fatigue_equals_offline_rainflow_of_the_recorded_stress() {
    use elevib::metrics::fatigue::{rainflow, Cycle};
    use elevib::model::dofs::RopeSection;
    use elevib::params::Residue;
    let sort = |mut v: Vec<Cycle>| {
        v.sort_by(|a, b| {
            (a.range, a.mean, a.count)
                .partial_cmp(&(b.range, b.mean, b.count))
                .unwrap()
        });
        v
    };
    for residue in [Residue::Half, Residue::Repeat] {
        let mut p = with_scenario(&Params::paper(), Some(Scenario::Combined));
        p.sim.duration = 6.0;
        p.sim.settle = 1.0;
        p.fatigue.residue = Some(residue);
        let prep = Prepared::new(&p).unwrap();
        let (m, counted) = prep.run_counted();
        let rows = all_outputs(&prep);
        let n = prep.reduced.segments;
        // rows[0] is step first_step + 1 (the run starts steady at the window opening).
        let start = (prep.grid.window_start - prep.grid.first_step - 1) as usize;
        let mut total = 0;
        for (si, section) in RopeSection::ALL.into_iter().enumerate() {
            for seg in 0..n {
                let k = si * n + seg;
                let history: Vec<f64> = rows[start..]
                    .iter()
                    .map(|y| y[OUT_STRESS + k] + prep.reduced.static_top[k])
                    .collect();
                let offline = rainflow(&history, residue);
                let streamed: Vec<Cycle> = counted
                    .iter()
                    .filter(|c| c.section == section && c.segment == seg)
                    .map(|c| c.cycle)
                    .collect();
                total += streamed.len();
                match residue {
                    Residue::Half => assert_eq!(streamed, offline, "{section:?} {seg}"),
                    Residue::Repeat => {
                        assert_eq!(sort(streamed), sort(offline), "{section:?} {seg}")
                    }
                }
            }
        }
        assert!(total > 100, "{total} cycles");
        // The per-section damage is the worst segment's sum of the cycles' damages.
        let f = m.fatigue.unwrap();
        for s in &f.fatigue_sections {
            let sum: f64 = counted
                .iter()
                .filter(|c| c.section == s.section && c.segment == s.worst_segment)
                .map(|c| c.damage.unwrap())
                .sum();
            assert_relative_eq!(s.damage.unwrap(), sum, max_relative = 1e-12);
        }
    }
}

#[test]
fn steady_eccentric_damage_matches_the_frequency_domain_stress_amplitude() {
    // After 150 s the start-up transient has decayed (slowest mode: 5.5 s): each segment's
    // stress is static + A_k cos(...), so a window of 32 whole periods holds 32 cycles of
    // range 2 A_k at mean static_top_k, A_k from the frequency-domain solution.
    use elevib::params::{MeanCorrection, Residue};
    let mut p = with_scenario(&Params::paper(), Some(Scenario::Eccentric));
    let omega = p.run.speed / p.sheave.radius;
    let period = 2.0 * std::f64::consts::PI / omega;
    p.sim.settle = 150.0;
    p.sim.duration = 150.0 + 32.0 * period;
    p.fatigue.residue = Some(Residue::Repeat);
    p.fatigue.mean_correction = MeanCorrection::Goodman;
    let prep = Prepared::new(&p).unwrap();
    let m = prep.run();
    let f = m.fatigue.clone().unwrap();

    let model = Model::new(&p).unwrap();
    let (_, x) = exact::eccentric_steady(&p, &model);
    let rows = physical_output_rows(&model);
    let (m_exp, s_ref, n_ref) = (
        p.fatigue.sn_exponent,
        p.fatigue.reference_range,
        p.fatigue.reference_cycles,
    );
    let n = p.hoistway.segments as usize;
    for (si, s) in f.fatigue_sections.iter().enumerate() {
        let strength = if s.section.is_hoist() {
            p.hoist_rope.breaking_strength
        } else {
            p.comp_rope.breaking_strength
        };
        let want = (0..n)
            .map(|seg| {
                let k = si * n + seg;
                let a: C64 = rows[OUT_STRESS + k]
                    .iter()
                    .zip(x.iter())
                    .map(|(r, xi)| *xi * *r)
                    .sum();
                let s_eq = 2.0 * a.norm() / (1.0 - prep.reduced.static_top[k] / strength);
                32.0 * (s_eq / s_ref).powf(m_exp) / n_ref
            })
            .fold(0.0, f64::max);
        let got = s.damage.unwrap();
        eprintln!(
            "{:?}: damage {got:.6e}, frequency domain {want:.6e}",
            s.section
        );
        assert_relative_eq!(got, want, max_relative = 1e-4);
        assert_relative_eq!(s.cycles, 32.0, max_relative = 1e-9);
    }
    // Steady: the rate is the damage per period over the period.
    let d = f.fatigue_damage.unwrap();
    // The window (settle, duration] holds steps - window_start + 1 samples of dt each.
    let window = (prep.grid.steps - prep.grid.window_start + 1) as f64 * prep.grid.dt;
    assert_relative_eq!(
        f.fatigue_damage_rate.unwrap(),
        d / window,
        max_relative = 1e-12
    );
    assert_relative_eq!(
        f.fatigue_damage_rate.unwrap() * 32.0 * period,
        d,
        max_relative = 1e-3
    );
    assert_relative_eq!(
        f.fatigue_life_hours.unwrap() * 3600.0 * d,
        window,
        max_relative = 1e-9
    );
}

#[test]
fn travel_counts_static_plus_dynamic_stress() {
    // The travel scenario integrates dynamic stress only; the fatigue counter adds each
    // band's static stress. Goodman against the hoist ropes' ~260-350 MPa static mean
    // raises the damage by (1 / (1 - mean / 1770))^4 > 1.8; with the static part missing
    // (mean ~ 0) it would not change.
    use elevib::params::MeanCorrection;
    let run = |mc: MeanCorrection| {
        let mut p = with_scenario(&Params::paper(), Some(Scenario::Travel));
        p.fatigue.mean_correction = mc;
        let r = elevib::travel::simulate_travel_with(&p, &Default::default()).unwrap();
        r.metrics.fatigue.clone().unwrap()
    };
    let (plain, goodman) = (run(MeanCorrection::None), run(MeanCorrection::Goodman));
    let ratio =
        goodman.fatigue_sections[0].damage.unwrap() / plain.fatigue_sections[0].damage.unwrap();
    eprintln!("travel hoist_car damage: Goodman / plain = {ratio}");
    assert!(ratio > 1.8 && ratio < 2.5, "{ratio}");
    // A trip is an event, not a steady run.
    assert!(plain.fatigue_damage.unwrap() > 0.0 && plain.fatigue_damage_rate.is_none());
}

// --- Issue 11: the chunked FMA kernel -------------------------------------------------

/// Largest output difference relative to that output's peak over the run.
fn worst_output_rel(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    let mut worst = 0.0_f64;
    for k in 0..b[0].len() {
        let peak = b.iter().map(|y| y[k].abs()).fold(0.0, f64::max);
        let diff = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x[k] - y[k]).abs())
            .fold(0.0, f64::max);
        if peak > 0.0 {
            worst = worst.max(diff / peak);
        }
    }
    worst
}

/// Forwards to an accumulator but asks for every output at every step.
struct AllOutputs(elevib::metrics::Accumulator);

impl Observer for AllOutputs {
    fn begin(&mut self, first: u64, steady: Option<integrate::SteadyOutputs<'_>>) {
        self.0.begin(first, steady);
    }
    fn jump(&mut self, step: u64, after: f64, dy: &[f64]) {
        Observer::jump(&mut self.0, step, after, dy);
    }
    fn observe(&mut self, step: u64, t: f64, y: &[f64], u: &[f64; INPUTS]) {
        Observer::observe(&mut self.0, step, t, y, u);
    }
}

/// Each fused kernel (AVX2 + FMA, and AVX-512 where the CPU has it) against the portable
/// one. Outputs within 1e-12 of their peaks (measured: 1.3e-14; the difference grows
/// with the run's length, 1.7e-12 after 715 000 steps at n = 5 at the bottom of the
/// hoistway). Metrics within 1e-10 (measured 1e-11): the Wk P-P picks half-cycles of the
/// weighted signal, which moves round-off by more than the outputs' own difference.
#[test]
fn fused_and_portable_kernels_agree_on_a_batch() {
    use elevib::integrate::Kernel;
    let fused: Vec<Kernel> = [Kernel::Fma, Kernel::Avx512]
        .into_iter()
        .filter(|k| k.available())
        .collect();
    if fused.is_empty() {
        eprintln!("no AVX2 + FMA on this CPU: only the portable kernel exists");
        return;
    }
    let batch = kernel_batch();
    let real = batch
        .iter()
        .map(|p| {
            p.reduced
                .modes
                .iter()
                .filter(|m| m.lambda.im == 0.0)
                .count()
        })
        .sum::<usize>();
    assert!(real > 0, "the batch must contain real eigenvalues");
    for kernel in fused {
        let (mut worst_y, mut worst_m) = (0.0_f64, (0.0_f64, ""));
        for (i, p) in batch.iter().enumerate() {
            let mut ys = Vec::new();
            for k in [Kernel::Portable, kernel] {
                let mut keep = Keep {
                    every: 1,
                    rows: vec![],
                };
                integrate::run_kernel(k, &p.packed, &mut Scratch::default(), &mut keep).unwrap();
                ys.push(keep.rows);
            }
            assert_eq!(ys[0].len(), ys[1].len());
            worst_y = worst_y.max(worst_output_rel(&ys[1], &ys[0]));
            let m: Vec<Metrics> = [Kernel::Portable, kernel]
                .map(|k| p.run_on(k, &mut p.accumulator(), &mut Scratch::default()))
                .into();
            let w = worst_rel(&m[1], &m[0]);
            assert!(
                w.0 <= 1e-10,
                "{kernel:?}, variant {i}: metric {} differs by {:e}",
                w.1,
                w.0
            );
            if w.0 > worst_m.0 {
                worst_m = w;
            }
        }
        eprintln!(
            "{kernel:?} vs portable: outputs {worst_y:e} of their peaks, metrics {worst_m:?}"
        );
        assert!(
            worst_y <= 1e-12,
            "{kernel:?}: outputs differ by {worst_y:e} of their peaks"
        );
        // The two paths are not the same arithmetic (else the test would prove nothing).
        assert!(
            worst_y > 0.0,
            "{kernel:?} and portable gave bit-identical outputs"
        );
    }
}

/// Skipping the outputs the accumulator does not read (the stresses before the window, the
/// frame acceleration throughout) and its chunk-wise pass over the rest change no metric:
/// bit-identical to a run that computes every output at every step and hands them over
/// step by step, on either kernel.
#[test]
fn skipping_outputs_the_metrics_do_not_read_changes_no_metric() {
    use elevib::integrate::Kernel;
    let kernels = [Kernel::Portable, Kernel::Fma, Kernel::Avx512];
    for p in kernel_batch() {
        for &kernel in kernels.iter().filter(|k| k.available()) {
            let skipped = p.run_on(kernel, &mut p.accumulator(), &mut Scratch::default());
            let mut all = AllOutputs(p.accumulator());
            integrate::run_kernel(kernel, &p.packed, &mut Scratch::default(), &mut all).unwrap();
            let all = all
                .0
                .finish(&p.reduced.static_top, &p.reduced.static_bottom);
            assert_eq!(
                format!("{:?}", skipped.values()),
                format!("{:?}", all.values()),
                "{kernel:?} {:?}",
                p.params.excitation
            );
        }
    }
}
