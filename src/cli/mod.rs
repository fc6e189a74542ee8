//! The binary's own modules: argument definitions and command implementations.

pub mod args;
pub mod commands;
