//! The results page after a sweep or a merge, reported on the terminal.

use anyhow::Result;

/// After a sweep or a merge: the plots and `DIR/index.html`. The results themselves are
/// already written, so a failure here is a warning, not the command's failure.
pub fn results_page(dir: &std::path::Path) -> Result<()> {
    print_page(dir, Some(elevib::report::page::results_page(dir)))
}

/// Reports a results page written by [`elevib::report::page::results_page`].
pub fn print_page(
    dir: &std::path::Path,
    page: Option<elevib::Result<elevib::report::page::ResultsPage>>,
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
