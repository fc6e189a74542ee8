use elevib::excitation::Scenario;
fn main() {
    for sc in [
        Scenario::Eccentric,
        Scenario::Braking,
        Scenario::Rail,
        Scenario::Combined,
    ] {
        for load in [0.0, 0.5, 1.0] {
            let mut p = elevib::Params::paper();
            p.car.load = load;
            let t = std::time::Instant::now();
            let prep =
                elevib::simulate::Prepared::new(&elevib::simulate::with_scenario(&p, Some(sc)))
                    .unwrap();
            let t1 = t.elapsed();
            let m = prep.run();
            let t2 = t.elapsed();
            println!(
                "{:?} load {load}: slots {} maxdt {:.2e} dt {:.2e} steps {} prep {:?} run {:?}",
                sc,
                prep.reduced.slots(),
                prep.reduced.max_stable_dt,
                m.dt,
                m.steps,
                t1,
                t2 - t1
            );
            println!("   pp {:.4} peak {:.4} rms {:.4} wk {:.4}/{:.4} f {:?} dur {:?} smax {:.1} smin {:.1} dpp {:.2} sf {:.2}", m.acc_pp, m.acc_peak, m.acc_rms, m.acc_wk_max_pp, m.acc_wk_a95_pp, m.dominant_freq_hz, m.vib_duration_s, m.stress_max_mpa, m.stress_min_mpa, m.stress_dyn_pp_mpa, m.safety_factor_min);
        }
    }
}
