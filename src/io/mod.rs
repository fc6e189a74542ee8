//! Writing results safely: atomic file replacement and the removal of temporaries a
//! killed run left behind ([`atomic`]), fresh output folders ([`fresh`]), the exclusive
//! lock of a results folder ([`lock`]), the crash-proof framed journal a sweep appends to
//! ([`journal`]), the crash injection that tests their recovery ([`failpoint`]), hex
//! hashes ([`hash`]), Matrix Market matrices ([`mtx`]), the column descriptions beside a
//! time-history CSV ([`columns`]), bounded reading of input files ([`input`]) and the
//! process's CPU time ([`cpu_time`]).

pub mod atomic;
pub mod columns;
pub mod cpu_time;
pub mod failpoint;
pub mod fresh;
pub mod hash;
pub mod input;
pub mod journal;
pub mod lock;
pub mod mtx;

pub use atomic::{
    check_target, is_stdout, is_temp_name, parent_dir, remove_stale_temps, sync_dir, write_atomic,
    AtomicFile,
};
pub use fresh::fresh_dir;
pub use input::{read_input, MAX_INPUT_BYTES};
