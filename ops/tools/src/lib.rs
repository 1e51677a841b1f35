//! # throwcell-ops — the operator's tools
//!
//! - [`logline`]: the JSON log lines every process writes, parsed and rendered for people.
//! - [`rundir`]: the run directory a launch writes (`summary.json`, `outcomes.jsonl`,
//!   `logs/<process>.jsonl`, `pids.json`) and how to find the newest one.

pub mod logline;
pub mod rundir;
pub mod summary;
