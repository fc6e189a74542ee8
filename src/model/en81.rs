//! The EN 81 suspension-rope check of a traction lift, from the parameters alone (the
//! same on every backend): the rope safety factor as EN 81-20 defines it (minimum breaking
//! force of the ropes / largest static rope force with the rated load and the car at the
//! lowest landing), the factor EN 81-50 requires for the sheave-to-rope diameter ratio and
//! the equivalent number of pulleys, the EN 81-20 minimum for the rope count, the minimum
//! rope diameter and D/d, and the verdict. Formula and sources: docs/model.md, section 8.

use serde::Serialize;

use super::geometry::sheave_side_masses;
use crate::params::{Params, GRAVITY};

/// EN 81-20 5.5.2.1: smallest ratio of sheave pitch diameter to rope diameter.
pub const MIN_SHEAVE_ROPE_RATIO: f64 = 40.0;

/// EN 81-20 5.5.2 (EN 81-1:1998, 9.1.2 before it): smallest nominal diameter of a
/// suspension rope, m.
pub const MIN_ROPE_DIAMETER: f64 = 0.008;

/// Steel density used to judge whether a rope's metallic area fits its mass per metre,
/// kg/m^3.
pub const STEEL_DENSITY: f64 = 7850.0;

/// Required hoist-rope safety factor of EN 81-50 (5.12; EN 81-1:1998+A3 Annex N before it)
/// for traction drives: S_f = 10^(2.6834 - log10(695.85e6 N_equiv / (D_t/d_r)^8.567) /
/// log10(77.09 (D_t/d_r)^-2.894)), evaluated in logarithms so it stays finite for any
/// ratio above the formula's pole at D_t/d_r = 77.09^(1/2.894) = 4.49.
pub fn en81_50_safety_factor(sheave_rope_ratio: f64, equivalent_pulleys: f64) -> f64 {
    let lr = sheave_rope_ratio.log10();
    let num = 695.85e6_f64.log10() + equivalent_pulleys.log10() - 8.567 * lr;
    let den = 77.09_f64.log10() - 2.894 * lr;
    10f64.powf(2.6834 - num / den)
}

/// EN 81-20 5.5.2.2 minimum safety factor of traction-drive suspension ropes: 12 with three
/// or more ropes, 16 with two; `None` for one rope (5.5.1 asks for at least two).
pub fn en81_20_minimum(ropes: u32) -> Option<f64> {
    match ropes {
        0 | 1 => None,
        2 => Some(16.0),
        _ => Some(12.0),
    }
}

/// Breaking force of one hoist rope that the code check uses, N: the certified minimum
/// breaking force `hoist_rope.min_breaking_force` where it is set, else the nominal wire
/// strength times the metallic area (R A, above a real rope's minimum breaking force by the
/// spinning loss).
pub fn rope_breaking_force(p: &Params) -> f64 {
    let r = &p.hoist_rope;
    r.min_breaking_force.unwrap_or(r.breaking_strength * r.area)
}

/// A typical catalogue minimum breaking force of a 12 mm eight-strand fibre-core lift rope
/// (1570/1770 dual grade), N: the order of EN 12385-5's tabulated values and of
/// manufacturers' catalogues for that class and size. The report's illustration of a real
/// rope, not a default: the paper gives no breaking force.
pub const TYPICAL_MBF_12MM: f64 = 84e3;

/// [`TYPICAL_MBF_12MM`] scaled to diameter `d` (a rope's breaking force grows with d^2 at
/// a given construction and grade), N.
pub fn typical_mbf(d: f64) -> f64 {
    TYPICAL_MBF_12MM * (d / 0.012).powi(2)
}

/// Largest static force in one hoist rope with the rated load at the lowest landing, N
/// (the denominator of the code's factor).
pub fn code_rope_force(p: &Params) -> f64 {
    code_static_stress(p) * p.hoist_rope.area
}

/// The code check of one design.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RopeCode {
    /// EN 81-20 safety factor: N F / largest static hoist rope force, rated load, car at
    /// the lowest landing (F = [`rope_breaking_force`] per rope).
    pub safety_factor_code: f64,
    /// max(EN 81-50, EN 81-20 minimum); `None` where the code permits no design at all
    /// (fewer than two ropes, or D/d below 40), so no factor is required of it.
    pub safety_factor_required: Option<f64>,
    /// The factor meets the required one and the rope diameter is at least 8 mm.
    pub rope_code_ok: bool,
    /// Breaking force of one rope the factor uses, N ([`rope_breaking_force`]).
    pub rope_breaking_force: f64,
    /// The nominal rope diameter is at least [`MIN_ROPE_DIAMETER`].
    pub rope_diameter_ok: bool,
    /// D_t / d_r: traction sheave pitch diameter (2 sheave.radius) / rope diameter.
    pub rope_sheave_ratio: f64,
    /// The EN 81-50 formula value (where D/d >= 40).
    pub rope_safety_factor_en81_50: Option<f64>,
    /// The EN 81-20 minimum for the rope count.
    pub rope_safety_factor_en81_20: Option<f64>,
    /// Metallic area the rope's mass per metre implies at the steel density, m^2 (an upper
    /// bound: lubricant and a fibre core add mass without steel).
    pub rope_area_from_mass: f64,
}

impl RopeCode {
    pub fn new(p: &Params) -> RopeCode {
        let r = &p.hoist_rope;
        let ratio = 2.0 * p.sheave.radius / r.diameter;
        let ratio_ok = ratio >= MIN_SHEAVE_ROPE_RATIO;
        let formula = ratio_ok.then(|| en81_50_safety_factor(ratio, r.equivalent_pulleys));
        let minimum = en81_20_minimum(r.count);
        let required = match (formula, minimum) {
            (Some(f), Some(m)) => Some(f.max(m)),
            _ => None,
        };
        let force = rope_breaking_force(p);
        // Without a breaking force the factor is R / sigma (the same as R A / (sigma A),
        // written so it does not depend on the area's rounding).
        let factor = match r.min_breaking_force {
            Some(f) => f / code_rope_force(p),
            None => r.breaking_strength / code_static_stress(p),
        };
        let diameter_ok = r.diameter >= MIN_ROPE_DIAMETER;
        RopeCode {
            safety_factor_code: factor,
            safety_factor_required: required,
            rope_code_ok: diameter_ok && required.is_some_and(|req| factor >= req),
            rope_breaking_force: force,
            rope_diameter_ok: diameter_ok,
            rope_sheave_ratio: ratio,
            rope_safety_factor_en81_50: formula,
            rope_safety_factor_en81_20: minimum,
            rope_area_from_mass: r.density / STEEL_DENSITY,
        }
    }

    /// One plain sentence: the verdict and, when it fails, why.
    pub fn verdict(&self, p: &Params) -> String {
        let r = &p.hoist_rope;
        let mut s = match self.safety_factor_required {
            Some(req) => format!(
                "{} EN 81-20/-50: rope safety factor {:.2} (rated load, car at the lowest \
                 landing) against {:.2} required (EN 81-50 gives {:.2} at D/d = {:.1}, \
                 N_equiv = {}; the EN 81-20 minimum for {} ropes is {})",
                if self.rope_code_ok { "passes" } else { "FAILS" },
                self.safety_factor_code,
                req,
                self.rope_safety_factor_en81_50.unwrap_or(f64::NAN),
                self.rope_sheave_ratio,
                r.equivalent_pulleys,
                r.count,
                self.rope_safety_factor_en81_20.unwrap_or(f64::NAN),
            ),
            None if r.count < 2 => {
                "FAILS EN 81-20: a traction lift needs at least two suspension ropes".into()
            }
            None => format!(
                "FAILS EN 81-20: D/d = {:.1} is below the minimum of {MIN_SHEAVE_ROPE_RATIO} \
                 (sheave.radius {} m, hoist_rope.diameter {} m); rope safety factor {:.2}",
                self.rope_sheave_ratio, p.sheave.radius, r.diameter, self.safety_factor_code
            ),
        };
        if let Some(f) = r.min_breaking_force {
            let _ = std::fmt::Write::write_fmt(
                &mut s,
                format_args!(
                    "; breaking force {:.1} kN per rope (hoist_rope.min_breaking_force)",
                    1e-3 * f
                ),
            );
        }
        if !self.rope_diameter_ok {
            let _ = std::fmt::Write::write_fmt(
                &mut s,
                format_args!(
                    "; hoist_rope.diameter = {} m is below the EN 81-20 minimum of \
                     {MIN_ROPE_DIAMETER} m",
                    r.diameter
                ),
            );
        }
        if !self.rope_code_ok
            && r.min_breaking_force.is_none()
            && r.area < 0.5 * self.rope_area_from_mass
        {
            s.push_str(&self.area_explanation(p));
        }
        s
    }

    /// Why a design without a breaking force fails on the rope area, with the arithmetic
    /// of what a real rope of its diameter would give.
    fn area_explanation(&self, p: &Params) -> String {
        let r = &p.hoist_rope;
        let paper = if r.area == Params::paper().hoist_rope.area {
            " (the paper's Table 2 value)"
        } else {
            ""
        };
        let n = r.count as f64;
        let f_max = code_rope_force(p);
        let mbf = typical_mbf(r.diameter);
        format!(
            ". The cause is the rope area: hoist_rope.area = {:.3e} m^2 per rope{paper} is \
             {:.0} % of the {:.3e} m^2 of steel a rope of {} kg/m can hold at most, so the \
             factor counts R A = {:.1} kN per rope. That mass-derived area is an upper bound \
             (lubricant and a fibre core add mass without steel, and R A has no spinning \
             loss), and so is the factor of {:.1} it would give. A catalogue eight-strand \
             rope of d = {} mm breaks at about {:.0} kN (set hoist_rope.min_breaking_force): \
             N F / F_max = {} x {:.1} kN / {:.2} kN = {:.1}",
            r.area,
            100.0 * r.area / self.rope_area_from_mass,
            self.rope_area_from_mass,
            r.density,
            1e-3 * r.breaking_strength * r.area,
            self.safety_factor_code * self.rope_area_from_mass / r.area,
            1e3 * r.diameter,
            1e-3 * mbf,
            r.count,
            1e-3 * mbf,
            1e-3 * n * f_max,
            n * mbf / (n * f_max),
        )
    }
}

/// Largest static stress of the hoist ropes with the rated load in the car and the car at
/// the lowest landing (z = 0): the weight hanging from the sheave on either side / (N A), Pa.
pub fn code_static_stress(p: &Params) -> f64 {
    let mut rated = *p;
    rated.car.load = 1.0;
    let (car, cwt) = sheave_side_masses(&rated, 0.0);
    GRAVITY * car.max(cwt) / (p.hoist_rope.count as f64 * p.hoist_rope.area)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::dofs::RopeSection;
    use crate::model::Model;

    #[test]
    fn en81_50_formula_against_a_hand_calculation() {
        // Hand calculation, step by step (log = log10):
        // D/d = 40, N_equiv = 1:
        //   log(40^8.567) = 8.567 x 1.602060 = 13.724848
        //   log(695.85e6 x 1 / 40^8.567) = 8.842516 - 13.724848 = -4.882332
        //   log(77.09 x 40^-2.894) = 1.886998 - 2.894 x 1.602060 = 1.886998 - 4.636362 = -2.749364
        //   S_f = 10^(2.6834 - (-4.882332 / -2.749364)) = 10^(2.6834 - 1.775805) = 10^0.907595
        //       = 8.0834
        // D/d = 50, N_equiv = 1 + (600 / 400)^4 x (1 + 4 x 0) = 1 + 5.0625 = 6.0625 (a U-groove
        // sheave, N_equiv(t) = 1, and one 400 mm deflector pulley with a simple bend):
        //   log(50^8.567) = 8.567 x 1.698970 = 14.555076
        //   log(695.85e6 x 6.0625 / 50^8.567) = 8.842516 + 0.782652 - 14.555076 = -4.929908
        //   log(77.09 x 50^-2.894) = 1.886998 - 4.916819 = -3.029821
        //   S_f = 10^(2.6834 - 1.627129) = 10^1.056271 = 11.3834
        let cases = [(40.0, 1.0, 8.0834), (50.0, 6.0625, 11.3834)];
        for (ratio, n, want) in cases {
            let got = en81_50_safety_factor(ratio, n);
            assert!(
                (got / want - 1.0).abs() < 1e-4,
                "D/d {ratio}, N {n}: {got} vs {want}"
            );
        }
        // More bends, or a smaller sheave, need a larger factor.
        assert!(en81_50_safety_factor(40.0, 10.0) > en81_50_safety_factor(40.0, 1.0));
        assert!(en81_50_safety_factor(40.0, 5.0) > en81_50_safety_factor(60.0, 5.0));
    }

    #[test]
    fn en81_20_minimum_by_rope_count() {
        assert_eq!(en81_20_minimum(1), None);
        assert_eq!(en81_20_minimum(2), Some(16.0));
        assert_eq!(en81_20_minimum(3), Some(12.0));
        assert_eq!(en81_20_minimum(15), Some(12.0));
    }

    #[test]
    fn code_stress_is_the_models_static_stress_at_rated_load_lowest_landing() {
        let mut p = Params::paper();
        p.car.load = 1.0;
        let m = Model::at_position(&p, 0.0);
        let car = m.static_stress(RopeSection::HoistCar).segments[0].0;
        // hoist_cwt runs from the cwt hitch up to the sheave: its last segment's top.
        let cwt = m
            .static_stress(RopeSection::HoistCwt)
            .segments
            .last()
            .unwrap()
            .0;
        let want = car.max(cwt);
        // Any load and position of the variant itself: the code fixes both.
        let mut q = Params::paper();
        q.car.load = 0.3;
        q.hoistway.position = 70.0;
        assert!((code_static_stress(&q) / want - 1.0).abs() < 1e-12);
    }

    #[test]
    fn paper_preset_fails_by_a_wide_margin_and_says_why() {
        let p = Params::paper();
        let c = RopeCode::new(&p);
        assert!((c.rope_sheave_ratio - 50.0).abs() < 1e-12);
        assert!(c.safety_factor_code > 4.0 && c.safety_factor_code < 5.0);
        assert_eq!(c.safety_factor_required, Some(12.0));
        assert!(!c.rope_code_ok);
        let v = c.verdict(&p);
        assert!(v.starts_with("FAILS") && v.contains("Table 2"), "{v}");
        // With the area the rope's mass implies, the same design passes.
        let mut q = p;
        q.hoist_rope.area = c.rope_area_from_mass;
        let c2 = RopeCode::new(&q);
        assert!(c2.rope_code_ok, "{}", c2.verdict(&q));
        // D/d below 40 or a single rope: no factor is required, the design fails.
        let mut q = p;
        q.hoist_rope.diameter = 0.016;
        let c3 = RopeCode::new(&q);
        assert!(c3.safety_factor_required.is_none() && !c3.rope_code_ok);
        assert!(c3.verdict(&q).contains("below the minimum"));
    }

    /// The paper preset's largest rope force by hand: car at z = 0, rated load, car side
    /// (the heavier): hoist_car 5 + 100 = 105 m, comp_car 3 + 0 = 3 m;
    /// 1805 + 2282 + 1600 + 7 x 0.878 x 3 + 1260 / 2 + 15 x 0.494 x 105 = 7113.488 kg
    /// (cwt side 4887.4 + 7 x 0.878 x 103 + 630 + 15 x 0.494 x 5 = 6187.488 kg);
    /// 7113.488 x 9.80665 = 69 759.487 N on 15 ropes: 4650.632 N per rope.
    const PAPER_ROPE_FORCE: f64 = 7113.488 * 9.80665 / 15.0;

    #[test]
    fn breaking_force_path_against_a_hand_calculation() {
        let p = Params::paper();
        assert!((code_rope_force(&p) / PAPER_ROPE_FORCE - 1.0).abs() < 1e-12);
        // No breaking force: R A = 1770e6 x 1.2e-5 = 21 240 N; 21 240 / 4650.632 = 4.5671.
        let c = RopeCode::new(&p);
        assert!((c.rope_breaking_force - 21_240.0).abs() < 1e-9);
        assert!((c.safety_factor_code - 21_240.0 / PAPER_ROPE_FORCE).abs() < 1e-12);
        assert!((c.safety_factor_code - 4.5671).abs() < 1e-4);
        // A catalogue 84 kN rope: 84 000 / 4650.632 = 18.062, above the required 12; the
        // area no longer matters (the factor is a force ratio).
        let mut q = p;
        q.hoist_rope.min_breaking_force = Some(84e3);
        let c = RopeCode::new(&q);
        assert!((c.safety_factor_code - 18.0621).abs() < 1e-4);
        assert!(c.rope_code_ok, "{}", c.verdict(&q));
        q.hoist_rope.area = 2.0e-5;
        assert!((RopeCode::new(&q).safety_factor_code - 18.0621).abs() < 1e-4);
        // 50 kN: 10.751 < 12 fails, and the verdict names the breaking force, not the area.
        q.hoist_rope.min_breaking_force = Some(50e3);
        let c = RopeCode::new(&q);
        assert!((c.safety_factor_code - 50e3 / PAPER_ROPE_FORCE).abs() < 1e-12);
        assert!(!c.rope_code_ok);
        let v = c.verdict(&q);
        assert!(
            v.contains("50.0 kN per rope") && !v.contains("rope area"),
            "{v}"
        );
    }

    #[test]
    fn min_breaking_force_key_reads_none_or_a_positive_force() {
        use crate::params::keys::Value;
        let mut p = Params::paper();
        assert_eq!(p.hoist_rope.min_breaking_force, None);
        p.set("hoist_rope.min_breaking_force", &Value::Real(84e3))
            .unwrap();
        assert_eq!(p.hoist_rope.min_breaking_force, Some(84e3));
        p.set("hoist_rope.min_breaking_force", &Value::Text("none".into()))
            .unwrap();
        assert_eq!(p.hoist_rope.min_breaking_force, None);
        let e = p
            .set("hoist_rope.min_breaking_force", &Value::Real(-5.0))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("hoist_rope.min_breaking_force") && e.contains("-5") && e.contains("> 0"),
            "{e}"
        );
    }

    #[test]
    fn the_paper_verdict_shows_the_catalogue_arithmetic() {
        // 15 x 84.0 kN / 69.76 kN = 18.1; the mass-derived area gives at most
        // 0.494 / 7850 x 1770e6 / 4650.632 = 23.95.
        let p = Params::paper();
        let v = RopeCode::new(&p).verdict(&p);
        assert!(v.contains("15 x 84.0 kN / 69.76 kN = 18.1"), "{v}");
        assert!(
            v.contains("factor of 24.0") && v.contains("upper bound"),
            "{v}"
        );
        assert!((typical_mbf(0.012) - 84e3).abs() < 1e-9);
        assert!((typical_mbf(0.016) - 84e3 * 16.0 / 9.0).abs() < 1e-6);
    }

    #[test]
    fn minimum_diameter_and_sheave_ratio_against_hand_values() {
        let mut p = Params::paper();
        p.hoist_rope.min_breaking_force = Some(84e3);
        // 8 mm: D/d = 0.6 / 0.008 = 75 >= 40, diameter at the minimum: passes.
        p.hoist_rope.diameter = 0.008;
        let c = RopeCode::new(&p);
        assert!((c.rope_sheave_ratio - 75.0).abs() < 1e-12);
        assert!(c.rope_diameter_ok && c.rope_code_ok, "{}", c.verdict(&p));
        // 7.5 mm: D/d = 80, the factor passes (18.06 >= max(12, EN 81-50)), the
        // diameter does not.
        p.hoist_rope.diameter = 0.0075;
        let c = RopeCode::new(&p);
        assert!(!c.rope_diameter_ok && !c.rope_code_ok);
        assert!(c.safety_factor_code >= c.safety_factor_required.unwrap());
        assert!(c
            .verdict(&p)
            .contains("below the EN 81-20 minimum of 0.008 m"));
        // D/d exactly 40 (r1 = 0.32 m, d = 16 mm: 0.64 / 0.016) is allowed; 16.5 mm
        // (38.8) is not, and then no factor is required of a design the code forbids.
        p.sheave.radius = 0.32;
        p.hoist_rope.diameter = 0.016;
        let c = RopeCode::new(&p);
        assert_eq!(c.rope_sheave_ratio, 40.0);
        assert!(c.rope_safety_factor_en81_50.is_some());
        p.hoist_rope.diameter = 0.0165;
        let c = RopeCode::new(&p);
        assert!((c.rope_sheave_ratio - 0.64 / 0.0165).abs() < 1e-12);
        assert!(c.safety_factor_required.is_none() && !c.rope_code_ok);
    }
}
