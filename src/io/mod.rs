//! Writing results safely: atomic file replacement and the removal of temporaries a
//! killed run left behind ([`atomic`]), fresh output folders ([`fresh`]), the exclusive
//! lock of a results folder ([`lock`]), the crash-proof framed journal a sweep appends to
//! ([`journal`]), the crash injection that tests their recovery ([`failpoint`]), hex
//! hashes ([`hash`]) and Matrix Market matrices ([`mtx`]).

pub mod atomic;
pub mod failpoint;
pub mod fresh;
pub mod hash;
pub mod journal;
pub mod lock;
pub mod mtx;

pub use atomic::{
    is_temp_name, parent_dir, remove_stale_temps, sync_dir, write_atomic, AtomicFile,
};
pub use fresh::fresh_dir;
