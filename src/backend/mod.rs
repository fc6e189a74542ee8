//! Compute backends other than the built-in CPU path.

pub mod gpu;
