//! The integration tests as one binary (each linked test binary is a full link of the
//! library with debug info, which dominates the test build on a 2-core machine): one
//! module per theme, sharing `common` (running the executable, the exact solutions, the
//! variant batches, the fake accelerator). `cargo test --release --test suite <theme>::`
//! runs one theme.

mod common;

mod architecture;
mod browser;
mod cli;
mod complex_modes;
mod decisions;
mod estimate;
mod gpu;
mod integrity;
mod model;
mod precision;
mod readme;
mod report;
mod response;
mod sensitivity;
mod sweep;
mod travel;
mod truncation;
