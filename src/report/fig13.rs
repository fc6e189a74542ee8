//! Fig. 13: cabin acceleration at guide-rail joints at 2 and 6 m/s, no load (the rise of
//! the peak with speed).

use std::fmt::Write as _;

use super::paper;
use super::runs::{Plan, Runs};
use super::writer::{f4, history_series, pct, ratio, table, Report};
use crate::chart::Chart;
use crate::error::Error;

pub(super) fn write(r: &mut Report, plan: &Plan, runs: &Runs) -> Result<(), Error> {
    let rail = &runs.rail;
    let rpk = [rail[0].metrics.acc_peak, rail[1].metrics.acc_peak];
    let rrise = rpk[1] / rpk[0] - 1.0;
    let _ = writeln!(
        r.md,
        "## Fig. 13: rail joints (dh = {} mm) at 2 and 6 m/s, no load\n",
        1e3 * plan.base.excitation.rail.step
    );
    r.md.push_str(&table(
        &["quantity", "paper", "elevib", "ratio"],
        &[
            vec![
                "peak at 2 m/s (m/s^2)".into(),
                "-".into(),
                f4(rpk[0]),
                "-".into(),
            ],
            vec![
                "peak at 6 m/s (m/s^2)".into(),
                f4(paper::TABLE4[2].1),
                f4(rpk[1]),
                ratio(rpk[1], paper::TABLE4[2].1),
            ],
            vec![
                "peak rise 2 -> 6 m/s".into(),
                pct(paper::RAIL_RISE),
                pct(rrise),
                ratio(rrise, paper::RAIL_RISE),
            ],
        ],
    ));
    r.check(
        "Fig. 13",
        "the rail-joint peak rises with speed (about +18 % from 2 to 6 m/s)",
        "+18 %".into(),
        pct(rrise),
        rrise > 0.0,
    );
    let _ = writeln!(
        r.md,
        "\nThe joint step dh is assumed (the paper gives none; it was chosen so the 6 m/s \
         peak is near Table 4), so only the rise is a check. The rise comes from the \
         shorter pulse (l_j / v) and the c u' term growing with v. The joint enters as the \
         paper writes it, k3 u + c3 u' on the cabin and k4 u + c4 u' on the frame: a net \
         external force on the car with no reaction on the rail (a guide shoe pushed by a \
         joint pushes back on it), so part of it accelerates the whole rope loop. elevib \
         keeps that reading to stay with the paper; a base-excitation model of the joint \
         would differ.\n"
    );
    let settle = plan.base.sim.settle;
    r.chart(
        "fig13_rail.svg",
        Chart {
            title: "Fig. 13: cabin acceleration at rail joints".into(),
            x_label: "t (s)".into(),
            y_label: "cabin acceleration (m/s^2)".into(),
            series: vec![
                history_series("2 m/s", &rail[0].rows, settle, |r| r.cabin_acc),
                history_series("6 m/s", &rail[1].rows, settle, |r| r.cabin_acc),
            ],
        },
    )
}
