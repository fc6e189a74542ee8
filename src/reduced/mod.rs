//! The reduced state-space model of one variant:
//! mass-normalised elastic modes (all, or those below `sim.f_cut`), the rigid loop mode
//! kept apart as exact feedthrough, damping projected (C_r = Phi^T C Phi, full), then
//! diagonalised into complex modes so one RK4 step is O(modes) per state and
//! O(modes x outputs) for the outputs. Dropped modes keep their static contribution
//! (mode-acceleration / static correction). [`Reduced::pack`] writes the shared layout.

pub mod complex_modes;
pub mod layout;
pub mod schur;

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, ModelError, SimError};
use crate::excitation::{input_vectors, Excitation, INPUTS};
use crate::modal::{self, Modes, Solver};
use crate::model::dofs::RopeSection;
use crate::model::Model;
use complex_modes::{complex_modes, ComplexMode, C64};
use layout::{h, Layout, Weight, LAYOUT_VERSION, OUT_CABIN, OUT_FRAME, OUT_STRESS};

/// The continuous-time reduced model (independent of dt).
#[derive(Debug, Clone)]
pub struct Reduced {
    /// Complex modes (one per conjugate pair or real eigenvalue).
    pub modes: Vec<ComplexMode>,
    /// `b[j][i]` = v_j^T Phi_e^T f_i / a_j.
    pub b: Vec<[C64; INPUTS]>,
    /// `cz[j][k]`: output k = Re(sum_j `cz[j][k]` z_j) + feedthrough.
    pub cz: Vec<Vec<C64>>,
    /// `d[i][k]`: feedthrough of input i to output k (rigid mode, direct force, static
    /// correction of dropped modes).
    pub d: [Vec<f64>; INPUTS],
    /// Static stress per stress output (upper end, lower end of its segment), Pa.
    pub static_top: Vec<f64>,
    pub static_bottom: Vec<f64>,
    pub segments: usize,
    pub excitation: Excitation,
    pub breaking_strength: f64,
    /// Rigid-mode modal mass m_eq, kg.
    pub rigid_mass: f64,
    /// Elastic modes kept dynamically / kept statically.
    pub retained: usize,
    pub dropped: usize,
    /// Largest RK4-stable step over the retained eigenvalues, s.
    pub max_stable_dt: f64,
}

/// Upper bound of [`rk4_stable_radius`] (the end of its scan).
const RK4_RADIUS_BOUND: f64 = 3.2;
/// Lower bound of [`rk4_stable_radius`] over directions with Re <= 0 (the minimum is
/// 2.6156 near arg = 0.682 pi; a unit test scans the half-plane).
const RK4_RADIUS_LEFT_MIN: f64 = 2.6;

/// Largest s >= 0 with |P(s e^{i theta})| <= 1, P the RK4 stability polynomial.
fn rk4_stable_radius(dir: C64) -> f64 {
    // |P|^2 against (1 + 1e-12)^2: the same test as |P| > 1 + 1e-12 without a hypot.
    let limit = (1.0 + 1e-12_f64).powi(2);
    let one = C64::new(1.0, 0.0);
    let p = |s: f64| {
        let x = dir * s;
        // Horner form of 1 + x + x^2/2 + x^3/6 + x^4/24.
        (one + x * (one + x * (one + x * (one + x * 0.25) * (1.0 / 3.0)) * 0.5)).norm_sqr()
    };
    // The boundary lies in (0, 3] along every ray (the region is star-shaped about 0):
    // a coarse scan brackets it, bisection refines it.
    let mut lo = 0.0;
    let mut hi = RK4_RADIUS_BOUND;
    let mut s = 0.0;
    while s < RK4_RADIUS_BOUND {
        s += 0.05;
        if p(s) > limit {
            hi = s;
            break;
        }
        lo = s;
    }
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if p(mid) > limit {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    lo
}

/// One output row in physical coordinates as at most two taps (DOF index, coefficient):
/// cabin, frame, then E / (L/n) (x_a - x_b) per segment. A second tap of coefficient 0
/// pads the single-DOF rows.
type Taps = [(usize, f64); 2];

fn output_taps(model: &Model) -> Vec<Taps> {
    use crate::model::dofs::Dof;
    let (cab, frame) = (model.index(Dof::CarCabin), model.index(Dof::CarFrame));
    let mut rows = vec![[(cab, 1.0), (cab, 0.0)], [(frame, 1.0), (frame, 0.0)]];
    for s in RopeSection::ALL {
        let rope = model.rope(s);
        let nodes = model.dofs.rope_nodes(s);
        let factor = rope.modulus / rope.segment_length();
        for w in nodes.windows(2) {
            rows.push([(w[0], factor), (w[1], -factor)]);
        }
    }
    rows
}

/// `taps` applied to a vector in physical coordinates.
fn tap_dot(taps: &Taps, x: &[f64]) -> f64 {
    taps.iter().map(|&(i, c)| c * x[i]).sum()
}

/// Output rows (physical coordinates), dense.
fn output_rows(model: &Model) -> Vec<DVector<f64>> {
    let n = model.n();
    output_taps(model)
        .iter()
        .map(|taps| {
            let mut v = DVector::zeros(n);
            for &(i, c) in taps {
                v[i] += c;
            }
            v
        })
        .collect()
}

/// C Phi for a sparse (banded) C stored dense: only its nonzeros are multiplied.
fn sparse_times(c: &DMatrix<f64>, phi: &DMatrix<f64>) -> DMatrix<f64> {
    let (n, m) = (c.nrows(), phi.ncols());
    let mut out = DMatrix::zeros(n, m);
    for j in 0..c.ncols() {
        for i in 0..n {
            let cij = c[(i, j)];
            if cij != 0.0 {
                for k in 0..m {
                    out[(i, k)] += cij * phi[(j, k)];
                }
            }
        }
    }
    out
}

/// The retained part of the undamped modes (all, or those up to `sim.f_cut`) and the
/// damping projected on it: the input of [`complex_modes`].
#[derive(Debug, Clone)]
pub struct ModalDamping {
    /// Elastic modes kept dynamically, and those kept statically (indices into `Modes`).
    pub keep: Vec<usize>,
    pub drop: Vec<usize>,
    /// Their shapes (columns) and w^2.
    pub phi: DMatrix<f64>,
    pub omega2: Vec<f64>,
    /// C_r = Phi^T C Phi, symmetrised.
    pub cr: DMatrix<f64>,
}

impl ModalDamping {
    pub fn new(model: &Model, modes: &Modes) -> ModalDamping {
        let f_cut = model.params.sim.f_cut;
        let kept: Vec<bool> = modes
            .frequencies_hz()
            .iter()
            .map(|&f| f_cut.is_none_or(|fc| f <= fc))
            .collect();
        let keep: Vec<usize> = (0..modes.count()).filter(|&j| kept[j]).collect();
        let drop: Vec<usize> = (0..modes.count()).filter(|&j| !kept[j]).collect();
        let phi = modes.shapes.select_columns(&keep);
        let omega2: Vec<f64> = keep.iter().map(|&j| modes.omega2[j]).collect();
        let cr = phi.transpose() * sparse_times(&model.c, &phi);
        let cr = (&cr + cr.transpose()) * 0.5;
        ModalDamping {
            keep,
            drop,
            phi,
            omega2,
            cr,
        }
    }
}

impl Reduced {
    /// Builds the reduced model of `model` from its undamped modes.
    ///
    /// Every product over modes is one matrix product on the (re, im) parts of the
    /// eigenvector matrix V (N x slots), and the output rows are used in their sparse form,
    /// so the cost is the complex-mode step's O(N^3) plus O(outputs N slots).
    pub fn new(model: &Model, modes: &Modes) -> Result<Reduced, ModelError> {
        let damping = ModalDamping::new(model, modes);
        let cmodes = complex_modes(&damping.omega2, &damping.cr)?;
        Reduced::assemble(model, modes, damping, cmodes)
    }

    /// The rest of [`Reduced::new`], from the complex modes of `damping` (apart so that
    /// `elevib bench` can time the phases).
    pub fn assemble(
        model: &Model,
        modes: &Modes,
        damping: ModalDamping,
        cmodes: Vec<ComplexMode>,
    ) -> Result<Reduced, ModelError> {
        let p = &model.params;
        let ModalDamping {
            keep, drop, phi, ..
        } = damping;
        let nm = keep.len();
        let slots = cmodes.len();

        let forces = input_vectors(model);
        let g: Vec<DVector<f64>> = forces.iter().map(|f| phi.tr_mul(f)).collect();
        let rigid_force: Vec<f64> = forces.iter().map(|f| modes.rigid.dot(f)).collect();
        let taps = output_taps(model);
        let outputs = taps.len();
        // Output rows in modal coordinates, c_k = Phi^T r_k (outputs x N).
        let mut cm = DMatrix::<f64>::zeros(outputs, nm);
        for (k, row) in taps.iter().enumerate() {
            for &(i, c) in row {
                if c != 0.0 {
                    for j in 0..nm {
                        cm[(k, j)] += c * phi[(i, j)];
                    }
                }
            }
        }

        // Eigenvector matrix V = Vre + i Vim, one column per slot.
        let mut vre = DMatrix::<f64>::zeros(nm, slots);
        let mut vim = DMatrix::<f64>::zeros(nm, slots);
        for (j, m) in cmodes.iter().enumerate() {
            for (i, z) in m.v.iter().enumerate() {
                vre[(i, j)] = z.re;
                vim[(i, j)] = z.im;
            }
        }
        let (ore, oim) = (&cm * &vre, &cm * &vim);
        let mut b = Vec::with_capacity(slots);
        let mut cz = Vec::with_capacity(slots);
        for (j, m) in cmodes.iter().enumerate() {
            let mut bj = [C64::new(0.0, 0.0); INPUTS];
            for i in 0..INPUTS {
                let vg = C64::new(vre.column(j).dot(&g[i]), vim.column(j).dot(&g[i]));
                bj[i] = vg / m.a;
            }
            b.push(bj);
            let row: Vec<C64> = (0..outputs)
                .map(|k| {
                    let cv = C64::new(ore[(k, j)], oim[(k, j)]) * m.weight;
                    if k == OUT_CABIN || k == OUT_FRAME {
                        cv * m.lambda * m.lambda
                    } else {
                        cv
                    }
                })
                .collect();
            cz.push(row);
        }

        check_complete(&cmodes, &b, (&vre, &vim), &g)?;
        let d = feedthrough(modes, &drop, (&forces, &g, &rigid_force), &taps, &cm);
        let (static_top, static_bottom) = static_stresses(model, outputs);
        let max_stable_dt = max_stable_dt(&cmodes);
        Ok(Reduced {
            modes: cmodes,
            b,
            cz,
            d,
            static_top,
            static_bottom,
            segments: p.hoistway.segments as usize,
            excitation: Excitation::new(p),
            breaking_strength: p.hoist_rope.breaking_strength,
            rigid_mass: modes.rigid_mass,
            retained: keep.len(),
            dropped: drop.len(),
            max_stable_dt,
        })
    }

    /// Model -> modes -> reduced model. The time-domain path uses nalgebra's symmetric
    /// eigensolver: it agrees with the threshold Jacobi to 1e-9 (tests/model.rs) and is
    /// about 4x faster on the small matrices a sweep builds by the thousand.
    pub fn from_model(model: &Model) -> Result<Reduced, ModelError> {
        let modes = modal::solve(model, Solver::Nalgebra)?;
        Reduced::new(model, &modes)
    }

    pub fn slots(&self) -> usize {
        self.modes.len()
    }

    pub fn outputs(&self) -> usize {
        self.cz
            .first()
            .map_or(OUT_STRESS + 4 * self.segments, |r| r.len())
    }

    pub fn layout(&self) -> Layout {
        Layout::new(self.slots(), self.outputs())
    }

    /// Fastest retained eigenvalue magnitude, 1/s.
    pub fn fastest_rate(&self) -> f64 {
        self.modes.iter().fold(0.0, |m, c| m.max(c.lambda.norm()))
    }
}

/// Completeness: the modal expansion of every input direction must reproduce
/// A^-1 [g; 0] = [0; g]; this is what makes the modal model exact for the inputs.
fn check_complete(
    cmodes: &[ComplexMode],
    b: &[[C64; INPUTS]],
    (vre, vim): (&DMatrix<f64>, &DMatrix<f64>),
    g: &[DVector<f64>],
) -> Result<(), ModelError> {
    let nm = vre.nrows();
    for i in 0..INPUTS {
        let gn = g[i].norm();
        if gn == 0.0 {
            continue;
        }
        let mut upper = DVector::<f64>::zeros(nm);
        let mut lower = DVector::<f64>::zeros(nm);
        for (j, (m, bj)) in cmodes.iter().zip(b).enumerate() {
            // Re(v (w b)) and Re(v (w lambda b)), column by column.
            let u = bj[i] * m.weight;
            let l = u * m.lambda;
            upper.axpy(u.re, &vre.column(j), 1.0);
            upper.axpy(-u.im, &vim.column(j), 1.0);
            lower.axpy(l.re, &vre.column(j), 1.0);
            lower.axpy(-l.im, &vim.column(j), 1.0);
        }
        let err = upper.norm().max((lower - &g[i]).norm()) / gn;
        if err.is_nan() || err >= 1e-7 {
            return Err(ModelError::ComplexModes {
                reason: format!(
                    "modal expansion of input {i} is incomplete (relative residual {err:.2e})"
                ),
            });
        }
    }

    Ok(())
}

/// The feedthrough of each input to each output: the direct force term of q'' and the
/// rigid mode's exact acceleration for the accelerations, and the static correction of
/// the dropped modes for the stresses.
fn feedthrough(
    modes: &Modes,
    drop: &[usize],
    (forces, g, rigid_force): (&[DVector<f64>], &[DVector<f64>], &[f64]),
    taps: &[[(usize, f64); 2]],
    cm: &DMatrix<f64>,
) -> [Vec<f64>; INPUTS] {
    let outputs = taps.len();
    let rigid = modes.rigid.as_slice();
    let mut d: [Vec<f64>; INPUTS] = std::array::from_fn(|_| vec![0.0; outputs]);
    for i in 0..INPUTS {
        for k in [OUT_CABIN, OUT_FRAME] {
            // Direct force term of q'' plus the rigid mode's exact acceleration.
            d[i][k] = cm.row(k).transpose().dot(&g[i]) + tap_dot(&taps[k], rigid) * rigid_force[i];
        }
    }
    // Static correction: dropped modes respond quasi-statically, x = phi phi^T f / w^2.
    for &j in drop {
        let col = modes.shapes.column(j);
        let col = col.as_slice();
        for i in 0..INPUTS {
            let modal_force = forces[i]
                .as_slice()
                .iter()
                .zip(col)
                .map(|(f, c)| f * c)
                .sum::<f64>()
                / modes.omega2[j];
            for (k, row) in taps.iter().enumerate().skip(OUT_STRESS) {
                d[i][k] += tap_dot(row, col) * modal_force;
            }
        }
    }

    d
}

/// The static stress of each segment at its upper and lower end, Pa, in output order.
fn static_stresses(model: &Model, outputs: usize) -> (Vec<f64>, Vec<f64>) {
    let mut static_top = Vec::with_capacity(outputs - OUT_STRESS);
    let mut static_bottom = Vec::with_capacity(outputs - OUT_STRESS);
    for s in RopeSection::ALL {
        for (top, bottom) in model.static_stress(s).segments {
            static_top.push(top);
            static_bottom.push(bottom);
        }
    }
    (static_top, static_bottom)
}

/// The largest RK4-stable step over the modes.
fn max_stable_dt(cmodes: &[ComplexMode]) -> f64 {
    // Along a ray into the closed left half-plane the radius is at least
    // RK4_RADIUS_LEFT_MIN, so such a mode with RK4_RADIUS_LEFT_MIN / |lambda| above the
    // smallest step found so far cannot lower it: fastest modes first, those skipped
    // (the minimum is unchanged).
    let mut max_stable_dt = f64::INFINITY;
    for m in cmodes.iter().rev() {
        let ln = m.lambda.norm();
        if m.lambda.re <= 0.0 && RK4_RADIUS_LEFT_MIN / ln >= max_stable_dt {
            continue;
        }
        max_stable_dt = max_stable_dt.min(rk4_stable_radius(m.lambda / ln) / ln);
    }
    max_stable_dt
}

/// Step choice for one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeGrid {
    pub dt: f64,
    pub steps: u64,
    /// First step (1-based) whose state lies inside the analysis window t > settle.
    pub window_start: u64,
    /// The state at t = first_step dt is the initial state; steps 1..=first_step are
    /// not integrated (0 from rest; window_start - 1 from the steady state, exact because
    /// no transient input acts before the window opens).
    pub first_step: u64,
    /// Start from the periodic steady state of the eccentric input (else from rest).
    pub steady: bool,
}

impl TimeGrid {
    /// Steps integrated: `steps - first_step` (the `steps` metric).
    pub fn integrated(&self) -> u64 {
        self.steps - self.first_step
    }
}

/// Whole steps of length dt in [0, t], a multiple of dt within rounding counted as whole.
fn whole_steps(t: f64, dt: f64) -> u64 {
    let x = t / dt;
    let n = x.round();
    if (x - n).abs() <= 1e-9 * n.max(1.0) {
        n as u64
    } else {
        x.floor() as u64
    }
}

/// Most steps one run may take (a 10 s run at 1 us).
pub const MAX_STEPS: u64 = 10_000_000;
/// Upper bound on the auto step: keeps peaks of 10 Hz content sampled to < 0.05 %.
pub const AUTO_DT_CAP: f64 = 1e-3;
/// Fraction of the stability limit the auto step never exceeds.
pub const AUTO_DT_STABILITY_FRACTION: f64 = 0.5;
/// Largest |dt lambda| over the retained modes for the auto step: keeps the RK4 error of
/// the fastest (rope) modes below ~1e-4 of the stress peak (tests/response.rs measures it).
pub const AUTO_DT_ACCURACY: f64 = 0.2;

impl TimeGrid {
    /// `sim.dt` as given (checked against RK4 stability) or auto. Whether the metrics can
    /// weight a signal sampled at the step is checked where they are attached
    /// (`simulate::Prepared`).
    pub fn choose(reduced: &Reduced, sim: &crate::params::Sim) -> Result<TimeGrid, Error> {
        let exc = &reduced.excitation;
        let dt = match sim.dt {
            Some(dt) => {
                if dt > reduced.max_stable_dt {
                    return Err(SimError::UnstableDt {
                        dt,
                        max_stable: reduced.max_stable_dt,
                    }
                    .into());
                }
                dt
            }
            None => {
                let mut dt = AUTO_DT_CAP
                    .min(AUTO_DT_STABILITY_FRACTION * reduced.max_stable_dt)
                    .min(AUTO_DT_ACCURACY / reduced.fastest_rate().max(1e-300));
                if exc.eccentric {
                    // >= 100 steps per eccentric period.
                    dt = dt.min(2.0 * std::f64::consts::PI / exc.omega / 100.0);
                }
                if exc.rail {
                    // >= 20 steps per joint pulse.
                    dt = dt.min(exc.pulse / 20.0);
                }
                if exc.braking {
                    dt = dt.min(exc.rise / 50.0);
                }
                // Land exactly on the duration.
                let steps = (sim.duration / dt).ceil();
                sim.duration / steps
            }
        };
        let steps_f = (sim.duration / dt).round();
        if steps_f > MAX_STEPS as f64 {
            return Err(SimError::TooManySteps {
                steps: steps_f as u64,
                duration: sim.duration,
                dt,
                limit: MAX_STEPS,
            }
            .into());
        }
        let steps = (steps_f as u64).max(1);
        // The window is settle < t <= duration, so a settle of 0 and a settle of N dt
        // see the same number of samples.
        let window_start = (whole_steps(sim.settle, dt) + 1).min(steps);
        let steady = sim.initial == crate::params::Initial::Steady;
        Ok(TimeGrid {
            dt,
            steps,
            window_start,
            first_step: if steady { window_start - 1 } else { 0 },
            steady,
        })
    }
}

/// RK4 weights of z' = lambda z + f(t) for one step of length dt:
/// z+ = P z + dt/6 [(1 + x + x^2/2 + x^3/4) f0 + (4 + 2x + x^2/2) fh + f1], x = dt lambda.
/// Identical (in exact arithmetic) to classical RK4 on the untransformed system, since RK4
/// commutes with linear changes of state variables.
pub fn rk4_weights(lambda: C64, dt: f64) -> (C64, [C64; 3]) {
    let one = C64::new(1.0, 0.0);
    let x = lambda * dt;
    let x2 = x * x;
    let x3 = x2 * x;
    let p = one + x + x2 / 2.0 + x3 / 6.0 + x2 * x2 / 24.0;
    let w0 = (one + x + x2 / 2.0 + x3 / 4.0) * (dt / 6.0);
    let wh = (C64::new(4.0, 0.0) + x * 2.0 + x2 / 2.0) * (dt / 6.0);
    let w1 = one * (dt / 6.0);
    (p, [w0, wh, w1])
}

impl Reduced {
    /// Packs the variant for a time grid into the shared layout (f64).
    pub fn pack(&self, grid: &TimeGrid) -> Vec<f64> {
        let l = self.layout();
        let mut out = vec![0.0; l.len()];
        let e = &self.excitation;
        let flag = |b: bool| if b { 1.0 } else { 0.0 };
        out[h::VERSION] = LAYOUT_VERSION as f64;
        out[h::SLOTS] = l.slots as f64;
        out[h::OUTPUTS] = l.outputs as f64;
        out[h::SEGMENTS] = self.segments as f64;
        out[h::DT] = grid.dt;
        out[h::STEPS] = grid.steps as f64;
        out[h::WINDOW_START] = grid.window_start as f64;
        out[h::BREAKING] = self.breaking_strength;
        e.write_header(&mut out);
        out[h::OFF_P_RE] = l.p_re() as f64;
        out[h::OFF_P_IM] = l.p_im() as f64;
        out[h::OFF_A] = l.a(Weight::Start, 0, false) as f64;
        out[h::OFF_CZ_RE] = l.cz_re() as f64;
        out[h::OFF_CZ_IM] = l.cz_im() as f64;
        out[h::OFF_D] = l.d() as f64;
        out[h::OFF_ST_TOP] = l.static_top() as f64;
        out[h::OFF_ST_BOT] = l.static_bottom() as f64;
        out[h::CZ_STRIDE] = l.cz_stride() as f64;
        out[h::STEADY] = flag(grid.steady);
        out[h::FIRST_STEP] = grid.first_step as f64;
        out[h::OFF_LAM_RE] = l.lam_re() as f64;
        out[h::OFF_LAM_IM] = l.lam_im() as f64;
        for (j, m) in self.modes.iter().enumerate() {
            let (p, w) = rk4_weights(m.lambda, grid.dt);
            out[l.p_re() + j] = p.re;
            out[l.p_im() + j] = p.im;
            out[l.lam_re() + j] = m.lambda.re;
            out[l.lam_im() + j] = m.lambda.im;
            for i in 0..INPUTS {
                for (wi, which) in [Weight::Start, Weight::Half, Weight::End]
                    .into_iter()
                    .enumerate()
                {
                    let c = w[wi] * self.b[j][i];
                    out[l.a(which, i, false) + j] = c.re;
                    out[l.a(which, i, true) + j] = c.im;
                }
            }
            let stride = l.cz_stride();
            for k in 0..l.outputs {
                out[l.cz_re() + j * stride + k] = self.cz[j][k].re;
                out[l.cz_im() + j * stride + k] = self.cz[j][k].im;
            }
        }
        for i in 0..INPUTS {
            for k in 0..l.outputs {
                out[l.d() + i * l.outputs + k] = self.d[i][k];
            }
        }
        out[l.static_top()..l.static_top() + l.stresses()].copy_from_slice(&self.static_top);
        out[l.static_bottom()..l.static_bottom() + l.stresses()]
            .copy_from_slice(&self.static_bottom);
        out
    }
}

/// Dense physical-coordinate first-order matrices (for tests and exact references):
/// x' = A x + B u with x = [q_phys; q_phys'].
pub fn physical_state_space(model: &Model) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
    let n = model.n();
    let minv = model.m.clone().try_inverse()?;
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, n), (n, n)).fill_with_identity();
    a.view_mut((n, 0), (n, n)).copy_from(&(-&minv * &model.k));
    a.view_mut((n, n), (n, n)).copy_from(&(-&minv * &model.c));
    let f = input_vectors(model);
    let mut b = DMatrix::zeros(2 * n, INPUTS);
    for (i, fi) in f.iter().enumerate() {
        b.view_mut((n, i), (n, 1)).copy_from(&(&minv * fi));
    }
    Some((a, b))
}

/// Physical output rows (same order as the packed outputs) for the dense reference.
pub fn physical_output_rows(model: &Model) -> Vec<DVector<f64>> {
    output_rows(model)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_radius_bounds_hold_over_the_left_half_plane() {
        // The pruning in `Reduced::new` relies on these bounds.
        let mut smallest = f64::INFINITY;
        for k in 0..=4000 {
            let theta = std::f64::consts::FRAC_PI_2 * (1.0 + 2.0 * k as f64 / 4000.0);
            let r = rk4_stable_radius(C64::from_polar(1.0, theta));
            assert!(r <= RK4_RADIUS_BOUND, "theta {theta}: {r}");
            smallest = smallest.min(r);
        }
        assert!(smallest >= RK4_RADIUS_LEFT_MIN, "{smallest}");
        assert!((smallest - 2.6156).abs() < 1e-3, "{smallest}");
        // The classical values: -2.785 on the real axis, 2 sqrt 2 on the imaginary axis.
        assert!((rk4_stable_radius(C64::new(-1.0, 0.0)) - 2.785_293_563).abs() < 1e-8);
        let imag = rk4_stable_radius(C64::new(0.0, 1.0));
        assert!((imag - 8f64.sqrt()).abs() < 1e-8, "{imag}");
    }
}
