//! Exact solutions the engine is checked against, written once: the physical model's
//! frequency response (a direct solve of the dynamic stiffness) and its steady response
//! to the sheave eccentricity.

use elevib::excitation::input_vectors;
use elevib::model::dofs::Dof;
use elevib::model::Model;
use elevib::reduced::complex_modes::C64;
use elevib::Params;
use nalgebra::{DMatrix, DVector};

/// K - w^2 M + i w C of the physical (unreduced) model.
pub fn dynamic_stiffness(model: &Model, omega: f64) -> DMatrix<C64> {
    model.k.map(|x| C64::new(x, 0.0)) - model.m.map(|x| C64::new(x * omega * omega, 0.0))
        + model.c.map(|x| C64::new(0.0, x * omega))
}

/// The steady eccentric response: the sheave's angular speed Omega and the complex
/// displacement amplitudes X (x(t) = Re(X e^{i Omega t})) for the imposed runout through
/// the upper rubber, (k + i Omega c) e.
pub fn eccentric_steady(p: &Params, model: &Model) -> (f64, DVector<C64>) {
    let omega = p.run.speed / p.sheave.radius;
    let g = &input_vectors(model)[0];
    let amp = C64::new(p.machine.rubber_upper_k, omega * p.machine.rubber_upper_c)
        * p.excitation.eccentric.eccentricity;
    let x = dynamic_stiffness(model, omega)
        .lu()
        .solve(&g.map(|v| amp * v))
        .expect("the damped dynamic stiffness is regular");
    (omega, x)
}

/// The steady P-P cabin acceleration under the eccentric input: 2 Omega^2 |X_cabin|.
pub fn eccentric_cabin_pp(p: &Params, model: &Model) -> f64 {
    let (omega, x) = eccentric_steady(p, model);
    2.0 * omega * omega * x[model.index(Dof::CarCabin)].norm()
}
