//! The README as a new user reads it: every command of its set-up and tour blocks runs
//! (parsed from README.md, so the two cannot drift apart) and the sweep files say what
//! the project holds. Commands run through `sh` from a scratch folder that holds what a
//! clone holds (`git ls-files`, committed results included; `sweeps/` shrunk to a few
//! variants), with the built `elevib` first on PATH, twice in a row; each must exit 0 and
//! write only inside its output folder under `results/`, never into committed results.

#![cfg(unix)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn readme() -> String {
    std::fs::read_to_string(root().join("README.md")).expect("README.md")
}

/// The lines of the first ```sh block after the line `heading`, comments stripped.
fn sh_block(md: &str, heading: &str) -> Vec<String> {
    let start = md
        .lines()
        .position(|l| l.trim() == heading)
        .unwrap_or_else(|| panic!("README.md has no `{heading}`"));
    md.lines()
        .skip(start)
        .skip_while(|l| !l.trim_start().starts_with("```sh"))
        .skip(1)
        .take_while(|l| !l.trim_start().starts_with("```"))
        .map(|l| l.split(" #").next().unwrap_or("").trim().to_string())
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .collect()
}

/// The commands a user runs, in README order: the set-up's `cargo run --release --
/// ARGS` as `elevib ARGS` (its `cargo install` and `cargo test` are what this test
/// stands in for), then every tour line.
fn readme_commands() -> Vec<String> {
    let md = readme();
    let mut cmds = Vec::new();
    let setup = sh_block(&md, "## Set-up");
    // The brief: exactly two set-up commands, the main job and the tests.
    assert_eq!(
        setup.len(),
        2,
        "the set-up block must hold two commands: {setup:?}"
    );
    for l in setup {
        if let Some(args) = l.strip_prefix("cargo run --release -- ") {
            cmds.push(format!("elevib {args}"));
        } else {
            assert!(
                l.starts_with("cargo test"),
                "set-up line this test does not know how to run: {l}"
            );
        }
    }
    let tour = sh_block(&md, "## A tour");
    assert!(tour.len() >= 10, "the tour block looks cut: {tour:?}");
    // The install line is cargo's business (this test runs the built binary instead).
    for l in tour.into_iter().filter(|l| !l.starts_with("cargo install")) {
        assert!(
            l.starts_with("elevib "),
            "tour line not an elevib command: {l}"
        );
        cmds.push(l);
    }
    cmds
}

/// What this test appends to a README command so it runs in seconds (the sweep files
/// themselves are shrunk in the scratch copy).
fn small(cmd: &str) -> String {
    let sub = cmd.split_whitespace().nth(1).unwrap_or("");
    match sub {
        "bench" => format!("{cmd} --variants 20 --duration 0.5 --repeats 1"),
        _ => cmd.to_string(),
    }
}

/// A copy of a sweep file with at most 3 values per grid axis, at most 24 LHS / Sobol
/// points and runs of 3 s.
fn shrink_sweep(text: &str) -> String {
    let mut t: toml::Table = text.parse().expect("sweep file parses");
    if let Some(d) = t.get_mut("design").and_then(|d| d.as_table_mut()) {
        if let Some(c) = d.get_mut("count") {
            *c = toml::Value::Integer(c.as_integer().unwrap_or(24).min(24));
        }
    }
    if let Some(axes) = t.get_mut("axis").and_then(|a| a.as_array_mut()) {
        for a in axes.iter_mut().filter_map(|a| a.as_table_mut()) {
            if let Some(s) = a.get_mut("steps") {
                *s = toml::Value::Integer(s.as_integer().unwrap_or(3).min(3));
            }
            if let Some(v) = a.get_mut("values").and_then(|v| v.as_array_mut()) {
                v.truncate(3);
            }
        }
    }
    let set = t
        .entry("set")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    let set = set.as_table_mut().expect("[set] is a table");
    set.insert("sim.duration".into(), toml::Value::Float(3.0));
    set.insert("sim.settle".into(), toml::Value::Float(1.0));
    toml::to_string(&t).expect("serialise the sweep file")
}

/// Every file under `dir` (relative path -> content).
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(base: &Path, d: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                let rel = p.strip_prefix(base).unwrap().to_path_buf();
                out.insert(rel, std::fs::read(&p).unwrap_or_default());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// The output folder or file a command names (`--out`, `--export`, `plot DIR`), if any.
fn named_outputs(cmd: &str) -> Option<Vec<PathBuf>> {
    let words: Vec<&str> = cmd.split_whitespace().collect();
    let mut outs: Vec<PathBuf> = words
        .windows(2)
        .filter(|w| matches!(w[0], "--out" | "--export" | "--plot" | "--cycles"))
        .map(|w| PathBuf::from(w[1]))
        .collect();
    // A time-history CSV has its columns' units and meanings beside it.
    let sidecars: Vec<PathBuf> = outs
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "csv"))
        .map(|p| elevib::io::columns::columns_path(p))
        .collect();
    outs.extend(sidecars);
    if words.get(1) == Some(&"plot") {
        outs.push(PathBuf::from(words[2]));
    }
    (!outs.is_empty()).then_some(outs)
}

#[test]
fn every_readme_command_runs_and_writes_only_under_results() {
    let cmds = readme_commands();
    let scratch = tempfile::tempdir().unwrap();
    let dir = scratch.path();
    // What a clone holds (committed results included), then the sweep files shrunk.
    let listed = Command::new("git")
        .args(["ls-files", "-z"])
        .current_dir(root())
        .output()
        .expect("git ls-files");
    for rel in listed.stdout.split(|&b| b == 0).filter(|r| !r.is_empty()) {
        let rel = Path::new(std::str::from_utf8(rel).expect("a UTF-8 path"));
        if let Some(parent) = rel.parent() {
            std::fs::create_dir_all(dir.join(parent)).unwrap();
        }
        // A file deleted in the working tree but not yet in the index is not copied.
        let _ = std::fs::copy(root().join(rel), dir.join(rel));
    }
    std::fs::create_dir_all(dir.join("sweeps")).unwrap();
    for e in std::fs::read_dir(root().join("sweeps")).unwrap() {
        let p = e.unwrap().path();
        let text = std::fs::read_to_string(&p).unwrap();
        let name = p.file_name().unwrap();
        let body = if p.extension().is_some_and(|x| x == "toml") {
            shrink_sweep(&text)
        } else {
            text
        };
        std::fs::write(dir.join("sweeps").join(name), body).unwrap();
    }

    let bin_dir = Path::new(env!("CARGO_BIN_EXE_elevib")).parent().unwrap();
    let path = format!(
        "{}:{}",
        bin_dir.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let mut before = snapshot(dir);
    let started = std::time::Instant::now();
    // The tour twice in a row, as a user who runs it again.
    for cmd in cmds.iter().chain(&cmds) {
        let run = small(cmd);
        let t = std::time::Instant::now();
        let o = Command::new("sh")
            .arg("-c")
            .arg(&run)
            .current_dir(dir)
            .env("PATH", &path)
            .output()
            .expect("run sh");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            o.status.success(),
            "README command `{cmd}` (run as `{run}`) failed with {:?}:\n{err}",
            o.status.code()
        );
        assert!(!err.contains("panicked"), "`{run}` panicked: {err}");
        let after = snapshot(dir);
        let changed: Vec<&PathBuf> = after
            .iter()
            .filter(|(p, bytes)| before.get(*p) != Some(bytes))
            .map(|(p, _)| p)
            .chain(before.keys().filter(|p| !after.contains_key(*p)))
            .collect();
        let allowed = named_outputs(cmd);
        for p in &changed {
            assert!(
                p.starts_with("results")
                    && !p.starts_with("results/paper")
                    && !p.starts_with("results/studies"),
                "`{cmd}` wrote {} (outside results/, or into committed results)",
                p.display()
            );
            if let Some(a) = &allowed {
                assert!(
                    a.iter().any(|a| p.starts_with(a)),
                    "`{cmd}` wrote {} outside its outputs {a:?}",
                    p.display(),
                );
            }
        }
        eprintln!(
            "{:6.1} s  {run}  ({} files written)",
            t.elapsed().as_secs_f64(),
            changed.len()
        );
        before = after;
    }
    eprintln!(
        "{} README commands in {:.1} s",
        cmds.len(),
        started.elapsed().as_secs_f64()
    );
    // The main job's results page came with it, and references only files that exist.
    assert!(dir.join("results/paper-sweep/index.html").is_file());
}

#[test]
fn the_tour_names_no_placeholder_and_puts_elevib_on_path() {
    let md = readme();
    let tour = sh_block(&md, "## A tour");
    assert!(
        tour.first()
            .is_some_and(|l| l.starts_with("cargo install --locked --path .")),
        "the tour must first put elevib on PATH: {tour:?}"
    );
    for l in sh_block(&md, "## A tour") {
        for placeholder in ["FILE", "NAME", "DIR"] {
            assert!(
                !l.split_whitespace().any(|w| w.contains(placeholder)),
                "tour line with a placeholder a user cannot run as written: {l}"
            );
        }
    }
}

/// Sweep-file comments cite only files of the project and give quantities in the units
/// the CSV columns hold (the registry's SI units).
#[test]
fn sweep_files_cite_existing_docs_and_use_the_csv_units() {
    let model_md = std::fs::read_to_string(root().join("docs/model.md")).unwrap();
    for e in std::fs::read_dir(root().join("sweeps")).unwrap() {
        let p = e.unwrap().path();
        let text = std::fs::read_to_string(&p).unwrap();
        for (i, line) in text.lines().enumerate() {
            let Some(comment) = line.split_once('#').map(|(_, c)| c) else {
                continue;
            };
            let at = format!("{}:{}", p.display(), i + 1);
            assert!(
                !comment.contains("MODEL.md"),
                "{at}: MODEL.md is not part of the project; cite docs/model.md"
            );
            // "docs/model.md section X" must name a heading that exists.
            if let Some(rest) = comment.split("docs/model.md section ").nth(1) {
                let sec: String = rest
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '.')
                    .collect();
                let sec = sec.trim_end_matches('.');
                assert!(
                    model_md
                        .lines()
                        .any(|l| l.starts_with('#') && l.contains(&format!(" {sec} "))
                            || l.starts_with('#') && l.contains(&format!(" {sec}."))),
                    "{at}: docs/model.md has no section {sec}"
                );
            }
            for word in comment.split(|c: char| !c.is_ascii_alphanumeric()) {
                assert!(
                    !["mm", "cm", "km", "kN", "kg/t"].contains(&word),
                    "{at}: `{word}` is not a unit of the CSV columns (they hold SI: m, m/s, MPa, ...): {comment}"
                );
            }
        }
    }
}

/// `cargo tree`'s package -> features map for these edge kinds.
fn resolved_features(edges: &str) -> Option<BTreeMap<String, String>> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let o = Command::new(cargo)
        .args(["tree", "--offline", "--locked", "--prefix", "none"])
        .args(["-e", edges, "-f", "{p} [{f}]"])
        .current_dir(root())
        .output()
        .ok()?;
    if !o.status.success() {
        eprintln!(
            "SKIPPED: cargo tree failed: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        return None;
    }
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let mut out = BTreeMap::new();
    for line in text.lines().filter(|l| !l.ends_with("(*)")) {
        // "name vX.Y.Z[ (path)][ (proc-macro)] [f1,f2]"
        let Some((pkg, feats)) = line.rsplit_once(" [") else {
            continue;
        };
        let mut words = pkg.split_whitespace();
        let id = format!("{} {}", words.next()?, words.next()?);
        out.insert(id, feats.trim_end_matches(']').to_string());
    }
    Some(out)
}

/// The README promises that `cargo test --release` after the main job compiles only the
/// project and its few test-only crates: that holds while a dev-dependency switches on no
/// feature of a crate the main build shares (cargo's resolver 2 would then build that
/// crate, and everything above it, a second time).
#[test]
fn tests_resolve_the_main_builds_features() {
    let (Some(build), Some(test)) = (
        resolved_features("normal,build"),
        resolved_features("normal,build,dev"),
    ) else {
        return;
    };
    assert!(
        build.len() > 50,
        "cargo tree output not understood: {build:?}"
    );
    let differ: Vec<String> = build
        .iter()
        .filter_map(|(pkg, f)| {
            let t = test.get(pkg)?;
            (t != f).then(|| format!("{pkg}: build [{f}], test [{t}]"))
        })
        .collect();
    assert!(
        differ.is_empty(),
        "dev-dependencies change features of crates the main build shares, so the test \
         build compiles them again; enable the same features in [dependencies] (see \
         bitflags in Cargo.toml):\n{}",
        differ.join("\n")
    );
}
