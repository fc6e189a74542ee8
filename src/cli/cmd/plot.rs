//! `elevib plot`: the SVG plots and results page of a sweep folder, written under the
//! folder's lock and recorded in its manifest.

use anyhow::Result;

use crate::cli::args::PlotArgs;

pub fn run(a: PlotArgs) -> Result<()> {
    let PlotArgs {
        dir,
        color_by,
        limits,
        objective,
    } = a;
    if !dir.join("variants.csv").is_file() {
        return Err(elevib::Error::from(elevib::error::FolderError::Unusable {
            dir: dir.display().to_string(),
            problem: "holds no variants.csv: give a sweep results folder".into(),
        })
        .into());
    }
    let options = elevib::view::PlotOptions {
        colour_by: color_by,
    };
    let (limits, objective) =
        crate::cli::plan::limits_and_objective(&limits, objective.as_deref())?;
    let rejudge = !limits.is_empty() || objective.is_some();
    let (plots, tornado, index) = elevib::sweep::results::manifest::writing_outputs(&dir, || {
        if rejudge {
            let (d, found) = elevib::sweep::judge::judge_again(&dir, &limits, objective.clone())?;
            if !found {
                errln!(
                    "warning: the sweep file of {} is not found: its [limits] are left out",
                    dir.display()
                );
            }
            for line in d.verdict_lines() {
                errln!("  {line}");
            }
        }
        let plots = elevib::view::plot_sweep_with(&dir, &options)?;
        // A saltelli / morris folder also gets its tornado / bar charts.
        let tornado = elevib::sensitivity::dir::plot_dir(&dir)?;
        let index = elevib::view::write_page(&dir, &plots)?;
        let mut files: Vec<_> = plots.plots.iter().map(|p| p.path.clone()).collect();
        files.extend(tornado.iter().cloned());
        files.push(index.clone());
        Ok(((plots, tornado, index), files))
    })?;
    for p in &plots.plots {
        outln!("{}", p.path.display());
    }
    for m in &plots.maps {
        outln!("{}", m.path.display());
    }
    for f in &tornado {
        outln!("{}", f.display());
    }
    outln!("{}", index.display());
    errln!(
        "wrote {} plots and the results page {}",
        plots.plots.len() + plots.maps.len() + tornado.len(),
        index.display()
    );
    for why in &plots.skipped {
        errln!("not drawn: {why}");
    }
    Ok(())
}
