//! Band stepping of a trip: the frozen-coefficient bands of car travel, the exact one-step
//! propagator of each (matrix exponential with a first-order hold of the inputs), the
//! trip's input signals, the static equilibrium the trip starts from, and the step loop
//! that hands every sample to an observer.

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use super::profile::Profile;
use crate::error::{Error, ModelError};
use crate::excitation::{input_vectors, INPUTS};
use crate::model::dofs::{Dof, RopeSection};
use crate::model::Model;
use crate::params::{Params, PulseShape};
use crate::reduced::layout::{OUT_CABIN, OUT_FRAME, OUT_STRESS};
use crate::reduced::physical_output_rows;

/// Number of input channels on a trip: the four of `excitation` plus the profile inertia.
pub(super) const TRIP_INPUTS: usize = INPUTS + 1;
/// The inertia channel (u = s'', the loop's nominal acceleration).
const IN_INERTIA: usize = INPUTS;

/// Most squarings of [`expm`]: a norm beyond 0.5 * 2^64 (a step about 1e19 times the
/// fastest time scale) comes only from a mass, stiffness or damping far out of range.
const MAX_SQUARINGS: i32 = 64;

/// exp(a) by scaling and squaring of a degree-14 Taylor polynomial (||a / 2^s||_1 <= 0.5,
/// truncation below 1e-16); `None` when ||a||_1 is not finite or needs more than
/// [`MAX_SQUARINGS`] squarings.
pub(super) fn expm(a: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let norm = a
        .column_iter()
        .map(|c| c.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    if !norm.is_finite() {
        return None;
    }
    let s = if norm > 0.5 {
        (norm / 0.5).log2().ceil() as i32
    } else {
        0
    };
    if s > MAX_SQUARINGS {
        return None;
    }
    let x = a / 2f64.powi(s);
    let n = a.nrows();
    let id = DMatrix::<f64>::identity(n, n);
    let mut e = id.clone();
    for k in (1..=14).rev() {
        e = &id + (&x * &e) / k as f64;
    }
    for _ in 0..s {
        e = &e * &e;
    }
    Some(e)
}

/// The force direction of every trip input channel, n x TRIP_INPUTS: the four excitation
/// channels and the profile's inertia, with the drive torque that makes its rigid-mode
/// projection vanish: q = f_b m_eq / (r . f_b) - M r.
fn force_matrix(model: &Model) -> DMatrix<f64> {
    let n = model.n();
    let mut forces: Vec<DVector<f64>> = input_vectors(model).into_iter().collect();
    let r = model.rigid_shape();
    let fb = &forces[1];
    let rfb = r.dot(fb);
    let mr = &model.m * &r;
    let q = if rfb.abs() > 0.0 {
        fb * (model.rigid_modal_mass() / rfb) - &mr
    } else {
        DVector::zeros(n)
    };
    forces.push(q);
    let mut bf = DMatrix::zeros(n, TRIP_INPUTS);
    for (i, f) in forces.iter().enumerate() {
        bf.set_column(i, f);
    }
    bf
}

/// Exact one-step propagator of one frozen band (scaled state [x; h x']).
pub(super) struct Band {
    /// Phi, 2n x 2n.
    phi: DMatrix<f64>,
    /// Input weights at the step start and end, 2n x TRIP_INPUTS.
    g0: DMatrix<f64>,
    g1: DMatrix<f64>,
    /// Cabin / frame acceleration rows on the state and on the inputs.
    acc_state: [DVector<f64>; 2],
    acc_input: [DVector<f64>; 2],
    /// Dynamic stress rows on the displacements (4n of them).
    stress: DMatrix<f64>,
    /// Static (gravity) stress at each segment's upper / lower end, Pa.
    pub static_top: Vec<f64>,
    pub static_bottom: Vec<f64>,
}

impl Band {
    fn new(p: &Params, z: f64, h: f64) -> Result<Band, Error> {
        let model = Model::at_position(p, z);
        let n = model.n();
        let minv = model
            .m
            .clone()
            .cholesky()
            .ok_or(ModelError::MassNotPositiveDefinite)?
            .inverse();
        let bf = force_matrix(&model);
        let mk = &minv * &model.k;
        let mc = &minv * &model.c;
        let mb = &minv * &bf;
        // Generator in normalised time tau = t / h on [x; w = h x'; u; du]:
        // x' = w, w' = -h^2 M^-1 K x - h M^-1 C w + h^2 M^-1 B u, u' = du, du' = 0.
        let nn = 2 * n + 2 * TRIP_INPUTS;
        let mut g = DMatrix::zeros(nn, nn);
        g.view_mut((0, n), (n, n)).fill_with_identity();
        g.view_mut((n, 0), (n, n)).copy_from(&(&mk * (-h * h)));
        g.view_mut((n, n), (n, n)).copy_from(&(&mc * (-h)));
        g.view_mut((n, 2 * n), (n, TRIP_INPUTS))
            .copy_from(&(&mb * (h * h)));
        g.view_mut((2 * n, 2 * n + TRIP_INPUTS), (TRIP_INPUTS, TRIP_INPUTS))
            .fill_with_identity();
        let e = expm(&g).ok_or_else(|| ModelError::ComplexModes {
            reason: format!(
                "the exact step of the band at z = {z} m has a generator norm out of range (a mass, stiffness or damping far from any elevator's)"
            ),
        })?;
        let phi = e.view((0, 0), (2 * n, 2 * n)).into_owned();
        let e12 = e.view((0, 2 * n), (2 * n, TRIP_INPUTS)).into_owned();
        let e13 = e
            .view((0, 2 * n + TRIP_INPUTS), (2 * n, TRIP_INPUTS))
            .into_owned();
        // x1 = Phi x0 + E12 u0 + E13 (u1 - u0).
        let g0 = &e12 - &e13;
        let g1 = e13;
        let acc_row = |dof: Dof| {
            let i = model.index(dof);
            let mut s = DVector::zeros(2 * n);
            for j in 0..n {
                s[j] = -mk[(i, j)];
                // w = h x', so x' = w / h.
                s[n + j] = -mc[(i, j)] / h;
            }
            (s, mb.row(i).transpose())
        };
        let (cs, ci) = acc_row(Dof::CarCabin);
        let (fs, fi) = acc_row(Dof::CarFrame);
        let rows = physical_output_rows(&model);
        let ns = rows.len() - OUT_STRESS;
        let mut stress = DMatrix::zeros(ns, n);
        for (k, row) in rows.iter().skip(OUT_STRESS).enumerate() {
            stress.set_row(k, &row.transpose());
        }
        let mut static_top = Vec::with_capacity(ns);
        let mut static_bottom = Vec::with_capacity(ns);
        for s in RopeSection::ALL {
            for (top, bottom) in model.static_stress(s).segments {
                static_top.push(top);
                static_bottom.push(bottom);
            }
        }
        Ok(Band {
            phi,
            g0,
            g1,
            acc_state: [cs, fs],
            acc_input: [ci, fi],
            stress,
            static_top,
            static_bottom,
        })
    }

    /// Number of stress outputs (4 n).
    pub(super) fn stresses(&self) -> usize {
        self.stress.nrows()
    }

    /// The outputs (cabin and frame acceleration, dynamic stresses) of state `x` under
    /// inputs `u`, into `y` (layout of `reduced::layout`).
    fn outputs(
        &self,
        x: &DVector<f64>,
        u: &DVector<f64>,
        y: &mut [f64],
        scratch: &mut DVector<f64>,
    ) {
        let dofs = self.stress.ncols();
        for (k, out) in [OUT_CABIN, OUT_FRAME].into_iter().enumerate() {
            y[out] = self.acc_state[k].dot(x) + self.acc_input[k].dot(u);
        }
        scratch.gemv(1.0, &self.stress, &x.rows(0, dofs), 0.0);
        y[OUT_STRESS..].copy_from_slice(scratch.as_slice());
    }
}

/// The static deflection of `model` under the constant forces `f` (no velocity), with no
/// component along the rigid loop mode. K is singular only along that mode (K r = 0), so
/// the rigid part of `f` (which the drive holds: it imposes the profile on that mode) is
/// removed and K + alpha (M r)(M r)^T, positive definite, is solved; dotting with r shows
/// the solution has r^T M x = 0 and so solves K x = f itself.
pub(super) fn static_deflection(model: &Model, f: &DVector<f64>) -> Result<DVector<f64>, Error> {
    let r = model.rigid_shape();
    let mr = &model.m * &r;
    let m_eq = r.dot(&mr);
    let f_elastic = f - &mr * (r.dot(f) / m_eq);
    // Scale the rank-one term like K's diagonal so the sum stays well conditioned.
    let k_scale = model.k.diagonal().iter().fold(0.0_f64, |a, &b| a.max(b));
    let alpha = k_scale / mr.norm_squared();
    let reg = &model.k + &mr * mr.transpose() * alpha;
    let chol = reg.cholesky().ok_or(ModelError::NoStaticEquilibrium {
        position: model.position,
    })?;
    Ok(chol.solve(&f_elastic))
}

/// The input signals of a trip at one instant: (s, v, a) of the profile, car height z.
pub(super) fn trip_inputs(p: &Params, s: f64, v: f64, a_loop: f64, z: f64) -> [f64; TRIP_INPUTS] {
    let mut u = [0.0; TRIP_INPUTS];
    let x = &p.excitation;
    if x.eccentric.enabled {
        // Sheave angle = travelled rope length / r1; the frequency follows the speed.
        let r1 = p.sheave.radius;
        let th = s / r1 + x.eccentric.phase;
        let e = x.eccentric.eccentricity;
        u[0] = p.machine.rubber_upper_k * e * th.cos()
            - p.machine.rubber_upper_c * e * (v / r1) * th.sin();
    }
    if x.rail.enabled && v > 1e-9 {
        // Joints at heights k L_r; xi = distance travelled past the last one.
        let r = &x.rail;
        let xi = (p.run.direction.sign() * z).rem_euclid(r.rail_length);
        if xi < r.joint_length {
            let (d, dv) = match r.shape {
                PulseShape::Rectangular => (r.step, 0.0),
                PulseShape::Haversine => {
                    let w = 2.0 * std::f64::consts::PI / r.joint_length;
                    (
                        0.5 * r.step * (1.0 - (w * xi).cos()),
                        0.5 * r.step * w * (w * xi).sin() * v,
                    )
                }
            };
            u[2] = p.car.hitch_k * d + p.car.hitch_c * dv;
            u[3] = p.car.floor_k * d + p.car.floor_c * dv;
        }
    }
    u[IN_INERTIA] = a_loop;
    u
}

/// One sample of a trip, handed to the observer of [`Trip::run`].
pub(super) struct Sample<'a> {
    /// 0 for the initial state at t = 0, then 1, 2, ...
    pub step: u64,
    pub t: f64,
    /// Car floor height, m.
    pub z: f64,
    /// Car speed, m/s.
    pub v: f64,
    /// Nominal (profile) acceleration of the car, physically up, m/s^2.
    pub profile_acc: f64,
    /// Cabin and frame acceleration (vibration about the profile) and dynamic stresses.
    pub y: &'a [f64],
    /// The band the sample was computed in (its static stresses).
    pub band: &'a Band,
}

/// A trip cut into frozen bands, ready to step.
pub(super) struct Trip<'a> {
    p: &'a Params,
    profile: &'a Profile,
    z0: f64,
    dir: f64,
    h: f64,
    steps: u64,
    /// Whether the profile's inertia loads the structure.
    inertia: bool,
    band_len: f64,
    pub bands: Vec<Band>,
}

impl<'a> Trip<'a> {
    /// Builds the propagators of `ceil(distance / dz)` equal bands (in parallel: they are
    /// independent) for the step `h`; `inertia` loads the structure with the profile's
    /// inertia (start / stop transients).
    pub fn new(
        p: &'a Params,
        profile: &'a Profile,
        dz: f64,
        h: f64,
        steps: u64,
        inertia: bool,
    ) -> Result<Trip<'a>, Error> {
        let z0 = p.run.start_height;
        let dir = p.run.direction.sign();
        let nb = ((profile.distance / dz).ceil() as usize).max(1);
        let band_len = profile.distance / nb as f64;
        let bands: Vec<Band> = (0..nb)
            .into_par_iter()
            .map(|k| Band::new(p, z0 + dir * (k as f64 + 0.5) * band_len, h))
            .collect::<Result<_, _>>()?;
        Ok(Trip {
            p,
            profile,
            z0,
            dir,
            h,
            steps,
            inertia,
            band_len,
            bands,
        })
    }

    /// Width of one band, m.
    pub fn band_len(&self) -> f64 {
        self.band_len
    }

    fn band_of(&self, s: f64) -> &Band {
        let k = ((s / self.band_len).floor() as usize).min(self.bands.len() - 1);
        &self.bands[k]
    }

    /// Profile state and inputs at time t.
    fn signals(&self, t: f64) -> (f64, f64, f64, [f64; TRIP_INPUTS]) {
        let (s, v, a) = self.profile.at(t);
        let z = self.z0 + self.dir * s;
        // Loop coordinates run with the rope of an upward trip.
        let a_loop = if self.inertia { self.dir * a } else { 0.0 };
        (z, v, a, trip_inputs(self.p, s, v, a_loop, z))
    }

    /// The state the trip starts from: the model of the first band (the one the first
    /// step uses), loaded by u(0) statically.
    pub fn start(&self) -> Result<DVector<f64>, Error> {
        let (_, _, _, u0) = self.signals(0.0);
        let model0 = Model::at_position(self.p, self.z0 + self.dir * 0.5 * self.band_len);
        let f0 = force_matrix(&model0) * DVector::from_column_slice(&u0);
        static_deflection(&model0, &f0)
    }

    /// Steps the trip from the static equilibrium under the inputs at t = 0 (the
    /// eccentric force of the sheave at rest, as a static load: no step at the start) and
    /// hands the initial state and every step to `observe`, in order.
    pub fn run(&self, mut observe: impl FnMut(&Sample)) -> Result<(), Error> {
        let first = &self.bands[0];
        let dofs = first.stress.ncols();
        let ns = first.stresses();
        let (z, v, a, u0) = self.signals(0.0);
        let mut x = DVector::<f64>::zeros(2 * dofs);
        x.rows_mut(0, dofs).copy_from(&self.start()?);
        let mut xn = DVector::<f64>::zeros(2 * dofs);
        let mut y = vec![0.0; OUT_STRESS + ns];
        let mut scratch = DVector::<f64>::zeros(ns);
        let mut uv0 = DVector::from_column_slice(&u0);
        first.outputs(&x, &uv0, &mut y, &mut scratch);
        observe(&Sample {
            step: 0,
            t: 0.0,
            z,
            v,
            profile_acc: self.dir * a,
            y: &y,
            band: first,
        });
        for step in 1..=self.steps {
            let t0 = (step - 1) as f64 * self.h;
            let t1 = step as f64 * self.h;
            // The band is chosen at the step's midpoint (frozen over the step).
            let (sm, ..) = self.profile.at(t0 + 0.5 * self.h);
            let b = self.band_of(sm);
            let (z, v, a, u1) = self.signals(t1);
            let uv1 = DVector::from_column_slice(&u1);
            xn.gemv(1.0, &b.phi, &x, 0.0);
            xn.gemv(1.0, &b.g0, &uv0, 1.0);
            xn.gemv(1.0, &b.g1, &uv1, 1.0);
            std::mem::swap(&mut x, &mut xn);
            b.outputs(&x, &uv1, &mut y, &mut scratch);
            observe(&Sample {
                step,
                t: t1,
                z,
                v,
                profile_acc: self.dir * a,
                y: &y,
                band: b,
            });
            uv0 = uv1;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expm_matches_scalar_and_rotation() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 3.0, -3.0, 0.0]);
        let e = expm(&a).unwrap();
        assert!((e[(0, 0)] - 3f64.cos()).abs() < 1e-13);
        assert!((e[(0, 1)] - 3f64.sin()).abs() < 1e-13);
        let b = DMatrix::from_row_slice(1, 1, &[-70.0]);
        assert!((expm(&b).unwrap()[(0, 0)] / (-70f64).exp() - 1.0).abs() < 1e-9);
        // A generator out of range is refused, not squared 2^31 times.
        assert!(expm(&DMatrix::from_row_slice(1, 1, &[f64::INFINITY])).is_none());
        assert!(expm(&DMatrix::from_row_slice(1, 1, &[1e300])).is_none());
    }

    #[test]
    fn static_deflection_solves_k_x_equals_f() {
        let p = Params::paper();
        let model = Model::at_position(&p, 30.0);
        let mut u = [0.0; TRIP_INPUTS];
        u[0] = 1.0e5;
        let f = force_matrix(&model) * DVector::from_column_slice(&u);
        let x = static_deflection(&model, &f).unwrap();
        let res = (&model.k * &x - &f).norm() / f.norm();
        assert!(res < 1e-9, "residual {res}");
        let r = model.rigid_shape();
        assert!((r.dot(&(&model.m * &x))).abs() < 1e-9 * x.norm() * model.m.norm());
    }
}
