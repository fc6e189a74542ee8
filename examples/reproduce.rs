//! Writes the full reproduction report: `cargo run --release --example reproduce [DIR] [--quick]`.
fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let quick = args.iter().any(|a| a == "--quick");
    let out = args
        .iter()
        .find(|a| !a.starts_with("--"))
        .cloned()
        .unwrap_or_else(|| "results/paper".into());
    match elevib::report::reproduce(&elevib::report::ReproduceOptions::new(&out, quick)) {
        Ok(s) => {
            let held = s.checks.iter().filter(|c| c.holds).count();
            println!(
                "{} ({} plots, {held}/{} claims hold, {:.1} s)",
                s.report.display(),
                s.plots.len(),
                s.checks.len(),
                s.elapsed_s
            );
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::from(e.exit_code())
        }
    }
}
