//! How many models of a grid fail to build their complex modes, and why: n 1..40, the car
//! at and near both ends of travel and mid travel, rope damping beta from 0 (undamped) to
//! 1 s (250x the assumed 0.004 s). The figure quoted in `docs/model.md`.
//!
//! `cargo run --release --example schur_robustness`

use elevib::reduced::Reduced;
use elevib::{Model, Params};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (mut ok, mut failed) = (0, 0);
    let t0 = std::time::Instant::now();
    for n in [1u32, 2, 5, 10, 20, 40] {
        for z in [0.0, 0.5, 50.0, 99.5, 100.0] {
            for beta in [0.0, 0.004, 0.05, 0.2, 1.0] {
                let mut p = Params::paper();
                p.hoistway.segments = n;
                p.hoistway.position = z;
                p.hoist_rope.damping_beta = beta;
                p.comp_rope.damping_beta = beta;
                let model = Model::new(&p)?;
                match Reduced::from_model(&model) {
                    Ok(_) => ok += 1,
                    Err(e) => {
                        failed += 1;
                        println!("n {n}, car at {z} m, beta {beta} s: {e}");
                    }
                }
            }
        }
    }
    println!(
        "{ok} models built, {failed} failed, in {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
