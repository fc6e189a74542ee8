//! What the executable-driven tests share: running `elevib`, checking its exit code and
//! message, small file helpers, and the small sweep several suites run.
//!
//! Each test binary uses a subset, hence the `dead_code` allowance.
#![allow(dead_code)]

pub mod batches;
pub mod exact;
pub mod fake;

use std::path::Path;
use std::process::{Command, Output};

/// The elevib binary, with no failpoint inherited from the environment.
pub fn cmd(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_elevib"));
    c.args(args).env_remove(elevib::io::failpoint::VAR);
    c
}

pub fn elevib(args: &[&str]) -> Output {
    cmd(args).output().expect("run elevib")
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit code 0.
pub fn ok(o: &Output) {
    assert!(o.status.success(), "{}", stderr(o));
}

/// Exit code 2 (bad input), no panic, and every `needle` in the message.
pub fn err_with(o: &Output, needles: &[&str]) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(!e.contains("panicked"), "{e}");
    for n in needles {
        assert!(e.contains(n), "expected {n:?} in {e:?}");
    }
}

/// Writes `text` to `dir/name` and returns the path as a string for an argument list.
pub fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

pub fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap()
}

/// A small, fast sweep: 3 loads x 2 speeds x 2 scenarios = 12 variants of 1.5 s.
pub const SMALL: &str = r#"
name = "small"
scenarios = ["eccentric", "braking"]
[set]
"sim.duration" = 1.5
"sim.settle" = 0.5
"sim.dt" = 0.001
[[axis]]
key = "car.load"
min = 0.0
max = 1.0
steps = 3
[[axis]]
key = "run.speed"
values = [2.0, 6.0]
"#;

/// Eccentric runs on a 60 m hoistway at car positions `positions` (m); a position above
/// 60 m makes that variant invalid (its `error` names `hoistway.position`).
pub fn positions_sweep(name: &str, positions: &str) -> String {
    format!(
        r#"
name = "{name}"
scenario = "eccentric"
[set]
"sim.duration" = 1.0
"sim.settle" = 0.2
"hoistway.travel" = 60.0
[[axis]]
key = "hoistway.position"
values = [{positions}]
"#
    )
}
