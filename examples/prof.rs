use std::time::Instant;
fn main() {
    let p = elevib::Params::paper();
    let n = 200;
    let t = Instant::now();
    for _ in 0..n { let m = elevib::Model::new(&p).unwrap(); std::hint::black_box(&m); }
    let t_model = t.elapsed().as_secs_f64() / n as f64;
    let m = elevib::Model::new(&p).unwrap();
    let t = Instant::now();
    for _ in 0..n { let x = elevib::modal::solve(&m, elevib::modal::Solver::Jacobi).unwrap(); std::hint::black_box(&x); }
    let t_jac = t.elapsed().as_secs_f64() / n as f64;
    let t = Instant::now();
    for _ in 0..n { let x = elevib::modal::solve(&m, elevib::modal::Solver::Nalgebra).unwrap(); std::hint::black_box(&x); }
    let t_nal = t.elapsed().as_secs_f64() / n as f64;
    let modes = elevib::modal::solve(&m, elevib::modal::Solver::Jacobi).unwrap();
    let t = Instant::now();
    for _ in 0..n { let x = elevib::reduced::Reduced::new(&m, &modes).unwrap(); std::hint::black_box(&x); }
    let t_red = t.elapsed().as_secs_f64() / n as f64;
    let prep = elevib::simulate::Prepared::new(&elevib::simulate::with_scenario(&p, Some(elevib::excitation::Scenario::Eccentric))).unwrap();
    let mut q = p; q.sim.dt = Some(1e-3);
    let prep1 = elevib::simulate::Prepared::new(&q).unwrap();
    let t = Instant::now();
    let mut acc = elevib::metrics::Accumulator::new(); let mut sc = elevib::integrate::Scratch::default();
    for _ in 0..50 { std::hint::black_box(prep1.run_with(&mut acc, &mut sc)); }
    let t_run = t.elapsed().as_secs_f64() / 50.0;
    println!("model {:.1} us, jacobi {:.1} us, nalgebra {:.1} us, reduced {:.1} us, run(10k steps) {:.1} us -> {:.2e} steps/s; slots {}", t_model*1e6, t_jac*1e6, t_nal*1e6, t_red*1e6, t_run*1e6, 1e4/t_run, prep.reduced.slots());
}
