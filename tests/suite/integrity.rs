//! Sweep results under attack (issue 10): kills at any instant, damaged and foreign
//! journals, concurrent runs, changed inputs between a kill and its resume, tampered
//! shards at merge, unbounded work and non-finite results. Every reproducer of the issue
//! is a test here; each asserts the exact outcome (byte-identical results, or exit code
//! 2 with a message naming what is wrong).

use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};

use elevib::sweep::results::{self, Manifest};
use elevib::sweep::spec::SweepSpec;
use elevib::sweep::{run_with, Engine, Held, Progress, Reporter, SweepOptions};

use crate::common::{cmd, elevib, err_with, ok, positions_sweep, read, stderr, write, SMALL};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `speeds` x 16 eccentricities x 2 scenarios of 0.1 s: one model, many cheap variants,
/// 64 to a batch with one thread; braking reads neither axis (deduplicated).
fn many(speeds: usize) -> String {
    format!(
        r#"
name = "many"
scenarios = ["eccentric", "braking"]
[set]
"sim.duration" = 0.1
"sim.settle" = 0.05
"sim.dt" = 0.001
[[axis]]
key = "run.speed"
min = 1.0
max = 7.0
steps = {speeds}
[[axis]]
key = "excitation.eccentric.eccentricity"
min = 0.0005
max = 0.004
steps = 16
"#
    )
}

/// Names of the files in a folder (sorted), hidden ones included.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// A complete results folder has these files and nothing else (the CLI adds the results
/// page and its plots after the sweep).
fn assert_clean(dir: &Path) {
    assert_eq!(
        names(dir),
        [
            ".elevib.lock",
            "columns.json",
            "index.html",
            "manifest.json",
            "plots",
            "summary.json",
            "variants.csv"
        ],
        "{}",
        dir.display()
    );
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &to.join(e.file_name()));
        } else {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

/// Stops a library run after `after` batches and records what it held.
struct StopAfter {
    after: usize,
    seen: usize,
    held: Vec<Held>,
    total: u64,
}

impl StopAfter {
    fn new(after: usize) -> StopAfter {
        StopAfter {
            after,
            seen: 0,
            held: Vec::new(),
            total: 0,
        }
    }
}

impl Reporter for StopAfter {
    fn progress(&mut self, p: &Progress) -> std::ops::ControlFlow<()> {
        self.seen += 1;
        self.held.push(p.held);
        self.total = p.total;
        if self.seen >= self.after {
            std::ops::ControlFlow::Break(())
        } else {
            std::ops::ControlFlow::Continue(())
        }
    }
}

/// An interrupted run of `text` in `dir/part` (stopped after `batches` batches, one
/// thread's batch of 64 or more), and the uninterrupted result's bytes.
fn interrupted(dir: &Path, text: &str, batches: usize) -> (String, PathBuf, String) {
    let f = write(dir, "s.toml", text);
    let full = dir.join("full");
    ok(&elevib(&[
        "sweep",
        &f,
        "--out",
        s(&full),
        "--quiet",
        "--threads",
        "1",
    ]));
    let part = dir.join("part");
    let spec = SweepSpec::load(Path::new(&f)).unwrap();
    let mut stop = StopAfter::new(batches);
    assert!(run_with(
        &spec,
        &SweepOptions::new(&part),
        Some((Engine::Cpu, "cpu".into())),
        &mut stop,
    )
    .is_err());
    (f, part, read(&full.join("variants.csv")))
}

fn resume(f: &str, dir: &Path) -> Output {
    elevib(&[
        "sweep",
        f,
        "--out",
        s(dir),
        "--resume",
        "--quiet",
        "--threads",
        "1",
    ])
}

/// The journal's records as (meta, payload) with their raw bytes.
fn journal_records(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut r = elevib::io::journal::JournalReader::open(&dir.join("variants.partial")).unwrap();
    let mut v = Vec::new();
    while let elevib::io::journal::Scan::Record(rec) = r.next_record().unwrap() {
        v.push((rec.meta, rec.payload));
    }
    v
}

fn rewrite_journal(dir: &Path, recs: &[(String, Vec<u8>)]) {
    let mut bytes = Vec::new();
    for (m, p) in recs {
        bytes.extend(elevib::io::journal::frame(m, p));
    }
    std::fs::write(dir.join("variants.partial"), bytes).unwrap();
}

#[test]
fn duplicate_foreign_and_edited_rows_in_the_journal_are_refused_by_name() {
    let d = tempfile::tempdir().unwrap();
    let (f, part, _) = interrupted(d.path(), &many(8), 1);
    let recs = journal_records(&part);
    assert_eq!(recs.len(), 2, "header and one batch");
    let try_with = |name: &str, recs: &[(String, Vec<u8>)], needles: &[&str]| {
        let t = d.path().join(name);
        copy_dir(&part, &t);
        rewrite_journal(&t, recs);
        err_with(&resume(&f, &t), needles);
        // Nothing was finished from a bad journal.
        assert!(!t.join("variants.csv").exists());
    };
    // The same batch twice (two interrupted runs appending to one file).
    let mut dup = recs.clone();
    dup.push(recs[1].clone());
    try_with("dup", &dup, &["variant 0 appears twice"]);
    // A whole, correctly framed row with an id outside the design.
    let m = Manifest::read(&part).unwrap();
    let mut row = String::new();
    results::push_row(
        &mut row,
        &m.identity.sha256,
        m.metric_set(),
        999_999,
        &[1.0, 0.001],
        elevib::excitation::Scenario::Eccentric,
        &Err("x".into()),
    );
    let mut foreign = recs.clone();
    foreign.push(("rows=1 computed=0 copied=0".into(), row.into_bytes()));
    try_with(
        "foreign",
        &foreign,
        &["variant 999999 is outside the design (256 variants)"],
    );
    // A row edited inside a record that was re-framed (so only the row check sees it).
    let mut edited = recs.clone();
    let text = String::from_utf8(recs[1].1.clone()).unwrap();
    let line = text.lines().nth(3).unwrap();
    let fields: Vec<&str> = line.split(',').collect();
    let changed = line.replacen(fields[5], &format!("{}1", fields[5]), 1);
    edited[1].1 = text.replacen(line, &changed, 1).into_bytes();
    try_with("edited", &edited, &["the row of variant 3 fails its check"]);
    // A byte changed in the middle of the file (whole records after it): damage.
    let t = d.path().join("damaged");
    copy_dir(&part, &t);
    let mut b = std::fs::read(t.join("variants.partial")).unwrap();
    let extra = elevib::io::journal::frame("rows=0 computed=0 copied=0", b"");
    let at = b.len() - 20;
    b[at] ^= 1;
    b.extend(extra);
    std::fs::write(t.join("variants.partial"), b).unwrap();
    err_with(&resume(&f, &t), &["is damaged", "--force"]);
}

#[test]
fn a_torn_tail_or_a_torn_first_batch_is_dropped_and_resume_gives_the_same_bytes() {
    let d = tempfile::tempdir().unwrap();
    let (f, part, want) = interrupted(d.path(), &many(8), 2);
    let journal = std::fs::read(part.join("variants.partial")).unwrap();
    let recs = journal_records(&part);
    let head = elevib::io::journal::frame(&recs[0].0, &recs[0].1).len();
    let first = elevib::io::journal::frame(&recs[1].0, &recs[1].1).len();
    // Cut inside the first batch (mid-row: a disk that filled up), inside the second,
    // and inside the header itself.
    for (name, cut) in [
        ("first", head + first / 2),
        ("second", head + first + 100),
        ("header", head / 2),
    ] {
        let t = d.path().join(name);
        copy_dir(&part, &t);
        std::fs::write(t.join("variants.partial"), &journal[..cut]).unwrap();
        let o = elevib(&["sweep", &f, "--out", s(&t), "--resume", "--threads", "1"]);
        ok(&o);
        assert!(stderr(&o).contains("dropped"), "{name}: {}", stderr(&o));
        assert_eq!(read(&t.join("variants.csv")), want, "{name}");
        assert_clean(&t);
        // A second interruption after the repair is as harmless (the old failure mode).
        let u = d.path().join(format!("{name}-again"));
        copy_dir(&part, &u);
        let mut torn = journal[..cut].to_vec();
        torn.extend_from_slice(b"17,garbage");
        std::fs::write(u.join("variants.partial"), torn).unwrap();
        ok(&resume(&f, &u));
        assert_eq!(read(&u.join("variants.csv")), want, "{name} again");
    }
}

#[test]
fn a_kill_before_the_manifest_exists_and_an_empty_folder_resume_simply_start() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), "s.toml", SMALL);
    let full = d.path().join("full");
    ok(&elevib(&["sweep", &f, "--out", s(&full), "--quiet"]));
    let want = read(&full.join("variants.csv"));
    // What a kill in the first milliseconds leaves: the lock file and a half temporary.
    let early = d.path().join("early");
    std::fs::create_dir(&early).unwrap();
    std::fs::write(early.join(".elevib.lock"), "").unwrap();
    std::fs::write(early.join(".manifest.json.tmp4242"), "{\"swe").unwrap();
    ok(&elevib(&["sweep", &f, "--out", s(&early), "--resume"]));
    assert_eq!(read(&early.join("variants.csv")), want);
    assert_clean(&early);
    // --resume of a folder that does not exist yet, or is empty, starts.
    let missing = d.path().join("missing");
    ok(&elevib(&["sweep", &f, "--out", s(&missing), "--resume"]));
    assert_eq!(read(&missing.join("variants.csv")), want);
    // A folder with other files and no manifest is not taken for a sweep.
    let other = d.path().join("other");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join("notes.txt"), "mine").unwrap();
    err_with(
        &elevib(&["sweep", &f, "--out", s(&other), "--resume"]),
        &["no manifest.json", "notes.txt", "--force"],
    );
    assert_eq!(read(&other.join("notes.txt")), "mine");
}

/// Kill (SIGKILL) `elevib sweep` at 20 instants spread from its start to past its end,
/// resume each, and compare with the uninterrupted bytes.
#[test]
fn killed_at_twenty_instants_every_resume_gives_the_same_bytes() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), "s.toml", &many(20));
    let full = d.path().join("full");
    let t0 = Instant::now();
    ok(&elevib(&[
        "sweep",
        &f,
        "--out",
        s(&full),
        "--quiet",
        "--threads",
        "1",
    ]));
    let took = t0.elapsed();
    let want = read(&full.join("variants.csv"));
    assert_eq!(want.lines().count(), 1 + 640);
    let mut killed = 0;
    for i in 0..20u32 {
        let dir = d.path().join(format!("k{i}"));
        let mut child = cmd(&["sweep", &f, "--out", s(&dir), "--quiet", "--threads", "1"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(took.mul_f64(f64::from(i) / 16.0));
        let _ = child.kill();
        let status = child.wait().unwrap();
        killed += usize::from(!status.success());
        let o = resume(&f, &dir);
        ok(&o);
        assert_eq!(read(&dir.join("variants.csv")), want, "kill {i}");
        assert_clean(&dir);
    }
    assert!(
        killed >= 5,
        "only {killed} of 20 runs were killed before they ended"
    );
}

/// Crash at every durability point of a run (each journal append, each step of every
/// atomic write: first the manifest, last the final files), leaving half-written
/// records and temporaries as a kill does; resume, sometimes crashing the resume too.
#[test]
fn crashed_at_every_durability_point_every_resume_gives_the_same_bytes() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), "s.toml", &many(8));
    let full = d.path().join("full");
    ok(&elevib(&[
        "sweep",
        &f,
        "--out",
        s(&full),
        "--quiet",
        "--threads",
        "1",
    ]));
    let want = read(&full.join("variants.csv"));
    let run = |dir: &Path, resume: bool, at: Option<u64>| {
        let mut args = vec!["sweep", &f, "--out", s(dir), "--quiet", "--threads", "1"];
        if resume {
            args.push("--resume");
        }
        let mut c = cmd(&args);
        if let Some(k) = at {
            c.env(elevib::io::failpoint::VAR, k.to_string());
        }
        c.output().unwrap()
    };
    let mut points = 0;
    for k in 1..200u64 {
        let dir = d.path().join(format!("p{k}"));
        let o = run(&dir, false, Some(k));
        if o.status.success() {
            break;
        }
        assert_eq!(
            o.status.code(),
            Some(elevib::io::failpoint::EXIT_CODE),
            "point {k}: {}",
            stderr(&o)
        );
        points += 1;
        if k % 3 == 0 {
            // The resume crashes too, at an early point of its own (a folder that was
            // already complete has none: it is only verified).
            let o = run(&dir, true, Some(1 + k % 4));
            assert!(
                matches!(
                    o.status.code(),
                    Some(0) | Some(elevib::io::failpoint::EXIT_CODE)
                ),
                "resume crash {k}: {}",
                stderr(&o)
            );
        }
        let o = run(&dir, true, None);
        ok(&o);
        assert_eq!(read(&dir.join("variants.csv")), want, "point {k}");
        assert_clean(&dir);
    }
    // Manifest and journal creation, 4 appends, the final variants.csv, columns,
    // summary, manifest and the journal's removal.
    assert!(points >= 25, "only {points} durability points");
}

#[test]
fn a_second_run_into_a_locked_folder_exits_2_naming_the_holder() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), "s.toml", &many(40));
    let out = d.path().join("r");
    // Another process's lock, held by this test process.
    std::fs::create_dir(&out).unwrap();
    let lock = elevib::io::lock::DirLock::acquire(&out).unwrap();
    for extra in [&[][..], &["--force"][..], &["--resume"][..]] {
        let mut args = vec!["sweep", &f, "--out", s(&out)];
        args.extend_from_slice(extra);
        let o = elevib(&args);
        err_with(
            &o,
            &[
                "in use by another elevib run",
                &format!("pid {}", std::process::id()),
            ],
        );
        assert!(!stderr(&o).contains("backend:"), "{}", stderr(&o));
    }
    drop(lock);
    // Two real runs at once: the second is refused naming the first, which finishes.
    let first = cmd(&["sweep", &f, "--out", s(&out), "--quiet", "--threads", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let first_pid = first.id();
    let lockfile = out.join(".elevib.lock");
    let t0 = Instant::now();
    while !read(&lockfile).contains(&format!("pid {first_pid} ")) {
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "the first run never locked"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let o = elevib(&["sweep", &f, "--out", s(&out), "--force", "--quiet"]);
    let done = first.wait_with_output().unwrap();
    err_with(&o, &[&format!("pid {first_pid} ")]);
    ok(&done);
    assert_eq!(read(&out.join("variants.csv")).lines().count(), 1 + 1280);
    assert_clean(&out);
}

#[test]
fn the_default_folder_stays_inside_results_and_name_dotdot_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let work = d.path().join("work");
    std::fs::create_dir(&work).unwrap();
    std::fs::write(d.path().join("precious.csv"), "keep").unwrap();
    for name in ["..", ".", ".hidden", "a/b", ""] {
        let f = write(
            d.path(),
            "dots.toml",
            &SMALL.replace("name = \"small\"", &format!("name = \"{name}\"")),
        );
        let o = cmd(&["sweep", &f, "--force"])
            .current_dir(&work)
            .output()
            .unwrap();
        err_with(&o, &["name", "results/<name>"]);
    }
    assert!(names(&work).is_empty(), "{:?}", names(&work));
    assert_eq!(names(d.path()), ["dots.toml", "precious.csv", "work"]);
    // A proper name goes to results/<name>; --out may point anywhere.
    let f = write(d.path(), "ok.toml", SMALL);
    let o = cmd(&["sweep", &f, "--quiet"])
        .current_dir(&work)
        .output()
        .unwrap();
    ok(&o);
    assert!(work.join("results/small/variants.csv").exists());
    let up = d.path().join("elsewhere");
    ok(&elevib(&["sweep", &f, "--out", s(&up), "--quiet"]));
}

/// A sweep over a base config file, in `dir`.
fn with_base(dir: &Path, stiffness: &str) -> String {
    std::fs::write(
        dir.join("base.toml"),
        format!("[hoist_rope]\nmodulus = {stiffness}\n"),
    )
    .unwrap();
    write(
        dir,
        "b.toml",
        &many(8).replace(
            "[set]",
            "[base]\npreset = \"paper\"\nconfig = \"base.toml\"\n[set]",
        ),
    )
}

#[test]
fn a_changed_base_config_is_refused_on_resume_and_on_merge() {
    let d = tempfile::tempdir().unwrap();
    let f = with_base(d.path(), "1.176e11");
    let spec = SweepSpec::load(Path::new(&f)).unwrap();
    let part = d.path().join("part");
    let mut stop = StopAfter::new(1);
    assert!(run_with(&spec, &SweepOptions::new(&part), None, &mut stop).is_err());
    with_base(d.path(), "1.0e11");
    err_with(
        &resume(&f, &part),
        &["different sweep", "base config base.toml differs"],
    );
    // Shard 1 before the change, shard 2 after it.
    let one = d.path().join("one");
    let two = d.path().join("two");
    with_base(d.path(), "1.176e11");
    ok(&elevib(&[
        "sweep",
        &f,
        "--out",
        s(&one),
        "--shard",
        "1/2",
        "--quiet",
    ]));
    with_base(d.path(), "1.0e11");
    ok(&elevib(&[
        "sweep",
        &f,
        "--out",
        s(&two),
        "--shard",
        "2/2",
        "--quiet",
    ]));
    err_with(
        &elevib(&["merge", s(&one), s(&two), "--out", s(&d.path().join("m"))]),
        &["not shards of one sweep", "base config base.toml differs"],
    );
}

/// Rewrites a folder's manifest as another elevib build would have written it.
fn as_other_build(dir: &Path, change: impl Fn(&mut Manifest)) {
    let mut m = Manifest::read(dir).unwrap();
    change(&mut m);
    m.identity.sha256 = m.identity.computed_sha256();
    m.write(dir).unwrap();
}

#[test]
fn other_versions_and_layouts_are_refused_on_resume() {
    let d = tempfile::tempdir().unwrap();
    let (f, part, _) = interrupted(d.path(), &many(8), 1);
    let v = d.path().join("v");
    copy_dir(&part, &v);
    as_other_build(&v, |m| m.identity.elevib_version = "0.0.9".into());
    err_with(&resume(&f, &v), &["elevib version 0.0.9 there"]);
    let l = d.path().join("l");
    copy_dir(&part, &l);
    as_other_build(&l, |m| m.identity.layout_version += 1);
    err_with(&resume(&f, &l), &["layout version"]);
    // Another shard, or another sweep file.
    err_with(
        &elevib(&["sweep", &f, "--out", s(&part), "--resume", "--shard", "1/2"]),
        &["shard"],
    );
    let g = write(d.path(), "g.toml", &many(9));
    err_with(&resume(&g, &part), &["the sweep file differs"]);
    // The intact folder still resumes.
    ok(&resume(&f, &part));
}

#[test]
fn every_merge_tampering_is_refused_naming_it() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), "s.toml", SMALL);
    let full = d.path().join("full");
    ok(&elevib(&["sweep", &f, "--out", s(&full), "--quiet"]));
    let mut shards = Vec::new();
    for k in 1..=3 {
        let o = d.path().join(format!("s{k}"));
        ok(&elevib(&[
            "sweep",
            &f,
            "--out",
            s(&o),
            "--shard",
            &format!("{k}/3"),
            "--quiet",
        ]));
        shards.push(o);
    }
    let merged = d.path().join("merged");
    ok(&elevib(&[
        "merge",
        s(&shards[0]),
        s(&shards[1]),
        s(&shards[2]),
        "--out",
        s(&merged),
    ]));
    assert_eq!(
        read(&merged.join("variants.csv")),
        read(&full.join("variants.csv"))
    );
    assert_clean(&merged);

    let mut case = 0;
    let mut tamper = |change: &dyn Fn(&[PathBuf]), needles: &[&str]| {
        case += 1;
        let copies: Vec<PathBuf> = (0..3)
            .map(|i| {
                let c = d.path().join(format!("t{case}-{i}"));
                copy_dir(&shards[i], &c);
                c
            })
            .collect();
        change(&copies);
        let out = d.path().join(format!("t{case}-out"));
        err_with(
            &elevib(&[
                "merge",
                s(&copies[0]),
                s(&copies[1]),
                s(&copies[2]),
                "--out",
                s(&out),
            ]),
            needles,
        );
        assert!(!out.join("variants.csv").exists());
    };
    let edit = |p: &Path, f: &dyn Fn(String) -> String| std::fs::write(p, f(read(p))).unwrap();
    // An edited metric (stress_max_mpa of the first row of shard 2).
    tamper(
        &|c| {
            edit(&c[1].join("variants.csv"), &|t| {
                let line = t.lines().nth(1).unwrap().to_string();
                let mut f: Vec<String> = line.split(',').map(String::from).collect();
                f[11] = "999".into();
                t.replacen(&line, &f.join(","), 1)
            })
        },
        &["variants.csv line 2", "variant 1 fails its check"],
    );
    // A row moved to another shard.
    tamper(
        &|c| {
            let a = read(&c[0].join("variants.csv"));
            let row = a.lines().nth(2).unwrap().to_string();
            std::fs::write(
                c[0].join("variants.csv"),
                a.replacen(&format!("{row}\n"), "", 1),
            )
            .unwrap();
            edit(&c[1].join("variants.csv"), &|t| format!("{t}{row}\n"));
        },
        &["t2-0", "variant 3 is missing"],
    );
    // Swapped manifests.
    tamper(
        &|c| {
            let (a, b) = (c[0].join("manifest.json"), c[1].join("manifest.json"));
            let (ta, tb) = (read(&a), read(&b));
            std::fs::write(&a, tb).unwrap();
            std::fs::write(&b, ta).unwrap();
        },
        &["does not belong to shard"],
    );
    // Another version.
    tamper(
        &|c| as_other_build(&c[2], |m| m.identity.elevib_version = "9.9.9".into()),
        &["not shards of one sweep", "elevib version"],
    );
    // A tampered variants_total.
    tamper(
        &|c| {
            edit(&c[0].join("manifest.json"), &|t| {
                t.replace("\"variants_total\": 12", "\"variants_total\": 9")
            })
        },
        &["manifest was edited"],
    );
    // A missing summary.json.
    tamper(
        &|c| std::fs::remove_file(c[1].join("summary.json")).unwrap(),
        &["has no summary.json"],
    );
    // A duplicated row inside one shard, and a deleted one.
    tamper(
        &|c| {
            edit(&c[2].join("variants.csv"), &|t| {
                let row = t.lines().nth(1).unwrap().to_string();
                t.replacen(&row, &format!("{row}\n{row}"), 1)
            })
        },
        &["variant 2 appears twice"],
    );
    tamper(
        &|c| {
            edit(&c[2].join("variants.csv"), &|t| {
                let row = t.lines().nth(2).unwrap().to_string();
                t.replacen(&format!("{row}\n"), "", 1)
            })
        },
        &["variant 5 is missing"],
    );
    // An incomplete shard.
    tamper(
        &|c| as_other_build(&c[1], |m| m.complete = false),
        &["not complete"],
    );
}

#[test]
fn deduplicated_and_full_sweeps_give_the_same_bytes() {
    let d = tempfile::tempdir().unwrap();
    let text = r#"
name = "dedupe"
scenarios = ["eccentric", "braking", "rail"]
[set]
"sim.duration" = 1.0
"sim.settle" = 0.3
[[axis]]
key = "run.speed"
values = [2.0, 4.0, 6.0]
[[axis]]
key = "excitation.eccentric.eccentricity"
values = [0.001, 0.003]
"#;
    let f = write(d.path(), "d.toml", text);
    let (a, b) = (d.path().join("a"), d.path().join("b"));
    ok(&elevib(&["sweep", &f, "--out", s(&a), "--quiet"]));
    ok(&elevib(&[
        "sweep",
        &f,
        "--out",
        s(&b),
        "--quiet",
        "--no-dedupe",
    ]));
    assert_eq!(read(&a.join("variants.csv")), read(&b.join("variants.csv")));
    let summary = |p: &Path| -> serde_json::Value {
        serde_json::from_str(&read(&p.join("summary.json"))).unwrap()
    };
    // eccentric reads both axes (6), braking neither (1), rail only the speed (3).
    assert_eq!(
        (
            summary(&a)["computed"].as_u64(),
            summary(&a)["copied"].as_u64()
        ),
        (Some(10), Some(8))
    );
    assert_eq!(
        (
            summary(&b)["computed"].as_u64(),
            summary(&b)["copied"].as_u64()
        ),
        (Some(18), Some(0))
    );
    let o = elevib(&["sweep", &f, "--dry-run"]);
    ok(&o);
    let t = String::from_utf8_lossy(&o.stdout);
    assert!(t.contains("dedupe: 10 computed, 8 rows copied"), "{t}");
    assert!(
        t.contains("braking does not read run.speed, excitation.eccentric.eccentricity"),
        "{t}"
    );
}

/// The streaming path holds one batch of rows and a bounded cache, whatever the design
/// size: a 1e9-variant grid (which a row vector, an id vector or a done-set would need
/// gigabytes for) starts at once and is stopped after three batches.
#[test]
fn a_billion_variant_grid_streams_in_bounded_memory() {
    let d = tempfile::tempdir().unwrap();
    let text = r#"
name = "huge"
scenario = "eccentric"
[set]
"sim.duration" = 0.02
"sim.settle" = 0.01
"sim.dt" = 0.001
[[axis]]
key = "run.speed"
min = 1.0
max = 7.0
steps = 31623
[[axis]]
key = "excitation.eccentric.eccentricity"
min = 0.0005
max = 0.004
steps = 31623
"#;
    let spec = SweepSpec::parse(text, Path::new("huge.toml"), "h".into()).unwrap();
    assert!(spec.len() > 1_000_000_000);
    let out = d.path().join("huge");
    let mut opts = SweepOptions::new(&out);
    // Without --yes the size is refused (and so is the work).
    let e = run_with(&spec, &opts, None, &mut StopAfter::new(3)).unwrap_err();
    assert!(e.to_string().contains("--yes"), "{e}");
    opts.yes = true;
    let mut stop = StopAfter::new(3);
    let e = run_with(&spec, &opts, None, &mut stop).unwrap_err();
    assert!(e.to_string().contains("--resume"), "{e}");
    assert_eq!(stop.total, spec.len());
    assert_eq!(stop.held.len(), 3);
    for h in &stop.held {
        assert!(h.batch_rows <= h.batch_capacity, "{h:?}");
        assert!(h.batch_capacity <= 64 * 1024, "{h:?}");
        assert!(h.dedupe_entries <= elevib::sweep::dedupe::CAPACITY, "{h:?}");
    }
    let recs = journal_records(&out);
    let rows: usize = recs[1..]
        .iter()
        .map(|(_, p)| p.iter().filter(|&&b| b == b'\n').count())
        .sum();
    assert_eq!(rows as u64, 3 * stop.held[0].batch_capacity as u64);
    // The summary accumulator is bounded too: see results::tests.
}

#[test]
fn every_variant_failing_exits_2_and_still_writes_the_results() {
    let d = tempfile::tempdir().unwrap();
    let f = write(
        d.path(),
        "s.toml",
        &positions_sweep("all-bad", "70.0, 80.0"),
    );
    let out = d.path().join("r");
    let o = elevib(&["sweep", &f, "--out", s(&out), "--quiet"]);
    err_with(
        &o,
        &["every one of the 2 variants failed", "hoistway.position"],
    );
    // No rate of zero steps: the line says nothing was integrated.
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("no step integrated") && !stdout.contains("variant-steps/s"),
        "{stdout}"
    );
    assert_clean(&out);
}

#[test]
fn non_finite_results_are_refused_naming_the_metric_and_the_input() {
    for (scenario, key) in [
        ("eccentric", "excitation.eccentric.eccentricity"),
        ("braking", "excitation.braking.torque_max"),
    ] {
        let o = elevib(&[
            "simulate",
            "--scenario",
            scenario,
            "--set",
            &format!("{key}=1e308"),
            "--set",
            "sim.duration=1",
            "--set",
            "sim.settle=0.2",
        ]);
        err_with(&o, &["not a finite number", key]);
        let out = String::from_utf8_lossy(&o.stdout).to_lowercase();
        assert!(!out.contains("inf") && !out.contains("nan"), "{out}");
    }
    // In a sweep the variant's row says it; the others run.
    let d = tempfile::tempdir().unwrap();
    let f = write(
        d.path(),
        "s.toml",
        r#"
scenario = "eccentric"
[set]
"sim.duration" = 1.0
"sim.settle" = 0.2
[[axis]]
key = "excitation.eccentric.eccentricity"
values = [0.001, 1e308]
"#,
    );
    let out = d.path().join("r");
    ok(&elevib(&["sweep", &f, "--out", s(&out), "--quiet"]));
    let csv = read(&out.join("variants.csv"));
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert!(
        rows[1].contains("is inf (not a finite number)")
            || rows[1].contains("is NaN (not a finite number)"),
        "{}",
        rows[1]
    );
    assert!(
        rows[1].contains("excitation.eccentric.eccentricity"),
        "{}",
        rows[1]
    );
    assert!(!rows[1].to_lowercase().contains(",inf,") && !rows[1].contains(",NaN,"));
    // A deep model check names the key behind it.
    err_with(
        &elevib(&[
            "simulate",
            "--scenario",
            "eccentric",
            "--set",
            "machine.mass=1e-300",
        ]),
        &["rigid", "caused by `machine.mass` = 1e-300"],
    );
}

#[test]
fn unbounded_work_is_refused_with_the_way_around_it() {
    err_with(
        &elevib(&[
            "simulate",
            "--scenario",
            "eccentric",
            "--set",
            "hoistway.segments=100",
        ]),
        &["hoistway.segments = 100", "over the budget", "--yes"],
    );
    let d = tempfile::tempdir().unwrap();
    let f = write(
        d.path(),
        "seg.toml",
        "scenario = \"eccentric\"\n[[axis]]\nkey = \"hoistway.segments\"\nvalues = [5, 100]\n",
    );
    err_with(
        &elevib(&["sweep", &f, "--out", s(&d.path().join("r"))]),
        &["hoistway.segments = 100", "--yes"],
    );
    assert!(!d.path().join("r").exists());
    // A run whose integration is long: tiny fixed step.
    err_with(
        &elevib(&[
            "simulate",
            "--scenario",
            "eccentric",
            "--set",
            "hoistway.segments=25",
            "--set",
            "sim.dt=1e-6",
            "--set",
            "sim.duration=9",
        ]),
        &["integrating one run", "sim.f_cut", "--yes"],
    );
    err_with(
        &elevib(&["sweep", &f, "--threads", "100000", "--dry-run"]),
        &["--threads 100000", "at most"],
    );
    // A 2 MB unknown key is echoed cut short (a file: no argument may be that long).
    let cfg = write(
        d.path(),
        "long.toml",
        &format!("{} = 1\n", "k".repeat(2_000_000)),
    );
    let o = elevib(&["modes", "--config", &cfg]);
    err_with(&o, &["(2000000 characters)", "did you mean"]);
    assert!(stderr(&o).len() < 1000, "{} bytes", stderr(&o).len());
}

#[test]
fn missing_inputs_exit_2_everywhere() {
    let d = tempfile::tempdir().unwrap();
    let nowhere = d.path().join("nowhere");
    err_with(&elevib(&["plot", s(&nowhere)]), &["nowhere"]);
    err_with(
        &elevib(&["merge", s(&nowhere), "--out", s(&d.path().join("m"))]),
        &["nowhere", "does not exist"],
    );
    err_with(
        &elevib(&[
            "calibrate",
            "--unknown",
            "hoistway.travel=8:150",
            "--target-file",
            s(&nowhere),
        ]),
        &["nowhere"],
    );
    err_with(&elevib(&["sweep", s(&nowhere)]), &["nowhere"]);
}

#[test]
fn closed_and_full_stdout_end_quietly() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), "s.toml", SMALL);
    let out = d.path().join("r");
    // The reader goes away before elevib writes: EPIPE on the first line.
    let mut child = cmd(&["sweep", &f, "--out", s(&out)])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(141), "{}", stderr(&o));
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    assert_clean(&out);
    for args in [&["params"][..], &["sweep", &f, "--dry-run"][..]] {
        let full = std::fs::File::create("/dev/full").unwrap();
        let o = cmd(args).stdout(full).output().unwrap();
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    }
}

#[test]
fn terminal_and_json_outputs_carry_units_and_labels() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), "s.toml", SMALL);
    let out = d.path().join("r");
    let o = elevib(&["sweep", &f, "--out", s(&out)]);
    ok(&o);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("run.speed (m/s)"), "{text}");
    assert!(
        text.lines()
            .any(|l| l.contains("stress_max_mpa") && l.ends_with("MPa")),
        "{text}"
    );
    assert!(stderr(&o).contains("backend: cpu"), "{}", stderr(&o));
    // summary.json: labelled envelopes, exactly these fields.
    let sj: serde_json::Value = serde_json::from_str(&read(&out.join("summary.json"))).unwrap();
    let fields = |v: &serde_json::Value| -> Vec<String> {
        let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
        k.sort();
        k
    };
    let env = &sj["metrics"]["stress_max_mpa"];
    assert_eq!(
        fields(env),
        ["count", "max", "max_id", "min", "min_id", "unit"]
    );
    assert_eq!(env["unit"], "MPa");
    let p = &sj["axes"]["car.load"]["braking"][0];
    assert_eq!(fields(p), ["count", "metrics", "slope_of_max", "value"]);
    assert_eq!(
        fields(&p["metrics"]["acc_pp"]),
        ["max", "max_id", "min", "min_id", "unit"]
    );
    assert_eq!(p["metrics"]["acc_pp"]["unit"], "m/s^2");
    assert_eq!(
        (sj["computed"].as_u64(), sj["copied"].as_u64()),
        (Some(9), Some(3))
    );
    // columns.json names and explains every column, in order.
    let cj: serde_json::Value = serde_json::from_str(&read(&out.join("columns.json"))).unwrap();
    let cols = cj["columns"].as_array().unwrap();
    let header = read(&out.join("variants.csv"))
        .lines()
        .next()
        .unwrap()
        .to_string();
    let names: Vec<&str> = cols.iter().map(|c| c["name"].as_str().unwrap()).collect();
    assert_eq!(names.join(","), header);
    for c in cols {
        assert!(!c["meaning"].as_str().unwrap().is_empty(), "{c}");
    }
    let unit = |n: &str| cols.iter().find(|c| c["name"] == n).unwrap()["unit"].clone();
    assert_eq!(unit("run.speed"), "m/s");
    assert_eq!(unit("acc_peak"), "m/s^2");
    // --quiet drops the backend line; a refused run never printed it.
    let o = elevib(&["sweep", &f, "--out", s(&out), "--force", "--quiet"]);
    ok(&o);
    assert!(!stderr(&o).contains("backend:"), "{}", stderr(&o));
    let o = elevib(&["sweep", &f, "--out", s(&out)]);
    err_with(&o, &["already exists"]);
    assert!(!stderr(&o).contains("backend:"), "{}", stderr(&o));
    // --dry-run names the shard count only with --shard; an empty shard prints no rate.
    let o = elevib(&["sweep", &f, "--dry-run", "--shard", "2/5"]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("(3 in shard 2/5)"));
    let o = elevib(&[
        "sweep",
        &f,
        "--out",
        s(&d.path().join("e")),
        "--shard",
        "13/20",
    ]);
    ok(&o);
    let t = String::from_utf8_lossy(&o.stdout);
    assert!(
        t.contains("no variants in this shard") && !t.contains("variant-steps/s"),
        "{t}"
    );
}

// ---------------------------------------------------------------------------------------
// The second round of attacks: the files around the results, the build and backend in
// the identity, bounded input. Each reproducer of that round is a test below.

/// A runs-in-a-second simulate with `extra` arguments.
fn quick_sim(extra: &[&str]) -> Output {
    let mut args = vec![
        "simulate",
        "--scenario",
        "eccentric",
        "--set",
        "sim.duration=0.3",
        "--set",
        "sim.settle=0.1",
    ];
    args.extend_from_slice(extra);
    elevib(&args)
}

/// Runs `sh -c script` with a memory limit (KiB of address space) and a time limit (s):
/// an unbounded read or allocation ends in the limit, never on the test machine.
fn limited(script: &str, kib: u64, secs: u64) -> Output {
    let bin = env!("CARGO_BIN_EXE_elevib");
    let mut child = std::process::Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v {kib}; {}",
            script.replace("ELEVIB", bin)
        ))
        .env_remove(elevib::io::failpoint::VAR)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > Duration::from_secs(secs) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("`{script}` still ran after {secs} s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn mkfifo(p: &Path) {
    let ok = std::process::Command::new("mkfifo")
        .arg(p)
        .status()
        .unwrap()
        .success();
    assert!(ok, "mkfifo {}", p.display());
}

fn is_root() -> bool {
    std::fs::read_to_string("/proc/self/status")
        .map(|s| {
            s.lines()
                .any(|l| l.starts_with("Uid:") && l.split_whitespace().nth(1) == Some("0"))
        })
        .unwrap_or(false)
}

#[test]
fn output_paths_that_are_not_regular_files_are_refused_and_dash_is_stdout() {
    use std::os::unix::fs::FileTypeExt;
    let d = tempfile::tempdir().unwrap();
    let target = d.path().join("target.csv");
    std::fs::write(&target, "keep").unwrap();
    let link = d.path().join("link.csv");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let fifo = d.path().join("fifo.csv");
    mkfifo(&fifo);
    let folder = d.path().join("folder");
    std::fs::create_dir(&folder).unwrap();
    let mut cases = vec![
        (link.clone(), "symbolic link"),
        (fifo.clone(), "FIFO"),
        (folder.clone(), "directory"),
    ];
    let null = d.path().join("mynull");
    if is_root() {
        let made = std::process::Command::new("mknod")
            .args([s(&null), "c", "1", "3"])
            .status()
            .unwrap()
            .success();
        if made {
            cases.push((null.clone(), "character device"));
        }
    }
    for (path, kind) in &cases {
        for flag in ["--out", "--cycles"] {
            let o = quick_sim(&[flag, s(path)]);
            err_with(&o, &[s(path), kind]);
        }
    }
    let o = elevib(&["simulate", "--scenario", "travel", "--plot", s(&link)]);
    err_with(&o, &["link.csv", "symbolic link"]);
    // Nothing was replaced, nothing was written through the link.
    assert_eq!(read(&target), "keep");
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    if null.exists() {
        assert!(std::fs::metadata(&null)
            .unwrap()
            .file_type()
            .is_char_device());
    }
    // A regular file is replaced; `-` is standard output.
    ok(&quick_sim(&["--out", s(&target)]));
    assert!(read(&target).starts_with("t,cabin_acc"));
    let o = quick_sim(&["--out", "-"]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("t,cabin_acc"));
    assert!(!Path::new("-").exists());
}

#[test]
fn a_linked_lock_file_is_refused_and_its_target_untouched() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), "s.toml", SMALL);
    let victim = d.path().join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    let sym = d.path().join("Ls");
    std::fs::create_dir(&sym).unwrap();
    std::os::unix::fs::symlink(&victim, sym.join(".elevib.lock")).unwrap();
    err_with(
        &elevib(&["sweep", &f, "--out", s(&sym), "--quiet"]),
        &[".elevib.lock", "symbolic link"],
    );
    let hard = d.path().join("Lh");
    std::fs::create_dir(&hard).unwrap();
    std::fs::hard_link(&victim, hard.join(".elevib.lock")).unwrap();
    err_with(
        &elevib(&["sweep", &f, "--out", s(&hard), "--quiet"]),
        &[".elevib.lock", "link"],
    );
    // merge locks its --out the same way.
    let one = d.path().join("one");
    ok(&elevib(&["sweep", &f, "--out", s(&one), "--quiet"]));
    err_with(
        &elevib(&["merge", s(&one), "--out", s(&sym)]),
        &[".elevib.lock", "symbolic link"],
    );
    assert_eq!(read(&victim), "precious");
    // A run that is refused leaves no lock file where it found none.
    let other = d.path().join("other");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join("notes.txt"), "mine").unwrap();
    err_with(&elevib(&["sweep", &f, "--out", s(&other)]), &["--force"]);
    err_with(
        &elevib(&["sweep", &f, "--out", s(&other), "--resume"]),
        &["no manifest.json"],
    );
    assert_eq!(names(&other), ["notes.txt"]);
}

/// Runs `sweep f --out dir` with a failpoint and a build id (None: this build's).
fn sweep_as(
    f: &str,
    dir: &Path,
    extra: &[&str],
    build: Option<&str>,
    crash_at: Option<u64>,
) -> Output {
    let mut args = vec!["sweep", f, "--out", s(dir), "--quiet", "--threads", "1"];
    args.extend_from_slice(extra);
    let mut c = cmd(&args);
    if let Some(b) = build {
        c.env("ELEVIB_BUILD_ID", b);
    }
    if let Some(k) = crash_at {
        c.env(elevib::io::failpoint::VAR, k.to_string());
    }
    c.output().unwrap()
}

#[test]
fn rows_of_another_build_are_refused_on_resume_and_merge_unless_accepted() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), "s.toml", &many(8));
    let full = d.path().join("full");
    ok(&sweep_as(&f, &full, &[], None, None));
    let want = read(&full.join("variants.csv"));
    // Killed after two batches under the previous build, resumed under this one.
    let part = d.path().join("part");
    let o = sweep_as(&f, &part, &[], Some("0.1.0+previous"), Some(11));
    assert_eq!(o.status.code(), Some(elevib::io::failpoint::EXIT_CODE));
    let o = sweep_as(&f, &part, &["--resume"], None, None);
    err_with(&o, &["0.1.0+previous", "--accept-build"]);
    assert!(!part.join("variants.csv").exists());
    // The user who knows the change is harmless says so; the manifest records it.
    ok(&sweep_as(
        &f,
        &part,
        &["--resume", "--accept-build"],
        None,
        None,
    ));
    assert_eq!(read(&part.join("variants.csv")), want);
    let m = read(&part.join("manifest.json"));
    assert!(
        m.contains("0.1.0+previous") && m.contains("accept-build"),
        "{m}"
    );
    // A shard from each build does not merge without the same acceptance.
    let one = d.path().join("one");
    let two = d.path().join("two");
    ok(&sweep_as(
        &f,
        &one,
        &["--shard", "1/2"],
        Some("0.1.0+previous"),
        None,
    ));
    ok(&sweep_as(&f, &two, &["--shard", "2/2"], None, None));
    let merged = d.path().join("merged");
    err_with(
        &elevib(&["merge", s(&one), s(&two), "--out", s(&merged)]),
        &["0.1.0+previous", "shard 1/2", "--accept-build"],
    );
    assert!(!merged.join("variants.csv").exists());
    ok(&elevib(&[
        "merge",
        s(&one),
        s(&two),
        "--out",
        s(&merged),
        "--accept-build",
    ]));
    assert_eq!(read(&merged.join("variants.csv")), want);
    assert!(read(&merged.join("manifest.json")).contains("accept-build"));
}

/// Whether `--backend gpu` finds an adapter here (lavapipe counts).
fn gpu_here() -> bool {
    matches!(elevib::backend::gpu::GpuContext::new(true), Ok(Some(_)))
}

#[test]
fn rows_of_another_backend_are_refused_on_resume_and_merge() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), "g.toml", &many(8));
    if !gpu_here() {
        eprintln!("SKIPPED: no GPU adapter (not even lavapipe)");
        return;
    }
    let mix = d.path().join("mixg");
    let o = sweep_as(&f, &mix, &["--backend", "cpu"], None, Some(11));
    assert_eq!(o.status.code(), Some(elevib::io::failpoint::EXIT_CODE));
    err_with(
        &sweep_as(&f, &mix, &["--resume", "--backend", "gpu"], None, None),
        &["cpu-f64", "gpu-f32", "--accept-build"],
    );
    assert!(!mix.join("variants.csv").exists());
    // The same backend resumes.
    ok(&sweep_as(
        &f,
        &mix,
        &["--resume", "--backend", "cpu"],
        None,
        None,
    ));
    let one = d.path().join("one");
    let two = d.path().join("two");
    ok(&sweep_as(
        &f,
        &one,
        &["--shard", "1/2", "--backend", "cpu"],
        None,
        None,
    ));
    ok(&sweep_as(
        &f,
        &two,
        &["--shard", "2/2", "--backend", "gpu"],
        None,
        None,
    ));
    assert!(read(&two.join("manifest.json")).contains("gpu-f32"));
    err_with(
        &elevib(&["merge", s(&one), s(&two), "--out", s(&d.path().join("m"))]),
        &["cpu-f64", "gpu-f32", "shard 2/2"],
    );
}

/// Multiplies `metric` by 3 in every `every`-th row of `dir/variants.csv`, keeping the
/// rows' checks.
fn edit_metric(dir: &Path, metric: &str, every: usize) {
    let p = dir.join("variants.csv");
    let text = read(&p);
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let col = header.split(',').position(|c| c == metric).unwrap();
    let mut out = format!("{header}\n");
    for (i, line) in lines.enumerate() {
        let mut f: Vec<String> = line.split(',').map(String::from).collect();
        if i % every == 0 {
            if let Ok(v) = f[col].parse::<f64>() {
                f[col] = format!("{}", v * 3.0);
            }
        }
        out.push_str(&f.join(","));
        out.push('\n');
    }
    std::fs::write(&p, out).unwrap();
}

#[test]
fn readers_of_a_folder_refuse_edited_rows_and_take_its_lock() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), "s.toml", SMALL);
    let out = d.path().join("r");
    ok(&elevib(&["sweep", &f, "--out", s(&out), "--quiet"]));
    // plot takes the folder's lock for what it writes.
    let lock = elevib::io::lock::DirLock::acquire(&out).unwrap();
    err_with(
        &elevib(&["plot", s(&out)]),
        &["in use by another elevib run"],
    );
    drop(lock);
    ok(&elevib(&["plot", s(&out)]));
    ok(&elevib(&[
        "query",
        s(&out),
        "--top",
        "3",
        "--sort",
        "stress_max_mpa",
    ]));
    edit_metric(&out, "stress_max_mpa", 7);
    err_with(
        &elevib(&["plot", s(&out)]),
        &["variants.csv line 2", "fails its check"],
    );
    // query verifies the rows before it prints any.
    let q = elevib(&["query", s(&out), "--top", "3", "--sort", "stress_max_mpa"]);
    err_with(&q, &["variants.csv line 2", "fails its check"]);
    assert!(
        q.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&q.stdout)
    );
    // The library's readers refuse the same file.
    assert!(results::read_rows(&out).is_err());
    assert!(elevib::view::SweepScan::read(&out).is_err());
}

/// 3 trajectories x 3 points = 9 short variants of a morris design.
const MORRIS_SMALL: &str = r#"
name = "mor"
scenario = "eccentric"
[set]
"sim.duration" = 0.5
"sim.settle" = 0.2
"sim.dt" = 0.001
[design]
method = "morris"
trajectories = 3
levels = 4
[sensitivity]
metrics = ["acc_pp"]
[[axis]]
key = "car.load"
min = 0.0
max = 1.0
[[axis]]
key = "tension_sheave.mass"
min = 1000.0
max = 1500.0
"#;

#[test]
fn sensitivity_refuses_edited_rows_takes_the_lock_and_finds_its_sweep_file_from_anywhere() {
    let d = tempfile::tempdir().unwrap();
    let work = d.path().join("work");
    std::fs::create_dir(&work).unwrap();
    write(&work, "m.toml", MORRIS_SMALL);
    // The sweep file is given relative to `work`; the analysis runs from elsewhere.
    let o = cmd(&["sweep", "m.toml", "--out", "r", "--quiet"])
        .current_dir(&work)
        .output()
        .unwrap();
    ok(&o);
    let out = work.join("r");
    let o = cmd(&["sensitivity", s(&out)])
        .current_dir(d.path())
        .output()
        .unwrap();
    ok(&o);
    let lock = elevib::io::lock::DirLock::acquire(&out).unwrap();
    err_with(
        &elevib(&["sensitivity", s(&out)]),
        &["in use by another elevib run"],
    );
    drop(lock);
    edit_metric(&out, "acc_pp", 4);
    err_with(
        &cmd(&["sensitivity", s(&out)])
            .current_dir(&work)
            .output()
            .unwrap(),
        &["variants.csv line 2", "fails its check"],
    );
}

#[test]
fn a_manifest_with_seventeen_digit_ranges_reads_back() {
    // 0.00011497391529296791 is one the default JSON float parser reads one ulp off,
    // which made the manifest's own check fail right after the sweep wrote it.
    let d = tempfile::tempdir().unwrap();
    let f = write(
        d.path(),
        "r.toml",
        r#"
name = "r"
scenario = "eccentric"
[set]
"sim.duration" = 0.5
"sim.settle" = 0.2
[[axis]]
key = "sim.dt"
values = [0.00011497391529296791, 0.0006226165460347109]
"#,
    );
    let out = d.path().join("r");
    let o = elevib(&["sweep", &f, "--out", s(&out), "--quiet"]);
    ok(&o);
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    assert!(results::Manifest::read(&out).is_ok());
    ok(&elevib(&["plot", s(&out)]));
}

#[test]
fn force_removes_what_the_previous_run_wrote_and_a_killed_force_resumes() {
    let d = tempfile::tempdir().unwrap();
    // A morris sweep with its analysis and plots, then a grid run forced into its folder.
    let morris = write(
        d.path(),
        "m.toml",
        r#"
name = "m"
scenario = "eccentric"
[set]
"sim.duration" = 0.5
"sim.settle" = 0.2
"sim.dt" = 0.001
[design]
method = "morris"
trajectories = 4
levels = 4
[[axis]]
key = "car.load"
min = 0.0
max = 1.0
[[axis]]
key = "tension_sheave.mass"
min = 1000.0
max = 1500.0
"#,
    );
    let out = d.path().join("r");
    ok(&elevib(&["sweep", &morris, "--out", s(&out), "--quiet"]));
    assert!(out.join("sensitivity.md").exists());
    let old_plots = names(&out.join("plots"));
    let f = write(d.path(), "s.toml", SMALL);
    ok(&elevib(&[
        "sweep",
        &f,
        "--out",
        s(&out),
        "--force",
        "--quiet",
    ]));
    assert!(!out.join("sensitivity.md").exists());
    assert!(!out.join("sensitivity.json").exists());
    let new_plots = names(&out.join("plots"));
    for p in &old_plots {
        if p.contains("tension_sheave") || p.contains("tornado") || p.contains("morris") {
            assert!(!new_plots.contains(p), "{p} survived --force");
        }
    }
    // A --force killed at any durability point leaves a folder --resume finishes.
    let full = d.path().join("full");
    ok(&elevib(&["sweep", &f, "--out", s(&full), "--quiet"]));
    let want = read(&full.join("variants.csv"));
    let mut points = 0;
    for k in 1..60u64 {
        let dir = d.path().join(format!("f{k}"));
        copy_dir(&out, &dir);
        let o = sweep_as(&f, &dir, &["--force"], None, Some(k));
        if o.status.success() {
            break;
        }
        assert_eq!(o.status.code(), Some(elevib::io::failpoint::EXIT_CODE));
        points += 1;
        let o = sweep_as(&f, &dir, &["--resume"], None, None);
        ok(&o);
        assert_eq!(read(&dir.join("variants.csv")), want, "point {k}");
    }
    assert!(points >= 5, "only {points} durability points");
}

#[test]
fn a_killed_merge_leaves_no_finished_looking_folder() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), "s.toml", SMALL);
    let one = d.path().join("one");
    let two = d.path().join("two");
    ok(&elevib(&[
        "sweep",
        &f,
        "--out",
        s(&one),
        "--shard",
        "1/2",
        "--quiet",
    ]));
    ok(&elevib(&[
        "sweep",
        &f,
        "--out",
        s(&two),
        "--shard",
        "2/2",
        "--quiet",
    ]));
    let whole = d.path().join("whole");
    ok(&elevib(&["merge", s(&one), s(&two), "--out", s(&whole)]));
    let want = read(&whole.join("variants.csv"));
    let mut points = 0;
    for k in 1..40u64 {
        let out = d.path().join(format!("m{k}"));
        let o = cmd(&["merge", s(&one), s(&two), "--out", s(&out)])
            .env(elevib::io::failpoint::VAR, k.to_string())
            .output()
            .unwrap();
        if o.status.success() {
            break;
        }
        points += 1;
        // Whatever is left: a finished folder, or one the same merge finishes.
        if out.join("variants.csv").exists() {
            let m = Manifest::read(&out);
            assert!(
                m.is_ok_and(|m| !m.complete) || out.join("manifest.json").exists(),
                "point {k}: a variants.csv without a manifest"
            );
        }
        ok(&elevib(&["merge", s(&one), s(&two), "--out", s(&out)]));
        assert_eq!(read(&out.join("variants.csv")), want, "point {k}");
    }
    assert!(points >= 3, "only {points} durability points");
}

#[test]
fn inputs_that_are_devices_fifos_or_too_large_are_refused() {
    let d = tempfile::tempdir().unwrap();
    // 2 GiB of address space: far more than elevib needs, far less than an unbounded read.
    let lim = 2 * 1024 * 1024;
    let o = limited("ELEVIB simulate --config /dev/zero", lim, 30);
    err_with(&o, &["/dev/zero", "character device"]);
    let o = limited("ELEVIB sweep /dev/zero --dry-run", lim, 30);
    err_with(&o, &["/dev/zero", "character device"]);
    let inc = write(
        d.path(),
        "inc.toml",
        &SMALL.replace("[set]", "[base]\nconfig = \"/dev/zero\"\n[set]"),
    );
    let o = limited(&format!("ELEVIB sweep {inc} --dry-run"), lim, 30);
    err_with(&o, &["/dev/zero", "character device"]);
    let fifo = d.path().join("fifo.toml");
    mkfifo(&fifo);
    let o = limited(&format!("ELEVIB sweep {} --dry-run", s(&fifo)), lim, 30);
    err_with(&o, &["fifo.toml", "FIFO"]);
    // A regular file over the size limit is refused with its size.
    let big = d.path().join("big.toml");
    std::fs::write(&big, format!("# {}\n", "x".repeat(17 << 20))).unwrap();
    let o = limited(&format!("ELEVIB simulate --config {}", s(&big)), lim, 30);
    err_with(&o, &["big.toml", "17825795 bytes", "16777216"]);
    // An allocation sized by a user number is checked before it is made.
    let o = limited("ELEVIB bench --variants 100000000", lim, 30);
    err_with(&o, &["--variants 100000000", "memory"]);
}

/// The tables a design holds (the LHS permutations, the Morris trajectories and the
/// candidates' distances) are checked against the memory budget before they are made.
#[test]
fn design_tables_are_checked_against_the_memory_budget() {
    let d = tempfile::tempdir().unwrap();
    let axes = "[[axis]]\nkey = \"car.load\"\nmin = 0.0\nmax = 1.0\n[[axis]]\nkey = \"run.speed\"\nmin = 1.0\nmax = 2.0\n";
    let lhs = write(
        d.path(),
        "lhs.toml",
        &format!("name = \"l\"\nscenario = \"eccentric\"\n[design]\nmethod = \"lhs\"\ncount = 1000000\nseed = 1\n{axes}"),
    );
    let morris = write(
        d.path(),
        "morris.toml",
        &format!("name = \"m\"\nscenario = \"eccentric\"\n[design]\nmethod = \"morris\"\ntrajectories = 10\noptimise = 3000\nlevels = 4\n{axes}"),
    );
    let with_budget = |file: &str, budget: &str| {
        crate::common::cmd(&["sweep", file, "--dry-run"])
            .env(elevib::budget::MEMORY_BUDGET_VAR, budget)
            .output()
            .unwrap()
    };
    // 8 MB of permutations; 73 MB of candidate points and distances: over a 4 MB budget.
    err_with(
        &with_budget(&lhs, "4000000"),
        &["count = 1000000 x 2 axes", "8 MB", "ELEVIB_MEMORY_BUDGET"],
    );
    err_with(
        &with_budget(&morris, "4000000"),
        &["optimise = 3000", "73 MB", "lower optimise"],
    );
    // Within a budget that holds them, the same files are designs.
    ok(&with_budget(&lhs, "100000000"));
    ok(&with_budget(&morris, "100000000"));
}

#[test]
fn a_sweep_alternating_short_and_long_variants_needs_yes() {
    let d = tempfile::tempdir().unwrap();
    // 500 loads x 2 durations, the duration varying fastest: ids alternate between a
    // 0.01 s and a 140 s variant of the untruncated model (every mode stepped).
    let f = write(
        d.path(),
        "alt.toml",
        "name = \"alt\"\nscenario = \"eccentric\"\n[set]\n\"hoistway.segments\" = 30\n\"sim.f_cut\" = \"none\"\n\
         \"sim.settle\" = 0.005\n[[axis]]\nkey = \"car.load\"\nmin = 0.0\nmax = 1.0\n\
         steps = 500\n[[axis]]\nkey = \"sim.duration\"\nvalues = [0.01, 140.0]\n",
    );
    let out = d.path().join("r");
    let o = limited(
        &format!("ELEVIB sweep {f} --out {} --quiet --backend cpu", s(&out)),
        4 * 1024 * 1024,
        120,
    );
    err_with(&o, &["--yes"]);
    assert!(!out.join("variants.csv").exists());
}

#[test]
fn forged_rows_that_are_not_design_points_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let (f, part, _) = interrupted(d.path(), &many(8), 1);
    let m = Manifest::read(&part).unwrap();
    let key = m.identity.sha256.clone();
    // The first row of the first batch, its speed changed and its check recomputed.
    let forge = |change: &dyn Fn(&mut Vec<String>)| {
        let mut recs = journal_records(&part);
        let text = String::from_utf8(recs[1].1.clone()).unwrap();
        let first = text.lines().next().unwrap().to_string();
        let (body, _) = first.rsplit_once(',').unwrap();
        let mut cells: Vec<String> = body.split(',').map(String::from).collect();
        change(&mut cells);
        let body = cells.join(",");
        let forged = format!("{body},{}", results::row_check(&key, &body));
        recs[1].1 = text.replacen(&first, &forged, 1).into_bytes();
        let dir = d.path().join(format!("forged-{}", cells[1]));
        copy_dir(&part, &dir);
        rewrite_journal(&dir, &recs);
        dir
    };
    let dir = forge(&|c| c[1] = "0.777".into());
    err_with(&resume(&f, &dir), &["run.speed", "0.777", "design"]);
    let dir = forge(&|c| c[3] = "braking".into());
    err_with(&resume(&f, &dir), &["scenario", "braking", "design"]);
    ok(&resume(&f, &part));
}

#[test]
fn a_restored_summary_keeps_the_run_counts_and_says_it_was_restored() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), "s.toml", SMALL);
    let out = d.path().join("r");
    ok(&elevib(&["sweep", &f, "--out", s(&out), "--quiet"]));
    let before = results::read_summary(&out).unwrap();
    std::fs::remove_file(out.join("summary.json")).unwrap();
    ok(&resume(&f, &out));
    let after = results::read_summary(&out).unwrap();
    assert_eq!(
        (after.variants, after.failed, after.computed, after.copied),
        (
            before.variants,
            before.failed,
            before.computed,
            before.copied
        )
    );
    assert_ne!(after.run.backend, "none");
    assert!(
        after.run.backend.contains("restored"),
        "{}",
        after.run.backend
    );
}

#[test]
fn an_axis_whose_samples_are_not_finite_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let f = write(
        d.path(),
        "ln.toml",
        "name = \"ln\"\nscenario = \"eccentric\"\n[design]\nmethod = \"lhs\"\ncount = 8\n\
         [[axis]]\nkey = \"car.load\"\ndist = \"lognormal\"\nmedian = 0.5\nsigma = 1e300\n",
    );
    err_with(
        &elevib(&["sweep", &f, "--dry-run"]),
        &["car.load", "not finite"],
    );
}
