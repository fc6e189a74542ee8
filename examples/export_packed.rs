//! Writes the `elevib bench` batch as packed models (the layout of `reduced::layout`) for
//! peers outside Rust (`scripts/numpy_peer.py`): `export_packed DIR [VARIANTS [SEGMENTS]]`.
//!
//! - `models.f64`: the packed array (little-endian f64) of the first variant of each
//!   distinct modal model, one after another;
//! - `index.json`: each model's offset in `models.f64` and the offsets of its arrays
//!   inside it (from `Layout`, so a reader needs no copy of the header's field numbers),
//!   each variant's model, step, step counts and eccentric input, and elevib's metrics of
//!   every variant (`stress_max_mpa`, `acc_peak`) for the peer to check its own against.

use std::io::Write;

use elevib::backend::cpu;
use elevib::bench::{batch, BenchSpec};
use elevib::reduced::layout::Weight;
use elevib::simulate::{model_key, Prepared};

fn fail(msg: String) -> ! {
    eprintln!("export_packed: {msg}");
    std::process::exit(1)
}

fn write(path: &std::path::Path, values: &[f64]) {
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(path, bytes).unwrap_or_else(|e| fail(format!("{}: {e}", path.display())));
}

fn main() {
    let mut args = std::env::args().skip(1);
    let Some(dir) = args.next().map(std::path::PathBuf::from) else {
        fail("usage: export_packed DIR [VARIANTS [SEGMENTS]]".into())
    };
    let variants = args.next().map_or(Ok(2000), |s| s.parse());
    let segments = args.next().map_or(Ok(5), |s| s.parse());
    let (Ok(variants), Ok(segments)) = (variants, segments) else {
        fail("VARIANTS and SEGMENTS are whole numbers".into())
    };
    // The bench's batch: dt = 1 ms at n = 5, the auto step otherwise.
    let spec = BenchSpec {
        variants,
        segments,
        dt: (segments == 5).then_some(1e-3),
        ..BenchSpec::default()
    };
    let prepared: Vec<Prepared> = cpu::prepare_all(&batch(&spec))
        .into_iter()
        .collect::<Result<_, _>>()
        .unwrap_or_else(|e| fail(e.to_string()));
    let results = cpu::run_prepared(&prepared.iter().cloned().map(Ok).collect::<Vec<_>>());
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| fail(format!("{}: {e}", dir.display())));
    let mut keys: Vec<String> = Vec::new();
    let (mut models, mut spans, mut rows) = (vec![], vec![], vec![]);
    for p in &prepared {
        let key = format!("{:?}", model_key(&p.params));
        let m = keys.iter().position(|k| *k == key).unwrap_or_else(|| {
            let l = p.reduced.layout();
            keys.push(key);
            spans.push(serde_json::json!({
                "offset": models.len(), "len": p.packed.len(),
                "slots": l.slots, "outputs": l.outputs, "dt": p.grid.dt,
                "lam_re": l.lam_re(), "lam_im": l.lam_im(),
                "a_end_re": l.a(Weight::End, 0, false), "a_end_im": l.a(Weight::End, 0, true),
                "cz_re": l.cz_re(), "cz_im": l.cz_im(), "cz_stride": l.cz_stride(),
                "d": l.d(), "static_top": l.static_top(),
            }));
            models.extend_from_slice(&p.packed);
            keys.len() - 1
        });
        let e = &p.reduced.excitation;
        rows.push(serde_json::json!({
            "model": m, "dt": p.grid.dt, "steps": p.grid.steps, "first_step": p.grid.first_step,
            "ecc_k": e.ecc_k, "ecc_c": e.ecc_c, "omega": e.omega, "phase": e.phase,
            "phase_t0": e.phase_t0,
        }));
    }
    let metrics: Vec<serde_json::Value> = results
        .iter()
        .map(|r| match r {
            Ok(m) => {
                serde_json::json!({"stress_max_mpa": m.stress_max_mpa, "acc_peak": m.acc_peak})
            }
            Err(e) => fail(e.to_string()),
        })
        .collect();
    write(&dir.join("models.f64"), &models);
    let index = serde_json::json!({
        "segments": segments,
        "models": spans,
        "variants": rows,
        "elevib_metrics": metrics,
    });
    let path = dir.join("index.json");
    let mut f =
        std::fs::File::create(&path).unwrap_or_else(|e| fail(format!("{}: {e}", path.display())));
    writeln!(f, "{index}").unwrap_or_else(|e| fail(format!("{}: {e}", path.display())));
    println!(
        "export_packed: {variants} variants, {} distinct models, n = {segments}, into {}",
        keys.len(),
        dir.display()
    );
}
