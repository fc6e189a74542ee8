//! Crash injection for the tests that prove a kill at any instant is recoverable: with
//! `ELEVIB_FAILPOINT_EXIT_AT=k` in the environment, the k-th durability point of the
//! process (a journal append, each step of an atomic write) ends the process there and
//! then, without running destructors or flushing buffers, as a kill would. Unset (always,
//! outside those tests) it costs one relaxed atomic load. Hand-written: the `fail` crate
//! needs a cargo feature and a registry for what is one counter here.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

/// The environment variable naming the point.
pub const VAR: &str = "ELEVIB_FAILPOINT_EXIT_AT";
/// The exit code of an injected crash (128 + SIGKILL, like a kill -9).
pub const EXIT_CODE: i32 = 137;
static COUNT: AtomicU64 = AtomicU64::new(0);

fn target() -> Option<u64> {
    static TARGET: OnceLock<Option<u64>> = OnceLock::new();
    *TARGET.get_or_init(|| std::env::var(VAR).ok().and_then(|v| v.parse().ok()))
}

/// Whether this durability point is the one to crash at (the caller may first
/// leave a half-done write, then calls [`crash`]).
pub fn hit() -> bool {
    match target() {
        Some(t) => COUNT.fetch_add(1, Ordering::Relaxed) + 1 == t,
        None => false,
    }
}

/// Ends the process at once, like a kill.
pub fn crash() -> ! {
    std::process::exit(EXIT_CODE)
}

/// A durability point with nothing half-done.
pub fn point() {
    if hit() {
        crash();
    }
}
