//! Rope lengths from the hoistway geometry (docs/model.md section 3), the masses hanging
//! from the traction sheave on either side, and the geometry rule that every rope is
//! longer than zero at the car position.

use super::dofs::RopeSection;
use crate::error::ParamError;
use crate::params::Params;

/// Length of one rope section at car position `z`, m.
pub fn rope_length_at(p: &Params, section: RopeSection, z: f64) -> f64 {
    let h = &p.hoistway;
    match section {
        RopeSection::HoistCar => h.hoist_car_offset + (h.travel - z),
        RopeSection::HoistCwt => h.hoist_cwt_offset + z,
        RopeSection::CompCar => h.comp_car_offset + z,
        RopeSection::CompCwt => h.comp_cwt_offset + (h.travel - z),
    }
}

/// Mass hanging from the traction sheave on the car side and on the counterweight side
/// with the car at `z` and the payload `p.car.load`, kg (docs/model.md section 5): car
/// side m3 + m4 + load Q + car-side compensation rope + m6/2 + car-side hoist rope;
/// counterweight side m5 + its compensation rope + m6/2 + its hoist rope.
pub fn sheave_side_masses(p: &Params, z: f64) -> (f64, f64) {
    let mass = |s: RopeSection| {
        let rope = if s.is_hoist() {
            &p.hoist_rope
        } else {
            &p.comp_rope
        };
        rope.count as f64 * rope.density * rope_length_at(p, s, z)
    };
    let half_tension = p.tension_sheave.mass / 2.0;
    let car = p.car.frame_mass
        + p.car.cabin_mass
        + p.car.load * p.car.rated_load
        + mass(RopeSection::CompCar)
        + half_tension
        + mass(RopeSection::HoistCar);
    let cwt = p.counterweight.mass
        + mass(RopeSection::CompCwt)
        + half_tension
        + mass(RopeSection::HoistCwt);
    (car, cwt)
}

/// All four section lengths at the configured position, in loop order.
pub fn rope_lengths(p: &Params) -> [(&'static str, f64); 4] {
    RopeSection::ALL.map(|s| (s.name(), rope_length_at(p, s, p.hoistway.position)))
}

/// Every rope section must be longer than 0 at the configured position (a position error
/// names `hoistway.position`, the key a user moves).
pub fn validate(p: &Params) -> Result<(), ParamError> {
    for (name, len) in rope_lengths(p) {
        if len <= 0.0 {
            return Err(ParamError::Relation {
                key: "hoistway.position".into(),
                value: p.hoistway.position.to_string(),
                valid: format!(
                    "a position where every rope is longer than 0 (the {name} rope would be {len} m)"
                ),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sheave_side_masses_and_out_of_balance_torque_by_hand() {
        // z = 50 m: hoist ropes 55 m each side, compensation ropes 53 m each side.
        // Car, no load: 1805 + 2282 + 7 x 0.878 x 53 + 630 + 15 x 0.494 x 55
        //   = 1805 + 2282 + 325.738 + 630 + 407.55 = 5450.288 kg;
        // counterweight: 4887.4 + 325.738 + 630 + 407.55 = 6250.688 kg.
        let mut p = Params::paper();
        let (car, cwt) = sheave_side_masses(&p, 50.0);
        assert!((car - 5450.288).abs() < 1e-9 && (cwt - 6250.688).abs() < 1e-9);
        // Out of balance at the sheave: (6250.688 - 5450.288) x 9.80665 x 0.3 = 2354.77 N m
        // with the car empty; full load (+1600 kg): -799.6 x 2.941995 = -2352.42 N m.
        let torque = |p: &Params| {
            let (c, w) = sheave_side_masses(p, 50.0);
            (w - c) * crate::params::GRAVITY * p.sheave.radius
        };
        assert!((torque(&p) - 2354.773).abs() < 1e-3, "{}", torque(&p));
        p.car.load = 1.0;
        assert!((torque(&p) + 2352.420).abs() < 1e-3, "{}", torque(&p));
    }
}
