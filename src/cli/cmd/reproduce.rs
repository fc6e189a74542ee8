//! `elevib reproduce`: the paper's studies as a report with tables, plots and the verdict
//! on each of its claims.

use anyhow::Result;

use crate::cli::args::ReproduceArgs;

pub fn run(a: ReproduceArgs) -> Result<()> {
    use elevib::report::Verdict;
    let ReproduceArgs {
        params,
        out,
        force,
        quick,
        json,
    } = a;
    let base = params.resolve()?;
    // Never the committed results/paper/ unless asked for by name.
    let out = match out {
        Some(dir) => dir,
        None => elevib::report::default_out_dir(std::path::Path::new("results"), quick)?,
    };
    let mut opts = elevib::report::ReproduceOptions::new(&out, quick);
    opts.base = base;
    opts.overwrite = force;
    let s = elevib::report::reproduce(&opts)?;
    if json {
        elevib::report::write_summary_json(&out.join("summary.json"), &s)?;
    }
    let held = s.count(Verdict::Holds);
    let unjudged = s.count(Verdict::NotJudged);
    let judged = s.checks.len() - unjudged;
    if quick {
        outln!(
            "{}: {} plots, QUICK MODE: {held} of {judged} judged paper claims hold in elevib, {unjudged} not judged ({:.1} s)",
            s.report.display(),
            s.plots.len(),
            s.elapsed_s
        );
        outln!("  {}", elevib::report::QUICK_MODE_TEXT);
    } else {
        outln!(
            "{}: {} plots, {held} of {judged} paper claims hold in elevib ({:.1} s)",
            s.report.display(),
            s.plots.len(),
            s.elapsed_s
        );
    }
    for c in &s.checks {
        let note = if c.note.is_empty() {
            String::new()
        } else {
            format!(" ({})", c.note)
        };
        outln!("  [{}] {}{note}", c.verdict.word(), c.claim);
    }
    Ok(())
}
