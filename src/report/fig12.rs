//! Fig. 12: cabin acceleration under the reverse braking torque at three loads (the peak
//! and how it changes with the load at a fixed torque), in both readings of the torque:
//! added to the motor's holding torque, and a machine brake's with the motor torque off.

use std::fmt::Write as _;

use super::paper;
use super::runs::{Plan, Runs, LOADS, LOAD_NAMES};
use super::writer::{f4, history_series, pct, ratio, table, Report};
use crate::chart::Chart;
use crate::error::Error;
use crate::excitation::{braking_peak_torque, out_of_balance_torque};
use crate::params::{BrakeReading, Params};

/// Brake torque M, N m, at which the machine-brake reading's peak rises by `rise` from no
/// load to full load. Peaks are linear in the net torque: peak(load) = |M + d T(load)|
/// k(load), with d T the imbalance acting with the brake and k the peak per N m of the
/// added reading. Solved with both net torques positive (the brake stops the car at
/// either load); `None` when no such M exists.
pub(super) fn machine_brake_torque_for_rise(
    rise: f64,
    imbalance: [f64; 2],
    per_newton_metre: [f64; 2],
) -> Option<f64> {
    let ([t0, t1], [k0, k1]) = (imbalance, per_newton_metre);
    let r = 1.0 + rise;
    let den = k1 - r * k0;
    let m = (r * k0 * t0 - k1 * t1) / den;
    (den != 0.0 && m.is_finite() && m + t0 > 0.0 && m + t1 > 0.0).then_some(m)
}

/// The imbalance acting with the brake at each report load, N m (dir (W_car - W_cwt) g r1).
fn imbalance_with_brake(base: &Params) -> [f64; 3] {
    LOADS.map(|load| {
        let mut p = *base;
        p.car.load = load;
        p.run.direction.sign() * out_of_balance_torque(&p)
    })
}

pub(super) fn write(r: &mut Report, plan: &Plan, runs: &Runs) -> Result<(), Error> {
    let base = &plan.base;
    let m_max = base.excitation.braking.torque_max;
    let peaks = |c: &[super::runs::CaseResult]| -> Vec<f64> {
        c.iter().map(|c| c.metrics.acc_peak).collect()
    };
    let (bpk, mpk) = (peaks(&runs.brk), peaks(&runs.brk_machine));
    let bdur: Vec<f64> = runs
        .brk
        .iter()
        .map(|c| c.metrics.vib_duration_s.unwrap_or(f64::NAN))
        .collect();
    let dt = imbalance_with_brake(base);
    let m_eff: Vec<f64> = LOADS
        .iter()
        .map(|&load| {
            let mut p = *base;
            p.car.load = load;
            p.excitation.braking.reading = BrakeReading::MachineBrake;
            braking_peak_torque(&p)
        })
        .collect();
    tables(r, m_max, [&bpk, &mpk], &bdur, &dt, &m_eff);
    let rise = bpk[2] / bpk[0] - 1.0;
    let rise_m = mpk[2] / mpk[0] - 1.0;
    r.check(
        "Fig. 12",
        "the braking peak is higher at full load than at no load (about +15 %)",
        "+15 %".into(),
        pct(rise),
        rise > 0.0,
    );
    let k = [bpk[0] / m_max, bpk[2] / m_max];
    let m_for = machine_brake_torque_for_rise(paper::BRAKING_RISE, [dt[0], dt[2]], k);
    let m_for_text = match m_for {
        Some(m) => format!(
            "a brake torque of {m:.0} N m would give +15 % in this reading, with peaks of \
             {:.2} / {:.2} m/s^2 at no / full load, {:.0}x Table 4's {} m/s^2",
            (m + dt[0]) * k[0],
            (m + dt[2]) * k[1],
            (m + dt[2]) * k[1] / paper::TABLE4[1].1,
            paper::TABLE4[1].1
        ),
        None => "no brake torque gives +15 % in this reading".into(),
    };
    // "About +15 %": the machine-brake reading gets the sign by construction (the
    // imbalance grows with the load), so only a rise of the paper's size would support it.
    let size = rise_m / paper::BRAKING_RISE;
    r.check_noted(
        "Fig. 12",
        "... with the torque read as a machine brake's (motor torque off): a rise of the \
         paper's size (within 2x)",
        "+15 %".into(),
        pct(rise_m),
        (0.5..=2.0).contains(&size),
        &format!("the sign holds, at {size:.0}x the paper's rise; {m_for_text}"),
    );
    let _ = writeln!(
        r.md,
        "\nAdded: with a given torque the rigid-body deceleration is M_b / (r1 m_eq) and \
         m_eq grows with the payload, so a torque-driven linear model gives a *lower* peak \
         at full load ({}).\n\n\
         Machine brake: the static out-of-balance torque is +-(Q/2) g r1 (the counterweight \
         balances half the rated load): {:.0} N m empty and {:.0} N m full, larger than the \
         assumed M_max = {m_max} N m. The imbalance then dominates and flips the load trend \
         ({}), but far past the paper's: the empty car's net torque is {:.0} N m, the brake \
         cannot even hold it (a machine brake must hold the out-of-balance torque), and \
         {m_for_text}.\n\n\
         Which reading the paper's numbers support: its peak level (Table 4, {} m/s^2 at \
         M_max = {m_max} N m) is the added reading's ({:.3} - {:.3} m/s^2), not the \
         machine brake's ({:.3} - {:.3}); its +15 % is neither's: the added reading has \
         the wrong sign, and the machine brake the right sign at {:.0}x the size, or the \
         size only at a torque whose peak is far above Table 4. The +15 % needs a torque \
         that grows with the load more gently (e.g. a brake sized to a fixed deceleration) \
         or the nonlinear effects the paper invokes, none of which its equations contain.\n",
        pct(rise),
        dt[0].abs(),
        dt[2].abs(),
        pct(rise_m),
        m_eff[0],
        paper::TABLE4[1].1,
        bpk[2].min(bpk[0]),
        bpk[2].max(bpk[0]),
        mpk[0].min(mpk[2]),
        mpk[0].max(mpk[2]),
        rise_m / paper::BRAKING_RISE,
    );
    chart(r, runs, base.sim.settle)
}

/// The two readings' peaks at the three loads, and the paper's figures beside them.
fn tables(
    r: &mut Report,
    m_max: f64,
    peaks: [&[f64]; 2],
    bdur: &[f64],
    dt: &[f64; 3],
    m_eff: &[f64],
) {
    let [bpk, mpk] = peaks;
    let _ = writeln!(
        r.md,
        "## Fig. 12: reverse braking torque (M_max = {m_max} N m) at three loads\n\n\
         Two readings of the torque. *Added* (elevib's default, \
         `excitation.braking.reading = added`): M_b acts on top of the motor's torque, \
         which keeps holding the static out-of-balance torque, so M_b alone drives the \
         event. *Machine brake* (`machine_brake`): the motor's torque is taken off as the \
         brake's builds up, so the gravity imbalance (W_car - W_cwt) g r1 acts beside M_b \
         (taken with the brake's time shape; the brake holds the car after the event), a \
         net M_eff = M_max + dir (W_car - W_cwt) g r1.\n"
    );
    let rows: Vec<Vec<String>> = (0..3)
        .map(|i| {
            vec![
                LOAD_NAMES[i].into(),
                f4(bpk[i]),
                pct(bpk[i] / bpk[0] - 1.0),
                f4(bdur[i]),
                format!("{:.0}", dt[i]),
                format!("{:.0}", m_eff[i]),
                f4(mpk[i]),
                pct(mpk[i] / mpk[0] - 1.0),
            ]
        })
        .collect();
    r.md.push_str(&table(
        &[
            "load",
            "added: peak (m/s^2)",
            "added: change vs no load",
            "added: duration (s)",
            "imbalance with the brake (N m)",
            "machine brake: M_eff (N m)",
            "machine brake: peak (m/s^2)",
            "machine brake: change vs no load",
        ],
        &rows,
    ));
    let rise = bpk[2] / bpk[0] - 1.0;
    let rise_m = mpk[2] / mpk[0] - 1.0;
    r.md.push_str(&table(
        &["quantity", "paper", "elevib", "ratio"],
        &[
            vec![
                "peak rise no -> full load, added".into(),
                pct(paper::BRAKING_RISE),
                pct(rise),
                ratio(rise, paper::BRAKING_RISE),
            ],
            vec![
                "peak rise no -> full load, machine brake".into(),
                pct(paper::BRAKING_RISE),
                pct(rise_m),
                ratio(rise_m, paper::BRAKING_RISE),
            ],
            vec![
                "peak, no / full load, added (m/s^2)".into(),
                format!("{} (Table 4)", paper::TABLE4[1].1),
                format!("{:.3} / {:.3}", bpk[0], bpk[2]),
                format!(
                    "{} / {}",
                    ratio(bpk[0], paper::TABLE4[1].1),
                    ratio(bpk[2], paper::TABLE4[1].1)
                ),
            ],
            vec![
                "peak, no / full load, machine brake (m/s^2)".into(),
                format!("{} (Table 4)", paper::TABLE4[1].1),
                format!("{:.3} / {:.3}", mpk[0], mpk[2]),
                format!(
                    "{} / {}",
                    ratio(mpk[0], paper::TABLE4[1].1),
                    ratio(mpk[2], paper::TABLE4[1].1)
                ),
            ],
        ],
    ));
}

/// Both readings' cabin acceleration at the three loads.
fn chart(r: &mut Report, runs: &Runs, settle: f64) -> Result<(), Error> {
    let mut series: Vec<_> = (0..3)
        .map(|i| history_series(LOAD_NAMES[i], &runs.brk[i].rows, settle, |r| r.cabin_acc))
        .collect();
    series.extend((0..3).map(|i| {
        history_series(
            &format!("{}, machine brake", LOAD_NAMES[i]),
            &runs.brk_machine[i].rows,
            settle,
            |r| r.cabin_acc,
        )
    }));
    r.chart(
        "fig12_braking.svg",
        Chart {
            title: "Fig. 12: cabin acceleration under reverse braking torque".into(),
            x_label: "t (s)".into(),
            y_label: "cabin acceleration (m/s^2)".into(),
            series,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The torque for +15 % by hand: with the added reading's peaks per N m k0, k1
    /// (k1 / k0 = 0.896) and the imbalance -2354.77 / +2352.42 N m,
    /// (M + 2352.42) 0.896 = 1.15 (M - 2354.77), M = (1.15 x 2354.77 + 0.896 x 2352.42)
    /// / (1.15 - 0.896) = 18 960 N m; the paper preset's imbalance with the brake at the
    /// report loads is that of the hand calculation of `model::geometry`.
    #[test]
    fn machine_brake_torque_for_the_papers_rise() {
        let (k0, k1) = (1.0, 0.896);
        let m = machine_brake_torque_for_rise(0.15, [-2354.77, 2352.42], [k0, k1]).unwrap();
        let want = (1.15 * 2354.77 + 0.896 * 2352.42) / (1.15 - 0.896);
        assert!((m - want).abs() < 1e-6, "{m} vs {want}");
        assert!(((m + 2352.42) * k1 / ((m - 2354.77) * k0) - 1.15).abs() < 1e-12);
        // A rise the linear peaks cannot reach with both net torques positive: none.
        assert!(machine_brake_torque_for_rise(-0.5, [-2354.77, 2352.42], [k0, k1]).is_none());
        let t = imbalance_with_brake(&Params::paper());
        assert!(
            (t[0] + 2354.773).abs() < 1e-3 && (t[2] - 2352.420).abs() < 1e-3,
            "{t:?}"
        );
    }
}
