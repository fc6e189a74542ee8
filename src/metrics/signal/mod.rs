//! Ride-quality signal processing for lift cars, one concept per file: the ISO 2631-1 Wk
//! weighting (`wk`), ISO 18738-1 peak-to-peak values between zero crossings (`pp`), the
//! dominant frequency of a decimated record (`spectrum`) and the vibration duration
//! (`duration`). Pure functions of sampled records; nothing here knows the model.

mod duration;
mod pp;
mod spectrum;
mod wk;

pub use duration::vibration_duration;
pub use pp::{HalfCyclePp, PpSummary, PP_HYSTERESIS};
pub use spectrum::{
    amplitude_spectrum, dominant_frequency, Decimator, Spectrum, DOMINANT_FLOOR_HZ, SPECTRUM_LEN,
    SPECTRUM_MIN_RATE,
};
pub use wk::{wk_magnitude, WkFilter, WK_MIN_SAMPLE_RATE, WK_TABLE};
