//! The typed parameter set of the elevator model (docs/model.md section 6).
//! The `Params` value, its built-in `paper` preset and cross-key validation live in
//! `set`; the `section.key` registry in [`keys`], TOML / `--set` loading in [`config`].

pub mod config;
pub mod keys;
mod set;

pub use set::{
    A95Rank, BrakeReading, Braking, Car, Counterweight, Direction, Eccentric, Excitation, Fatigue,
    Hoistway, Initial, Lowpass, Machine, MeanCorrection, ModalCut, Params, PulseShape, Rail,
    Residue, Ride, Rope, Run, Sheave, Sim, TensionSheave, GRAVITY,
};
