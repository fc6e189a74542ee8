//! The results page after a sweep or a merge, written under the folder's lock and
//! recorded in its manifest, reported on the terminal.

use anyhow::Result;

/// After a sweep or a merge: the plots and `DIR/index.html`. The results themselves are
/// already written, so a failure here is a warning, not the command's failure.
pub fn results_page(dir: &std::path::Path) -> Result<()> {
    print_page(dir, Some(write_page(dir)))
}

/// [`elevib::view::results_page`] holding the folder's lock, its files recorded
/// in the manifest (what `--force` removes).
pub fn write_page(dir: &std::path::Path) -> elevib::Result<elevib::view::ResultsPage> {
    elevib::sweep::results::manifest::writing_outputs(dir, || {
        let page = elevib::view::results_page(dir)?;
        let mut files = vec![page.index.clone()];
        files.extend(page.plots.plots.iter().map(|p| p.path.clone()));
        Ok((page, files))
    })
}

/// Reports a results page written by [`write_page`].
pub fn print_page(
    dir: &std::path::Path,
    page: Option<elevib::Result<elevib::view::ResultsPage>>,
) -> Result<()> {
    let Some(page) = page else { return Ok(()) };
    match page {
        Ok(p) => outln!(
            "results page {} ({} plots)",
            p.index.display(),
            p.plots.plots.len()
        ),
        Err(e) => errln!("warning: no results page in {}: {e}", dir.display()),
    }
    Ok(())
}
