//! Complex modes against computations that share nothing with the modal route: the dense
//! nonsymmetric eigenproblem of the physical first-order system x' = A x, the quadratic
//! pencil lambda^2 M + lambda C + K in physical coordinates, and the physical frequency
//! response by a dense complex solve. At n = 1, 5, 20, 40 segments, each with real
//! (overdamped) eigenvalues present: the car near an end of travel, or heavy rope damping.

#![allow(clippy::needless_range_loop)] // index loops mirror the formulas

use crate::common::exact;
use elevib::excitation::{input_vectors, INPUTS};
use elevib::modal::{self, Solver};
use elevib::model::dofs::Dof;
use elevib::model::Model;
use elevib::params::ModalCut;
use elevib::reduced::complex_modes::C64;
use elevib::reduced::layout::OUT_STRESS;
use elevib::reduced::{physical_output_rows, physical_state_space, Reduced};
use elevib::Params;
use nalgebra::DMatrix;

/// (label, parameters): every segment count with the car 0.5 m from either end of travel
/// (very short ropes: stiff, overdamped segments) and with 50x the assumed rope damping at
/// mid travel (nearly every rope mode overdamped).
fn cases() -> Vec<(String, Params)> {
    let mut out = Vec::new();
    for n in [1, 5, 20, 40] {
        for (what, z, beta) in [
            ("near the bottom", 0.5, 0.004),
            ("near the top", 99.5, 0.004),
            ("beta 0.2", 50.0, 0.2),
        ] {
            let mut p = Params::paper();
            p.hoistway.segments = n;
            p.hoistway.position = z;
            p.hoist_rope.damping_beta = beta;
            p.comp_rope.damping_beta = beta;
            p.car.load = 0.3;
            // The complete modal model: every slot, none kept quasi-statically.
            p.sim.f_cut = ModalCut::Off;
            out.push((format!("n {n}, {what}"), p));
        }
    }
    out
}

/// Eigenvalues of the physical first-order system, scaled by the similarity
/// diag(I, s I) (s^2 = max |M^-1 K|) so both off-diagonal blocks have one scale; the two
/// of the rigid mode (a double zero) removed.
fn physical_eigenvalues(model: &Model) -> Vec<C64> {
    let (a, _) = physical_state_space(model).unwrap();
    let n = model.n();
    let s = a.view((n, 0), (n, n)).amax().sqrt();
    let mut scaled = a.clone();
    for i in 0..n {
        for j in 0..n {
            scaled[(i, n + j)] *= s;
            scaled[(n + i, j)] /= s;
        }
    }
    let mut all: Vec<C64> = scaled.complex_eigenvalues().iter().copied().collect();
    all.sort_by(|x, y| x.norm().total_cmp(&y.norm()));
    let rigid: Vec<C64> = all.drain(..2).collect();
    let slowest = all[0].norm();
    assert!(
        rigid.iter().all(|l| l.norm() < 1e-3 * slowest),
        "rigid pair {rigid:?} vs slowest elastic {slowest}"
    );
    all
}

/// Largest distance from each modal eigenvalue (and its conjugate) to its own physical
/// eigenvalue, relative to max(|lambda|, 1), greedy nearest matching.
fn worst_eigenvalue_mismatch(red: &Reduced, phys: &[C64]) -> f64 {
    let mut ours: Vec<C64> = Vec::new();
    for m in &red.modes {
        ours.push(m.lambda);
        if m.weight == 2.0 {
            ours.push(m.lambda.conj());
        }
    }
    assert_eq!(ours.len(), phys.len(), "eigenvalue count");
    let mut used = vec![false; phys.len()];
    let mut worst = 0.0_f64;
    for l in &ours {
        let (k, d) = phys
            .iter()
            .enumerate()
            .filter(|(k, _)| !used[*k])
            .map(|(k, p)| (k, (p - l).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        used[k] = true;
        worst = worst.max(d / l.norm().max(1.0));
    }
    worst
}

#[test]
fn complex_modes_match_the_physical_eigenproblem_with_real_eigenvalues_present() {
    for (label, p) in cases() {
        let model = Model::new(&p).unwrap();
        let red = Reduced::from_model(&model).unwrap_or_else(|e| panic!("{label}: {e}"));
        let modes = modal::solve(&model, Solver::Nalgebra).unwrap();
        let states = 2 * (model.n() - 1);

        // Slots: real eigenvalues are exact real slots of weight 1 with real vectors.
        let real = red.modes.iter().filter(|m| m.lambda.im == 0.0).count();
        assert!(real > 0, "{label}: the case must have real eigenvalues");
        for (j, m) in red.modes.iter().enumerate() {
            if m.lambda.im == 0.0 {
                assert_eq!(m.weight, 1.0, "{label}");
                assert!(
                    m.v.iter().all(|z| z.im == 0.0),
                    "{label}: real mode, complex v"
                );
                // So the integrator may treat the slot as real: real inputs and outputs.
                assert!(
                    red.b[j].iter().chain(&red.cz[j]).all(|z| z.im == 0.0),
                    "{label}: real mode with complex b or cz"
                );
            } else {
                assert!(m.lambda.im > 0.0 && m.weight == 2.0, "{label}");
            }
        }
        let count: f64 = red.modes.iter().map(|m| m.weight).sum();
        assert_eq!(count as usize, states, "{label}");

        // Eigenvalue sets.
        let phys = physical_eigenvalues(&model);
        let mismatch = worst_eigenvalue_mismatch(&red, &phys);

        // Residual on the physical quadratic pencil, x = Phi v.
        let (mn, cn, kn) = (model.m.amax(), model.c.amax(), model.k.amax());
        let to_c = |a: &DMatrix<f64>| a.map(|x| C64::new(x, 0.0));
        let (mc, cc, kc) = (to_c(&model.m), to_c(&model.c), to_c(&model.k));
        let phi = to_c(&modes.shapes);
        let mut worst_residual = 0.0_f64;
        for m in &red.modes {
            let x = &phi * &m.v;
            let l = m.lambda;
            let r = &mc * &x * (l * l) + &cc * &x * l + &kc * &x;
            let scale = (l.norm_sqr() * mn + l.norm() * cn + kn) * x.camax();
            worst_residual = worst_residual.max(r.camax() / scale);
        }
        eprintln!(
            "{label}: {} slots ({real} real), eigenvalue mismatch {mismatch:.1e}, \
             pencil residual {worst_residual:.1e}",
            red.slots()
        );
        assert!(
            mismatch < 1e-8,
            "{label}: eigenvalues differ by {mismatch:e}"
        );
        assert!(
            worst_residual < 1e-9,
            "{label}: pencil residual {worst_residual:e}"
        );
    }
}

#[test]
fn reduced_model_reproduces_the_physical_frequency_response_with_real_eigenvalues() {
    // The assumed rope damping: the cases with the car near an end of travel.
    for (label, p) in cases().into_iter().filter(|(l, _)| l.contains("near")) {
        let model = Model::new(&p).unwrap();
        let red = Reduced::from_model(&model).unwrap();
        let rows = physical_output_rows(&model);
        let forces = input_vectors(&model);
        let cab = model.index(Dof::CarCabin);
        let frame = model.index(Dof::CarFrame);
        // Below the first mode, among the rope modes, far above most of them.
        let omegas = [3.0, 60.0, 2000.0];
        // (physical, modal) H[w][input][output].
        let mut phys = vec![vec![Vec::new(); INPUTS]; omegas.len()];
        let mut modal = phys.clone();
        for (wi, &omega) in omegas.iter().enumerate() {
            let i_w = C64::new(0.0, omega);
            let lu = exact::dynamic_stiffness(&model, omega).lu();
            for i in 0..INPUTS {
                let x = lu.solve(&forces[i].map(|v| C64::new(v, 0.0))).unwrap();
                // Accelerations -w^2 x, stresses r . x.
                let mut h = vec![x[cab] * (-omega * omega), x[frame] * (-omega * omega)];
                h.extend(
                    rows.iter()
                        .skip(OUT_STRESS)
                        .map(|r| r.iter().zip(x.iter()).map(|(a, b)| b * *a).sum::<C64>()),
                );
                // y = d u + Re(sum cz z). Under u = cos(w t) a slot settles to
                // z = b/2 (e^{iwt} / (iw - lambda) + e^{-iwt} / (-iw - lambda)), so the
                // e^{iwt} coefficient of 2 y is d + sum (cz zp + conj(cz zm)) / 2.
                let y: Vec<C64> = (0..h.len())
                    .map(|k| {
                        let mut y = C64::new(red.d[i][k], 0.0);
                        for (j, m) in red.modes.iter().enumerate() {
                            let zp = red.b[j][i] / (i_w - m.lambda);
                            let zm = red.b[j][i] / (-i_w - m.lambda);
                            y += (red.cz[j][k] * zp + (red.cz[j][k] * zm).conj()) * 0.5;
                        }
                        y
                    })
                    .collect();
                phys[wi][i] = h;
                modal[wi][i] = y;
            }
        }
        // Error per input and output group (accelerations, stresses) relative to the
        // group's largest response over the band (at 2000 rad/s the cabin barely moves:
        // its response there is the rigid mode's feedthrough cancelled by the elastic
        // modes, so only the band's scale is meaningful).
        let group = |k: usize| k >= OUT_STRESS;
        let mut worst = 0.0_f64;
        for i in 0..INPUTS {
            for g in [false, true] {
                let scale = phys
                    .iter()
                    .flat_map(|hw| hw[i].iter().enumerate())
                    .filter(|(k, _)| group(*k) == g)
                    .map(|(_, v)| v.norm())
                    .fold(0.0, f64::max);
                for wi in 0..omegas.len() {
                    for k in (0..phys[wi][i].len()).filter(|&k| group(k) == g) {
                        let e = (modal[wi][i][k] - phys[wi][i][k]).norm() / scale;
                        worst = worst.max(e);
                    }
                }
            }
        }
        eprintln!("{label}: worst error {worst:.1e} of the band's peak response");
        assert!(worst < 1e-8, "{label}: {worst:e}");
    }
}
