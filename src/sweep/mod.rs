//! Design sweeps. A sweep file ([`spec`], its [`identity`], its [`design`]) becomes a
//! results folder: [`run`] drives a run from start or resume to the complete folder
//! ([`options`] say how; [`folder`] says what is there; [`engine`] picks the CPU or an
//! accelerator; [`batches`] loops over the shard's ids ([`shard`]) through the
//! [`pipeline`], each distinct computation once ([`dedupe`]), into the [`journal`];
//! [`complete`] turns the journal into the final files), reporting through
//! [`progress`]. [`extend`] grows a complete folder to its doubled design (`until_ci`).
//! [`merge`] joins the shards of one sweep, [`dry_run`] describes one, [`rerun`]
//! rebuilds one variant of a folder, and
//! [`results`] owns every file a folder holds. Nothing here prints.

pub mod analysis;
pub mod batches;
pub mod complete;
pub mod dedupe;
pub mod design;
pub mod dry_run;
pub mod engine;
pub mod estimate;
pub mod extend;
pub mod folder;
pub mod identity;
pub mod journal;
pub mod judge;
pub mod merge;
pub mod options;
pub mod pipeline;
pub mod progress;
pub mod rerun;
pub mod results;
pub mod run;
pub mod shard;
pub mod spec;

pub use engine::Engine;
pub use merge::{merge, MergeOptions};
pub use options::{default_out, SweepOptions};
pub use progress::{Held, Progress, Reporter, Silent, Started};
pub use run::{run, run_on, run_with};
