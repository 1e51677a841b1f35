//! Recordings of the bus: every sample of every topic with the time it was received, one flat
//! file per topic in `<run>/recording/<topic>.rec` ([`format`]), read back in time order across
//! topics ([`merge`]).

pub mod format;
pub mod merge;

use std::path::{Path, PathBuf};

/// Where a run keeps its recording.
pub fn recording_dir(run: &Path) -> PathBuf {
    run.join("recording")
}

/// The file of `topic` in recording directory `dir`.
pub fn topic_file(dir: &Path, topic: &str) -> PathBuf {
    dir.join(format!("{}.rec", crate::topic_registry::file_stem(topic)))
}
