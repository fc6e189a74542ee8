//! The reproduction report: runs every study of the paper's
//! sections 2.6 and 4 (Tables 1, 3, 4; Figs. 9-15) on the elevib model, sets each number
//! beside the paper's, checks each trend the paper claims, and writes `<out>/report.md`
//! plus one SVG per figure (through [`crate::chart`]). The view of any sweep's results
//! (plots and page) is [`crate::view`].
//!
//! The paper omits rope lengths, damping and excitation amplitudes, so its absolute
//! numbers are targets to compare with, not to force; the report says by how much each
//! differs and why, and states for every claimed trend whether it holds in elevib.
//!
//! One module per study (`table1`, `table3`, `fig09`, `fig10_11`, `fig12`, `fig13`,
//! `fig14`, `fig15`, `table4`), each writing its section through the shared
//! [`writer`] helpers; [`runs`] does every model run once, in parallel.

pub mod paper;
pub mod rope_code;

mod fig09;
mod fig10_11;
mod fig12;
mod fig13;
mod fig14;
mod fig15;
mod reproduce;
mod runs;
mod table1;
mod table3;
mod table4;
mod writer;

pub use reproduce::{
    default_out_dir, reproduce, write_summary_json, ReportSummary, ReproduceOptions,
    QUICK_MODE_TEXT,
};
pub use writer::{Check, Verdict};
