//! The binary's own modules: argument definitions, command implementations, the
//! panic-free terminal output they print through and the sweep's progress display.

#[macro_use]
pub mod output;
pub mod args;
pub mod cmd;
pub mod commands;
pub mod page;
pub mod plan;
pub mod progress;
