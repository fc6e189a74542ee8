//! `elevib plot`: the SVG plots and results page of a sweep folder.

use anyhow::Result;

use crate::cli::args::PlotArgs;

pub fn run(a: PlotArgs) -> Result<()> {
    let PlotArgs { dir, color_by } = a;
    if !dir.join("variants.csv").is_file() {
        return Err(elevib::Error::Usage(format!(
            "{} holds no variants.csv: give a sweep results folder",
            dir.display()
        ))
        .into());
    }
    let options = elevib::view::PlotOptions {
        colour_by: color_by,
    };
    let plots = elevib::view::plot_sweep_with(&dir, &options)?;
    // A saltelli / morris folder also gets its tornado / bar charts.
    let tornado = elevib::sensitivity::dir::plot_dir(&dir)?;
    let index = elevib::view::write_page(&dir, &plots)?;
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
