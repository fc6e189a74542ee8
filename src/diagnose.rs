//! Naming the parameter behind a failure that surfaces deep in the model, and refusing
//! non-finite results. A value can be inside its key's valid range and still break the
//! model (`machine.mass = 1e-300` leaves no rigid mode) or overflow the response
//! (`excitation.eccentric.eccentricity = 1e308`); the check that notices it knows no key.
//!
//! [`reduce`] builds the reduced model and, when a model check fails, puts back one
//! changed key at a time (the ones furthest from the `paper` preset first) and names the
//! first whose preset value makes the model well posed. [`check_finite`] turns a
//! non-finite metric into an error naming the metric and the input furthest from the
//! preset among the keys the run reads.

use crate::error::{compact, Error, ModelError, SimError};
use crate::excitation::Scenario;
use crate::metrics::Metrics;
use crate::model::Model;
use crate::params::keys::{registry, Access, ParamSpec};
use crate::params::Params;
use crate::reduced::Reduced;

/// Keys tried one at a time when looking for the cause of a model failure.
const MAX_TRIES: usize = 8;

/// A key whose value differs from the reference parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Suspect {
    pub key: &'static str,
    pub value: String,
    pub reference: String,
    /// |ln(value / reference)| for numbers of one sign; large for a sign change or a
    /// zero; 0 for a changed switch or choice.
    pub distance: f64,
}

fn copy_key(spec: &ParamSpec, from: &Params, to: &mut Params) {
    match spec.access {
        Access::Real { get, set, .. } => set(to, get(from)),
        Access::Int { get, set, .. } => set(to, get(from)),
        Access::Bool { get, set } => set(to, get(from)),
        Access::Choice { get, set, .. } => set(to, get(from)),
        Access::OptReal { get, set, .. } => set(to, get(from)),
        Access::Cut { get, set } => set(to, get(from)),
    }
}

/// How far `a` moved from `b`, in natural-log decades: a move from or to zero counts
/// as 12 decades, a sign change adds 12 decades to the change of magnitude.
fn distance(a: f64, b: f64) -> f64 {
    const ZERO: f64 = 12.0 * std::f64::consts::LN_10;
    if a == b {
        0.0
    } else if a == 0.0 || b == 0.0 {
        ZERO
    } else {
        let mag = (a.abs().ln() - b.abs().ln()).abs();
        if a.signum() == b.signum() {
            mag
        } else {
            mag + ZERO
        }
    }
}

/// The keys where `p` differs from `reference` and `reads(key)` holds, furthest first
/// (registry order on ties).
pub fn suspects(p: &Params, reference: &Params, reads: impl Fn(&str) -> bool) -> Vec<Suspect> {
    let mut v: Vec<Suspect> = registry()
        .iter()
        .filter(|s| reads(s.key))
        .filter_map(|s| {
            if s.display(p) == s.display(reference) {
                return None;
            }
            let (a, b) = (s.numeric(p), s.numeric(reference));
            let (value, reference_text) = match (a, b) {
                (Some(a), Some(b)) => (compact(a), compact(b)),
                _ => (s.display(p), s.display(reference)),
            };
            let d = match (a, b) {
                (Some(a), Some(b)) => distance(a, b),
                _ => 0.0,
            };
            Some(Suspect {
                key: s.key,
                value,
                reference: reference_text,
                distance: d,
            })
        })
        .collect();
    v.sort_by(|a, b| b.distance.total_cmp(&a.distance));
    v
}

/// The scenario whose excitations `p` has switched on, if they make one.
fn scenario_of(p: &Params) -> Option<Scenario> {
    let e = &p.excitation;
    match (e.eccentric.enabled, e.braking.enabled, e.rail.enabled) {
        (true, false, false) => Some(Scenario::Eccentric),
        (false, true, false) => Some(Scenario::Braking),
        (false, false, true) => Some(Scenario::Rail),
        (true, true, true) => Some(Scenario::Combined),
        _ => None,
    }
}

fn try_reduce(p: &Params) -> Result<Reduced, Error> {
    let model = Model::new(p)?;
    Ok(Reduced::from_model(&model)?)
}

/// The model, modes and reduced model of `p`; a failing model check names the key that
/// caused it where putting one key back to the preset cures it.
pub fn reduce(p: &Params) -> Result<Reduced, Error> {
    match try_reduce(p) {
        Err(Error::Model(e)) => Err(Error::Model(blame(p, e))),
        other => other,
    }
}

/// Adds the likely cause to a model error of `p` (tries at most [`MAX_TRIES`] keys).
pub fn blame(p: &Params, e: ModelError) -> ModelError {
    let preset = Params::paper();
    let list = suspects(p, &preset, |_| true);
    for s in list.iter().take(MAX_TRIES) {
        let Some(spec) = registry().iter().find(|r| r.key == s.key) else {
            continue;
        };
        let mut q = *p;
        copy_key(spec, &preset, &mut q);
        if q.validate().is_ok() && try_reduce(&q).is_ok() {
            return ModelError::Caused {
                inner: Box::new(e),
                cause: format!(
                    "caused by `{}` = {}: with the paper preset's {} the model is well posed",
                    s.key, s.value, s.reference
                ),
            };
        }
    }
    match list.first() {
        Some(s) => ModelError::Caused {
            inner: Box::new(e),
            cause: format!(
                "no single key explains it; the value furthest from the paper preset is `{}` = {} (preset {})",
                s.key, s.value, s.reference
            ),
        },
        None => e,
    }
}

/// The key behind a failure of `p` that `works` notices: the first of the keys furthest
/// from the paper preset (at most [`MAX_TRIES`]) whose preset value makes `works` hold,
/// in words; else the key furthest from the preset.
pub fn cause_of(p: &Params, works: impl Fn(&Params) -> bool) -> Option<String> {
    let preset = Params::paper();
    let list = suspects(p, &preset, |_| true);
    for s in list.iter().take(MAX_TRIES) {
        let Some(spec) = registry().iter().find(|r| r.key == s.key) else {
            continue;
        };
        let mut q = *p;
        copy_key(spec, &preset, &mut q);
        if q.validate().is_ok() && works(&q) {
            return Some(format!(
                "caused by `{}` = {}: with the paper preset's {} it runs",
                s.key, s.value, s.reference
            ));
        }
    }
    list.first().map(|s| {
        format!(
            "no single key explains it; the value furthest from the paper preset is `{}` = {} (preset {})",
            s.key, s.value, s.reference
        )
    })
}

/// The first non-finite scalar metric or per-section stress.
pub fn first_non_finite(m: &Metrics) -> Option<(String, f64)> {
    for (c, v) in Metrics::COLUMNS.iter().zip(m.values()) {
        if let Some(v) = v.filter(|v| !v.is_finite()) {
            return Some((c.name.to_string(), v));
        }
    }
    for s in &m.sections {
        for (what, v) in [
            ("stress_max_mpa", s.stress_max_mpa),
            ("stress_min_mpa", s.stress_min_mpa),
            ("stress_dyn_pp_mpa", s.stress_dyn_pp_mpa),
        ] {
            if !v.is_finite() {
                return Some((format!("{what} of section {}", s.section.name()), v));
            }
        }
    }
    None
}

/// An error naming the first non-finite metric of a run of `p` and its likely cause.
pub fn check_finite(m: &Metrics, p: &Params) -> Result<(), SimError> {
    let Some((metric, value)) = first_non_finite(m) else {
        return Ok(());
    };
    Err(overflow(metric, value, p))
}

/// The error of a run of `p` whose `metric` came out `value`, not finite, with the input
/// furthest from the paper preset among those its scenario reads.
pub fn overflow(metric: String, value: f64, p: &Params) -> SimError {
    let sc = scenario_of(p);
    let list = suspects(p, &Params::paper(), |k| sc.is_none_or(|s| s.affects(k)));
    let cause = match list.iter().find(|s| s.distance > 0.0).or(list.first()) {
        Some(s) => format!(
            "the response overflowed f64; the input furthest from the paper preset is `{}` = {} (preset {})",
            s.key, s.value, s.reference
        ),
        None => "the response overflowed f64".to_string(),
    };
    SimError::NonFinite {
        metric,
        value: format!("{value}"),
        cause,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tiny_machine_mass_is_named_as_the_cause_of_the_missing_rigid_mode() {
        let mut p = Params::paper();
        p.set_f64("machine.mass", 1e-300).unwrap();
        p.set_f64("car.load", 0.5).unwrap();
        let e = reduce(&p).unwrap_err().to_string();
        assert!(e.contains("rigid"), "{e}");
        assert!(e.contains("caused by `machine.mass` = 1e-300"), "{e}");
        // The preset itself is well posed.
        assert!(reduce(&Params::paper()).is_ok());
    }

    #[test]
    fn suspects_are_ordered_by_how_far_they_moved() {
        let mut p = Params::paper();
        p.set_f64("car.load", 0.9).unwrap();
        p.set_f64("excitation.eccentric.eccentricity", 1e308)
            .unwrap();
        let s = suspects(&p, &Params::paper(), |_| true);
        assert_eq!(s[0].key, "excitation.eccentric.eccentricity");
        assert_eq!(s.len(), 2);
        // Only keys the run reads are named.
        let s = suspects(&p, &Params::paper(), |k| !k.starts_with("excitation."));
        assert_eq!(s[0].key, "car.load");
    }
}
