//! The default modal cut-off (`sim.f_cut = "auto"`, docs/model.md 5a) against the
//! untruncated model (`sim.f_cut = "none"`): every metric of every scenario, near an end of
//! travel (where the cut-off removes the stiff short-rope modes) and at mid travel with
//! more segments. Kept small for a 2-core CI: short runs at positions where the
//! untruncated model still takes a manageable step.

use elevib::excitation::Scenario;
use elevib::metrics::Metrics;
use elevib::params::ModalCut;
use elevib::simulate::{with_scenario, Prepared};
use elevib::Params;

/// Relative tolerance of every metric but the stresses and the dominant frequency.
const REL: f64 = 1e-3;
/// Absolute tolerance of the stresses, MPa.
const STRESS_MPA: f64 = 0.05;
/// The dominant frequency is the interpolated peak of a 3 s spectrum: it moves by up to
/// 2e-3 with the step alone (the decimated record's sample instants follow dt) in these
/// short runs; at the default 10 s it is within 1e-4 (scripts/truncation-accuracy.sh).
const DOMINANT_REL: f64 = 3e-3;

fn metrics(p: &Params, cut: ModalCut) -> (Metrics, usize, u64) {
    let mut q = *p;
    q.sim.f_cut = cut;
    let prepared = Prepared::new(&q).expect("valid variant");
    let (slots, steps) = (prepared.reduced.slots(), prepared.grid.steps);
    (prepared.run(), slots, steps)
}

#[test]
fn the_default_cut_off_keeps_every_metric_of_the_untruncated_model() {
    let names: Vec<&str> = Metrics::names().collect();
    for (position, segments) in [(95.0, 5), (50.0, 20)] {
        for scenario in [
            Scenario::Eccentric,
            Scenario::Braking,
            Scenario::Rail,
            Scenario::Combined,
        ] {
            let mut p = with_scenario(&Params::paper(), Some(scenario));
            p.hoistway.position = position;
            p.hoistway.segments = segments;
            p.sim.duration = 4.0;
            p.sim.settle = 1.0;
            let (full, full_slots, full_steps) = metrics(&p, ModalCut::Off);
            let (cut, cut_slots, cut_steps) = metrics(&p, ModalCut::Auto);
            assert!(cut_slots < full_slots && cut_steps < full_steps);
            eprintln!(
                "z {position} n {segments} {scenario:?}: slots {full_slots} -> {cut_slots}, \
                 steps {full_steps} -> {cut_steps}"
            );
            for ((name, a), b) in names.iter().zip(full.values()).zip(cut.values()) {
                let (Some(a), Some(b)) = (a, b) else {
                    assert_eq!(a.is_some(), b.is_some(), "{name}: present in one only");
                    continue;
                };
                if *name == "dt" || *name == "steps" {
                    continue;
                }
                let (err, tol) = if name.ends_with("_mpa") {
                    ((a - b).abs(), STRESS_MPA)
                } else if *name == "dominant_freq_hz" {
                    ((a - b).abs() / a.abs(), DOMINANT_REL)
                } else {
                    ((a - b).abs() / a.abs().max(1e-300), REL)
                };
                assert!(
                    err <= tol,
                    "z {position} n {segments} {scenario:?} {name}: {a} (none) vs {b} (auto): {err:.2e} > {tol:.0e}"
                );
            }
        }
    }
}
