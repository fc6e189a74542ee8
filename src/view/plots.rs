//! The envelope plots of one scenario of a scanned sweep: per, swept key and metric, the
//! variants as points (coloured by a second swept key: a colour per value up to
//! [`PALETTE`]'s eight, else a continuous scale with a colour bar) over the envelope, a
//! light band between black lines. A metric or key that spans more than three decades
//! gets a log axis; axis labels are short, with units (SI prefixes for large stiffnesses
//! and moduli), and the SVG's description gives each column's full meaning.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::columns::{display_unit, Columns};
use super::scan::GroupAcc;
use crate::chart::{
    format_value, write_chart_with, Chart, ChartOptions, ColourBar, Scale, Series, Style, PALETTE,
};
use crate::error::Error;
use crate::excitation::Scenario;
use crate::params::keys;

/// One envelope plot of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPlot {
    pub path: PathBuf,
    pub metric: String,
    pub key: String,
    /// The scenario of its variants (`""` for a CSV without a scenario column).
    pub scenario: String,
    pub title: String,
    /// Successful variants with this metric: all of them are under the envelope.
    pub variants: u64,
    /// How many of them are drawn as points (`variants` or [`MAX_PLOT_POINTS`]).
    ///
    /// [`MAX_PLOT_POINTS`]: super::MAX_PLOT_POINTS
    pub shown: usize,
}

impl SweepPlot {
    /// Whether the points are a sample of the variants.
    pub fn sampled(&self) -> bool {
        (self.shown as u64) < self.variants
    }
}

/// One heat map of a sweep: a metric over two grid axes, the largest value over the
/// other keys in each cell.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepMap {
    pub path: PathBuf,
    pub metric: String,
    /// The keys along x (columns) and y (rows).
    pub x_key: String,
    pub y_key: String,
    pub scenario: String,
    pub title: String,
    /// Levels along x and y: the map has `x_levels * y_levels` cells.
    pub x_levels: usize,
    pub y_levels: usize,
}

/// The plots of a sweep and the ones left out.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SweepPlots {
    pub plots: Vec<SweepPlot>,
    /// Heat maps, for scenarios with two grid axes.
    pub maps: Vec<SweepMap>,
    /// Why a (metric, key, scenario) was not drawn, one sentence each.
    pub skipped: Vec<String>,
    /// Metric columns of `variants.csv` without a value in any row (the page leaves
    /// them out).
    pub empty_columns: Vec<String>,
}

/// How a sweep's plots are drawn.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct PlotOptions {
    /// The swept key whose value colours the points (`elevib plot --color-by`); by
    /// default the first other key that varies and that the scenario reads.
    pub colour_by: Option<String>,
}

/// Log when a linear axis would crush the values: none below zero, the positive ones
/// spanning more than three decades, and half of them in the bottom 1 % of the range
/// (a Miner damage of 1e-15..1e-6; not a position of 0..100 m that has one value near 0).
pub(super) fn scale_of(values: impl Iterator<Item = f64>) -> Scale {
    let mut v: Vec<f64> = values.filter(|v| v.is_finite()).collect();
    if v.iter().any(|&x| x < 0.0) {
        return Scale::Linear;
    }
    v.sort_by(f64::total_cmp);
    let lo = v.iter().copied().find(|&x| x > 0.0);
    let (Some(lo), Some(&hi)) = (lo, v.last()) else {
        return Scale::Linear;
    };
    let median = v[v.len() / 2];
    if hi / lo > 1e3 && median <= hi * 1e-2 {
        Scale::Log
    } else {
        Scale::Linear
    }
}

/// The accumulated rows of one scenario and what labels them.
pub(super) struct Group<'a> {
    pub(super) acc: &'a GroupAcc,
    pub(super) axes: &'a [(usize, String)],
    pub(super) metrics: &'a [(usize, &'static str)],
    pub(super) columns: &'a Columns,
    /// The key chosen to colour points by, if any.
    pub(super) colour_by: Option<usize>,
}

/// How the values of one swept key are shown: scaled by `factor` into `unit`.
pub(super) struct KeyDisplay {
    pub(super) factor: f64,
    pub(super) unit: String,
}

impl Group<'_> {
    /// A short name of a swept key for legends: its registry label, else the key.
    fn key_name(&self, key: &str) -> String {
        keys::lookup(key).map_or_else(|_| key.to_string(), |s| s.label())
    }

    /// How key `k`'s values are shown (a prefix for large moduli and stiffnesses).
    pub(super) fn key_display(&self, k: usize) -> KeyDisplay {
        let d = &self.acc.axes[k];
        let (factor, unit) = display_unit(
            &self.columns.unit(&self.axes[k].1),
            d.lo.abs().max(d.hi.abs()),
        );
        KeyDisplay { factor, unit }
    }

    /// Keys the scenario reads (all, when the CSV names no known scenario).
    pub(super) fn reads(&self, key: &str) -> bool {
        Scenario::parse(&self.acc.scenario).is_none_or(|s| s.affects(key))
    }

    /// The swept keys (by index) that take two or more values in this scenario.
    pub(super) fn varying(&self) -> Vec<usize> {
        (0..self.axes.len())
            .filter(|&k| self.acc.axes[k].varies())
            .collect()
    }

    /// The SVG description line of column `name` on `axis` (`x`, `y`, `colour`).
    pub(super) fn describe(&self, axis: &str, name: &str) -> String {
        format!("{axis}: {name}: {}", self.columns.axis_label(name))
    }

    /// Draws the scenario's envelope plots into `out_dir`.
    pub(super) fn plot(
        &self,
        out_dir: &Path,
        suffix: &str,
        out: &mut SweepPlots,
    ) -> Result<(), Error> {
        let sc = self.acc.scenario.as_str();
        let varying = self.varying();
        // The metrics with values here: the others are not mentioned.
        let with_values: Vec<&str> = self
            .acc
            .metrics
            .iter()
            .zip(self.metrics)
            .filter(|(m, _)| m.count > 0)
            .map(|(_, (_, name))| *name)
            .collect();
        for (k, (_, key)) in self.axes.iter().enumerate() {
            if !varying.contains(&k) {
                continue;
            }
            if !self.reads(key) {
                if !with_values.is_empty() {
                    out.skipped.push(format!(
                        "{} against {key}: the {sc} scenario does not read {key}, so they would be flat",
                        with_values.join(", "),
                    ));
                }
                continue;
            }
            // Colour by the chosen key, else the first other key that varies and that
            // the scenario reads.
            let colour_by = self
                .colour_by
                .filter(|&o| o != k && varying.contains(&o))
                .or_else(|| {
                    varying
                        .iter()
                        .copied()
                        .find(|&o| o != k && self.reads(&self.axes[o].1))
                });
            for mi in 0..self.metrics.len() {
                if self.acc.metrics[mi].count > 0 {
                    let plot = self.plot_one(out_dir, suffix, k, mi, colour_by, varying.len())?;
                    out.plots.push(plot);
                }
            }
        }
        Ok(())
    }

    /// The plot of metric `mi` against key `k`, points coloured by key `colour_by`.
    fn plot_one(
        &self,
        out_dir: &Path,
        suffix: &str,
        k: usize,
        mi: usize,
        colour_by: Option<usize>,
        varying: usize,
    ) -> Result<SweepPlot, Error> {
        let sc = self.acc.scenario.as_str();
        let key = &self.axes[k].1;
        let metric = self.metrics[mi].1;
        let m = &self.acc.metrics[mi];
        let xd = self.key_display(k);
        let pts: Vec<(f64, f64, f64)> = m
            .sample
            .rows()
            .iter()
            .map(|r| {
                (
                    r.axes[k] * xd.factor,
                    r.y,
                    colour_by.map_or(0.0, |o| r.axes[o]),
                )
            })
            .collect();
        let shown = pts.len();
        let sampled = (shown as u64) < m.count;
        let (upper, lower) = m.envelopes[k].lines();
        let scaled = |l: Vec<(f64, f64)>| -> Vec<(f64, f64)> {
            l.into_iter().map(|(x, y)| (x * xd.factor, y)).collect()
        };
        let (upper, lower) = (scaled(upper), scaled(lower));
        // With one varying key each value has one variant, so no envelope is needed,
        // unless the points are a sample: then it keeps every variant bounded.
        let envelope = varying > 1 || sampled;
        let ys = || {
            let env = envelope.then(|| upper.iter().chain(&lower).map(|p| p.1));
            pts.iter().map(|q| q.1).chain(env.into_iter().flatten())
        };
        let y_scale = scale_of(ys());
        let x_scale = scale_of(pts.iter().map(|q| q.0));
        let mut options = ChartOptions {
            x_scale,
            y_scale,
            description: vec![self.describe("x", key), self.describe("y", metric)],
            ..ChartOptions::default()
        };
        let mut series = match colour_by {
            Some(o) => {
                options
                    .description
                    .push(self.describe("colour", &self.axes[o].1));
                self.coloured_series(o, &pts, &mut options)
            }
            None => vec![Series::new(
                "variants",
                pts.iter().map(|q| (q.0, q.1)).collect(),
                Style::Points,
            )],
        };
        if envelope {
            series.push(Series::new("envelope max", upper, Style::EnvelopeUpper));
            series.push(Series::new("envelope min", lower, Style::EnvelopeLower));
        }
        if sampled {
            options.notes.extend([
                format!("{shown} of {} variants shown", m.count),
                "(a fixed sample by id);".into(),
                format!("envelope over all {}", m.count),
            ]);
        }
        let hidden = pts
            .iter()
            .filter(|q| {
                (y_scale == Scale::Log && q.1 <= 0.0) || (x_scale == Scale::Log && q.0 <= 0.0)
            })
            .count();
        if hidden > 0 {
            options
                .notes
                .push(format!("{hidden} at 0 not drawn (log axis)"));
        }
        let safe_key = key.replace(|c: char| !c.is_ascii_alphanumeric() && c != '_', "_");
        let path = out_dir.join(format!("{metric}_vs_{safe_key}{suffix}.svg"));
        let what = if sc.is_empty() {
            String::new()
        } else {
            format!("{sc}, ")
        };
        let title = format!("{metric} vs {key} ({what}{} variants)", m.count);
        write_chart_with(
            &path,
            &Chart {
                title: title.clone(),
                x_label: self.columns.short_axis_label(key, &xd.unit),
                y_label: self
                    .columns
                    .short_axis_label(metric, &self.columns.unit(metric)),
                series,
            },
            &options,
        )?;
        Ok(SweepPlot {
            path,
            metric: metric.to_string(),
            key: key.clone(),
            scenario: sc.to_string(),
            title,
            variants: m.count,
            shown,
        })
    }

    /// The points split by the value of key `o`: one series per value in a palette
    /// colour when it takes at most as many values as there are colours, else one per
    /// colour step of a continuous scale, explained by a colour bar in `options`.
    fn coloured_series(
        &self,
        o: usize,
        pts: &[(f64, f64, f64)],
        options: &mut ChartOptions,
    ) -> Vec<Series> {
        let d = &self.acc.axes[o];
        let key = &self.axes[o].1;
        let name = self.key_name(key);
        let kd = self.key_display(o);
        let with_unit = |v: f64| {
            let v = format_value(v * kd.factor);
            if kd.unit.is_empty() {
                v
            } else {
                format!("{v} {}", kd.unit)
            }
        };
        if let Some(levels) = d.exact().filter(|l| l.len() <= PALETTE.len()) {
            return levels
                .iter()
                .map(|&level| {
                    let p: Vec<(f64, f64)> = pts
                        .iter()
                        .filter(|q| q.2 == level)
                        .map(|q| (q.0, q.1))
                        .collect();
                    Series::new(format!("{name} = {}", with_unit(level)), p, Style::Points)
                })
                .collect();
        }
        let bar = ColourBar {
            label: self.columns.short_axis_label(key, &kd.unit),
            lo: d.lo * kd.factor,
            hi: d.hi * kd.factor,
            scale: scale_of(pts.iter().map(|q| q.2)),
        };
        // One series per colour step, in the order of the colour's value.
        let mut by_colour: BTreeMap<(u8, u8, u8), Vec<(f64, f64)>> = BTreeMap::new();
        let mut order: Vec<(u8, u8, u8)> = Vec::new();
        let mut sorted: Vec<&(f64, f64, f64)> = pts.iter().collect();
        sorted.sort_by(|a, b| a.2.total_cmp(&b.2));
        for q in sorted {
            let c = bar.colour_of(q.2 * kd.factor);
            let rgb = (c.0, c.1, c.2);
            if !by_colour.contains_key(&rgb) {
                order.push(rgb);
            }
            by_colour.entry(rgb).or_default().push((q.0, q.1));
        }
        options.colour_bar = Some(bar);
        order
            .into_iter()
            .map(|rgb| {
                let p = by_colour.remove(&rgb).unwrap_or_default();
                Series::new("", p, Style::Points)
                    .with_colour(plotters::style::RGBColor(rgb.0, rgb.1, rgb.2))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_only_where_a_linear_axis_would_crush_the_values() {
        let decades = |a: i32, b: i32| (a..=b).map(|e| 10f64.powi(e));
        assert_eq!(scale_of(decades(-15, -6)), Scale::Log);
        assert_eq!(
            scale_of(std::iter::once(0.0).chain(decades(-15, -6))),
            Scale::Log
        );
        assert_eq!(scale_of([340.0, 425.0].into_iter()), Scale::Linear);
        assert_eq!(scale_of([-1.0, 1e-6, 1.0].into_iter()), Scale::Linear);
        assert_eq!(scale_of([0.001, 0.016].into_iter()), Scale::Linear);
        // Uniform over 0..100 with one value near 0: linear.
        let uniform = (0..1000).map(|i| 0.0068 + i as f64 * 0.1);
        assert_eq!(scale_of(uniform), Scale::Linear);
    }
}
