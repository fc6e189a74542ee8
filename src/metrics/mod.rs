//! Ride and rope metrics accumulated on the fly over the analysis window (no full time
//! history is kept: a decimated cabin acceleration for the spectrum, and for transient
//! runs the window's cabin acceleration for the duration), and their JSON / CSV names.
//! One concept per file: the result and its columns (`schema`), the accumulator that
//! observes a run (`accumulator`), the stress fold over segments and sections (`fold`);
//! signal processing (Wk, P-P, spectrum, duration) in [`signal`], the ISO 18738-1 ride
//! report of a recorded trip in [`ride`], rope fatigue (rainflow + Miner) in
//! [`fatigue`]. The EN 81 rope check is `model::en81`.

mod accumulator;
mod envelope;
pub mod fatigue;
mod fold;
pub mod ride;
mod schema;
pub mod signal;

pub use accumulator::{Accumulator, WindowSpec};
pub use fold::{StressFold, WindowFigures};
pub use schema::{Column, Metrics, SectionStress, RIDE_COUNT};
pub use signal::PP_HYSTERESIS;
