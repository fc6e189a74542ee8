use std::time::Instant;
use nalgebra::DMatrix;
fn main() {
    let p = elevib::Params::paper();
    let m = elevib::Model::new(&p).unwrap();
    let modes = elevib::modal::solve(&m, elevib::modal::Solver::Jacobi).unwrap();
    let phi = &modes.shapes;
    let cr = phi.transpose() * &m.c * phi;
    let n = 200;
    let t = Instant::now();
    for _ in 0..n { std::hint::black_box(elevib::reduced::complex_modes::complex_modes(&modes.omega2, &cr).unwrap()); }
    let t_cm = t.elapsed().as_secs_f64() / n as f64;
    let k = modes.omega2.len();
    let mut a = DMatrix::<f64>::zeros(2*k, 2*k);
    for i in 0..k { a[(i,k+i)] = modes.omega2[i].sqrt(); a[(k+i,i)] = -modes.omega2[i].sqrt(); for j in 0..k { a[(k+i,k+j)] = -cr[(i,j)]; } a[(i,i)] += 500.0; a[(k+i,k+i)] += 500.0; }
    let t = Instant::now();
    for _ in 0..n { std::hint::black_box(nalgebra::Schur::try_new(a.clone(), f64::EPSILON, 10000).unwrap().complex_eigenvalues()); }
    let t_s = t.elapsed().as_secs_f64() / n as f64;
    let t = Instant::now();
    for _ in 0..n { std::hint::black_box(a.clone().hessenberg()); }
    let t_h = t.elapsed().as_secs_f64() / n as f64;
    println!("complex_modes {:.1} us, schur {:.1} us, hessenberg {:.1} us", t_cm*1e6, t_s*1e6, t_h*1e6);
}
