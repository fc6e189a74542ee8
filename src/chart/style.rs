//! How a chart's series look: the line / point styles, the print-friendly palette and the
//! black the envelopes alone use.

use plotters::style::RGBColor;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    Line,
    Points,
    /// Line with a marker at every point (few points: n-convergence, load sweeps).
    LinePoints,
    /// Upper envelope: a solid black line (takes no palette colour).
    EnvelopeUpper,
    /// Lower envelope: a dashed black line (takes no palette colour).
    EnvelopeLower,
}

impl Style {
    pub(super) fn is_envelope(self) -> bool {
        matches!(self, Style::EnvelopeUpper | Style::EnvelopeLower)
    }
}

/// The series palette (print-friendly, no black: black is the envelopes').
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// The colour of the envelope lines.
pub const ENVELOPE_COLOUR: RGBColor = RGBColor(0, 0, 0);

/// Viridis (van der Walt & Smith, matplotlib 2015) at nine evenly spaced stops: a
/// perceptually uniform scale that stays readable in grey print and to colour-blind readers.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 45, 123),
    (59, 82, 139),
    (44, 114, 142),
    (33, 145, 140),
    (40, 174, 128),
    (94, 201, 98),
    (173, 220, 48),
    (253, 231, 37),
];

/// The colour of `t` in `[0, 1]` on the continuous scale (clamped; `NaN` is the first
/// colour). It stops short of viridis' last, pale yellow, which points on white hide.
pub fn scale_colour(t: f64) -> RGBColor {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) } * 0.9;
    let x = t * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * f).round() as u8;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The colour of series i (cycles through [`PALETTE`]).
pub(crate) fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}
