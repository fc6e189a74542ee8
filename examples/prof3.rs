use std::time::Instant;
fn main() {
    let mut q = elevib::Params::paper(); q.sim.dt = Some(1e-3);
    let prep1 = elevib::simulate::Prepared::new(&q).unwrap();
    let mut acc = elevib::metrics::Accumulator::new(); let mut sc = elevib::integrate::Scratch::default();
    let mut best = f64::INFINITY;
    for _ in 0..40 { let t = Instant::now(); std::hint::black_box(prep1.run_with(&mut acc, &mut sc)); best = best.min(t.elapsed().as_secs_f64()); }
    let mut bestp = f64::INFINITY;
    let p = elevib::Params::paper();
    for _ in 0..40 { let t = Instant::now(); std::hint::black_box(elevib::simulate::Prepared::new(&p).unwrap()); bestp = bestp.min(t.elapsed().as_secs_f64()); }
    println!("min run(10k steps) {:.1} us -> {:.2e} steps/s; min prepare {:.1} us", best*1e6, 1e4/best, bestp*1e6);
}
