//! Fig. 14: car-side hoist rope stress under each excitation at full load (dynamic P-P
//! ordering, total range, and why the paper's totals are twice elevib's).

use std::fmt::Write as _;

use super::paper;
use super::runs::{section, static_hoist_car_top, Plan, Runs};
use super::writer::{history_series, ratio, table, Report};
use crate::chart::Chart;
use crate::error::Error;
use crate::model::dofs::RopeSection;
use crate::model::en81::STEEL_DENSITY;

pub(super) fn write(r: &mut Report, plan: &Plan, runs: &Runs) -> Result<(), Error> {
    let _ = writeln!(
        r.md,
        "## Fig. 14: hoist rope (car side) stress under each excitation, full load\n"
    );
    let full_static = {
        let mut q = plan.base;
        q.car.load = 1.0;
        static_hoist_car_top(&q)?
    };
    let full = [
        (&runs.brk[2], "braking"),
        (&runs.ecc[2], "eccentric"),
        (&runs.rail[2], "rail"),
    ];
    let rows: Vec<Vec<String>> = full
        .iter()
        .zip(paper::STRESS_PP)
        .map(|((c, name), ppp)| {
            let (lo, hi, dpp) = section(&c.metrics, RopeSection::HoistCar);
            vec![
                name.to_string(),
                format!("{ppp:.0}"),
                format!("{dpp:.1}"),
                ratio(dpp, ppp),
                format!("{lo:.0} - {hi:.0}"),
            ]
        })
        .collect();
    r.md.push_str(&table(
        &[
            "excitation",
            "paper dynamic P-P (MPa)",
            "elevib dynamic P-P (MPa)",
            "ratio",
            "elevib total range (MPa)",
        ],
        &rows,
    ));
    let dpp: Vec<f64> = full
        .iter()
        .map(|(c, _)| section(&c.metrics, RopeSection::HoistCar).2)
        .collect();
    r.check(
        "Fig. 14",
        "stress P-P ordering: rail > eccentric > braking",
        "> 60, ~50, > 40 MPa".into(),
        format!(
            "rail {:.1}, eccentric {:.1}, braking {:.1} MPa",
            dpp[2], dpp[1], dpp[0]
        ),
        dpp[2] > dpp[1] && dpp[1] > dpp[0],
    );
    let (h, c) = (&plan.base.hoist_rope, &plan.base.comp_rope);
    let _ = writeln!(
        r.md,
        "\nThe paper's total stresses (680-740 MPa) are about twice elevib's: with Table 2 \
         (15 ropes of 1.2e-5 m^2; frame + cabin + load + compensation rope + half the tension \
         sheave hanging on the car side) the static stress at the top of the car-side hoist \
         rope is {:.0} MPa at full load. The paper must have used a smaller metallic area or \
         fewer ropes than it lists. Table 2's areas fit neither rope's mass per metre: \
         {} kg/m on {:.1e} m^2 is {:.0} kg/m^3 for the hoist rope and {} kg/m on {:.1e} m^2 \
         is {:.0} kg/m^3 for the compensation rope, {:.1}x and {:.1}x the {:.0} kg/m^3 of \
         steel. Its dynamic P-P values are also larger; the rail-joint \
         stress in elevib is small because the joint pulse acts on the cabin and frame, \
         which the hitch springs and the long rope isolate from the rope.\n",
        full_static,
        h.density,
        h.area,
        h.density / h.area,
        c.density,
        c.area,
        c.density / c.area,
        h.density / h.area / STEEL_DENSITY,
        c.density / c.area / STEEL_DENSITY,
        STEEL_DENSITY,
    );
    let settle = plan.base.sim.settle;
    r.chart(
        "fig14_stress.svg",
        Chart {
            title: "Fig. 14: car-side hoist rope stress, full load".into(),
            x_label: "t (s)".into(),
            y_label: "max stress along the rope (MPa)".into(),
            series: full
                .iter()
                .map(|(c, name)| history_series(name, &c.rows, settle, |r| r.stress_mpa[0]))
                .collect(),
        },
    )
}
