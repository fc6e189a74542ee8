//! Table 3: the first five natural frequencies against the paper's ADAMS and Jacobi
//! columns, the calibration of the unknown geometry to the ADAMS column, and whether the
//! fitted hoistway is one a lift of the paper's rated speed can have.

use std::fmt::Write as _;

use super::paper;
use super::runs::{frequencies, top_speed, travel_for_speed, Plan, Runs};
use super::writer::{f4, pct, ratio, table, Report};
use crate::calibrate::Calibration;
use crate::chart::{Chart, Series, Style};
use crate::error::Error;

pub(super) fn write(r: &mut Report, plan: &Plan, runs: &Runs) -> Result<(), Error> {
    frequencies_section(r, plan, &runs.calibration, &runs.calibration_building)?;
    calibration_section(r, plan, &runs.calibration, &runs.calibration_building);
    Ok(())
}

/// Mean and largest |f / f_ADAMS - 1| over the five modes.
fn errors(f: &[f64]) -> (f64, f64) {
    let e: Vec<f64> = f
        .iter()
        .zip(paper::ADAMS)
        .map(|(a, b)| (a / b - 1.0).abs())
        .collect();
    (
        e.iter().sum::<f64>() / 5.0,
        e.iter().copied().fold(0.0, f64::max),
    )
}

/// The table of the five frequencies, its two checks and its chart.
fn frequencies_section(
    r: &mut Report,
    plan: &Plan,
    calibration: &Calibration,
    building: &Calibration,
) -> Result<(), Error> {
    let f5 = frequencies(&plan.base, 5)?;
    let _ = writeln!(r.md, "## Table 3: first five natural frequencies\n");
    let rows: Vec<Vec<String>> = (0..5)
        .map(|i| {
            let e = f5.get(i).copied().unwrap_or(f64::NAN);
            let c = calibration.model_hz.get(i).copied().unwrap_or(f64::NAN);
            vec![
                format!("{}", i + 1),
                f4(paper::ADAMS[i]),
                f4(paper::JACOBI[i]),
                f4(e),
                ratio(e, paper::ADAMS[i]),
                ratio(e, paper::JACOBI[i]),
                f4(c),
                ratio(c, paper::ADAMS[i]),
            ]
        })
        .collect();
    r.md.push_str(&table(
        &[
            "mode",
            "paper ADAMS (Hz)",
            "paper Jacobi (Hz)",
            "elevib (Hz)",
            "ratio to ADAMS",
            "ratio to Jacobi",
            "elevib calibrated (Hz)",
            "calibrated / ADAMS",
        ],
        &rows,
    ));
    let (mean, max) = errors(&f5);
    r.check(
        "Table 3",
        "the model's frequencies are within 10 % of ADAMS (default geometry)",
        "max 9.44 %, mean 4.93 %".into(),
        format!("max {:.1} %, mean {:.1} %", 100.0 * max, 100.0 * mean),
        max < 0.10,
    );
    let run = &plan.base.run;
    let free = calibration.params.hoistway.travel;
    let need = travel_for_speed(run.speed, run.accel, run.jerk);
    let (mean, max) = errors(&building.model_hz);
    r.check_full_only(
        "Table 3",
        &format!(
            "... and with a calibrated geometry a {} m/s lift can have (travel >= {need:.0} m)",
            run.speed
        ),
        "max 9.44 %, mean 4.93 %".into(),
        format!(
            "max {:.1} %, mean {:.1} % (travel {:.1} m); a free fit reaches max {:.1} % only \
             at {free:.1} m of travel (at most {:.2} m/s)",
            100.0 * max,
            100.0 * mean,
            building.params.hoistway.travel,
            100.0 * errors(&calibration.model_hz).1,
            top_speed(free, run.accel, run.jerk)
        ),
        max < 0.10,
        "the calibration fits 2 of the 4 unknown lengths",
    );
    let modes: Vec<f64> = (1..=5).map(|i| i as f64).collect();
    let pts = |f: &[f64]| modes.iter().copied().zip(f.iter().copied()).collect();
    r.chart(
        "table3_frequencies.svg",
        Chart {
            title: "Table 3: natural frequencies by mode".into(),
            x_label: "mode number (-)".into(),
            y_label: "frequency (Hz)".into(),
            series: vec![
                Series::new("paper ADAMS", pts(&paper::ADAMS), Style::LinePoints),
                Series::new("paper Jacobi", pts(&paper::JACOBI), Style::LinePoints),
                Series::new("elevib (paper preset)", pts(&f5), Style::LinePoints),
                Series::new(
                    "elevib (calibrated)",
                    pts(&calibration.model_hz),
                    Style::LinePoints,
                ),
            ],
        },
    )
}

/// What the calibration to the ADAMS column fitted, how well, how unique it is, and
/// whether its hoistway could carry the paper's rated speed.
fn calibration_section(
    r: &mut Report,
    plan: &Plan,
    calibration: &Calibration,
    building: &Calibration,
) {
    let _ = writeln!(
        r.md,
        "### Calibration to the ADAMS column\n\nLeast squares on the relative frequency \
         error (Levenberg-Marquardt, bounded transform, {} starts) over the unknown \
         geometry:\n",
        calibration.starts
    );
    let rows: Vec<Vec<String>> = calibration
        .unknowns
        .iter()
        .zip(&calibration.values)
        .zip(&calibration.at_bound)
        .map(|((u, v), b)| {
            vec![
                format!("`{}`", u.key),
                format!("{} .. {}", u.min, u.max),
                format!("{v:.4}"),
                if *b { "at bound".into() } else { "".into() },
            ]
        })
        .collect();
    r.md.push_str(&table(&["unknown", "bounds", "fitted", "note"], &rows));
    let rows: Vec<Vec<String>> = (0..calibration.targets_hz.len())
        .map(|i| {
            vec![
                format!("{}", i + 1),
                f4(calibration.targets_hz[i]),
                f4(calibration.model_hz[i]),
                pct(calibration.residuals[i]),
            ]
        })
        .collect();
    r.md.push_str(&table(
        &["mode", "target ADAMS (Hz)", "fitted model (Hz)", "residual"],
        &rows,
    ));
    let _ = writeln!(
        r.md,
        "Largest residual {:.1} %; Jacobian singular values {:?} (rank {}, condition {:.3e}); \
         other optima of similar cost: {}. The fit is {}. Five frequencies cannot all be \
         matched by geometry alone: a short hoistway (ropes of roughly 10-20 m instead of \
         the 55 m default) is what brings f1 from 1.23 Hz to the paper's 2.3 Hz; the \
         remaining misfit points to unreported differences in the paper's model (rope \
         lumping, tension-sheave suspension).\n",
        100.0 * calibration.max_rel_error,
        calibration
            .singular_values
            .iter()
            .map(|s| (s * 1e4).round() / 1e4)
            .collect::<Vec<_>>(),
        calibration.rank,
        calibration.condition,
        calibration.alternatives.len(),
        if calibration.unique {
            "unique (full rank, one optimum)"
        } else {
            "not unique (rank-deficient or several optima)"
        }
    );
    let run = &plan.base.run;
    let (v, a, j) = (run.speed, run.accel, run.jerk);
    let travel = calibration.params.hoistway.travel;
    let need = travel_for_speed(v, a, j);
    let fitted = |c: &Calibration| {
        c.unknowns
            .iter()
            .zip(&c.values)
            .zip(&c.at_bound)
            .map(|((u, x), b)| {
                format!(
                    "`{}` = {x:.2}{}",
                    u.key,
                    if *b { " (at its bound)" } else { "" }
                )
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let _ = writeln!(
        r.md,
        "The fitted geometry is a fit, not a plausible building. Under elevib's own motion \
         profile (a = {a} m/s^2, j = {j} m/s^3) a trip that reaches v = {v} m/s and stops \
         again needs at least v (v/a + a/j) = {v} x ({:.3} + {:.3}) = {need:.1} m of travel; \
         a {travel:.1} m hoistway lets the car reach at most {:.2} m/s (the root of \
         v^2 + (a^2/j) v - a H = 0). With the travel held at {need:.0} m or more \
         (same unknowns, same starts) the best fit is {} with a largest residual of \
         {:.1} % ({}).\n",
        v / a,
        a / j,
        top_speed(travel, a, j),
        fitted(building),
        100.0 * building.max_rel_error,
        building
            .residuals
            .iter()
            .enumerate()
            .map(|(i, x)| format!("f{} {}", i + 1, pct(*x)))
            .collect::<Vec<_>>()
            .join(", ")
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::travel::Profile;

    #[test]
    fn travel_needed_for_the_rated_speed_against_a_hand_calculation() {
        // a = 1 m/s^2, j = 1.5 m/s^3: the jerk phases take a/j = 0.667 s and gain
        // a^2/j = 0.667 m/s together; the constant-acceleration phase adds 5.333 m/s in
        // 5.333 s, so accelerating takes 6.667 s at a mean speed of 3 m/s: 20 m, and as
        // much to stop: 40 m.
        assert!((travel_for_speed(6.0, 1.0, 1.5) - 40.0).abs() < 1e-12);
        // 12.2214 m (the fitted travel): v^2 + 0.6667 v - 12.2214 = 0,
        // v = (-0.6667 + sqrt(0.4444 + 48.8856)) / 2 = (-0.6667 + 7.0235) / 2 = 3.1784 m/s.
        let v = top_speed(12.2214, 1.0, 1.5);
        assert!((v - 3.1784).abs() < 1e-4, "{v}");
        // Below a^2/j the acceleration limit is never reached: 2 v sqrt(v/j).
        assert!(
            (travel_for_speed(0.5, 1.0, 1.5) - 2.0 * 0.5 * (0.5f64 / 1.5).sqrt()).abs() < 1e-12
        );
        // The profile itself (its own bisection) agrees on both branches.
        for (h, a, j) in [
            (40.0, 1.0, 1.5),
            (12.2214, 1.0, 1.5),
            (0.3, 1.0, 1.5),
            (25.0, 0.8, 1.2),
        ] {
            let pr = Profile::new(h, 100.0, a, j).unwrap();
            let v = top_speed(h, a, j);
            assert!(
                (pr.peak_speed / v - 1.0).abs() < 1e-9,
                "{h}: {} vs {v}",
                pr.peak_speed
            );
            assert!((travel_for_speed(v, a, j) / h - 1.0).abs() < 1e-12);
        }
        // Exactly 40 m reaches 6 m/s; a little less does not.
        assert!((Profile::new(40.0, 6.0, 1.0, 1.5).unwrap().peak_speed - 6.0).abs() < 1e-12);
        // 39.9 m: (-0.6667 + sqrt(0.4444 + 159.6)) / 2 = 5.9917 m/s.
        assert!(Profile::new(39.9, 6.0, 1.0, 1.5).unwrap().peak_speed < 5.995);
    }
}
