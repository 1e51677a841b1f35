//! # throwcell-rundir — what the operator's tools share
//!
//! - [`layout`]: the run directory a launch writes ([`RunDir`]: every path in it) and how a
//!   tool finds the run, or the cell, to look at (re-exported here).
//! - [`summary`]: the records of a run (`outcomes.jsonl`, `summary.json`), its loop figures
//!   added up from every incarnation's stats file.
//! - [`logline`]: the JSON log lines every process writes, parsed and rendered for people.
//! - [`recording`]: `recording.mcap`, written by the recorder, read by replay and the report.
//! - [`args`]: the tools' numeric arguments, checked as they are parsed.

pub mod args;
pub mod layout;
pub mod logline;
pub mod recording;
pub mod summary;

pub use layout::{choose_cell, newest_run, runs_root, CellArgs, NoCell, RunDir, RunDirError};
