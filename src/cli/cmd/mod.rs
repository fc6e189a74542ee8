//! One file per command: each takes its parsed arguments, validates them into what the
//! library takes, calls the library and prints the result.

pub mod bench;
pub mod calibrate;
pub mod merge;
pub mod modes;
pub mod params;
pub mod plot;
pub mod query;
pub mod reproduce;
pub mod sensitivity;
pub mod simulate;
pub mod sweep;
