//! From results to decisions: a finished sweep judged against limits on its metrics (the
//! sweep file's `[limits]`, `--limit`, the EN 81 rope check built in), the best passing
//! design by an objective, and the worst and best variant of every metric named by its
//! scenario and swept values; for `summary.json`, the terminal and the results page.
//!
//! Files, each importing only those before it: `order` (reading order of the metrics),
//! `criteria` (limits, objective), `judge` (the streamed pass), `text` (in words).

pub mod criteria;
pub mod judge;
pub mod order;
pub mod text;

pub use criteria::{parse_limits_table, Criteria, Criterion, Objective, Sense, Source};
pub use judge::{judge_dir, Best, Decisions, Design, Extreme, LimitCount};
pub use order::{group_of, lower_is_worse, reading_order, Group};
