//! The run directory of a launch.

use std::path::{Path, PathBuf};

/// Where runs go unless told otherwise: `$THROWCELL_RUNS`, else `runs/` in the current directory.
pub fn runs_root() -> PathBuf {
    std::env::var_os("THROWCELL_RUNS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("runs"))
}

/// The most recently modified run directory under `root` (one holding `logs/`).
pub fn newest_run(root: &Path) -> Option<PathBuf> {
    std::fs::read_dir(root)
        .ok()?
        .filter_map(Result::ok)
        .filter(|e| e.path().join("logs").is_dir())
        .filter_map(|e| Some((e.metadata().ok()?.modified().ok()?, e.path())))
        .max_by(|a, b| a.0.cmp(&b.0).then_with(|| a.1.cmp(&b.1)))
        .map(|(_, p)| p)
}

/// `logs/` of a run.
pub fn logs_dir(run: &Path) -> PathBuf {
    run.join("logs")
}
