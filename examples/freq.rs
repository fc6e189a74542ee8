fn main() {
    for n in [1u32, 3, 5, 10, 20] {
        let mut p = elevib::Params::paper();
        p.hoistway.segments = n;
        let m = elevib::Model::new(&p).unwrap();
        let modes = elevib::modal::solve(&m, elevib::modal::Solver::Jacobi).unwrap();
        let f = modes.frequencies_hz();
        println!(
            "n={n} dofs={} sweeps={} rigid={:e} f={:?}",
            m.n(),
            modes.sweeps,
            modes.rigid_eigenvalue,
            &f[..5.min(f.len())]
        );
        println!("   max f {}", f.last().unwrap());
    }
}
