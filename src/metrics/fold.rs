//! A run's window folded into [`Metrics`]: the stress figures from per-segment extremes,
//! segment by segment and section by section, with the safety factor ([`StressFold`]),
//! and the one constructor of the metrics ([`Metrics::from_window`]) that the CPU
//! accumulator and the GPU read-back both finish with.

use super::fatigue::FatigueSummary;
use super::schema::{Metrics, SectionStress};
use crate::model::dofs::RopeSection;
use crate::model::en81::RopeCode;

/// The stress metrics from per-segment dynamic extremes and static stresses (Pa), shared
/// by the CPU accumulator and the GPU read-back: a segment's maximum uses the static
/// stress at its upper end, its minimum the one at its lower end.
#[derive(Debug, Clone, PartialEq)]
pub struct StressFold {
    pub sections: Vec<SectionStress>,
    pub max_mpa: f64,
    pub min_mpa: f64,
    pub dyn_pp_mpa: f64,
    /// Breaking strength / largest hoist-rope stress.
    pub safety_factor: f64,
}

impl StressFold {
    /// `dynamic(k)` gives segment k's (max, min) dynamic stress, Pa, k in loop order.
    pub fn new(
        segments: usize,
        static_top: &[f64],
        static_bottom: &[f64],
        dynamic: impl Fn(usize) -> (f64, f64),
        breaking_strength: f64,
    ) -> StressFold {
        let segment = |k: usize| {
            let (dmax, dmin) = dynamic(k);
            (static_top[k] + dmax, static_bottom[k] + dmin, dmax - dmin)
        };
        StressFold::from_segments(segments, segment, breaking_strength)
    }

    /// `segment(k)` gives segment k's largest and smallest total stress and the range of
    /// its dynamic stress, Pa, k in loop order (where the static stress moves during the
    /// run, the total's extremes are not the static plus the dynamic ones).
    pub fn from_segments(
        segments: usize,
        segment: impl Fn(usize) -> (f64, f64, f64),
        breaking_strength: f64,
    ) -> StressFold {
        let mpa = 1e-6;
        let mut sections = Vec::with_capacity(4);
        let mut hoist_max = f64::NEG_INFINITY;
        for (si, section) in RopeSection::ALL.into_iter().enumerate() {
            let mut smax = f64::NEG_INFINITY;
            let mut smin = f64::INFINITY;
            let mut dpp = 0.0_f64;
            for k in si * segments..(si + 1) * segments {
                let (tmax, tmin, range) = segment(k);
                smax = smax.max(tmax);
                smin = smin.min(tmin);
                dpp = dpp.max(range);
            }
            if section.is_hoist() {
                hoist_max = hoist_max.max(smax);
            }
            sections.push(SectionStress {
                section,
                stress_max_mpa: smax * mpa,
                stress_min_mpa: smin * mpa,
                stress_dyn_pp_mpa: dpp * mpa,
            });
        }
        let fold = |f: fn(&SectionStress) -> f64, init: f64, pick: fn(f64, f64) -> f64| {
            sections.iter().map(f).fold(init, pick)
        };
        StressFold {
            max_mpa: fold(|s| s.stress_max_mpa, f64::NEG_INFINITY, f64::max),
            min_mpa: fold(|s| s.stress_min_mpa, f64::INFINITY, f64::min),
            dyn_pp_mpa: fold(|s| s.stress_dyn_pp_mpa, 0.0, f64::max),
            safety_factor: breaking_strength / hoist_max,
            sections,
        }
    }
}

/// What a run's window yields, however it was accumulated (the CPU accumulator, the GPU
/// read-back): the one input [`Metrics`] is built from.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowFigures {
    /// Largest and smallest cabin acceleration, m/s^2, and the sum of its squares over
    /// the window's `count` samples.
    pub acc_max: f64,
    pub acc_min: f64,
    pub acc_sq: f64,
    pub count: u64,
    /// Largest Wk-weighted P-P and its A95, m/s^2; `None` where the Wk filter cannot be
    /// realised at the run's step (the columns are then NaN: never an unweighted value
    /// under a weighted name).
    pub wk_pp: Option<(f64, f64)>,
    pub dominant_freq_hz: Option<f64>,
    pub vib_duration_s: Option<f64>,
    pub stress: StressFold,
    pub fatigue: FatigueSummary,
    pub rope_code: RopeCode,
    pub dt: f64,
    /// Steps integrated.
    pub steps: u64,
}

impl Metrics {
    /// The metrics of a run's window (no ride report: a trip adds its own).
    pub fn from_window(w: WindowFigures) -> Metrics {
        let (wk_max, wk_a95) = w.wk_pp.unwrap_or((f64::NAN, f64::NAN));
        let count = w.count.max(1) as f64;
        Metrics {
            acc_peak: w.acc_max.abs().max(w.acc_min.abs()),
            acc_pp: w.acc_max - w.acc_min,
            acc_rms: (w.acc_sq / count).sqrt(),
            acc_wk_max_pp: wk_max,
            acc_wk_a95_pp: wk_a95,
            dominant_freq_hz: w.dominant_freq_hz,
            vib_duration_s: w.vib_duration_s,
            stress_max_mpa: w.stress.max_mpa,
            stress_min_mpa: w.stress.min_mpa,
            stress_dyn_pp_mpa: w.stress.dyn_pp_mpa,
            safety_factor_min: w.stress.safety_factor,
            rope_code: w.rope_code,
            fatigue: Some(w.fatigue),
            dt: w.dt,
            steps: w.steps,
            sections: w.stress.sections,
            ride: None,
        }
    }
}
