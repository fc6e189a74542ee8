//! Drawing a scanned sweep: for each scenario its envelope plots ([`super::plots`]) and
//! heat maps ([`super::maps`]) into `DIR/plots/`, with the `--color-by` key checked once.

use std::path::{Path, PathBuf};

use super::columns::Columns;
use super::maps::group_maps;
use super::plots::{Group, PlotOptions, SweepPlots};
use super::scan::SweepScan;
use crate::error::{Error, UsageError};

/// Envelope plots of a sweep: for every swept key and each of [`SWEEP_METRICS`], the
/// variants as points (coloured by a second swept key when there is one; a sample of at
/// most [`MAX_PLOT_POINTS`]) and the min / max envelope over the other keys as lines.
/// Reads only `dir/variants.csv` (`id,<swept keys...>,scenario,<metric names>,error,check`)
/// and, for the bins of a dense axis, `dir/manifest.json`; failed variants (non-empty
/// `error`) and empty cells are skipped. Writes `dir/plots/<metric>_vs_<key>.svg`.
/// Returns the paths.
///
/// [`SWEEP_METRICS`]: super::SWEEP_METRICS
/// [`MAX_PLOT_POINTS`]: super::MAX_PLOT_POINTS
pub fn plot_sweep(dir: &Path) -> Result<Vec<PathBuf>, Error> {
    Ok(plot_sweep_detailed(dir)?
        .plots
        .into_iter()
        .map(|p| p.path)
        .collect())
}

/// [`plot_sweep`], saying what each plot shows and which plots were left out: a metric
/// against a key its scenario does not read ([`Scenario::affects`]) would be flat.
///
/// [`Scenario::affects`]: crate::excitation::Scenario::affects Also
/// draws the heat maps (`dir/plots/map_<metric>_<x key>_<y key>.svg`).
pub fn plot_sweep_detailed(dir: &Path) -> Result<SweepPlots, Error> {
    plot_sweep_with(dir, &PlotOptions::default())
}

/// [`plot_sweep_detailed`] with `options`.
pub fn plot_sweep_with(dir: &Path, options: &PlotOptions) -> Result<SweepPlots, Error> {
    SweepScan::read(dir)?.plot_with(dir, options)
}

impl SweepScan {
    /// Draws the plots into `dir/plots/`.
    pub fn plot(&self, dir: &Path) -> Result<SweepPlots, Error> {
        self.plot_with(dir, &PlotOptions::default())
    }

    /// Draws the plots into `dir/plots/` with `options`.
    pub fn plot_with(&self, dir: &Path, options: &PlotOptions) -> Result<SweepPlots, Error> {
        let colour_by = self.colour_key(options)?;
        let out_dir = dir.join("plots");
        std::fs::create_dir_all(&out_dir)
            .map_err(|e| Error::io(format!("creating {}", out_dir.display()), e))?;
        let columns = Columns::read(dir);
        let mut out = SweepPlots {
            empty_columns: self.empty_metric_columns(),
            ..SweepPlots::default()
        };
        let several = self.groups.len() > 1;
        for g in &self.groups {
            // One set of plots per scenario; the file name says which when there are several.
            let suffix = if several && !g.scenario.is_empty() {
                format!("_{}", g.scenario)
            } else {
                String::new()
            };
            let group = Group {
                acc: g,
                axes: &self.axes,
                metrics: &self.metrics,
                columns: &columns,
                colour_by,
            };
            group.plot(&out_dir, &suffix, &mut out)?;
            group_maps(&group, &out_dir, &suffix, &mut out)?;
        }
        if out.plots.is_empty() {
            return Err(Error::from(UsageError::NothingToPlot { file: self.csv.display().to_string(), problem: ": no swept key that a scenario reads takes two or more values in the successful variants".into() }));
        }
        Ok(out)
    }

    /// The index of the `--color-by` key, checked: one of the swept keys, varying.
    fn colour_key(&self, options: &PlotOptions) -> Result<Option<usize>, Error> {
        let Some(name) = &options.colour_by else {
            return Ok(None);
        };
        let keys: Vec<&str> = self.axes.iter().map(|(_, k)| k.as_str()).collect();
        let Some(k) = keys.iter().position(|k| k == name) else {
            return Err(Error::from(UsageError::FlagValue {
                flag: "--color-by".into(),
                value: name.clone(),
                problem: format!(
                    "not a swept key of {}; its swept keys are {}",
                    self.csv.display(),
                    keys.join(", ")
                ),
            }));
        };
        if !self.groups.iter().any(|g| g.axes[k].varies()) {
            return Err(Error::from(UsageError::FlagValue { flag: "--color-by".into(), value: name.clone(), problem: format!("it takes one value in every successful variant of {}, so it cannot tell points apart", self.csv.display()) }));
        }
        Ok(Some(k))
    }
}
