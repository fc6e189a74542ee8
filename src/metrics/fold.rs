//! The stress metrics folded from per-segment extremes: segment by segment, section by
//! section, and the safety factor ([`StressFold`], shared by the CPU accumulator and the
//! GPU read-back).

use super::schema::SectionStress;
use crate::model::dofs::RopeSection;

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
        let mpa = 1e-6;
        let mut sections = Vec::with_capacity(4);
        let mut hoist_max = f64::NEG_INFINITY;
        for (si, section) in RopeSection::ALL.into_iter().enumerate() {
            let mut smax = f64::NEG_INFINITY;
            let mut smin = f64::INFINITY;
            let mut dpp = 0.0_f64;
            for k in si * segments..(si + 1) * segments {
                let (dmax, dmin) = dynamic(k);
                smax = smax.max(static_top[k] + dmax);
                smin = smin.min(static_bottom[k] + dmin);
                dpp = dpp.max(dmax - dmin);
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
