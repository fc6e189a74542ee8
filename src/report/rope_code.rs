//! The report's rope section (beyond the paper): the EN 81-20/-50 suspension
//! rope check of the studied design, with the reason when it fails, and the rope fatigue
//! damage of the report's events. Self-contained: `reproduce` calls [`markdown`] once.

use std::fmt::Write as _;

use crate::metrics::Metrics;
use crate::model::en81::{
    code_rope_force, typical_mbf, RopeCode, MIN_ROPE_DIAMETER, MIN_SHEAVE_ROPE_RATIO,
};
use crate::params::Params;

fn opt(x: Option<f64>, digits: usize) -> String {
    x.map_or("-".into(), |v| format!("{v:.digits$}"))
}

fn sci(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{v:.3e}"))
}

/// The section's markdown: `events` are (name, metrics) of runs of the design `base`.
pub fn markdown(base: &Params, events: &[(&str, &Metrics)]) -> String {
    let c = RopeCode::new(base);
    let r = &base.hoist_rope;
    let mut s = String::from("## Rope code check and rope fatigue (beyond the paper)\n\n");
    let _ = writeln!(
        s,
        "The paper reports rope stresses but does not check its ropes against the lift \
         code. EN 81-20 defines the suspension rope safety factor as the ropes' breaking \
         force over the largest rope force with the rated load in the car at the lowest \
         landing, and requires at least the larger of its own minimum and the EN 81-50 \
         value for the sheave-to-rope diameter ratio and the equivalent number of pulleys \
         (docs/model.md, section 8).\n"
    );
    let yes_no = |b: bool| if b { "yes" } else { "**no**" };
    let f_max = code_rope_force(base);
    let force_source = if r.min_breaking_force.is_some() {
        "hoist_rope.min_breaking_force"
    } else {
        "R A: none set, nominal wire strength x metallic area"
    };
    let mut catalogue = *base;
    catalogue.hoist_rope.min_breaking_force = Some(typical_mbf(r.diameter));
    let cat = RopeCode::new(&catalogue);
    let rows = vec![
        vec![
            "largest static force per rope, rated load at the lowest landing (kN)".into(),
            format!("{:.3}", 1e-3 * f_max),
        ],
        vec![
            format!("breaking force per rope F (kN; {force_source})"),
            format!("{:.1}", 1e-3 * c.rope_breaking_force),
        ],
        vec![
            "safety factor F / F_max (EN 81-20 definition)".into(),
            format!("{:.2}", c.safety_factor_code),
        ],
        vec![
            format!(
                "... with a catalogue rope of d = {} mm, F = {:.0} kN (illustration)",
                1e3 * r.diameter,
                1e-3 * typical_mbf(r.diameter)
            ),
            format!(
                "{:.2} ({})",
                cat.safety_factor_code,
                if cat.rope_code_ok { "passes" } else { "fails" }
            ),
        ],
        vec![
            "required: max(EN 81-50, EN 81-20 minimum)".into(),
            opt(c.safety_factor_required, 2),
        ],
        vec![
            format!(
                "EN 81-50 at D/d = {:.1}, N_equiv = {}",
                c.rope_sheave_ratio, r.equivalent_pulleys
            ),
            opt(c.rope_safety_factor_en81_50, 2),
        ],
        vec![
            format!("EN 81-20 minimum for {} ropes", r.count),
            opt(c.rope_safety_factor_en81_20, 0),
        ],
        vec![
            format!(
                "D/d = {:.3} / {} >= {MIN_SHEAVE_ROPE_RATIO}",
                2.0 * base.sheave.radius,
                r.diameter
            ),
            yes_no(c.rope_sheave_ratio >= MIN_SHEAVE_ROPE_RATIO).into(),
        ],
        vec![
            format!("d = {} m >= {MIN_ROPE_DIAMETER} m", r.diameter),
            yes_no(c.rope_diameter_ok).into(),
        ],
        vec!["passes the code".into(), yes_no(c.rope_code_ok).into()],
    ];
    s.push_str(&super::writer::table(&["quantity", "value"], &rows));
    let _ = writeln!(s, "The design {}.\n", c.verdict(base));
    if !events.is_empty() {
        let _ = writeln!(
            s,
            "Rope fatigue of the report's events (rainflow of every segment's static + \
             dynamic stress, ASTM E1049-85; Miner damage on the S-N curve of `fatigue.*`, \
             by default DNV-OS-E301's six/multi-strand rope curve, m = {}, a \
             tension-tension curve written for mooring ropes. Tension fluctuations only: the \
             bending fatigue of the ropes running over the sheave, usually what ends a lift \
             rope's life, is not in this metric; EN 81-50's required factor above is what \
             covers it, prescriptively, through D/d and N_equiv).\n",
            base.fatigue.sn_exponent
        );
        let rows: Vec<Vec<String>> = events
            .iter()
            .map(|(name, m)| {
                let f = m.fatigue.as_ref();
                let worst = f
                    .and_then(|f| {
                        f.fatigue_sections
                            .iter()
                            .filter(|x| x.damage.is_some())
                            .max_by(|a, b| {
                                a.damage.unwrap_or(0.0).total_cmp(&b.damage.unwrap_or(0.0))
                            })
                    })
                    .map_or("-".into(), |x| x.section.name().to_string());
                vec![
                    name.to_string(),
                    sci(f.and_then(|f| f.fatigue_damage)),
                    sci(f.and_then(|f| f.fatigue_life_events)),
                    worst,
                    sci(f.and_then(|f| f.fatigue_life_hours)),
                ]
            })
            .collect();
        s.push_str(&super::writer::table(
            &[
                "event (full load)",
                "damage per event",
                "events to failure",
                "worst section",
                "running hours (steady runs)",
            ],
            &rows,
        ));
    }
    s
}
