//! Fig. 15: car-side hoist rope stress against the load ratio (static and under all
//! excitations), and whether it is steepest on 0-0.2 as the paper says.

use std::fmt::Write as _;

use super::paper;
use super::runs::{section, static_hoist_car_top, Plan, Runs};
use super::writer::{ratio, table, Report};
use crate::chart::{Chart, Series, Style};
use crate::error::Error;
use crate::model::dofs::RopeSection;

pub(super) fn write(r: &mut Report, plan: &Plan, runs: &Runs) -> Result<(), Error> {
    let base = &plan.base;
    let loads = &plan.fig15_loads;
    let stat: Vec<f64> = loads
        .iter()
        .map(|&l| {
            let mut q = *base;
            q.car.load = l;
            static_hoist_car_top(&q)
        })
        .collect::<Result<_, _>>()?;
    let dynmax: Vec<f64> = runs
        .comb
        .iter()
        .map(|c| section(&c.metrics, RopeSection::HoistCar).1)
        .collect();
    let _ = writeln!(
        r.md,
        "## Fig. 15: car-side hoist rope stress vs load ratio\n"
    );
    let rows: Vec<Vec<String>> = loads
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let pv = if *l == 0.0 {
                paper::FIG15[0]
            } else if (*l - 0.2).abs() < 1e-9 {
                paper::FIG15[1]
            } else {
                f64::NAN
            };
            vec![
                format!("{l:.1}"),
                if pv.is_finite() {
                    format!("{pv:.0}")
                } else {
                    "-".into()
                },
                format!("{:.1}", stat[i]),
                format!("{:.1}", dynmax[i]),
                ratio(dynmax[i], pv),
            ]
        })
        .collect();
    r.md.push_str(&table(
        &[
            "load ratio",
            "paper (MPa)",
            "elevib static (MPa)",
            "elevib combined max (MPa)",
            "ratio",
        ],
        &rows,
    ));
    let slope = |y: &[f64], a: f64, b: f64| {
        let ia = loads.iter().position(|&l| (l - a).abs() < 1e-9);
        let ib = loads.iter().position(|&l| (l - b).abs() < 1e-9);
        match (ia, ib) {
            (Some(i), Some(j)) => (y[j] - y[i]) / (b - a),
            _ => f64::NAN,
        }
    };
    let (lo_s, hi_s) = (slope(&dynmax, 0.0, 0.2), slope(&dynmax, 0.8, 1.0));
    let (lo_st, hi_st) = (slope(&stat, 0.0, 0.2), slope(&stat, 0.8, 1.0));
    let idx = |a: f64| loads.iter().position(|&l| (l - a).abs() < 1e-9);
    let w0_q = match (idx(0.0), idx(1.0)) {
        (Some(i), Some(j)) => stat[i] / (stat[j] - stat[i]),
        _ => f64::NAN,
    };
    let paper_w0_q = paper_no_load_over_payload();
    r.check_noted(
        "Fig. 15",
        "stress is most sensitive to load on 0-0.2 (150 -> 300 MPa there)",
        "750 MPa per unit load on 0-0.2, levelling off on 0.8-1".into(),
        format!(
            "combined {lo_s:.0} vs {hi_s:.0} MPa per unit load (static {lo_st:.0} vs {hi_st:.0})"
        ),
        lo_s > 1.2 * hi_s,
        &format!(
            "the paper's stresses contradict its masses whatever the rope area: no-load \
             stress / payload increment is W0/Q = {w0_q:.2} with Table 2, {paper_w0_q:.2} \
             from its Fig. 15 and Table 4"
        ),
    );
    let (ropes, area) = (base.hoist_rope.count as f64, base.hoist_rope.area);
    let dsigma = 1e6 * (paper::FIG15[1] - paper::FIG15[0]);
    let q = rated_load_for_rise(dsigma, 0.2, ropes, area);
    let _ = writeln!(
        r.md,
        "\nThe static stress of a linear model is linear in the load (the payload adds \
         g Q / (N A) = {:.0} MPa per unit load ratio), and the dynamic part barely changes, \
         so \"steepest on 0-0.2\" cannot follow from the paper's own equations; its red \
         curve is a spline through a few points. A rise of {:.0} MPa over 0.2 of the rated \
         load needs {:.0} MPa x {} x {:.1e} m^2 = {:.1} kN more on the ropes, i.e. \
         {:.2} t of added payload and a rated load of {:.1} t (elevib's Q, inferred from \
         Table 2's counterweight, is {:.1} t).\n\n\
         The paper also contradicts itself independently of the rope area: the no-load \
         stress over the payload's increment is W0 / Q (both divide by the same N A), \
         {w0_q:.2} with Table 2's masses (W0 = frame + cabin + car-side ropes + half the \
         tension sheave); Fig. 15's {:.0} MPa at no load and Table 4's {:.1} MPa (mid \
         eccentric range) at full load give {:.0} / {:.1} = {paper_w0_q:.2}.\n",
        crate::params::GRAVITY * base.car.rated_load / (ropes * area) * 1e-6,
        1e-6 * dsigma,
        1e-6 * dsigma,
        ropes,
        area,
        1e-3 * dsigma * ropes * area,
        1e-3 * 0.2 * q,
        1e-3 * q,
        1e-3 * base.car.rated_load,
        paper::FIG15[0],
        paper_full_load_stress(),
        paper::FIG15[0],
        paper_full_load_stress() - paper::FIG15[0],
    );
    let zip = |y: &[f64]| loads.iter().copied().zip(y.iter().copied()).collect();
    r.chart(
        "fig15_stress_load.svg",
        Chart {
            title: "Fig. 15: car-side hoist rope stress vs load".into(),
            x_label: "load ratio (-)".into(),
            y_label: "stress (MPa)".into(),
            series: vec![
                Series::new("static (free)", zip(&stat), Style::LinePoints),
                Series::new("combined excitations, max", zip(&dynmax), Style::LinePoints),
                Series::new(
                    "paper (0 and 0.2)",
                    vec![(0.0, paper::FIG15[0]), (0.2, paper::FIG15[1])],
                    Style::Points,
                ),
            ],
        },
    )
}

/// Rated load whose fraction `dload` raises the static stress of `ropes` ropes of area
/// `area` by `dsigma` (Pa): dsigma N A / (g dload), kg.
pub(super) fn rated_load_for_rise(dsigma: f64, dload: f64, ropes: f64, area: f64) -> f64 {
    dsigma * ropes * area / (crate::params::GRAVITY * dload)
}

/// The paper's full-load stress of the car-side hoist rope, MPa: the middle of Table 4's
/// eccentric range (a steady harmonic swings about its static value).
pub(super) fn paper_full_load_stress() -> f64 {
    0.5 * (paper::TABLE4[0].3 + paper::TABLE4[0].4)
}

/// The paper's no-load stress over the payload's stress increment (Fig. 15 at no load,
/// Table 4 at full load).
pub(super) fn paper_no_load_over_payload() -> f64 {
    paper::FIG15[0] / (paper_full_load_stress() - paper::FIG15[0])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;

    #[test]
    fn payload_implied_by_the_papers_stress_rise() {
        // 150e6 Pa x 15 x 1.2e-5 m^2 = 27 000 N = 2753.2 kg x 9.80665; that is 0.2 of a
        // rated load of 13 766 kg.
        let q = rated_load_for_rise(150e6, 0.2, 15.0, 1.2e-5);
        assert!((q - 27_000.0 / (9.80665 * 0.2)).abs() < 1e-9);
        assert!((q - 13_766.1).abs() < 0.1, "{q}");
        assert!((0.2 * q - 2753.2).abs() < 0.1);
    }

    #[test]
    fn no_load_stress_over_payload_increment_paper_against_masses() {
        // The paper: 150 / ((686 + 715) / 2 - 150) = 150 / 550.5 = 0.2725.
        assert!((paper_no_load_over_payload() - 150.0 / 550.5).abs() < 1e-12);
        // Table 2 at z = 50 m: W0 = 1805 + 2282 + 7 x 0.878 x 53 (comp_car) + 1260 / 2
        // + 15 x 0.494 x 55 (hoist_car) = 5450.288 kg; W0 / Q = 5450.288 / 1600 = 3.4064.
        let p = Params::paper();
        let at = |load: f64| {
            let mut q = p;
            q.car.load = load;
            super::super::runs::static_hoist_car_top(&q).unwrap()
        };
        let ratio = at(0.0) / (at(1.0) - at(0.0));
        assert!((ratio - 5450.288 / 1600.0).abs() < 1e-9, "{ratio}");
    }
}
