//! # throwcell-ops — the operator's tools
//!
//! - [`bus_tap`]: a subscriber on its own thread, for tools that listen in.
//! - [`logline`]: the JSON log lines every process writes, parsed and rendered for people.
//! - [`rundir`]: the run directory a launch writes (`summary.json`, `outcomes.jsonl`,
//!   `logs/<process>.jsonl`, `pids.json`, `cell`, `cell.toml`, `recording/`) and how to find
//!   the newest one.
//! - [`summary`]: the records of a run.
//! - [`topic_registry`]: every topic by name, for tools told a topic at run time.
//! - [`sample_view`]: samples as text or JSON for `echo`.
//! - [`rate`]: rate and period statistics for `hz`.
//! - [`recording`]: the recording files of `--record` and their reading for `replay` and the
//!   report.
//! - [`progress`]: the launcher's live status line and final table.
//! - [`report`]: the run report's series, scene and figures.

pub mod bus_tap;
pub mod logline;
pub mod progress;
pub mod rate;
pub mod recording;
pub mod report;
pub mod rundir;
pub mod sample_view;
pub mod summary;
pub mod topic_registry;
