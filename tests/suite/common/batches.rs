//! The variant batches the engine suites share: the 256-variant load x speed x
//! eccentricity x scenario grid the GPU is held to, and the kernel batch (every scenario,
//! one to twelve segments) the CPU kernels are compared on.

use elevib::excitation::Scenario;
use elevib::simulate::{with_scenario, Prepared};
use elevib::Params;

pub fn params(load: f64, speed: f64, ecc_mm: f64, scenario: Scenario) -> Params {
    let mut p = Params::paper();
    p.car.load = load;
    p.run.speed = speed;
    p.excitation.eccentric.eccentricity = ecc_mm * 1e-3;
    p.sim.duration = 3.0;
    p.sim.settle = 1.0;
    with_scenario(&p, Some(scenario))
}

/// 4 loads x 4 speeds x 4 eccentricities x 4 scenarios = 256 variants.
pub fn batch() -> Vec<Prepared> {
    let mut out = Vec::new();
    for sc in [
        Scenario::Eccentric,
        Scenario::Braking,
        Scenario::Rail,
        Scenario::Combined,
    ] {
        for li in 0..4 {
            for si in 0..4 {
                for ei in 0..4 {
                    let p = params(
                        li as f64 / 3.0,
                        2.0 + 4.0 * si as f64 / 3.0,
                        1.0 + ei as f64,
                        sc,
                    );
                    out.push(Prepared::new(&p).expect("valid variant"));
                }
            }
        }
    }
    out
}

/// The batch both kernel tests run: every scenario, one to twelve segments (n = 12 has 40
/// real eigenvalues, overdamped rope modes), from rest and from the steady state, with
/// jumps (braking, rail joints) inside chunks of steps. 4 000 - 20 000 steps each.
pub fn kernel_batch() -> Vec<Prepared> {
    let mut out = Vec::new();
    for sc in [
        Scenario::Eccentric,
        Scenario::Braking,
        Scenario::Rail,
        Scenario::Combined,
    ] {
        for (n, z) in [(1, 50.0), (5, 50.0), (12, 50.0)] {
            let mut p = with_scenario(&Params::paper(), Some(sc));
            p.hoistway.segments = n;
            p.hoistway.position = z;
            p.sim.dt = None;
            p.sim.duration = 2.0;
            p.sim.settle = 0.5;
            out.push(Prepared::new(&p).unwrap());
        }
    }
    out
}
