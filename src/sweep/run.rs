//! Running a sweep (or one shard of it) into a results folder, from start or resume to
//! the complete folder:
//!
//! 1. refuses sizes and work over the budgets (`--yes` passes them; [`crate::budget`]);
//! 2. locks the folder (one writer, [`crate::io::lock`]), removes stale temporaries and
//!    checks what is there ([`super::folder`]): nothing yet (start), an interrupted run
//!    of the same sweep identity (`--resume`: every row verified, a torn tail dropped), a
//!    complete one (`--resume` verifies it and does nothing), or anything else (refused);
//! 3. integrates the shard's ids in order, in batches ([`super::batches`]), each distinct
//!    computation once ([`super::dedupe`]), appending each batch as one framed record to
//!    the journal ([`super::journal`], fsynced at a bounded interval), so the journal
//!    always holds a verified prefix of the shard's rows;
//! 4. streams the journal into `variants.csv` and writes the summary, columns and the
//!    complete manifest ([`super::complete`]). A kill at any instant leaves a folder that
//!    `--resume` turns into the same bytes.
//!
//! Memory does not grow with the variant count: ids are generated lazily, one batch of
//! rows is held at a time, summaries are online. Progress and warnings go to a
//! [`Reporter`]; the library prints nothing.

use super::batches::{self, Batches};
use super::complete::{finish_folder, verify_complete};
use super::engine::{self, Chosen, Engine};
use super::folder::{inspect, remove_results, Found};
use super::identity::{build_id, describe_parts, Maker, Part, ACCEPTED};
use super::journal::{self, read_journal, JournalTotals};
use super::options::SweepOptions;
use super::progress::{Reporter, Started};
use super::results::manifest::{relative_to, Manifest};
use super::results::summary::Summary;
use super::shard::Shard;
use super::spec::SweepSpec;
use crate::backend::BackendChoice;
use crate::error::{Error, FolderError};
use crate::integrate::Precision;
use crate::io::lock::DirLock;

/// Runs a sweep (or one shard of it) into `opts.out` on the backend `opts.backend` picks.
pub fn run(
    spec: &SweepSpec,
    opts: &SweepOptions,
    rep: &mut dyn Reporter,
) -> Result<Summary, Error> {
    run_with(spec, opts, None, rep)
}

/// Runs a sweep on a given engine (tests hand in a failing accelerator).
pub fn run_on(
    spec: &SweepSpec,
    opts: &SweepOptions,
    engine: Engine,
    backend_name: String,
    rep: &mut dyn Reporter,
) -> Result<Summary, Error> {
    run_with(spec, opts, Some((engine, backend_name)), rep)
}

/// Runs a sweep with an engine (chosen from `opts.backend` when `None`) and a reporter.
/// A run refused before it wrote anything leaves no trace: no lock file it created, no
/// folder it created.
pub fn run_with(
    spec: &SweepSpec,
    opts: &SweepOptions,
    engine: Option<(Engine, String)>,
    rep: &mut dyn Reporter,
) -> Result<Summary, Error> {
    // A folder that `until_ci` grew holds the rows of the doubled design.
    let grown;
    let spec = match super::folder::doublings_found(spec, opts)? {
        Some(d) if d > spec.doublings => {
            grown = spec.doubled(d - spec.doublings)?;
            &grown
        }
        _ => spec,
    };
    let estimate = if opts.yes {
        None
    } else {
        super::estimate::check_sweep_size(spec.len())?;
        Some(super::estimate::check_sweep(spec, opts.shard, opts.dedupe)?.total_s)
    };
    let dir = &opts.out;
    let existed = dir.exists();
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::io(format!("creating {}", dir.display()), e))?;
    let result = run_locked(spec, opts, engine, estimate, rep);
    if result.is_err() && !existed {
        // Only an empty folder goes: one the run wrote into stays for --resume.
        let _ = std::fs::remove_dir(dir);
    }
    result
}

/// Refuses to add rows of `now` after rows of another maker, unless the user accepted
/// it; returns the folder's parts with this run's.
fn parts_with(
    manifest: &Manifest,
    rows: u64,
    now: &Maker,
    opts: &SweepOptions,
) -> Result<Vec<Part>, Error> {
    let part = |from, accepted| Part {
        shard: None,
        from,
        maker: now.clone(),
        accepted,
    };
    if rows == 0 {
        return Ok(vec![part(0, None)]);
    }
    match manifest.last_maker() {
        Some(last) if last.same_rows(now) => Ok(manifest.parts.clone()),
        _ if opts.accept_build => {
            let mut parts = manifest.parts.clone();
            parts.push(part(rows, Some(ACCEPTED.to_string())));
            Ok(parts)
        }
        _ => Err(FolderError::OtherMaker {
            what: format!("--resume: {}", opts.out.display()),
            made: describe_parts(&manifest.parts, Some(rows)),
            now: format!("this run is {now}"),
        }
        .into()),
    }
}

/// `auto` continues on the class of backend the folder's rows were made on, so a resume
/// on a machine with a GPU does not mix GPU rows into a CPU run.
/// The CPU's f32 kernel is a CPU class of its own: `auto` runs it on the CPU.
fn backend_for(opts: &SweepOptions, m: &Manifest, rows: u64) -> BackendChoice {
    use super::identity::BackendClass;
    match (opts.backend, m.last_maker().map(|k| k.backend)) {
        (BackendChoice::Auto, _) if opts.precision == Precision::F32 => BackendChoice::Cpu,
        (BackendChoice::Auto, Some(BackendClass::CpuF64 | BackendClass::CpuF32)) if rows > 0 => {
            BackendChoice::Cpu
        }
        (b, _) => b,
    }
}

/// `--precision f32` picks the CPU's f32 kernel; the GPU runs in f32 already.
fn check_precision(opts: &SweepOptions) -> Result<(), Error> {
    if opts.precision == Precision::F32 && opts.backend == BackendChoice::Gpu {
        return Err(crate::error::UsageError::Needs {
            flag: "--precision f32".into(),
            needs: "selects the CPU's f32 kernel, but --backend is gpu (which runs in f32 already): use --backend cpu or auto, or drop --precision".into(),
        }
        .into());
    }
    Ok(())
}

/// `estimate`: the estimated CPU seconds of the whole shard (said in the summary of a
/// run that starts it, beside the CPU time it took).
fn run_locked(
    spec: &SweepSpec,
    opts: &SweepOptions,
    engine: Option<(Engine, String)>,
    estimate: Option<f64>,
    rep: &mut dyn Reporter,
) -> Result<Summary, Error> {
    let dir = &opts.out;
    let mut lock = DirLock::acquire_tentative(dir)?;
    crate::io::remove_stale_temps(dir)?;
    let threads = rayon::current_num_threads();
    let build = build_id();
    let (mut manifest, totals) = match inspect(spec, opts)? {
        Found::Complete(m) => {
            lock.keep();
            return verify_complete(dir, &m, spec, rep);
        }
        Found::Interrupted(m) => {
            lock.keep();
            let t = read_journal(dir, &m, Some(spec), true, |_, _| Ok(()))?;
            (m, t)
        }
        Found::Replace { outputs } => {
            // The new manifest first, saying what is being cleared: a kill at any point
            // of the removal leaves a folder --resume finishes clearing and starts.
            lock.keep();
            let mut m = new_manifest(spec, opts, threads);
            m.outputs = outputs;
            m.clearing = true;
            m.write(dir)?;
            remove_results(dir, &m.outputs, true)?;
            m.outputs.clear();
            m.clearing = false;
            (m, fresh())
        }
        Found::Nothing => (new_manifest(spec, opts, threads), fresh()),
    };
    let shard = Shard::of(opts.shard);
    let total = shard.len(spec.len());
    // A variant like the shard's next ones, for the backend's probes (batch size, auto).
    let next = (totals.rows..total.min(totals.rows + 64)).map(|i| shard.id(i));
    check_precision(opts)?;
    let backend = backend_for(opts, &manifest, totals.rows);
    let Chosen {
        mut engine,
        name: backend_name,
        why,
        sample,
    } = engine::choose(engine, backend, opts.gpu, spec, next, rep)?;
    let maker = Maker {
        build,
        backend: engine.class(opts.precision),
        adapter: backend_name.clone(),
        cpu_kernel: matches!(engine, Engine::Cpu)
            .then(|| crate::integrate::Kernel::best().name().to_string()),
    };
    manifest.parts = parts_with(&manifest, totals.rows, &maker, opts)?;
    rep.started(&Started {
        backend: backend_name.clone(),
        why,
        threads,
        total,
        done: totals.rows,
        dropped: totals.torn.clone(),
    });
    lock.keep();
    manifest.threads = threads;
    manifest.backend = backend_name.clone();
    manifest.precision = (opts.precision != Precision::F64).then(|| opts.precision.name().into());
    manifest.complete = false;
    manifest.write(dir)?;
    let journal = journal::open(dir, totals.fresh, spec, opts.shard)?;
    let work = Batches {
        spec,
        shard,
        done: totals.rows,
        total,
        threads,
        dedupe: opts.dedupe,
        sample: sample.as_ref(),
        precision: opts.precision,
    };
    let ran = batches::run(&work, &mut engine, journal, rep)?;
    let mut run = ran.info(engine.name(&backend_name), threads);
    if totals.rows == 0 {
        run.estimated_cpu_s = estimate;
    }
    manifest.backend = run.backend.clone();
    finish_folder(dir, &mut manifest, spec, run)
}

fn fresh() -> JournalTotals {
    JournalTotals {
        fresh: true,
        ..Default::default()
    }
}

/// The manifest of a run that starts afresh (not complete, the backend still to say).
fn new_manifest(spec: &SweepSpec, opts: &SweepOptions, threads: usize) -> Manifest {
    Manifest {
        sweep: spec.name.clone(),
        sweep_file: spec.source.display().to_string(),
        identity: spec.identity.clone(),
        variants_total: spec.len(),
        shard: opts.shard,
        keys: spec.keys(),
        axis_ranges: spec.axis_ranges(),
        scenarios: spec
            .scenarios
            .iter()
            .map(|s| s.name().to_string())
            .collect(),
        dt: spec.base.sim.dt.map_or("auto".into(), |d| d.to_string()),
        dt_min: None,
        dt_max: None,
        threads,
        backend: String::new(),
        precision: None,
        complete: false,
        doublings: spec.doublings,
        sweep_file_from_folder: relative_to(&spec.source, &opts.out),
        parts: Vec::new(),
        computed: None,
        copied: None,
        merged_from: Vec::new(),
        outputs: Vec::new(),
        clearing: false,
        check: String::new(),
    }
}
