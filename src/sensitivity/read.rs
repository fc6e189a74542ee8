//! Reading a sweep's `variants.csv` into [`Samples`], one per scenario, columnar and
//! streamed: one reused record buffer, only the columns the analysis needs parsed
//! (id, scenario, the swept keys, the chosen metrics, error), so a 1e6-row file takes
//! seconds and memory grows only with the output columns (8 bytes per point and metric).
//!
//! Columns are found by name, so extra columns (new metrics, checksums) are ignored.
//! Every row's swept values are checked against the design regenerated from the sweep
//! file: a file edited after the run cannot be analysed with the wrong structure.

use std::path::Path;

use super::samples::{Samples, FAILURES_SHOWN};
use crate::error::Error;
use crate::sweep::spec::SweepSpec;

/// What reading found, beside the samples.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReadStats {
    pub rows: u64,
    /// Rows with a non-empty `error`.
    pub failed_rows: u64,
    /// Design rows absent from the file.
    pub missing_rows: u64,
}

fn bad(path: &Path, msg: impl std::fmt::Display) -> Error {
    Error::damaged(path, msg)
}

/// Reads `path` (a `variants.csv` of `spec`) into one [`Samples`] per scenario of the
/// spec (in its order) with columns `metrics`; `None` for scenarios not in `only`.
pub fn read_variants(
    path: &Path,
    spec: &SweepSpec,
    metrics: &[String],
    only: Option<crate::excitation::Scenario>,
) -> Result<(Vec<Option<Samples>>, ReadStats), Error> {
    let file = std::fs::File::open(path)
        .map_err(|e| Error::io(format!("reading {}", path.display()), e))?;
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .buffer_capacity(1 << 20)
        .from_reader(std::io::BufReader::with_capacity(1 << 20, file));
    let header = rdr.byte_headers().map_err(|e| bad(path, e))?.clone();
    let col = |name: &str| header.iter().position(|h| h == name.as_bytes());
    let need = |name: &str, why: &str| {
        col(name).ok_or_else(|| bad(path, format!("no `{name}` column ({why})")))
    };
    let id_col = need("id", "is this a sweep's variants.csv?")?;
    let sc_col = need("scenario", "is this a sweep's variants.csv?")?;
    let err_col = need("error", "is this a sweep's variants.csv?")?;
    let keys = spec.keys();
    let key_cols = keys
        .iter()
        .map(|k| need(k, "the sweep file's axes do not match this folder"))
        .collect::<Result<Vec<_>, _>>()?;
    let metric_cols = metrics
        .iter()
        .map(|m| {
            if crate::metrics::Metrics::is_ride_column(m) && spec.metric_set().count() < crate::metrics::Metrics::COUNT {
                need(m, "the ride report's columns are written only by a sweep with the travel scenario")
            } else {
                need(m, "the sweep ran before this metric existed: run it again")
            }
        })
        .collect::<Result<Vec<_>, _>>()?;
    let design = &spec.design;
    let points = usize::try_from(design.len())
        .map_err(|_| bad(path, "the design is too large to analyse on this machine"))?;
    let ns = spec.scenarios.len();
    let total = points as u64 * ns as u64;
    let mut out: Vec<Option<Samples>> = spec
        .scenarios
        .iter()
        .map(|s| {
            only.is_none_or(|o| o == *s)
                .then(|| Samples::new(metrics.to_vec(), points))
        })
        .collect();
    let names: Vec<&[u8]> = spec.scenarios.iter().map(|s| s.name().as_bytes()).collect();
    let mut seen = vec![false; total as usize];
    let mut stats = ReadStats::default();
    let mut cursor = design.cursor();
    let mut expect = vec![0.0; keys.len()];
    let mut rec = csv::ByteRecord::new();
    let num =
        |bytes: &[u8]| -> Option<f64> { std::str::from_utf8(bytes).ok()?.trim().parse().ok() };
    while rdr.read_byte_record(&mut rec).map_err(|e| bad(path, e))? {
        stats.rows += 1;
        let line = stats.rows + 1;
        let field = |c: usize| rec.get(c).unwrap_or(b"");
        let id: u64 = std::str::from_utf8(field(id_col))
            .ok()
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| bad(path, format!("line {line}: id is not a number")))?;
        if id >= total {
            return Err(bad(
                path,
                format!("line {line}: id {id} is outside the design ({total} variants)"),
            ));
        }
        let (point, sc) = ((id / ns as u64) as usize, (id % ns as u64) as usize);
        if field(sc_col) != names[sc] {
            return Err(bad(
                path,
                format!(
                    "line {line}: id {id} should be scenario {} but the row says {}",
                    spec.scenarios[sc].name(),
                    String::from_utf8_lossy(field(sc_col))
                ),
            ));
        }
        if std::mem::replace(&mut seen[id as usize], true) {
            return Err(bad(path, format!("line {line}: id {id} appears twice")));
        }
        if !cursor.point_into(point as u64, &mut expect) {
            return Err(bad(
                path,
                format!("line {line}: id {id} is outside the design"),
            ));
        }
        for ((&c, key), &want) in key_cols.iter().zip(&keys).zip(&expect) {
            let got = num(field(c));
            // Shortest round-trip text gives the same f64; allow last-bit libm differences.
            let same = got
                .is_some_and(|g| g == want || (g - want).abs() <= 1e-12 * g.abs().max(want.abs()));
            if !same {
                return Err(bad(
                    path,
                    format!(
                        "line {line}: id {id} has {key} = {} but the sweep file's design gives {want}: the sweep file changed after the run (pass --sweep with the file that ran)",
                        String::from_utf8_lossy(field(c))
                    ),
                ));
            }
        }
        let error = field(err_col);
        let failed = !error.iter().all(u8::is_ascii_whitespace);
        if failed {
            stats.failed_rows += 1;
        }
        let Some(s) = out[sc].as_mut() else { continue };
        s.missing[point] = false;
        if failed {
            s.failed[point] = true;
            if s.failures.len() < FAILURES_SHOWN {
                s.failures
                    .push((id, String::from_utf8_lossy(error).into_owned()));
            }
            continue;
        }
        for (values, &c) in s.values.iter_mut().zip(&metric_cols) {
            let cell = field(c);
            if cell.is_empty() {
                continue;
            }
            let v = num(cell).ok_or_else(|| {
                bad(
                    path,
                    format!(
                        "line {line}: `{}` is not a number",
                        String::from_utf8_lossy(cell)
                    ),
                )
            })?;
            if v.is_finite() {
                values[point] = v;
            }
        }
    }
    stats.missing_rows = seen.iter().filter(|&&s| !s).count() as u64;
    Ok((out, stats))
}
