//! The results pages in a real browser: a grid sweep (with heat maps), a Saltelli and a
//! Morris sweep (with their sensitivity result) are run, and every `index.html` they wrote
//! is opened in headless Chromium, which must load every image and find every section.
//!
//! Chromium is Debian's `chromium` (`ELEVIB_CHROMIUM` names another). Without it the test
//! says so and passes, unless `ELEVIB_REQUIRE_BROWSER` is set (`.ci/run` sets it).

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::{elevib, ok, write};

/// 3 loads x 3 eccentricities x 2 scenarios = 18 short variants: two grid axes, so maps.
const GRID: &str = r#"
name = "grid"
scenarios = ["eccentric", "rail"]
[set]
"sim.duration" = 1.2
"sim.settle" = 0.4
"sim.dt" = 0.001
[[axis]]
key = "car.load"
min = 0.0
max = 1.0
steps = 3
[[axis]]
key = "excitation.eccentric.eccentricity"
values = [0.001, 0.002, 0.003]
"#;

/// 4 base points x (2 + 2) rows = 16 variants; the default metric list.
const SALTELLI: &str = r#"
name = "salt"
scenario = "eccentric"
[set]
"sim.duration" = 1.2
"sim.settle" = 0.4
"sim.dt" = 0.001
[design]
method = "saltelli"
count = 4
seed = 3
[sensitivity]
bootstrap = 50
[[axis]]
key = "car.load"
min = 0.0
max = 1.0
[[axis]]
key = "run.speed"
min = 2.0
max = 6.0
"#;

/// 3 trajectories x 3 points = 9 variants.
const MORRIS: &str = r#"
name = "mor"
scenario = "eccentric"
[set]
"sim.duration" = 1.2
"sim.settle" = 0.4
"sim.dt" = 0.001
[design]
method = "morris"
trajectories = 3
levels = 4
optimise = 8
[[axis]]
key = "car.load"
min = 0.0
max = 1.0
[[axis]]
key = "run.speed"
min = 2.0
max = 6.0
"#;

/// A page that loads `index.html` in a frame, then tries every image the page shows and
/// writes what it found into its own DOM, which `--dump-dom` prints.
const CHECKER: &str = r#"<!DOCTYPE html>
<html><body><iframe id="f" src="index.html" width="1400" height="900"></iframe>
<pre id="out">pending</pre>
<script>
document.getElementById('f').addEventListener('load', () => {
  const d = document.getElementById('f').contentDocument;
  const srcs = [...d.images].map(i => i.getAttribute('src'));
  const res = {images: srcs.length, bad: [],
    sections: [...d.querySelectorAll('h2[id]')].map(h => h.id)};
  let left = srcs.length;
  const done = () => {
    document.getElementById('out').textContent = 'RESULT ' + JSON.stringify(res) + ' END';
  };
  if (!left) done();
  for (const s of srcs) {
    const im = new Image();
    im.onload = () => { if (im.naturalWidth === 0) res.bad.push(s); if (--left === 0) done(); };
    im.onerror = () => { res.bad.push(s); if (--left === 0) done(); };
    im.src = new URL(s, d.baseURI).href;
  }
});
</script></body></html>
"#;

fn chromium() -> Option<String> {
    let bin = std::env::var("ELEVIB_CHROMIUM").unwrap_or_else(|_| "chromium".into());
    let found = Command::new(&bin)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    found.then_some(bin)
}

/// What the browser found on `dir/index.html`: images, the ones that failed, sections.
struct Seen {
    images: usize,
    bad: Vec<String>,
    sections: Vec<String>,
}

fn open(bin: &str, dir: &Path, profile: &Path) -> Seen {
    std::fs::write(dir.join("browser-check.html"), CHECKER).unwrap();
    let url = format!("file://{}", dir.join("browser-check.html").display());
    let o = Command::new(bin)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--allow-file-access-from-files",
            "--virtual-time-budget=30000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(["--dump-dom", &url])
        .output()
        .expect("run chromium");
    let dom = String::from_utf8_lossy(&o.stdout);
    let json = dom
        .split("RESULT ")
        .nth(1)
        .and_then(|r| r.split(" END").next())
        .unwrap_or_else(|| {
            panic!(
                "no result from the browser for {}: {dom}\n{}",
                dir.display(),
                String::from_utf8_lossy(&o.stderr)
            )
        });
    let v: serde_json::Value = serde_json::from_str(json).unwrap();
    let strings = |k: &str| -> Vec<String> {
        v[k].as_array()
            .unwrap()
            .iter()
            .map(|s| s.as_str().unwrap().to_string())
            .collect()
    };
    Seen {
        images: v["images"].as_u64().unwrap() as usize,
        bad: strings("bad"),
        sections: strings("sections"),
    }
}

fn sweep(dir: &Path, name: &str, toml: &str) -> PathBuf {
    let file = write(dir, &format!("{name}.toml"), toml);
    let out = dir.join(name);
    ok(&elevib(&[
        "sweep",
        &file,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--backend",
        "cpu",
    ]));
    out
}

#[test]
fn every_results_page_loads_its_images_and_shows_its_sections_in_a_browser() {
    let Some(bin) = chromium() else {
        assert!(
            std::env::var_os("ELEVIB_REQUIRE_BROWSER").is_none(),
            "ELEVIB_REQUIRE_BROWSER is set but no chromium runs"
        );
        eprintln!("no chromium: the browser check is skipped");
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let common = ["run", "envelopes", "plots", "columns", "files"];
    let pages: [(&str, &str, &[&str]); 3] = [
        ("grid", GRID, &["maps"]),
        ("salt", SALTELLI, &["sensitivity"]),
        ("mor", MORRIS, &["sensitivity"]),
    ];
    for (name, toml, own) in pages {
        let dir = sweep(tmp.path(), name, toml);
        let seen = open(&bin, &dir, &tmp.path().join(format!("profile-{name}")));
        assert!(seen.images > 0, "{name}: no image on the page");
        assert!(
            seen.bad.is_empty(),
            "{name}: images that do not load: {:?}",
            seen.bad
        );
        for s in common.iter().chain(own.iter()) {
            assert!(
                seen.sections.iter().any(|x| x == s),
                "{name}: no section {s}: {:?}",
                seen.sections
            );
        }
        let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
        if own.contains(&"sensitivity") {
            assert!(
                html.contains("href=\"sensitivity.md\"")
                    || html.contains("href=\"sensitivity/sensitivity.md\"")
            );
            assert!(
                html.contains("sensitivity_stress_max_mpa.svg"),
                "{name}: the tornado chart"
            );
            // The default list left out the trip's metrics, which an eccentric sweep lacks.
            assert!(
                !html.contains("<code>ride_"),
                "{name}: a ride metric on the page"
            );
        }
    }
}
