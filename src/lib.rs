//! elevib: longitudinal vibration of high-speed traction elevators.
//!
//! A substructure multi-degree-of-freedom model (Tian et al., Appl. Sci. 2026, 16, 4957,
//! as read in `docs/model.md`), its natural frequencies (threshold Jacobi), its forced
//! response under sheave eccentricity, braking torque and rail-joint pulses (RK4 on a
//! reduced modal model), and batch sweeps of thousands of variants on the CPU or a GPU.

pub mod backend;
pub mod bench;
pub mod budget;
pub mod calibrate;
pub mod chart;
pub mod decisions;
pub mod diagnose;
pub mod error;
pub mod excitation;
pub mod history;
pub mod integrate;
pub mod io;
pub mod limits;
pub mod metrics;
pub mod modal;
pub mod model;
pub mod params;
pub mod query;
pub mod reduced;
pub mod report;
pub mod sensitivity;
pub mod simulate;
pub mod sweep;
pub mod travel;
pub mod view;

pub use error::{Error, Result};
pub use model::Model;
pub use params::Params;
