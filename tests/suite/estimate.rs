//! The work estimate (`--dry-run`, the budget) against the CPU time the sweep then takes,
//! for the shipped sweeps and one whose axis reaches both ends of the travel. CPU time
//! (not wall time) is what the estimate predicts, and it moves little with the load of a
//! shared machine; the bound is loose (5x) for the rest of that noise. README's table
//! gives the ratios measured on a quiet machine.

use std::path::Path;

use crate::common::{ok, read, write};

/// A grid over car position from one end of the travel to the other, every scenario:
/// the short stiff rope segments at the ends are the hardest to estimate.
const TRAVEL_ENDS: &str = r#"
name = "travel-ends"
scenarios = ["eccentric", "braking", "rail", "combined"]
[set]
"sim.duration" = 4.0
[design]
method = "grid"
[[axis]]
key = "hoistway.position"
values = [0.0, 5.0, 50.0, 95.0, 100.0]
"#;

/// Runs `file` into a fresh folder and returns (CPU seconds, estimated CPU seconds).
fn measured(file: &str, out: &Path) -> (f64, f64) {
    let o = crate::common::elevib(&[
        "sweep",
        file,
        "--out",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
        "--no-analysis",
    ]);
    ok(&o);
    let s: serde_json::Value = serde_json::from_str(&read(&out.join("summary.json"))).unwrap();
    let run = &s["run"];
    let cpu = run["cpu_s"].as_f64().expect("summary.json run.cpu_s");
    let est = run["estimated_cpu_s"]
        .as_f64()
        .expect("summary.json run.estimated_cpu_s");
    // The terminal summary says both.
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("CPU time: ") && text.contains("(estimated "),
        "{text}"
    );
    (cpu, est)
}

#[test]
fn the_work_estimate_is_within_5x_of_the_cpu_time_taken() {
    let d = tempfile::tempdir().unwrap();
    let ends = write(d.path(), "ends.toml", TRAVEL_ENDS);
    let root = env!("CARGO_MANIFEST_DIR");
    let files = [
        format!("{root}/sweeps/paper.toml"),
        format!("{root}/sweeps/design-space.toml"),
        format!("{root}/sweeps/low-load-sensitivity.toml"),
        ends,
    ];
    let mut report = Vec::new();
    for (i, f) in files.iter().enumerate() {
        let (cpu, est) = measured(f, &d.path().join(format!("r{i}")));
        report.push(format!(
            "{f}: estimated {est:.3} s, took {cpu:.3} s, ratio {:.2}",
            est / cpu
        ));
        // Below 50 ms the process's own start and the page dominate; the estimate is
        // then only held to that floor.
        let cpu = cpu.max(0.05);
        assert!(
            est <= 5.0 * cpu && est >= cpu / 5.0,
            "estimate off by more than 5x:\n{}",
            report.join("\n")
        );
    }
    eprintln!("{}", report.join("\n"));
}
