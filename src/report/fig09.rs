//! Fig. 9: cabin acceleration under sheave eccentricity at no / half / full load (the
//! P-P trend with load, the eccentricity that would give the paper's level, and what a
//! centrifugal-force reading of the input would give instead).

use std::fmt::Write as _;

use nalgebra::{Complex, DMatrix, DVector};

use super::paper;
use super::runs::{Plan, Runs, LOADS, LOAD_NAMES};
use super::writer::{history_series, pct, ratio, table, Report};
use crate::chart::Chart;
use crate::error::Error;
use crate::model::dofs::Dof;
use crate::model::Model;
use crate::params::Params;

/// Balance grade G 6.3 of ISO 1940-1 (rotors of machines in general), m/s: the permitted
/// mass-centre offset of a rotor turning at Omega is G / Omega.
const G63: f64 = 6.3e-3;

/// Steady-state P-P cabin acceleration of `model` under the harmonic force
/// Re(F e^{i w t}): (K - w^2 M + i w C) X = F, a = -w^2 X(car.cabin), P-P = 2 |a|, m/s^2.
/// `None` when the dynamic stiffness is singular (w at an undamped resonance of an
/// undamped model).
pub(super) fn harmonic_cabin_pp(
    model: &Model,
    force: &DVector<Complex<f64>>,
    w: f64,
) -> Option<f64> {
    let n = model.n();
    let z = DMatrix::from_fn(n, n, |i, j| {
        Complex::new(
            model.k[(i, j)] - w * w * model.m[(i, j)],
            w * model.c[(i, j)],
        )
    });
    let x = z.lu().solve(force)?;
    Some(2.0 * w * w * x[model.index(Dof::CarCabin)].norm())
}

/// The eccentric input as elevib (and the paper's section 3.1) applies it: the runout
/// `e` imposed through the upper rubber, (k2 + i w c2) e on g = (1/2 on sheave.car,
/// -1/2 on sheave.cwt, -1 on machine). The tests check the steady-state solution with it
/// against the time integration.
#[cfg(test)]
pub(super) fn imposed_runout_force(model: &Model, e: f64, w: f64) -> DVector<Complex<f64>> {
    let p = &model.params.machine;
    let amp = Complex::new(p.rubber_upper_k * e, w * p.rubber_upper_c * e);
    let mut f = DVector::from_element(model.n(), Complex::new(0.0, 0.0));
    f[model.index(Dof::SheaveCar)] = 0.5 * amp;
    f[model.index(Dof::SheaveCwt)] = -0.5 * amp;
    f[model.index(Dof::Machine)] = -amp;
    f
}

/// The eccentricity read as the centrifugal force of the sheave mass m2 turning about a
/// centre offset by `e`: m2 e w^2 on the sheave centre y = (x2 - x3)/2, i.e. 1/2 on
/// sheave.car and -1/2 on sheave.cwt by virtual work; the machine takes it only through
/// the rubber.
pub(super) fn centrifugal_force(model: &Model, e: f64, w: f64) -> DVector<Complex<f64>> {
    let amp = Complex::new(model.params.sheave.mass * e * w * w, 0.0);
    let mut f = DVector::from_element(model.n(), Complex::new(0.0, 0.0));
    f[model.index(Dof::SheaveCar)] = 0.5 * amp;
    f[model.index(Dof::SheaveCwt)] = -0.5 * amp;
    f
}

/// P-P cabin acceleration at the three report loads under the centrifugal reading,
/// m/s^2 (the eccentricity and speed of `base`).
pub(super) fn centrifugal_pp(base: &Params) -> Result<[f64; 3], Error> {
    let e = base.excitation.eccentric.eccentricity;
    let w = base.run.speed / base.sheave.radius;
    let mut out = [f64::NAN; 3];
    for (o, &load) in out.iter_mut().zip(&LOADS) {
        let mut p = *base;
        p.car.load = load;
        let m = Model::new(&p)?;
        *o = harmonic_cabin_pp(&m, &centrifugal_force(&m, e, w), w).unwrap_or(f64::NAN);
    }
    Ok(out)
}

pub(super) fn write(r: &mut Report, plan: &Plan, runs: &Runs) -> Result<(), Error> {
    let base = &plan.base;
    let pp: Vec<f64> = runs.ecc.iter().map(|c| c.metrics.acc_pp).collect();
    let pp_cal: Vec<f64> = runs.ecc_cal.iter().map(|m| m.acc_pp).collect();
    let e_mm = 1e3 * base.excitation.eccentric.eccentricity;
    let _ = writeln!(
        r.md,
        "## Fig. 9: sheave eccentricity (e = {e_mm} mm) at no / half / full load\n"
    );
    let rows: Vec<Vec<String>> = (0..3)
        .map(|i| {
            vec![
                LOAD_NAMES[i].into(),
                format!("{:.1}", 1e3 * paper::ECC_PP[i]),
                format!("{:.1}", 1e3 * pp[i]),
                ratio(pp[i], paper::ECC_PP[i]),
                format!("{:.1}", 1e3 * pp_cal[i]),
                format!("{:.3}", e_mm * paper::ECC_PP[i] / pp[i]),
            ]
        })
        .collect();
    r.md.push_str(&table(
        &[
            "load",
            "paper P-P (mm/s^2)",
            "elevib P-P (mm/s^2)",
            "ratio",
            "elevib calibrated geometry (mm/s^2)",
            "eccentricity for the paper's P-P (mm)",
        ],
        &rows,
    ));
    let red = |a: f64, b: f64| 1.0 - b / a;
    let change = |label: &str, i: usize, j: usize| {
        vec![
            label.into(),
            pct(-red(paper::ECC_PP[i], paper::ECC_PP[j])),
            pct(-red(pp[i], pp[j])),
        ]
    };
    let rows = vec![
        change("no -> half", 0, 1),
        change("half -> full", 1, 2),
        change("no -> full", 0, 2),
    ];
    r.md.push_str(&table(&["change of P-P", "paper", "elevib"], &rows));
    r.check(
        "Fig. 9",
        "eccentric P-P falls as the load rises",
        "46.6 > 40.8 > 35.3 mm/s^2".into(),
        format!(
            "{:.1} > {:.1} > {:.1} mm/s^2",
            1e3 * pp[0],
            1e3 * pp[1],
            1e3 * pp[2]
        ),
        pp[0] > pp[1] && pp[1] > pp[2],
    );
    let w = base.run.speed / base.sheave.radius;
    let cf = centrifugal_pp(base)?;
    let mut swapped = *base;
    swapped.machine.mass = base.sheave.mass;
    swapped.sheave.mass = base.machine.mass;
    let cf_swapped = centrifugal_pp(&swapped)?;
    let mm = |x: &[f64; 3]| {
        x.iter()
            .map(|v| format!("{:.1}", 1e3 * v))
            .collect::<Vec<_>>()
            .join(" / ")
    };
    let _ = writeln!(
        r.md,
        "\nThe trend agrees (no -> full: paper {}, elevib {}); the level is {:.0}x the \
         paper's. elevib applies the input the paper writes (its section 3.1: the runout \
         u = e cos(Omega t) imposed through the upper rubber, F = (k2 u + c2 u') g), and \
         that is physically the right size for a {e_mm} mm runout: the response of a \
         linear model scales with e, and the paper's P-P is what a runout of about \
         {:.2} mm gives (k2 = {:.1e} N/m). The paper calls the input a centrifugal force, \
         but read as one it explains nothing: m2 e Omega^2 = {} kg x {} m x ({:.0} rad/s)^2 \
         = {:.0} N on the sheave centre gives {} mm/s^2 P-P at no / half / full load \
         (steady-state solution of the same model), {:.0}x *below* the paper. Only with \
         Table 2's \"racking girder\" read as the bedplate (m1 = {} kg) and its {} kg \
         \"traction device\" as the mass on the upper rubber (m2) does the force reading \
         come near the paper: {} mm/s^2, {:.1}x below it; but that needs the whole device \
         to turn {} mm off centre, an unbalance m2 e = {:.1} kg m, about {:.0}x what \
         balance grade G 6.3 (ISO 1940-1: e = 6.3 mm/s / Omega) allows such a rotor. The \
         calibrated (short-rope) geometry makes elevib's level larger still.\n",
        pct(-red(paper::ECC_PP[0], paper::ECC_PP[2])),
        pct(-red(pp[0], pp[2])),
        pp[0] / paper::ECC_PP[0],
        e_mm * paper::ECC_PP[0] / pp[0],
        base.machine.rubber_upper_k,
        base.sheave.mass,
        base.excitation.eccentric.eccentricity,
        w,
        base.sheave.mass * base.excitation.eccentric.eccentricity * w * w,
        mm(&cf),
        paper::ECC_PP[0] / cf[0],
        swapped.machine.mass,
        swapped.sheave.mass,
        mm(&cf_swapped),
        paper::ECC_PP[0] / cf_swapped[0],
        e_mm,
        swapped.sheave.mass * base.excitation.eccentric.eccentricity,
        base.excitation.eccentric.eccentricity / (G63 / w),
    );
    let settle = base.sim.settle;
    let show = settle + 3.0;
    r.chart(
        "fig09_eccentric_loads.svg",
        Chart {
            title: "Fig. 9: cabin acceleration under sheave eccentricity".into(),
            x_label: "t (s)".into(),
            y_label: "cabin acceleration (m/s^2)".into(),
            series: (0..3)
                .map(|i| {
                    let mut s =
                        history_series(LOAD_NAMES[i], &runs.ecc[i].rows, settle, |r| r.cabin_acc);
                    s.points.retain(|p| p.0 <= show);
                    s
                })
                .collect(),
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulate::{with_scenario, Prepared};

    /// The steady-state solution reproduces the time integration of the imposed runout
    /// (so the centrifugal numbers come from the same model), and the centrifugal reading
    /// gives the independent review's 2.3 / 1.8 / 1.5 mm/s^2 (numpy rebuild of
    /// docs/model.md), 238 N of force.
    #[test]
    fn centrifugal_reading_pp_against_the_time_integration_and_the_review() {
        let base = Params::paper();
        let (e, w) = (0.003, 6.0 / 0.3);
        // m2 e w^2 = 198.45 x 0.003 x 400 = 238.14 N.
        let m = Model::new(&base).unwrap();
        let f = centrifugal_force(&m, e, w);
        assert!((f[m.index(Dof::SheaveCar)].re - 0.5 * 238.14).abs() < 1e-9);
        for &load in &[0.0, 1.0] {
            let mut p = with_scenario(&base, Some(crate::excitation::Scenario::Eccentric));
            p.car.load = load;
            let sim = Prepared::new(&p).unwrap().run().acc_pp;
            let m = Model::new(&p).unwrap();
            let frf = harmonic_cabin_pp(&m, &imposed_runout_force(&m, e, w), w).unwrap();
            assert!(
                (frf / sim - 1.0).abs() < 1e-3,
                "load {load}: {frf} vs {sim}"
            );
        }
        let cf = centrifugal_pp(&base).unwrap();
        eprintln!("centrifugal P-P {cf:?}");
        for (got, want) in cf.iter().zip([2.3e-3, 1.8e-3, 1.5e-3]) {
            assert!((got - want).abs() < 0.05e-3, "{cf:?}");
        }
        // m1 and m2 swapped (the girder as the bedplate): 2835 x 0.003 x 400 = 3402 N,
        // 14.3x the force; the response per newton changes too (m2 moves with y).
        let mut sw = base;
        sw.machine.mass = 198.45;
        sw.sheave.mass = 2835.0;
        let m = Model::new(&sw).unwrap();
        assert!((centrifugal_force(&m, e, w)[m.index(Dof::SheaveCar)].re - 1701.0).abs() < 1e-9);
        let cf_sw = centrifugal_pp(&sw).unwrap();
        eprintln!("swapped centrifugal P-P {cf_sw:?}");
        assert!(cf_sw
            .iter()
            .zip(&cf)
            .all(|(a, b)| a / b > 10.0 && a / b < 20.0));
        // G 6.3 at 20 rad/s: 0.315 mm; 3 mm is 9.5x that.
        assert!((0.003 / (G63 / w) - 9.5238).abs() < 1e-3);
        // A linear response: the force's P-P over the imposed runout's is the same for
        // any e.
        let mut p = base;
        p.excitation.eccentric.eccentricity = 1.2e-4;
        let small = centrifugal_pp(&p).unwrap();
        assert!((small[0] / cf[0] - 0.04).abs() < 1e-12);
    }

    /// The "racking girder" reading: swapping m1 and m2 leaves f1-f4 unchanged to 3
    /// decimals and moves f5 by 0.07 % (11.5683 -> 11.5601 Hz) and the eccentric P-P by
    /// under 3 %, so the report's verdicts do not depend on it.
    #[test]
    fn swapping_machine_and_sheave_masses_barely_moves_the_modes() {
        let f = |p: &Params| super::super::runs::frequencies(p, 5).unwrap();
        let a = f(&Params::paper());
        let mut sw = Params::paper();
        sw.machine.mass = 198.45;
        sw.sheave.mass = 2835.0;
        let b = f(&sw);
        for i in 0..4 {
            assert!(
                (a[i] - b[i]).abs() < 5e-4,
                "f{}: {} vs {}",
                i + 1,
                a[i],
                b[i]
            );
        }
        let d5 = b[4] / a[4] - 1.0;
        assert!(d5 < -5e-4 && d5 > -1e-3, "f5 {} -> {}", a[4], b[4]);
        let m = |p: &Params| {
            let mut q = with_scenario(p, Some(crate::excitation::Scenario::Eccentric));
            q.sim.duration = 4.0;
            q.sim.settle = 1.0;
            Prepared::new(&q).unwrap().run().acc_pp
        };
        let r = m(&sw) / m(&Params::paper()) - 1.0;
        assert!(r > 0.0 && r < 0.03, "{r}");
    }
}
