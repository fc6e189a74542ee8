//! A judged sweep in words, for the terminal: the count passing each limit and all of
//! them, the best passing design with its parameter values, and the worst and best
//! variant of each headline metric with its scenario and swept values.

use super::judge::{Decisions, Design, Extreme};

/// The metrics the terminal summary names the worst and best variants of, in reading
/// order (the page lists every metric).
pub const HEADLINE: &[&str] = &[
    "acc_wk_max_pp",
    "acc_wk_a95_pp",
    "ride_cruise_wk_max_pp",
    "acc_pp",
    "stress_max_mpa",
    "stress_min_mpa",
    "stress_dyn_pp_mpa",
    "safety_factor_min",
    "safety_factor_code",
    "fatigue_damage",
];

/// A number with four significant digits, scientific outside 1e-3..1e5.
pub fn num(x: f64) -> String {
    if !x.is_finite() {
        return "-".into();
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.3e}")
    }
}

/// `value unit` (no unit for a dimensionless number).
pub fn with_unit(x: f64, unit: &str) -> String {
    if unit.is_empty() {
        num(x)
    } else {
        format!("{} {unit}", num(x))
    }
}

/// `car.load = 0.5, run.speed = 4 m/s`: swept values with their keys' units.
pub fn values_text(keys: &[String], values: &[f64]) -> String {
    if keys.is_empty() {
        return "(nothing swept)".into();
    }
    keys.iter()
        .zip(values)
        .map(|(k, v)| {
            let unit = crate::params::keys::lookup(k).map_or("", |s| s.unit);
            // The exact value where it is short (a grid's), else four digits.
            let exact = v.to_string();
            let shown = if exact.len() <= 9 { exact } else { num(*v) };
            match unit {
                "" => format!("{k} = {shown}"),
                u => format!("{k} = {shown} {u}"),
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// `id 246 rail: car.load = 1, ...`
pub fn design_text(keys: &[String], d: &Design) -> String {
    format!(
        "id {} {}: {}",
        d.id,
        d.scenario,
        values_text(keys, &d.values)
    )
}

impl Decisions {
    /// The verdict lines: one per limit, every limit, and the best passing design.
    pub fn verdict_lines(&self) -> Vec<String> {
        let mut out = Vec::new();
        let failed = if self.failed > 0 {
            format!(" ({} failed to run)", self.failed)
        } else {
            String::new()
        };
        out.push(format!(
            "limits, over the {} variants that ran{failed}:",
            self.variants
        ));
        let texts: Vec<String> = self
            .limits
            .iter()
            .map(|c| format!("{} ({})", c.criterion.limit, c.criterion.source.label()))
            .collect();
        let width = texts.iter().map(String::len).max().unwrap_or(0);
        for (t, c) in texts.iter().zip(&self.limits) {
            let none = if c.no_value > 0 {
                format!(", {} no value", c.no_value)
            } else {
                String::new()
            };
            out.push(format!(
                "  {t:<width$}  {} pass, {} fail{none}",
                c.pass, c.fail
            ));
        }
        out.push(format!(
            "  {:<width$}  {} of {} variants; {} of {} design points in every scenario",
            "every limit", self.pass_all, self.variants, self.designs_pass_all, self.designs
        ));
        out.push(self.best_line());
        out
    }

    /// The best passing design, or why there is none.
    pub fn best_line(&self) -> String {
        let o = &self.objective;
        let unit = crate::metrics::Metrics::column(&o.metric).map_or("", |c| c.unit);
        match &self.best {
            Some(b) => {
                let ids = b
                    .ids
                    .iter()
                    .map(u64::to_string)
                    .collect::<Vec<_>>()
                    .join(", ");
                format!(
                    "best passing design by {o}: {}; {} {} (worst scenario: {}; ids {ids})",
                    values_text(&self.keys, &b.values),
                    o.metric,
                    with_unit(b.value, unit),
                    b.scenario
                )
            }
            None => {
                let most = self
                    .limits
                    .iter()
                    .max_by_key(|c| c.fail + c.no_value)
                    .filter(|c| c.fail + c.no_value > 0);
                let why = most.map_or(String::new(), |c| {
                    format!(
                        " ({} rules out the most: {} of {} variants)",
                        c.criterion.limit,
                        c.fail + c.no_value,
                        self.variants
                    )
                });
                format!(
                    "best passing design by {o}: none passes every limit in every scenario{why}"
                )
            }
        }
    }

    /// The worst and best variant of each headline metric, grouped.
    pub fn extreme_lines(&self) -> Vec<String> {
        let shown: Vec<&Extreme> = HEADLINE
            .iter()
            .filter_map(|m| self.extremes.iter().find(|e| e.metric == *m))
            .collect();
        let mut out = Vec::new();
        if shown.is_empty() {
            return out;
        }
        out.push("worst and best variants (value, id, scenario: swept values):".into());
        let width = shown.iter().map(|e| e.metric.len()).max().unwrap_or(0);
        let mut group = "";
        for e in shown {
            if e.group != group {
                group = &e.group;
                out.push(format!("  {group}"));
            }
            let unit = if e.unit.is_empty() { "-" } else { &e.unit };
            out.push(format!(
                "    {:<width$} worst {:>10}  best {:>10}  {unit}",
                e.metric,
                num(e.worst.value),
                num(e.best.value)
            ));
            out.push(format!(
                "      worst: {}",
                design_text(&self.keys, &e.worst)
            ));
            out.push(format!("      best:  {}", design_text(&self.keys, &e.best)));
        }
        out
    }
}
