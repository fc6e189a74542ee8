//! Table 4: peak acceleration, vibration duration and stress range per excitation at
//! 6 m/s, no load and full load (the orderings the paper draws from it).

use std::fmt::Write as _;

use super::paper;
use super::runs::{section, Plan, Runs};
use super::writer::{f4, ratio, table, Report};
use crate::metrics::Metrics;
use crate::model::dofs::RopeSection;

pub(super) fn write(r: &mut Report, plan: &Plan, runs: &Runs) {
    let (ecc, brk, rail) = (&runs.ecc, &runs.brk, &runs.rail);
    let _ = writeln!(
        r.md,
        "## Table 4: responses per excitation at 6 m/s\n\nelevib at no load (the paper's \
         Figs. 12-13) and at full load (its Fig. 14); stresses are the car-side hoist rope's \
         total range.\n"
    );
    let t4 = [(&ecc[0], &ecc[2]), (&brk[0], &brk[2]), (&rail[1], &rail[2])];
    let mut rows = Vec::new();
    for ((name, pa, pd, smin, smax), (c0, c1)) in paper::TABLE4.iter().zip(t4) {
        let (m0, m1) = (&c0.metrics, &c1.metrics);
        rows.push(vec![
            format!("{name}: peak acc (m/s^2)"),
            f4(*pa),
            f4(m0.acc_peak),
            f4(m1.acc_peak),
            ratio(m0.acc_peak, *pa),
        ]);
        let d = |m: &Metrics| {
            m.vib_duration_s
                .map_or("continuous".into(), |d| format!("{d:.2}"))
        };
        rows.push(vec![
            format!("{name}: duration (s)"),
            if pd.is_finite() {
                format!("{pd}")
            } else {
                "continuous".into()
            },
            d(m0),
            d(m1),
            m0.vib_duration_s.map_or("-".into(), |x| ratio(x, *pd)),
        ]);
        let (l0, h0, _) = section(m0, RopeSection::HoistCar);
        let (l1, h1, _) = section(m1, RopeSection::HoistCar);
        rows.push(vec![
            format!("{name}: stress (MPa)"),
            format!("{smin:.0} - {smax:.0}"),
            format!("{l0:.0} - {h0:.0}"),
            format!("{l1:.0} - {h1:.0}"),
            ratio(h1, *smax),
        ]);
    }
    r.md.push_str(&table(
        &[
            "quantity",
            "paper",
            "elevib no load",
            "elevib full load",
            "ratio (no load; stress: full load max)",
        ],
        &rows,
    ));
    let peaks = [
        ecc[0].metrics.acc_peak,
        brk[0].metrics.acc_peak,
        rail[1].metrics.acc_peak,
    ];
    // The eccentric peak at the runout that gives the paper's Fig. 9 P-P (linear in e).
    let e_paper = paper::ECC_PP[0] / ecc[0].metrics.acc_pp;
    let ecc_at_paper = peaks[0] * e_paper;
    r.check_noted(
        "Table 4",
        "peak acceleration ordering: rail > braking > eccentric",
        "0.854 > 0.528 > 0.0446 m/s^2".into(),
        format!("{:.3} > {:.3} > {:.3} m/s^2", peaks[2], peaks[1], peaks[0]),
        peaks[2] > peaks[1] && peaks[1] > peaks[0],
        &format!(
            "the 3 mm imposed runout puts the eccentric level {:.0}x above the paper's; at \
             the {:.2} mm that gives its Fig. 9 P-P the eccentric peak is {ecc_at_paper:.3} \
             m/s^2 and the ordering holds; the paper's 0.0446 m/s^2 \"peak\" is its Fig. 9 \
             P-P (46.6 mm/s^2), not half of it",
            paper::ECC_PP[0].recip() * ecc[0].metrics.acc_pp,
            1e3 * plan.base.excitation.eccentric.eccentricity * e_paper
        ),
    );
    let (db, dr) = (
        brk[0].metrics.vib_duration_s.unwrap_or(f64::NAN),
        rail[1].metrics.vib_duration_s.unwrap_or(f64::NAN),
    );
    r.check(
        "Table 4",
        "braking vibration lasts far longer than a rail-joint event",
        "4 s vs 0.3 s".into(),
        format!("{db:.2} s vs {dr:.3} s"),
        db > 3.0 * dr,
    );
    let _ = writeln!(
        r.md,
        "\nThe eccentric peak is {:.1}x the paper's, against {:.1}x on Fig. 9's P-P: the \
         paper's Table 4 peak (0.0446 m/s^2) is within 5 % of its own Fig. 9 P-P (46.6 mm/s^2), \
         while the peak of a steady harmonic is half its P-P (elevib: {:.3} and {:.3} m/s^2), \
         so the paper's table and figure disagree by a factor of two between themselves. The \
         rail-joint duration is how long the car rings after a joint: from the end of the \
         first pulse until the cabin acceleration stays below 10 % of its peak after it, \
         within one joint interval ({dr:.2} s here, of the order of the paper's 0.3 s; \
         during the pulse the joint force's feedthrough dominates and would give the \
         pulse length).\n",
        ecc[0].metrics.acc_peak / paper::TABLE4[0].1,
        ecc[0].metrics.acc_pp / paper::ECC_PP[0],
        ecc[0].metrics.acc_peak,
        ecc[0].metrics.acc_pp,
    );
}
