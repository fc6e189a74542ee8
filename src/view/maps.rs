//! The heat maps of a scanned sweep: for a scenario with two grid axes (swept keys of at
//! most [`MAX_MAP_LEVELS`] values that the scenario reads, every pair of their values
//! present), each headline metric over those two keys, each cell the largest value over
//! the other keys. The first such pair in the sweep file's order is drawn (`paper.toml`:
//! load x speed, the worst eccentricity in each cell).
//!
//! [`MAX_MAP_LEVELS`]: super::grid::MAX_MAP_LEVELS

use std::path::Path;

use super::grid::PairMap;
use super::plots::{scale_of, Group, SweepMap, SweepPlots};
use crate::chart::{format_value, write_heat_map, HeatMap};
use crate::error::Error;

/// The metrics drawn as maps (of those with values): the ride, stress and fatigue
/// headline of each; `acc_peak` (half of `acc_pp`) and the A95 would repeat them.
const MAP_METRICS: &[&str] = &[
    "acc_wk_max_pp",
    "ride_cruise_wk_max_pp",
    "acc_pp",
    "stress_max_mpa",
    "fatigue_damage",
];

/// The first pair of keys that makes a complete grid the scenario reads.
fn grid_pair<'a>(g: &'a Group<'_>) -> Option<&'a PairMap> {
    let grid = &g.acc.grid;
    grid.pairs.iter().find(|p| {
        let (la, lb) = (&grid.levels[p.a], &grid.levels[p.b]);
        !p.dead
            && la.len() >= 2
            && lb.len() >= 2
            && g.reads(&g.axes[p.a].1)
            && g.reads(&g.axes[p.b].1)
            && la
                .sorted()
                .iter()
                .all(|&(_, ia)| lb.sorted().iter().all(|&(_, ib)| p.has(ia, ib)))
    })
}

/// Draws the maps of one scenario's group into `out_dir` (none without a grid pair).
pub(super) fn group_maps(
    g: &Group<'_>,
    out_dir: &Path,
    suffix: &str,
    out: &mut SweepPlots,
) -> Result<(), Error> {
    let Some(pair) = grid_pair(g) else {
        return Ok(());
    };
    let grid = &g.acc.grid;
    let sc = g.acc.scenario.as_str();
    let (xa, ya) = (&grid.levels[pair.a], &grid.levels[pair.b]);
    let (x_key, y_key) = (&g.axes[pair.a].1, &g.axes[pair.b].1);
    let (xd, yd) = (g.key_display(pair.a), g.key_display(pair.b));
    let labels = |levels: &[(f64, u8)], factor: f64| -> Vec<String> {
        levels
            .iter()
            .map(|&(v, _)| format_value(v * factor))
            .collect()
    };
    // What each cell is the largest over: the other keys that vary and that count here.
    let others: Vec<&str> = g
        .varying()
        .into_iter()
        .filter(|&k| k != pair.a && k != pair.b && g.reads(&g.axes[k].1))
        .map(|k| g.axes[k].1.as_str())
        .collect();
    // A title that fits above the map (about 72 characters): the keys, or their count.
    let over = match others.len() {
        0 => String::new(),
        n if others.join(", ").len() > 40 => format!(", max over the other {n} keys"),
        _ => format!(", max over {}", others.join(", ")),
    };
    let what = if sc.is_empty() {
        String::new()
    } else {
        format!(" ({sc})")
    };
    let safe = |k: &str| k.replace(|c: char| !c.is_ascii_alphanumeric() && c != '_', "_");
    for (mi, (_, metric)) in g.metrics.iter().enumerate() {
        if g.acc.metrics[mi].count == 0 || !MAP_METRICS.contains(metric) {
            continue;
        }
        let cells: Vec<Option<f64>> = ya
            .sorted()
            .iter()
            .flat_map(|&(_, ib)| xa.sorted().iter().map(move |&(_, ia)| pair.max(ia, ib, mi)))
            .collect();
        if cells.iter().all(Option::is_none) {
            continue;
        }
        let path = out_dir.join(format!(
            "map_{metric}_{}_{}{suffix}.svg",
            safe(x_key),
            safe(y_key)
        ));
        let title = format!("{metric}{over}{what}");
        let unit = g.columns.unit(metric);
        write_heat_map(
            &path,
            &HeatMap {
                title: title.clone(),
                x_label: g.columns.short_axis_label(x_key, &xd.unit),
                y_label: g.columns.short_axis_label(y_key, &yd.unit),
                x_levels: labels(xa.sorted(), xd.factor),
                y_levels: labels(ya.sorted(), yd.factor),
                value_label: g.columns.short_axis_label(metric, &unit),
                scale: scale_of(cells.iter().flatten().copied()),
                cells,
                description: vec![
                    g.describe("x", x_key),
                    g.describe("y", y_key),
                    g.describe("colour", metric),
                ],
            },
        )?;
        out.maps.push(SweepMap {
            path,
            metric: metric.to_string(),
            x_key: x_key.clone(),
            y_key: y_key.clone(),
            scenario: sc.to_string(),
            title,
            x_levels: xa.len(),
            y_levels: ya.len(),
        });
    }
    Ok(())
}
